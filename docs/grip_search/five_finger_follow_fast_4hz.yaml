# A candidate fast form for conf/planner/five_finger_follow.yaml (planner.fingers.fast), not adopted:
# a (1+4)-ES at 4 Hz over its 18 offsets and two finger leads, lead_s held at -0.019, five times the
# weight on the ring's contact, both tasks over 10 s, 49 generations (session 16, DEVELOPERS.md
# "Servos for the stroke, a stroke for the tempo"). Over those 10 s: unimanual tip 38.3 mm,
# 0.582 m/s, 39 of 40 one hit, drift 2.73 mm, middle / ring 0.65 / 0.50; bimanual
# 34.2 mm, 0.492 m/s, 39 of 40, 2.88 mm, 0.65 / 0.48 (the adopted fast form: ring 0.44 / 0.43 there).
# Not measured over 20 s, on exercise_240's timing or in the tests: the ring sits at the 0.5 goal
# with no margin. To try it: put this block in place of the file's `fast:` and run
# `grasp-check mode=fingers task.grasp=five_finger_follow planner=five_finger_follow --json`.
fast:
  strike: {thumb: 0.0, index: [0.125, -0.161, 0.065], middle: [0.004, 0.127, 0.218], ring: [0.168, 0.2, -0.079], little: 0.0}
  top: {thumb: 0.0, index: [0.068, -0.096, 0.155], middle: [-0.055, 0.034, 0.088], ring: [-0.062, -0.38, -0.134], little: 0.0}
  lead_s: -0.019
  finger_lead_s: {middle: -0.004, ring: 0.008}
