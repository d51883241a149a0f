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
init_log_std: -1.0        # the policy's initial std before the tanh: exp(-1) = 0.37
lr: 3.0e-4
clip_epsilon: 0.2
entropy_coef: 1.0e-3
critic_coef: 0.5
epochs: 4                 # passes over each collected batch
minibatch_size: 512
max_grad_norm: 1.0
num_envs: 2               # environments stepping in parallel worker processes (1: in this process)
frames_per_batch: 2048    # frames collected between updates, over all environments
total_frames: 200000      # null: the paper's 60M (bimanual) / 40M (unimanual)
curriculum_frames: 10000  # stick-kit contact off for this many frames first (drive=finger)
eval_every_frames: 20000  # a deterministic evaluation episode, written to eval/step_N.json
checkpoint_every_frames: 20000
time_limit_min: null      # stop (evaluate, checkpoint) after the batch that passes this many minutes
