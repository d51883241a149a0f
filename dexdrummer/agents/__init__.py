"""The low level of the hierarchy: PPO on the stage, from TorchRL parts (``dexdrummer train``)."""
