# The finger stroke of conf/grasps/five_finger_follow.yaml; the rest is conf/planner/default.yaml.
# Its middle and ring fingers both press the butt toward the palm, tip down, against the pinch (which
# turns the stick tip up when they open): the middle (43.6 N m/rad) drives the downstroke and eases
# off for the upstroke, the ring (a 2.08 N m/rad spring) follows the shaft both ways and opens for
# the upstroke, the index lifts at the top. A slow form (strikes 0.5 s apart or more) and a fast one
# (0.25 s or less), blended between: the fast one was searched at 4 Hz, the slow at 2 Hz, each on
# both tasks over 10 s, from the one stroke a (1+4)-ES found for both rates (DEVELOPERS.md). Both
# press 19-22 ms after the note (a negative lead_s): the yielding ring lets the tip reach the head
# before the fingers' full press, as an arm stroke's bead meets the head before its planned bottom;
# `play song=exercise_240` hit 49 ms early with the search's own leads (F1 0.65), 3 ms off with these (F1 1.0).
defaults:
  - default
  - _self_

fingers:
  strike: {thumb: 0.0, index: [0.076, -0.082, 0.067], middle: [0.087, 0.131, 0.172], ring: [0.16, 0.084, 0.016], little: 0.0}
  top: {thumb: 0.0, index: [0.049, -0.044, 0.109], middle: [-0.02, 0.004, 0.028], ring: [-0.234, -0.199, -0.142], little: 0.0}
  lead_s: -0.022
  finger_lead_s: {middle: 0.003, ring: 0.016}
  lift: 0.023
  fast:                 # strikes 0.25 s apart or closer; blended into the above up to 0.5 s
    strike: {thumb: 0.0, index: [0.109, -0.171, 0.057], middle: [0.021, 0.122, 0.236], ring: [0.16, 0.181, -0.08], little: 0.0}
    top: {thumb: 0.0, index: [0.046, -0.11, 0.137], middle: [-0.047, 0.022, 0.09], ring: [-0.068, -0.342, -0.119], little: 0.0}
    lead_s: -0.019
    finger_lead_s: {middle: -0.010, ring: 0.000}
