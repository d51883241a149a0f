# PPO on the stage (dexdrummer/agents/ppo.py), the paper's Appendix "Simulation Training".
# The paper: gamma 0.8, GAE lambda 0.9, policy and value MLPs of 3 x 512.
name: ppo
control: residual         # residual: planner + residual arm; scratch: no planner; planner_only: no arm action
drive: finger             # finger: the paper's reward and curriculum; arm: no arm-energy penalty, no curriculum
arm_scale: 0.1            # rad of arm target per unit of residual action (control=residual)
scratch_arm_scale: 1.0    # rad around the starting posture per unit of action (control=scratch)
hand_scale: 0.2           # rad of finger target around the settled grasp per unit of action (reactive grasp)
gamma: 0.8
gae_lambda: 0.9
cells: [512, 512, 512]
# Exploration: the policy's initial log-std before the tanh, for the arm residual and the fingers.
# Measured on jazz_hard's planner (F1 0.81) with that noise alone (docs/training.md): the 20 finger
# targets per hand at exp(-1) drop a stick in every episode (F1 0.00-0.15), at exp(-4) none
# (0.76-0.80), at exp(-5) 0.84; the arm at exp(-1) keeps the sticks but plays 0.53-0.72, at
# exp(-2) 0.63-0.72. The paper's (one std for both): init_log_std -1, finger_init_log_std null.
init_log_std: -2.0        # the arm residual's: exp(-2) = 0.14, x arm_scale = 0.014 rad
finger_init_log_std: -5.0 # the fingers' (reactive grasp); null: init_log_std
finger_policy: separate   # separate: with the reactive grasp, one policy network for the arm residual and one
                          # for the fingers, each with its own learning rate (lr_schedule=adaptive steers each
                          # by the KL of its own actions); shared: one network for both (the paper's). Shared,
                          # the fingers' tiny std set the rate for the arm too: on jazz_hard 1e-7-9e-6,
                          # against 7e-7-2e-4 for the arm alone (grasp=fixed) (docs/training.md)
lr: 3.0e-4
lr_schedule: adaptive     # adaptive: the policy's lr divided / multiplied by 1.5 after a minibatch step that
                          # leaves its KL above 2 x / below 0.5 x target_kl (rsl_rl's rule), the value network's
                          # kept at lr; constant (the paper's); linear / cosine from lr to lr_end over total_frames.
                          # With the fingers' tiny std one step at 3e-4 moved the policy 3.5-11 nats a batch
                          # (kl_batch) and a residual run drifted into dropping the stick; adaptive held
                          # 0.02-0.04 at lr 1.5e-6-1.8e-5 and played 1.0 from 41k frames, no drops (docs/notes/developers_log.md)
lr_end: 0.0
lr_bounds: [1.0e-7, 1.0e-3]  # where lr_schedule=adaptive keeps the policy's lr
target_kl: 0.02           # constant, linear, cosine: the policy stops for the rest of a batch once a
                          # minibatch's approximate KL passes this (the value network keeps learning);
                          # adaptive: the KL the lr is steered to; null: no limit. With finger_init_log_std -5
                          # a tiny std makes a small step a large KL: without the limit jazz_hard's KL reached
                          # 100-280 a batch and F1 fell to 0.53; with it, one step a batch. The paper's: null
critic_warmup_frames: 4096 # batches that start before this many frames train the value network alone
                          # (its explained variance on the first batch: 0.05; 0.6 after it). 0: none
clip_epsilon: 0.2
entropy_coef: 1.0e-3
critic_coef: 0.5
epochs: 4                 # passes over each collected batch
minibatch_size: 512
max_grad_norm: 1.0
num_envs: 2               # environments in all (1: one, in this process); envs_per_worker given: its product
num_workers: null         # worker processes; null: the largest divisor of num_envs up to the cores
envs_per_worker: null     # environments each worker steps in turn (one StageBatch); null: num_envs / num_workers
stagger_starts: true      # the environments' first episodes cut at i / num_envs of the song, so that a batch
                          # holds every part of it (started together, 32 environments gave a batch of 2048
                          # frames one 64-step stretch of the song); false: all in step
worker_threads: 1         # torch threads in each worker (it simulates: MuJoCo runs on one thread)
collector_threads: 1      # torch threads of the collecting process (small-batch policy, parent transforms)
learner_threads: 1        # torch threads of the updates (the workers wait then); null: every core. On two
                          # shared cores 2 threads made an update 7-15x slower than 1 (busy cores stall them)
device: auto              # the learner's device: auto (cuda when present), cpu, cuda[:N]; collection stays on CPU
frames_per_batch: 2048    # frames collected between updates, over all environments
total_frames: 200000      # null: the paper's 60M (bimanual) / 40M (unimanual)
curriculum_frames: 10000  # stick-kit contact off for this many frames first (drive=finger)
eval_every_frames: 20000  # a deterministic evaluation episode, written to eval/step_N.json
eval_episodes: 4          # and this many randomised ones (friction, gains), beside the planner's on them
eval_seed: 0              # randomised evaluation episode i is seeded eval_seed + i
checkpoint_every_frames: 20000
time_limit_min: null      # stop (evaluate, checkpoint) after the batch that passes this many minutes
