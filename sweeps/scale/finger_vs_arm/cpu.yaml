# @package _global_
# Fits two cores in <= 150 min: 60, 120, 180 and 240 BPM (the range's ends, where the paper's
# no-curriculum exception sits, and two tempi between) x 3 conditions x 2 seeds = 24 runs of 28672
# frames (14 batches of 2048), 688k frames, about 102 min at the exercise's measured 112 frames/s
# (`bench train`), plus about 0.75 min a run for start-up, evaluations and the video: about 120 min.
# Ran (2026-12-16) in 71 min: 194 frames/s on average, 2.9 min a run.
# Every condition gets the same tempi, frames and seeds; the contact curriculum keeps its 10,000
# frames, so finger_no_curriculum differs from finger in that alone.
defaults:
  - override /preset: cpu
agent:
  total_frames: 28672
  eval_every_frames: 14336
  checkpoint_every_frames: 4096
hydra:
  sweeper:
    params:
      song: exercise_60,exercise_120,exercise_180,exercise_240
      +condition: finger,arm,finger_no_curriculum
      seed: 0,1
