# The paper's Fig. 6: the exercise at 60..240 BPM, finger- vs arm-driven, and finger-driven without
# the contact curriculum (agent.curriculum_frames=0). Finger-driven runs correct the planner's finger
# strokes (planner.stroke=fingers: the arm still over the snare, the fingers strike) under the
# arm-energy penalty; arm-driven ones correct its arm strokes, without the penalty (the paper's).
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
  finger: {drive: finger, planner: {stroke: fingers}}
  arm: {drive: arm, planner: {stroke: arm}}
  finger_no_curriculum: {drive: finger, planner: {stroke: fingers}, agent: {curriculum_frames: 0}}
