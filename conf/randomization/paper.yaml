# The paper's domain randomisation (its Appendix), for training; evaluation uses `none`.
enabled: true
observation_noise_std: 0.05   # N(0, std^2) on proprioception and stick positions, every step
stick_friction: 0.2           # friction coefficient + U(-0.2, 0.2), drawn once per environment
gain_scale: 0.1               # every servo's gains * U(0.9, 1.1), drawn once per environment
seed: 0
