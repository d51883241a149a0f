# @package _global_
# Fits two cores in <= 150 min (README, "Sweeps and the report"): one Easy and one Hard track of
# three genres x fixed|reactive x 2 seeds = 24 runs of 16384 frames (8 PPO batches of 2048) each,
# 393k frames in all, about 77 min at the bimanual stage's measured 85 frames/s, plus about 2 min a
# run for start-up, evaluations and the last evaluation's video (measured when this was set: a 20 s
# song's video took 100 s to render here; the 60 fps recorder now takes about 30-45 s), about 125 min
# in all (less now). Both grasps get the same frames, songs and seeds, so
# their ratio per difficulty is the paper's comparison at a small budget.
defaults:
  - override /preset: cpu
agent:
  total_frames: 16384
  eval_every_frames: 8192
  checkpoint_every_frames: 4096
hydra:
  sweeper:
    params:
      song: rock_easy,rock_hard,funk_easy,funk_hard,jazz_easy,jazz_hard
      grasp: fixed,reactive
      seed: 0,1
