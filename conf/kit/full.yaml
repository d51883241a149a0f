# The seven-piece kit for the bimanual song task, placed for a seated drummer.
# World frame: the robot sits at the origin facing +x, +y is its left, z is up; metres and degrees.
# `position` is the centre of the playing surface (the top of the head or cymbal); `tilt_deg`
# tilts the surface toward the robot; `strike` is how far from the centre, toward the robot,
# a stick should land (as a fraction of the radius). Sizes from shared/reference/robot_specs.md.
name: full
pieces:
  snare:     {kind: drum,   position: [0.62, 0.10, 0.62], radius: 0.178, depth: 0.14, tilt_deg: 5}
  tom_high:  {kind: drum,   position: [0.80, 0.18, 0.80], radius: 0.127, depth: 0.20, tilt_deg: 15}
  tom_mid:   {kind: drum,   position: [0.80, -0.14, 0.80], radius: 0.152, depth: 0.22, tilt_deg: 15}
  tom_floor: {kind: drum,   position: [0.60, -0.40, 0.60], radius: 0.203, depth: 0.36, tilt_deg: 0}
  hihat:     {kind: cymbal, position: [0.54, 0.44, 0.80], radius: 0.178, tilt_deg: 0}
  crash:     {kind: cymbal, position: [0.84, 0.46, 1.02], radius: 0.229, tilt_deg: 15}
  ride:      {kind: cymbal, position: [0.82, -0.58, 0.96], radius: 0.254, tilt_deg: 10}
strike: 0.3
