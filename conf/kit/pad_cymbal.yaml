# The paper's real-world twin: a drum pad and a cymbal (the two-drum mapping plays cymbals on
# `hihat` and everything else on `snare`). A practice pad is a low, wide drum.
name: pad_cymbal
pieces:
  snare: {kind: drum,   position: [0.60, -0.34, 0.62], radius: 0.15, depth: 0.04, tilt_deg: 0}
  hihat: {kind: cymbal, position: [0.66, -0.02, 0.84], radius: 0.20, tilt_deg: 10}
strike: 0.2
