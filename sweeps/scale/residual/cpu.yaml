# @package _global_
# Fits two cores in <= 150 min: 3 controls x 2 seeds; planner_only is one `play` (seconds), the four
# training runs get 163840 frames (80 batches of 2048) each, 655k frames, about 98 min at 112
# frames/s, plus about a minute a run for start-up, evaluations and the video: about 105 min. The README's residual run on this song reached its best F1 by 61k frames, so residual
# and scratch are compared past the point where residual RL had converged there.
defaults:
  - override /preset: cpu
agent:
  total_frames: 163840
  eval_every_frames: 40960
  checkpoint_every_frames: 8192
hydra:
  sweeper:
    params:
      control: planner_only,residual,scratch
      seed: 0,1
