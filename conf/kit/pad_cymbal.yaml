# The paper's real-world twin: a drum pad and a cymbal (the two-drum mapping plays cymbals on
# `hihat` and everything else on `snare`). A practice pad is a low, wide drum. The pad stands in
# front of the (right) arm, where its stick starts; the cymbal beside it, inward and higher, so
# that the stick never starts under the cymbal.
name: pad_cymbal
pieces:
  snare: {kind: drum,   position: [0.60, -0.24, 0.62], radius: 0.15, depth: 0.04, tilt_deg: 0}
  hihat: {kind: cymbal, position: [0.62, 0.10, 0.80], radius: 0.18, tilt_deg: 10}
strike: 0.2
