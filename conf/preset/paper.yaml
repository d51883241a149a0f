# @package _global_
# The paper's scale, for a machine that can carry it: 1024 parallel environments and 60M
# (bimanual) / 40M (unimanual) frames (total_frames null picks by the number of hands).
agent:
  num_envs: 1024
  frames_per_batch: 262144
  total_frames: null
  minibatch_size: 32768
  epochs: 5
  eval_every_frames: 5000000
  checkpoint_every_frames: 5000000
