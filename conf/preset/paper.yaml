# @package _global_
# The paper's scale, for a machine that can carry it: 1024 parallel environments, one worker
# process per core stepping its share of them, and 60M (bimanual) / 40M (unimanual) frames
# (total_frames null picks by the number of hands).
agent:
  num_envs: 1024
  num_workers: null     # the node's cores (the largest divisor of 1024 up to them), each stepping the rest in turn
  learner_threads: null # a node of its own: the updates take every core while the workers wait
  frames_per_batch: 262144
  total_frames: null
  minibatch_size: 32768
  epochs: 5
  eval_every_frames: 5000000
  checkpoint_every_frames: 5000000
