# The finger stroke of conf/grasps/five_finger_follow.yaml; the rest is conf/planner/default.yaml.
# Its middle and ring fingers both press the butt toward the palm, tip down, against the pinch (which
# turns the stick tip up when they open): the middle (44 N m/rad) drives the downstroke and eases off
# for the upstroke, the ring (a 2.05 N m/rad spring) follows the shaft both ways and opens for the
# upstroke, the index's proximal and distal joints lift at the top; the back fingers lead the index by
# 12 ms. Found by a (1+4)-ES over these offsets, the leads, the back fingers' squeeze, stiffness and
# contact time constant and the arm's lift, on both tasks at 2 and 4 Hz over 8 s (DEVELOPERS.md).
defaults:
  - default
  - _self_

fingers:
  strike: {thumb: 0.0, index: [0.07, -0.078, 0.076], middle: [0.104, 0.106, 0.202], ring: [0.152, 0.129, 0.016], little: 0.0}
  top: {thumb: 0.0, index: [0.056, -0.075, 0.091], middle: [-0.014, -0.021, 0.065], ring: [-0.214, -0.184, -0.208], little: 0.0}
  lead_s: 0.03
  finger_lead_s: {middle: 0.012, ring: 0.012}
  lift: 0.023
