# @package _global_
# The paper's grid and frames: seven tempi x 3 conditions x 2 seeds = 42 runs of 40M frames.
defaults:
  - override /preset: paper
hydra:
  sweeper:
    params:
      song: exercise_60,exercise_90,exercise_120,exercise_150,exercise_180,exercise_210,exercise_240
      +condition: finger,arm,finger_no_curriculum
      seed: 0,1
