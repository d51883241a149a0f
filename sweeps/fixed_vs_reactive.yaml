# The paper's Fig. 5: the genres, Easy and Hard, with a fixed or a reactive grasp, bimanual.
#   dexdrummer sweep fixed_vs_reactive [scale=cpu|paper] [out=DIR] [hydra.launcher.n_jobs=N]
# scale=cpu (the default): sweeps/scale/fixed_vs_reactive/cpu.yaml; scale=paper: the paper's grid.
defaults:
  - config
  - scale/fixed_vs_reactive: cpu
  - override task: bimanual_song
  - override randomization: paper
  - _self_
progress: false
ablation: fixed_vs_reactive   # which of the paper's figures the report draws these runs in
logger: wandb                 # offline unless WANDB_MODE says otherwise; csv logs are written too
