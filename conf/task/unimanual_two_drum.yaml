# One arm and hand on a drum pad and a cymbal: the paper's real-world twin.
# Every other key: conf/task/common/stage.yaml.
defaults:
  - common/stage@_here_
  - _self_

name: unimanual_two_drum
n_hands: 1
kit: pad_cymbal
song: ccdd
tempo_factor: 1.0
mapping: two_drum
strike_press: 0.03
cymbal_strike_press: 0.025
