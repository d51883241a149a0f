"""The reward terms on the stage: specs hold, terms are logged, their sum is the reward."""

import torch
from omegaconf import OmegaConf
from torchrl.envs.utils import check_env_specs

from dexdrummer.config import compose
from dexdrummer.envs.torchrl_env import load_task_config, make_env
from dexdrummer.rewards import make_reward


def test_rewarded_env_passes_specs_and_logs_every_term():
    reward_cfg = OmegaConf.to_container(compose([]).reward)
    env = make_env(load_task_config(name="unimanual_exercise"), seed=0, reward_transform=make_reward(reward_cfg))
    check_env_specs(env, seed=0)
    td = env.reset()
    hold = env.base_env.hold_action()
    total = {}
    for _ in range(10):
        td["action"] = hold
        out = env.step(td)["next"]
        for k, v in out["reward_terms"].items():
            total[k] = total.get(k, 0.0) + float(v)
        td = out
    assert set(total) == {"fingertip", "fulcrum", "arm_energy", "trajectory", "drum_hit"}
    assert total["arm_energy"] < 0 and total["fingertip"] > 0 and total["fulcrum"] > 0
    weights = {"fingertip": 1.0, "fulcrum": 1.0, "arm_energy": 0.03, "trajectory": 2.0, "drum_hit": 1.0}
    assert torch.allclose(out["reward"], sum(w * out["reward_terms", k] for k, w in weights.items()))
