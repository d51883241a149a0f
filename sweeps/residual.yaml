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
# A planner that misses: on this stage the planner alone plays ccccdddd perfectly at its own depths,
# so, as the paper's real-robot planner (0.8), it is given an error the residual can correct: every
# stroke planned 1.5 cm into the head instead of the table's depths (planner alone: F1 0.55, five of
# eight hits missed or merged; a residual run, `preset=cpu`, reached 1.0 at 72k frames, docs/training.md).
task:
  strike_press: 0.015
  cymbal_strike_press: null
progress: false
ablation: arm_control
logger: wandb
