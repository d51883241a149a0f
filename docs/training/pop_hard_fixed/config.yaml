task:
  name: bimanual_song
  n_hands: 2
  kit: full
  song: rock_easy
  tempo_factor: 3.0
  segment_start_s: 0.0
  segment_duration_s: null
  mapping: default
  flam_window_s: 0.03
  lead_in_s: 0.5
  tail_s: 0.5
  lookahead: 5
  control_timestep: 0.05
  pd_hz: 100
  pd_interpolate: true
  physics_timestep: 0.001
  hit_window_s: 0.05
  strike_press: 0.03
  cymbal_strike_press: 0.025
  piece_strike_press:
    snare: 0.035
    hihat: 0.035
    ride: 0.025
  debounce_s: 0.03
  grasp: five_finger
  grasp_mode: reactive
  stick_friction: 1.0
  terminate_on_drop: true
  drop_radius: 0.05
  pedestal_height: 0.6
  arm_spacing: 0.44
  variation:
    stick_friction: 0.0
    gain_scale: 0.0
    per: episode
planner:
  stroke: arm
  primitives:
    lift_per_s: 0.25
    min_lift: 0.03
    max_lift: 0.12
    velocity_gain: 0.5
    rest_lift: 0.1
    pitch_deg: 25.0
    pitch_lift_deg: 10.0
    clearance: 0.03
    max_clearance_lift: 0.3
    max_stroke_s: 0.5
    strike_lead_s: 0.02
  arm:
    tracking: 100.0
    velocity: 0.001
    acceleration: 1.0e-06
    posture: 0.001
    velocity_margin: 0.9
    max_iter: 1000
    tolerance: 1.0e-06
    acceptable_tolerance: 0.0001
  fingers:
    strike:
      thumb: 0.0
      index: 0.0
      middle: 0.12
      ring: 0.0
      little: 0.0
    top:
      thumb: 0.0
      index: 0.05
      middle: -0.05
      ring: -0.2
      little: 0.0
    max_stroke_s: 0.5
    lead_s: 0.01
    lift: 0.025
reward:
  terms:
    fingertip:
      weight: 1.0
      eps: 1.0e-06
    fulcrum:
      weight: 1.0
      bound: 0.04
      margin: 0.04
    arm_energy:
      weight: 0.03
    trajectory:
      weight: 2.0
      bound: 0.01
      margin: 0.05
    drum_hit:
      weight: 1.0
randomization:
  enabled: true
  observation_noise_std: 0.05
  stick_friction: 0.2
  gain_scale: 0.1
  seed: 0
agent:
  name: ppo
  control: residual
  drive: finger
  arm_scale: 0.1
  scratch_arm_scale: 1.0
  hand_scale: 0.2
  gamma: 0.8
  gae_lambda: 0.9
  cells:
  - 512
  - 512
  - 512
  init_log_std: -2.0
  finger_init_log_std: -5.0
  finger_policy: separate
  lr: 0.0003
  lr_schedule: adaptive
  lr_end: 0.0
  lr_bounds:
  - 1.0e-07
  - 0.001
  target_kl: 0.02
  critic_warmup_frames: 4096
  clip_epsilon: 0.2
  entropy_coef: 0.001
  critic_coef: 0.5
  epochs: 4
  minibatch_size: 512
  max_grad_norm: 1.0
  num_envs: 32
  num_workers: 2
  envs_per_worker: 4
  stagger_starts: true
  worker_threads: 1
  collector_threads: 1
  learner_threads: 1
  device: auto
  frames_per_batch: 2048
  total_frames: 400000
  curriculum_frames: 10000
  eval_every_frames: 20480
  eval_episodes: 4
  eval_seed: 0
  checkpoint_every_frames: 20480
  time_limit_min: 15
song: pop_hard
tempo_scale: null
hands: null
segment:
  start_s: null
  duration_s: null
mapping: null
video: false
audio:
  enabled: true
  reference: false
  soundfont: null
progress: true
grasp: fixed
control: null
drive: null
logger: csv
experiment: null
wandb: {}
ablation: null
resume: null
checkpoint: null
seed: 0
out: runs/pop_hard_fixed_s12
