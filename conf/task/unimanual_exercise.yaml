# One arm and hand on a single drum: the finger exercise at 60..240 BPM (the paper's Fig. 6).
# Every other key: conf/task/common/stage.yaml.
defaults:
  - common/stage@_here_
  - _self_

name: unimanual_exercise
n_hands: 1
kit: single_drum
song: exercise_120
tempo_factor: 1.0
mapping: default
strike_press: 0.02
cymbal_strike_press: 0.02
