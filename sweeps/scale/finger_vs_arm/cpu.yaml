# @package _global_
# Fits two cores in <= 150 min: 60, 120, 180 and 240 BPM (the range's ends, where the paper's
# no-curriculum exception sits, and two tempi between) x 3 conditions x 2 seeds = 24 runs of 32768
# frames (16 batches of 2048), 786k frames, about 117 min at the exercise's measured 112 frames/s
# (`bench train`). Every condition gets the same tempi, frames and seeds; the contact curriculum
# keeps its 10,000 frames, so finger_no_curriculum differs from finger in that alone.
defaults:
  - override /preset: cpu
agent:
  total_frames: 32768
  eval_every_frames: 16384
  checkpoint_every_frames: 4096
hydra:
  sweeper:
    params:
      song: exercise_60,exercise_120,exercise_180,exercise_240
      +condition: finger,arm,finger_no_curriculum
      seed: 0,1
