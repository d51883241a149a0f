# @package _global_
# A run that finishes in about a minute on two cores: a 2 s exercise, tiny networks, few frames.
defaults:
  - override /task: unimanual_exercise
song: exercise_120
segment:
  duration_s: 2.0
agent:
  num_envs: 1
  cells: [64, 64]
  frames_per_batch: 128
  total_frames: 512
  minibatch_size: 64
  epochs: 2
  curriculum_frames: 128
  critic_warmup_frames: 128  # one batch: the policy learns from the second
  eval_episodes: 2
  eval_every_frames: 256
  checkpoint_every_frames: 256
