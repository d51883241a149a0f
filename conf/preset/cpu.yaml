# @package _global_
# Training that fits two cores: 32 environments in one worker process per core (2 x 16 here), the
# paper's networks. 16 stages a worker carry the per-step cost of TorchRL, the transforms and the
# collecting process 16 times less often than one: `bench train` 0.45-0.50 of the physics limit,
# against 0.26-0.28 with two environments (docs/training.md).
agent:
  num_envs: 32
  frames_per_batch: 2048
  total_frames: 400000
  minibatch_size: 512
  epochs: 4
  eval_every_frames: 20480
  checkpoint_every_frames: 20480
