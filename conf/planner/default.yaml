# The planner (dexdrummer/planning/): stick motion primitives and the CasADi arm optimiser.
stroke: arm             # arm: the arm strokes, the grasp held; fingers: the arm still above the piece, the
                        # fingers strike (planning/finger_stroke.py; each hand must play one piece)
primitives:
  lift_per_s: 0.25      # the stick rises this much (m) per second between two strokes of a hand ...
  min_lift: 0.03        # ... at least this much ...
  max_lift: 0.12        # ... and at most this much
  velocity_gain: 0.5    # louder strokes lift higher: lift * (1 + gain * (velocity / 127 - 0.5))
  rest_lift: 0.10       # where a hand with nothing to play waits, above its last strike point
  pitch_deg: 25.0       # the stick points down toward the kit by this much at a strike ...
  pitch_lift_deg: 10.0  # ... and flattens by up to this much at the top of a lift
  clearance: 0.03       # a move between strikes keeps the tip this far above the surfaces it passes over ...
  max_clearance_lift: 0.30  # ... lifting up to this much for it
  max_stroke_s: 0.5     # a stroke rises and falls within this; in longer gaps the stick waits at the top
  strike_lead_s: 0.02   # the tip meets the head this long before a stroke's planned bottom (which is
                        # the strike press below the surface), so the bottom is placed this much after
                        # the note (play-all: hits landed 20 ms early on average without it)
  shared_grip_gap: 0.12 # m: the two hands take turns on a piece only where, both sticks on its strike
                        # point, their grips stay this far apart (on the full kit not the crash, 10.5 cm,
                        # nor the ride, 9.5: sharing its ostinato, each palm knocked the other's stick)
hands:                  # which hand plays which hit (dexdrummer/planning/hands.py: an exact search)
  min_interval_s: 0.15  # a hand's fastest repeat (about 6.7 strokes/s)
  max_travel_speed: 1.75  # m/s from strike point to strike point, a climb over the kit counted (null: no limit)
  chord_window_s: 1.0e-6  # hits closer than this are simultaneous
  travel_per_m: 1.0     # the cost of a metre of stick travel ...
  crossing: 0.5         # ... of a hit played with the hands crossed ...
  far_side: 0.05        # ... and of one a hand plays on the other side of the kit's centre line
  pass_window_s: 0.5    # no hand moves past the other within this of the other's stroke (0: no rule)
arm:
  tracking: 100.0       # per m^2 of stick tip and tail error
  velocity: 1.0e-3      # per (rad/s)^2
  acceleration: 1.0e-6  # per (rad/s^2)^2
  posture: 1.0e-3       # per rad^2 away from the starting posture (fixes the arm's redundancy and the
                        # stick's free roll; much less left IPOPT ~500 iterations on an ill-posed problem)
  velocity_margin: 0.9  # the fraction of the Panda's joint velocity limits a plan may use
  max_iter: 1000
  tolerance: 1.0e-6     # IPOPT's optimality tolerance ...
  acceptable_tolerance: 1.0e-4  # ... and the looser one it may stop at after three iterations within it
fingers:                # finger strokes (dexdrummer/planning/finger_stroke.py): the arm still, the stick
                        # seesawing about the thumb-index pinch
  # rad added to each finger's flexion joints (one offset, or one per joint, proximal first) at a
  # strike (the downstroke) and at the top (the upstroke), for the default grip as it holds finger
  # strokes (conf/grasps/five_finger.yaml and its finger_stroke settings): its middle and ring both
  # press the butt toward the palm, tip down, against the pinch (which turns the stick tip up when
  # they let go). The middle (43.6 N m/rad) drives the downstroke and eases off for the upstroke,
  # the ring (a 2.08 N m/rad spring) follows the shaft both ways and opens for the upstroke, the
  # index lifts at the top. Each form found by a CMA-ES run on both tasks at its own rate, scored by
  # the worst of issue 13's goals (docs/notes/developers_log.md, "A steeper press, and the stick meeting the head
  # as over the snare"); measured with the arm still (`grasp-check mode=fingers`, 20 s): see
  # docs/grip.md. Other grips need their own (the signs depend on where each finger meets
  # the shaft).
  strike: {thumb: 0.0, index: [0.064, -0.0655, 0.003], middle: [0.0541, 0.1772, 0.2009], ring: [0.1836, 0.0278, -0.0345], little: 0.0}
  top: {thumb: 0.0, index: [-0.0183, -0.0068, 0.128], middle: [-0.0396, 0.0369, 0.0098], ring: [-0.2218, -0.2514, -0.2609], little: 0.0}
  shape: 1.382          # each finger presses s ** shape of the press profile s (1 at a strike, 0 at the
                        # top): above 1 a narrower press and a longer top, so a quicker downstroke from
                        # the same top (at 1 the 2 Hz strike was 0.67 m/s, at 1.5 0.90 and at 2 1.08,
                        # with the same swing), which the 2 Hz stroke spends on a higher top
  max_stroke_s: 0.5     # in longer gaps the stick waits at the top
  lead_s: -0.0677       # the press leads the strike by this much; negative: it follows the note. The
                        # yielding ring lets the tip reach the head before the fingers' full press, as
                        # an arm stroke's bead meets the head before its planned bottom. Searched with
                        # the offsets, held to the hits' timing of the stroke before it (`play
                        # task=unimanual_exercise song=exercise_60|120 planner.stroke=fingers`: 9 / 6 ms)
  finger_lead_s: {middle: -0.0032, ring: 0.0192}  # s, a finger's own lead on top of lead_s
  lift: 0.023           # with stroke=fingers, the settled grasp's tip this far (m) above the piece ...
  head_pitch_deg: 30.0  # ... the stick meeting the piece's head at this angle (the exercise's snare:
                        # 25.4 degrees below the horizontal, as the arm strokes' 25 meet it at 29.6;
                        # the full kit's toms, tilted toward the player, 15.7: at 25 they met the stick
                        # at 39 degrees, and the tip's swing along the head's normal fell by a tenth)
  fast:                 # the stroke for strikes fast_interval_s apart or closer (strike, top, lead_s,
                        # finger_lead_s, shape; what it leaves out is the above), blended into the above
                        # up to slow_interval_s; null: one stroke at every tempo (planner.fingers.fast=null:
                        # an override of {} merges into this one and keeps it). This one was searched at
                        # 4 Hz, the one above at 2 Hz, each on both tasks over 12 s
    strike: {thumb: 0.0, index: [0.1458, -0.1571, 0.0754], middle: [0.0459, 0.1121, 0.2481], ring: [0.1246, 0.192, -0.0908], little: 0.0}
    top: {thumb: 0.0, index: [0.0643, -0.0968, 0.1477], middle: [-0.0341, -0.002, 0.1217], ring: [-0.0559, -0.3358, -0.1046], little: 0.0}
    shape: 1.119
    lead_s: -0.0201
    finger_lead_s: {middle: -0.0187, ring: 0.003}
  fast_interval_s: 0.25
  slow_interval_s: 0.5
