# A candidate fast form for conf/planner/default.yaml (planner.fingers.fast), not adopted:
# a (1+4)-ES at 4 Hz over its 18 offsets and two finger leads, lead_s held at -0.019, five times the
# weight on the ring's contact, both tasks over 10 s, 49 generations (session 16, DEVELOPERS.md
# "Servos for the stroke, a stroke for the tempo"). Over those 10 s: unimanual tip 38.3 mm,
# 0.582 m/s, 39 of 40 one hit, drift 2.73 mm, middle / ring 0.65 / 0.50; bimanual
# 34.2 mm, 0.492 m/s, 39 of 40, 2.88 mm, 0.65 / 0.48 (the adopted fast form: ring 0.44 / 0.43 there).
# Over 20 s (session 17): unimanual 40.2 mm, 0.594 m/s, 78 of 80, drift 3.08 mm, 0.63 / 0.47;
# bimanual 33.9 mm, 0.462 m/s, 79 of 80, 2.88 mm, 0.65 / 0.49 (the adopted: ring 0.42 / 0.47), so
# still short of the 0.5 goal, with less swing. To try it: put this block in place of
# planner.fingers.fast and run `grasp-check mode=fingers --json`.
fast:
  strike: {thumb: 0.0, index: [0.125, -0.161, 0.065], middle: [0.004, 0.127, 0.218], ring: [0.168, 0.2, -0.079], little: 0.0}
  top: {thumb: 0.0, index: [0.068, -0.096, 0.155], middle: [-0.055, 0.034, 0.088], ring: [-0.062, -0.38, -0.134], little: 0.0}
  lead_s: -0.019
  finger_lead_s: {middle: -0.004, ring: 0.008}
