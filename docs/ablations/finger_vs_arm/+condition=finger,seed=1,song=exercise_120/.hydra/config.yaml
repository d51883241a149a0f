task:
  name: unimanual_exercise
  n_hands: 1
  kit: single_drum
  song: exercise_120
  tempo_factor: 1.0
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
  strike_press: 0.02
  cymbal_strike_press: 0.02
  piece_strike_press: null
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
    shared_grip_gap: 0.12
  hands:
    min_interval_s: 0.15
    max_travel_speed: 1.75
    chord_window_s: 1.0e-06
    travel_per_m: 1.0
    crossing: 0.5
    far_side: 0.05
    pass_window_s: 0.5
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
      index:
      - 0.064
      - -0.0655
      - 0.003
      middle:
      - 0.0541
      - 0.1772
      - 0.2009
      ring:
      - 0.1836
      - 0.0278
      - -0.0345
      little: 0.0
    top:
      thumb: 0.0
      index:
      - -0.0183
      - -0.0068
      - 0.128
      middle:
      - -0.0396
      - 0.0369
      - 0.0098
      ring:
      - -0.2218
      - -0.2514
      - -0.2609
      little: 0.0
    shape: 1.382
    max_stroke_s: 0.5
    lead_s: -0.0677
    finger_lead_s:
      middle: -0.0032
      ring: 0.0192
    lift: 0.023
    head_pitch_deg: 30.0
    fast:
      strike:
        thumb: 0.0
        index:
        - 0.1458
        - -0.1571
        - 0.0754
        middle:
        - 0.0459
        - 0.1121
        - 0.2481
        ring:
        - 0.1246
        - 0.192
        - -0.0908
        little: 0.0
      top:
        thumb: 0.0
        index:
        - 0.0643
        - -0.0968
        - 0.1477
        middle:
        - -0.0341
        - -0.002
        - 0.1217
        ring:
        - -0.0559
        - -0.3358
        - -0.1046
        little: 0.0
      shape: 1.119
      lead_s: -0.0201
      finger_lead_s:
        middle: -0.0187
        ring: 0.003
    fast_interval_s: 0.25
    slow_interval_s: 0.5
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
  num_workers: null
  envs_per_worker: null
  stagger_starts: true
  worker_threads: 1
  collector_threads: 1
  learner_threads: 1
  device: auto
  frames_per_batch: 2048
  total_frames: 28672
  curriculum_frames: 10000
  eval_every_frames: 14336
  eval_episodes: 4
  eval_seed: 0
  checkpoint_every_frames: 4096
  time_limit_min: null
song: exercise_120
tempo_scale: null
hands: null
segment:
  start_s: null
  duration_s: null
mapping: null
video:
  enabled: true
  cameras:
  - drummer
  fps: 60
  width: 640
  height: 480
  quality: fast
audio:
  enabled: true
  reference: false
  soundfont: null
progress: false
grasp: null
control: null
drive: null
logger: wandb
experiment: null
wandb: {}
ablation: finger_vs_arm
resume: null
checkpoint: null
seed: 1
out: null
conditions:
  finger:
    drive: finger
    planner:
      stroke: fingers
  arm:
    drive: arm
    planner:
      stroke: arm
  finger_no_curriculum:
    drive: finger
    planner:
      stroke: fingers
    agent:
      curriculum_frames: 0
condition: finger
