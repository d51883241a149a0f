"""The trained policy as one TorchScript file: raw observation in, deterministic action out.

``export_policy(checkpoint, path)`` writes ``path`` (a ``torch.jit.script`` module) and
``path`` with ``.json`` for its suffix (what a deployment needs to know about it). The module
maps a float32 observation, ``(obs_dim,)`` or ``(B, obs_dim)``, the concatenation of
``OBSERVATION_KEYS`` in that order (Table II's, the JSON's ``observation_keys``), to the policy's
action in [-1, 1]:

0. the observation put in the order training concatenated it: ``make_env``'s ``CatTensors``
   sorts its keys by name (TorchRL's default), so the network's input is not Table II's order
   (the JSON's ``training_order``); the module takes Table II's order and permutes it;
1. the observation normaliser of training, frozen at the checkpoint's statistics, exactly as
   TorchRL's ``VecNormV2`` computes it: with ``loc``, ``var`` the running means of x and x^2 and
   ``count`` the frames seen, ``bias = 1 - exp(count * log(decay))``, ``mean = loc / bias``,
   ``scale = max(sqrt((var - loc^2) / bias), eps)``, then ``(x - mean) / scale``;
2. the actor's MLP;
3. the mean half of its output through TorchRL's safe tanh (``TanhNormal``'s deterministic
   sample with low -1 and high 1: ``tanh`` clamped to 1 - float32 resolution).

``load_policy(path)`` needs only torch and json: no dexdrummer.agents, no TorchRL.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import warnings
from pathlib import Path
from typing import Any

import torch
from torch import nn

from dexdrummer.errors import DexDrummerError

# VecNormV2's settings in dexdrummer.agents.setup (make_training_env / make_eval_env) and its eps default.
VECNORM_DECAY = 0.9999
VECNORM_EPS = 1e-4
FORMAT = 1


class ExportError(DexDrummerError):
    """A policy file that is missing, unreadable or does not fit the task it is used on."""


class ExportedPolicy(nn.Module):
    """Normalise, MLP, safe tanh of the mean: the deterministic policy on a raw observation."""

    def __init__(self, mlp: nn.Module, obs_loc: torch.Tensor, obs_scale: torch.Tensor, action_dim: int,
                 order: torch.Tensor):
        super().__init__()
        self.mlp = mlp
        self.register_buffer("order", order.to(torch.int64))  # input index of each network input
        self.register_buffer("obs_loc", obs_loc.detach().clone().to(torch.float32))
        self.register_buffer("obs_scale", obs_scale.detach().clone().to(torch.float32))
        self.action_dim = action_dim
        self.tanh_limit = 1.0 - float(torch.finfo(torch.float32).resolution)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        x = (obs.to(torch.float32).index_select(-1, self.order) - self.obs_loc) / self.obs_scale
        loc = self.mlp(x)[..., : self.action_dim]
        return loc.tanh().clamp(-self.tanh_limit, self.tanh_limit)


def vecnorm_loc_scale(state: dict, key: str = "observation", decay: float = VECNORM_DECAY,
                      eps: float = VECNORM_EPS) -> tuple[torch.Tensor, torch.Tensor]:
    """The (mean, scale) a ``VecNormV2`` state dict normalises ``key`` with (its ``_norm``, op for op)."""
    extra = state.get("_extra_state") or {}
    sep = ".-|-."
    try:
        loc, var, count = (extra[f"{name}{sep}{key}"] for name in ("loc", "var", "count"))
    except KeyError:
        raise ExportError(f"the checkpoint's normaliser has no statistics for {key!r}") from None
    loc, var, count = torch.as_tensor(loc), torch.as_tensor(var), torch.as_tensor(count)
    bias = (1 - (count * math.log(decay)).exp()).to(loc.dtype)
    var = var - loc.pow(2)
    loc = loc / bias
    var = var / bias
    return loc, var.sqrt().clamp_min(eps)


def training_order(keys) -> list[str]:
    """The order ``make_env`` concatenates the named observations into ``"observation"``: its
    ``CatTensors(list(OBSERVATION_KEYS), "observation", del_keys=False)`` sorts them by name."""
    from torchrl.envs import CatTensors

    return [str(k) for k in CatTensors(list(keys), "observation", del_keys=False).in_keys]


def permutation(keys, sizes, order) -> torch.Tensor:
    """For each position of the concatenation in ``order``, its index in the concatenation in ``keys``."""
    start = dict(zip(keys, itertools.accumulate([0, *sizes])))
    size = dict(zip(keys, sizes))
    return torch.cat([torch.arange(start[k], start[k] + size[k]) for k in order])


def _plain_mlp(mlp: nn.Module) -> nn.Sequential:
    """TorchRL's ``MLP`` as a plain ``nn.Sequential`` of its layers (scriptable, same weights)."""
    layers = [m for m in mlp.children()]
    for m in layers:
        if not isinstance(m, (nn.Linear, nn.Tanh)):
            raise ExportError(f"cannot export a policy layer of type {type(m).__name__}")
    return nn.Sequential(*layers)


class _GroupedMLP(nn.Module):
    """``models.GroupedPolicyNet`` as plain layers (scriptable, same weights, same output)."""

    def __init__(self, mlps: list[nn.Sequential], to_action: torch.Tensor):
        super().__init__()
        self.mlps = nn.ModuleList(mlps)
        self.register_buffer("to_action", to_action.to(torch.int64))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        locs, log_stds = [], []
        for mlp in self.mlps:
            out = mlp(x)
            half = out.shape[-1] // 2
            locs.append(out[..., :half])
            log_stds.append(out[..., half:])
        return torch.cat([torch.cat(locs, -1).index_select(-1, self.to_action),
                          torch.cat(log_stds, -1).index_select(-1, self.to_action)], -1)


def _plain_policy(net: nn.Module) -> tuple[nn.Module, int, int]:
    """(scriptable network to mean and log-std, observation size, action size) of the actor's net."""
    from dexdrummer.agents.models import GroupedPolicyNet

    if isinstance(net, GroupedPolicyNet):
        mlps = [_plain_mlp(net.nets[g]) for g in net.names]
        return _GroupedMLP(mlps, net.to_action), int(mlps[0][0].in_features), int(net.to_action.numel())
    return _plain_mlp(net), int(net[0].in_features), int(net[-1].out_features) // 2


def _policy_from_checkpoint(state: dict):
    """(actor, run config, agent config, evaluation task config) of a loaded checkpoint."""
    from omegaconf import OmegaConf

    from dexdrummer.agents.setup import agent_config, make_policy, task_configs

    run_cfg = OmegaConf.create(state["config"])
    agent = agent_config(run_cfg)
    _, task_cfg, _ = task_configs(run_cfg)
    weights = state["actor"]
    groups = agent.action_groups(task_cfg.n_hands, task_cfg.grasp_mode == "reactive", task_cfg.hand_model.n_joints)
    first = weights.get("module.0.module.0.0.weight" if groups is None else "module.0.module.0.nets.arm.0.weight")
    last = [k for k in weights if k.endswith(".weight")][-1]
    if first is None:
        raise ExportError("the checkpoint's actor is not the MLP policy of dexdrummer.agents.models")
    obs_dim = int(first.shape[1])
    action_dim = len(groups) if groups is not None else int(weights[last].shape[0]) // 2
    actor = make_policy(agent, task_cfg, obs_dim, action_dim)
    actor.load_state_dict(weights)
    return actor, run_cfg, agent, task_cfg


def export_policy(checkpoint, path) -> Path:
    """Writes the checkpoint's deterministic policy to ``path`` (TorchScript) and ``path``.json."""
    from dexdrummer.agents.checkpoint import load_checkpoint
    from dexdrummer.envs.task import observation_dims
    from dexdrummer.envs.torchrl_env import OBSERVATION_KEYS
    from dexdrummer.planning.actions import arm_costs, planner_settings

    path = Path(path)
    for target in (path, meta_path(path)):
        if target.is_dir():
            raise ExportError(f"{target} is a directory: out= names the policy file to write (e.g. policy.pt)")
    state = checkpoint if isinstance(checkpoint, dict) else load_checkpoint(checkpoint, prefer="best")
    actor, run_cfg, agent, task_cfg = _policy_from_checkpoint(state)
    # ProbabilisticActor > TensorDictModule > Sequential(policy network, NormalParamExtractor)
    net, obs_dim, action_dim = _plain_policy(actor.module[0].module[0])
    loc, scale = vecnorm_loc_scale(state["vecnorm"])
    if loc.shape != (obs_dim,):
        raise ExportError(f"the normaliser's statistics have shape {tuple(loc.shape)}, the policy takes {obs_dim}")
    n = task_cfg.n_hands
    sizes = observation_dims(n, task_cfg.lookahead, task_cfg.hand_model.n_joints)
    if sum(sizes.values()) != obs_dim:
        raise ExportError(f"the policy takes {obs_dim} observations, its task {task_cfg.name} gives "
                          f"{sum(sizes.values())}")
    order = training_order(OBSERVATION_KEYS)
    perm = permutation(OBSERVATION_KEYS, [sizes[k] for k in OBSERVATION_KEYS], order)
    with warnings.catch_warnings():  # torch 2.9+ marks TorchScript deprecated; it is what deployments load
        warnings.simplefilter("ignore", DeprecationWarning)
        module = torch.jit.script(ExportedPolicy(net, loc, scale, action_dim, perm).eval())
    meta = {
        "format": FORMAT, "obs_dim": obs_dim, "action_dim": action_dim,
        "observation_keys": list(OBSERVATION_KEYS), "observation_sizes": [sizes[k] for k in OBSERVATION_KEYS],
        "training_order": order,  # the network's (and the normaliser's) input order, permuted inside
        "task": task_cfg.name, "song": task_cfg.song, "n_hands": n,
        "control_timestep": task_cfg.control_timestep,
        "agent": {"control": agent.control, "arm_scale": agent.arm_scale,
                  "scratch_arm_scale": agent.scratch_arm_scale, "hand_scale": agent.hand_scale,
                  "grasp_mode": task_cfg.grasp_mode},
        "frames": int(state["frames"]),
        # Enough to rebuild the stage (plan, grasp, kinematics) without hydra: TaskConfig.from_dict.
        "task_config": dataclasses.asdict(task_cfg),
        "planner_arm": dataclasses.asdict(arm_costs(run_cfg)),
        # The nominal the residual corrects: "arm" strokes, or "fingers" (the run config's planner.fingers).
        "planner_stroke": planner_settings(run_cfg).stroke,
        "seed": int(run_cfg.get("seed", 0)),
        "normaliser": {"decay": VECNORM_DECAY, "eps": VECNORM_EPS},
    }
    text = json.dumps(meta, indent=2, default=_jsonable)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        module.save(str(path))
        meta_path(path).write_text(text)
    except (OSError, RuntimeError) as exc:  # torch reports a file it cannot open as a RuntimeError
        raise ExportError(f"{path}: cannot write ({getattr(exc, 'strerror', None) or str(exc).splitlines()[0]})") from None
    return path


def _jsonable(x: Any):
    if isinstance(x, tuple):
        return list(x)
    raise TypeError(f"{type(x).__name__} is not JSON serialisable")


def meta_path(path) -> Path:
    return Path(path).with_suffix(".json")


def load_policy(path) -> tuple[torch.jit.ScriptModule, dict]:
    """The exported policy and its JSON: ``(module, meta)``. Only torch.jit and json."""
    path = Path(path)
    if not path.is_file():
        raise ExportError(f"no exported policy at {path}")
    if not meta_path(path).is_file():
        raise ExportError(f"{path}: its description {meta_path(path).name} is missing")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            module = torch.jit.load(str(path), map_location="cpu")
    except Exception as exc:  # torch raises several kinds for a file that is not TorchScript
        raise ExportError(f"{path}: not a TorchScript policy ({type(exc).__name__})") from None
    try:
        meta = json.loads(meta_path(path).read_text())
    except json.JSONDecodeError as exc:
        raise ExportError(f"{meta_path(path)}: not JSON ({exc.msg})") from None
    missing = {"obs_dim", "action_dim", "observation_keys", "observation_sizes", "agent"} - set(meta)
    if missing:
        raise ExportError(f"{meta_path(path)}: missing {', '.join(sorted(missing))}")
    module.eval()
    return module, meta
