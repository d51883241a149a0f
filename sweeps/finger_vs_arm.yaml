# The paper's Fig. 6: the exercise at 60..240 BPM, finger- vs arm-driven, and finger-driven without
# the contact curriculum (agent.curriculum_frames=0).
#   dexdrummer sweep finger_vs_arm [scale=cpu|paper] [out=DIR]
defaults:
  - config
  - scale/finger_vs_arm: cpu
  - override task: unimanual_exercise
  - override randomization: paper
  - _self_
progress: false
ablation: finger_vs_arm
logger: wandb
conditions:                # what each value of `condition` sets
  finger: {drive: finger}
  arm: {drive: arm}
  finger_no_curriculum: {drive: finger, agent: {curriculum_frames: 0}}
