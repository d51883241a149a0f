# The finger exercise: one snare in front of the right hand.
name: single_drum
pieces:
  snare: {kind: drum, position: [0.62, -0.18, 0.62], radius: 0.178, depth: 0.14, tilt_deg: 5}
strike: 0.3
