# DexDrummer's root config. Every job composes it; override any key on the command line:
#   dexdrummer config song=funk_hard tempo_factor=2
defaults:
  - task: bimanual_song   # the stage: conf/task/{bimanual_song,unimanual_exercise,unimanual_two_drum}.yaml
  - _self_

song: rock_easy        # a built-in name (`dexdrummer songs`) or a path to a MIDI file
tempo_factor: 3.0      # slow the song down this many times before playing (the paper uses 3)
segment:
  start_s: 0.0         # performance seconds, after the tempo factor
  duration_s: null     # null: to the end of the song
mapping: default       # note mapping: default, two_drum, or a .yaml/.json file (see conf/mapping/)
flam_window_s: 0.03    # merge strokes on the same piece closer than this
hit_window_s: 0.05     # a played hit matches a target hit within this window
seed: 0
out: null              # run directory; null: runs/<job>/<timestamp>
