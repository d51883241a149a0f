"""DexDrummer's SLURM launcher as a hydra plugin: hydra instantiates launchers only from the
``hydra_plugins`` namespace. ``dexdrummer sweep ... hydra/launcher=submitit_slurm`` picks it
(``hydra.launcher._target_``); what it changes and why: ``dexdrummer/sweep_slurm.py``."""

from dexdrummer import sweep_slurm


class SlurmLauncher(sweep_slurm.SlurmLauncher):
    """hydra-submitit-launcher's SlurmLauncher, waiting for every job (``dexdrummer.sweep_slurm``)."""
