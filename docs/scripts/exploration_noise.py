"""The planner with the initial policy's exploration noise added, no learning: what PPO's first
training episodes look like (README, Training: why learning fell below the planner).

Each action dimension gets tanh(N(0, std)) around the zero residual, a fresh draw every control
step, std exp(ARM_LOG_STD) on the 7 arm values and exp(FINGER_LOG_STD) on the 20 finger targets
per hand; the evaluation stage (no randomisation, contact on), one seeded episode per seed.

    PYTHONPATH=. python docs/scripts/exploration_noise.py jazz_hard -1 -1 3 task.grasp=matched
    (song, arm log-std, finger log-std ("none": no noise), seeds, then any config overrides)
"""

import json
import math
import sys

import torch

from dexdrummer.agents.setup import agent_config, make_eval_env, reward_config, task_configs
from dexdrummer.config import compose
from dexdrummer.performance import perform, performance_metrics
from dexdrummer.planning.actions import arm_costs


def main(song: str, arm_log_std: str, finger_log_std: str, seeds: int, overrides: list[str]) -> None:
    torch.set_num_threads(1)
    cfg = compose(["task=bimanual_song", f"song={song}", *overrides])
    agent = agent_config(cfg)
    _, eval_task, _ = task_configs(cfg)
    env = make_eval_env(eval_task, reward_config(cfg, agent), agent, arm_costs(cfg), 0)
    n_hands = eval_task.n_hands
    per_hand = env.action_spec.shape[-1] // n_hands
    std = lambda s: 0.0 if s == "none" else math.exp(float(s))  # noqa: E731
    scale = torch.tensor(n_hands * ([std(arm_log_std)] * 7 + [std(finger_log_std)] * (per_hand - 7)))
    rows = []
    for seed in range(seeds):
        noise = torch.Generator().manual_seed(seed)

        def act(td, k):
            td["action"] = torch.tanh(torch.randn(scale.shape, generator=noise) * scale)
            return td

        m, _ = performance_metrics(env.base_env.task, perform(env, act, progress=False))
        rows.append({"seed": seed, "f1": round(m["f1"], 3), "stick_hold_ratio": round(m["stick_hold_ratio"], 3)})
        print(json.dumps(rows[-1]), flush=True)
    f1, held = [r["f1"] for r in rows], [r["stick_hold_ratio"] for r in rows]
    print(f"{song} arm {arm_log_std} fingers {finger_log_std}: F1 {min(f1):.2f}-{max(f1):.2f}, "
          f"held {min(held):.2f}-{max(held):.2f} over {seeds} episodes")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4]), sys.argv[5:])
