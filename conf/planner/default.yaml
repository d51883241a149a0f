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
                        # pivoting about the thumb-index fulcrum
  back_rad: 0.3         # middle, ring and little flexion added at a strike (they press the butt side in)
  index_rad: 0.1        # index flexion added at the top (the lever's other side, for the upstroke)
  thumb_rad: 0.0        # thumb flexion added at a strike
  max_stroke_s: 0.5     # in longer gaps the stick waits at the top
  lead_s: -0.05         # the press leads the strike by this much; negative: the head meets the tip before
                        # the full press (measured on exercise_240: +0.03 played 85 ms early, F1 0)
  lift: 0.02            # with stroke=fingers, the settled grasp's tip this far (m) above the piece
