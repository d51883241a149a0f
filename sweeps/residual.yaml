# The arm-control ablation on the two-drum twin: planner only, planner + residual, RL from scratch
# (the paper: F1 0.8 / 1.0 / 0.5).
#   dexdrummer sweep residual [scale=cpu|paper] [out=DIR]
defaults:
  - config
  - scale/residual: cpu
  - override task: unimanual_two_drum
  - override randomization: paper
  - _self_
song: ccccdddd
progress: false
ablation: arm_control
logger: wandb
