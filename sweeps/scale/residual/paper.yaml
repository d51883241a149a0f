# @package _global_
# The paper's scale: 3 controls x 3 seeds, 40M frames for each training run.
defaults:
  - override /preset: paper
hydra:
  sweeper:
    params:
      control: planner_only,residual,scratch
      seed: 0,1,2
