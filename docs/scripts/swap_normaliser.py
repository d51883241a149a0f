"""Which drifted, a run's policy or its observation normaliser? Every pairing of the policy of
one checkpoint with the normaliser statistics of another, each played on the evaluation stage
(the deterministic episode, then randomised episodes 0 and 1): F1 and hold ratio
(DEVELOPERS.md, Training: why residual runs drifted into dropping the stick).

    PYTHONPATH=. python docs/scripts/swap_normaliser.py RUN 40960,81920,122880
    (a run directory with checkpoints/step_N.pt for each of the frame counts)
"""

import sys

import torch
from omegaconf import OmegaConf

from dexdrummer.agents.checkpoint import load_checkpoint
from dexdrummer.agents.evaluate import episode
from dexdrummer.agents.evaluations import make_randomised_eval_env
from dexdrummer.agents.models import make_actor
from dexdrummer.agents.setup import agent_config, make_eval_env, planner_for, reward_config, task_configs, vecnorm_of

RANDOMISED_SEEDS = (0, 1)


def main(run: str, frames: list[int]) -> None:
    torch.set_num_threads(1)
    states = {n: load_checkpoint(f"{run}/checkpoints/step_{n}.pt") for n in frames}
    cfg = OmegaConf.create(states[frames[0]]["config"])
    agent = agent_config(cfg)
    _, eval_task, _ = task_configs(cfg)
    planner, reward = planner_for(cfg, agent, eval_task), reward_config(cfg, agent)
    env = make_eval_env(eval_task, reward, agent, planner, 0)
    randomised = make_randomised_eval_env(cfg, eval_task, reward, agent, planner, 0)
    obs_dim, act_dim = env.observation_spec["observation"].shape[-1], env.action_spec.shape[-1]
    for policy_frames in frames:
        actor = make_actor(obs_dim, act_dim, agent.cells, agent.init_log_std)
        actor.load_state_dict(states[policy_frames]["actor"])
        for stats_frames in frames:
            played = []
            for stage, seeds in ((env, [None]), (randomised, RANDOMISED_SEEDS)):
                vecnorm_of(stage).load_state_dict(states[stats_frames]["vecnorm"])
                for seed in seeds:
                    if seed is not None:
                        stage.set_seed(seed)
                    m = episode(stage, actor)[0]
                    played.append(f"{m['f1']:.2f}/{m['stick_hold_ratio']:.2f}")
            print(f"policy {policy_frames} normaliser {stats_frames}: deterministic {played[0]}, "
                  f"randomised {', '.join(played[1:])} (F1/held)", flush=True)


if __name__ == "__main__":
    main(sys.argv[1], [int(n) for n in sys.argv[2].split(",")])
