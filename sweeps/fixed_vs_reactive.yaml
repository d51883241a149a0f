# The paper's Fig. 5: the six genres, Easy and Hard, with a fixed or a reactive grasp, bimanual.
#   dexdrummer sweep fixed_vs_reactive [out=DIR] [hydra.launcher.n_jobs=N]
defaults:
  - config
  - override task: bimanual_song
  - override preset: cpu
  - override randomization: paper
  - _self_
progress: false
hydra:
  sweeper:
    params:
      song: rock_easy,rock_hard,pop_easy,pop_hard,funk_easy,funk_hard,jazz_easy,jazz_hard,hiphop_easy,hiphop_hard,latin_easy,latin_hard
      grasp: fixed,reactive
      seed: 0,1,2
