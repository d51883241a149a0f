# @package _global_
# Fits two cores in <= 150 min (docs/sweeps_and_report.md): one Easy and one Hard track of
# three genres x fixed|reactive x 2 seeds = 24 runs of 32768 frames (16 PPO batches of 2048 from
# preset=cpu's 32 environments) each, 786k frames in all, about 66 min at the bimanual stage's
# 200 frames/s (bench train: 221 on rock_easy with 2 x 16), plus about 2 min a run for start-up,
# four evaluations and the last evaluation's video, about 115 min in all. Both grasps get the same
# frames, songs and seeds, so their ratio per difficulty is the paper's comparison at a small budget.
defaults:
  - override /preset: cpu
agent:
  total_frames: 32768
  eval_every_frames: 8192
  checkpoint_every_frames: 4096
hydra:
  sweeper:
    params:
      song: rock_easy,rock_hard,funk_easy,funk_hard,jazz_easy,jazz_hard
      grasp: fixed,reactive
      seed: 0,1
