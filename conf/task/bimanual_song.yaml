# Two Pandas with DG-5F hands on the full seven-piece kit, playing a song (the paper's Fig. 5).
# Every other key: conf/task/common/stage.yaml.
defaults:
  - common/stage@_here_
  - _self_

name: bimanual_song
n_hands: 2
kit: full
song: rock_easy
tempo_factor: 3.0
mapping: default
strike_press: 0.03
cymbal_strike_press: 0.025
piece_strike_press: {snare: 0.035, hihat: 0.035, ride: 0.025}  # play-all measured
