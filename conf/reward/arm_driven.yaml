# The paper's arm-driven baseline: the same terms without the arm-energy penalty.
defaults:
  - paper
  - _self_
terms:
  arm_energy: null
