# @package _global_
# Fits two cores in <= 150 min: 3 controls x 2 seeds; planner_only is one `play` (seconds), the four
# training runs get 122880 frames (60 batches of 2048) each, 492k frames, about 48 min at the 170
# frames/s `preset=cpu` trains this task at (the stage with one noslip iteration), plus about a
# minute a run for start-up, evaluations and the video: about 55 min. docs/training.md's residual run on
# this setting reached F1 1.0 at 72k frames, so residual and scratch are compared past the point
# where residual RL had converged there.
defaults:
  - override /preset: cpu
agent:
  total_frames: 122880
  eval_every_frames: 40960
  checkpoint_every_frames: 8192
hydra:
  sweeper:
    params:
      control: planner_only,residual,scratch
      seed: 0,1
