# A tiny grid of the same shape as the paper's sweeps: two settings, very few frames.
#   dexdrummer sweep smoke [out=DIR]
defaults:
  - config
  - override preset: smoke
  - override randomization: paper
  - _self_
agent:
  total_frames: 256
  eval_every_frames: 128
  checkpoint_every_frames: 128
progress: false
hydra:
  sweeper:
    params:
      grasp: fixed,reactive
