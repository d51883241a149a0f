# @package _global_
# Training that fits two cores: two environments in worker processes, the paper's networks.
agent:
  num_envs: 2
  frames_per_batch: 2048
  total_frames: 400000
  minibatch_size: 512
  epochs: 4
  eval_every_frames: 20480
  checkpoint_every_frames: 20480
