# A tiny grid of the same shape as the paper's sweeps: one condition of each ablation, very few
# frames, so that `dexdrummer report` on it draws every figure (about a minute here).
#   dexdrummer sweep smoke [out=DIR]
# Every condition plays the smoke preset's 2 s exercise (one snare), the grasp ablation's too: the
# report's grasp figure then has an "exercise" panel rather than Easy and Hard.
defaults:
  - config
  - override preset: smoke
  - override randomization: paper
  - _self_
agent:
  total_frames: 256
  eval_every_frames: 128
  checkpoint_every_frames: 128
progress: false
logger: wandb              # offline unless WANDB_MODE says otherwise; csv logs are written too
conditions:                # what each value of `condition` sets: one condition of each ablation
  planner_only: {ablation: arm_control, control: planner_only}     # residual.yaml
  fixed_grasp: {ablation: fixed_vs_reactive, grasp: fixed}          # fixed_vs_reactive.yaml
  arm_driven: {ablation: finger_vs_arm, drive: arm}                 # finger_vs_arm.yaml
hydra:
  sweeper:
    params:
      +condition: planner_only,fixed_grasp,arm_driven
