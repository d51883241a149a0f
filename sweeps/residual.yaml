# The arm-control ablation on the two-drum twin: planner only, planner + residual, RL from scratch
# (the paper: F1 0.8 / 1.0 / 0.5).
#   dexdrummer sweep residual [out=DIR]
defaults:
  - config
  - override task: unimanual_two_drum
  - override preset: cpu
  - override randomization: paper
  - _self_
song: ccccdddd
progress: false
hydra:
  sweeper:
    params:
      control: planner_only,residual,scratch
      seed: 0,1,2
