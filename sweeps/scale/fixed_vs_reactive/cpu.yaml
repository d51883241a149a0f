# @package _global_
# Fits two cores in <= 150 min (README, "Sweeps and the report"): one Easy and one Hard track of
# three genres x fixed|reactive x 2 seeds = 24 runs of 20480 frames (10 PPO batches of 2048) each,
# 491k frames in all, about 91 min at the bimanual stage's measured 85-100 frames/s, plus start-up
# and evaluations. Both grasps get the same frames, songs and seeds, so their ratio per difficulty
# is the paper's comparison at a small budget.
defaults:
  - override /preset: cpu
agent:
  total_frames: 20480
  eval_every_frames: 10240
  checkpoint_every_frames: 4096
hydra:
  sweeper:
    params:
      song: rock_easy,rock_hard,funk_easy,funk_hard,jazz_easy,jazz_hard
      grasp: fixed,reactive
      seed: 0,1
