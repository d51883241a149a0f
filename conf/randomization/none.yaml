# No domain randomisation (evaluation, `dexdrummer play`).
enabled: false
observation_noise_std: 0.0
stick_friction: 0.0
gain_scale: 0.0
seed: 0
