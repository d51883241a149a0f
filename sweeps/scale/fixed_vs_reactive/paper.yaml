# @package _global_
# The paper's grid and frames: six genres x Easy/Hard x fixed|reactive x 3 seeds = 72 runs of 60M
# frames (preset=paper: 1024 environments). For a cluster: hydra/launcher=submitit_slurm (docs/sweeps_and_report.md).
defaults:
  - override /preset: paper
hydra:
  sweeper:
    params:
      song: rock_easy,rock_hard,pop_easy,pop_hard,funk_easy,funk_hard,jazz_easy,jazz_hard,hiphop_easy,hiphop_hard,latin_easy,latin_hard
      grasp: fixed,reactive
      seed: 0,1,2
