# The paper's Fig. 6: the exercise at 60..240 BPM, finger- vs arm-driven, and finger-driven without
# the contact curriculum (agent.curriculum_frames=0).
#   dexdrummer sweep finger_vs_arm [out=DIR]
defaults:
  - config
  - override task: unimanual_exercise
  - override preset: cpu
  - override randomization: paper
  - _self_
progress: false
conditions:                # what each value of `condition` sets
  finger: {drive: finger}
  arm: {drive: arm}
  finger_no_curriculum: {drive: finger, agent: {curriculum_frames: 0}}
hydra:
  sweeper:
    params:
      song: exercise_60,exercise_90,exercise_120,exercise_150,exercise_180,exercise_210,exercise_240
      +condition: finger,arm,finger_no_curriculum
      seed: 0,1
