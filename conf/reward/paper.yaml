# The paper's reward (Table I): in-hand contact, external contact and task terms.
# Each term: its weight and, for distances, the tolerance g's bound and margin (m).
terms:
  fingertip: {weight: 1.0, eps: 1.0e-6}
  fulcrum: {weight: 1.0, bound: 0.04, margin: 0.04}     # thumb and index tips to the fulcrum
  arm_energy: {weight: 0.03}
  trajectory: {weight: 2.0, bound: 0.01, margin: 0.05}  # stick tip and tail to the plan
  drum_hit: {weight: 1.0}
