"""The policy's action space: residual arm targets on the planner's nominal, finger targets
around the settled grasp.

``ResidualAction`` is an inverse transform, so the policy stays a plain MLP with outputs in
[-1, 1]. Per hand, the policy gives 7 arm values (and, with the reactive grasp, 20 finger
values); the stage receives absolute joint targets:

- ``control=residual``: arm target = planner's nominal command at this step + ``arm_scale`` rad
  x policy value;
- ``control=scratch``: the nominal replaced by the starting posture, with ``scratch_arm_scale``;
- ``control=planner_only``: the policy's arm values ignored (what ``dexdrummer play`` does);
- fingers (reactive grasp): the planner's finger target at this step (the settled grasp, or with
  ``planner.stroke=fingers`` the finger strokes) + ``hand_scale`` rad x policy value. With the
  fixed grasp the fingers hold the settled grasp and have no action dimensions.

A zero policy output therefore plays the planner open loop (``dexdrummer play``).
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.data import Bounded, Composite
from torchrl.envs import Transform

CONTROLS = ("residual", "scratch", "planner_only")


class ResidualAction(Transform):
    """Maps the policy's action onto the stage's joint targets (see the module docstring).

    Args:
        nominal: (T, n_hands, 7) the arm commands per control step (the planner's, servo lead
            included), in radians.
        start: (n_hands, 7) the starting arm posture.
        hand_targets: (T, n_hands, 20) the planner's finger targets per control step (the reactive
            grasp), or None (the fixed grasp: no finger actions).
        arm_range, hand_range: (n_hands, 7 | 20, 2) the servos' control ranges (for normalising).
    """

    def __init__(self, nominal: np.ndarray, start: np.ndarray, hand_targets: np.ndarray | None,
                 arm_range: np.ndarray, hand_range: np.ndarray | None, control: str = "residual",
                 arm_scale: float = 0.1, scratch_arm_scale: float = 1.0, hand_scale: float = 0.2):
        super().__init__(in_keys=[], out_keys=[], in_keys_inv=["action"], out_keys_inv=["action"])
        if control not in CONTROLS:
            raise ValueError(f"control must be one of {', '.join(CONTROLS)}, not {control!r}")
        self.control = control
        self.n_hands = start.shape[0]
        self.reactive = hand_targets is not None
        lo, hi = arm_range[..., 0], arm_range[..., 1]
        to_action = lambda q: 2 * (q - lo) / (hi - lo) - 1  # noqa: E731 - radians to the stage's [-1, 1]
        base = np.repeat(start[None], len(nominal), axis=0) if control == "scratch" else nominal
        self.register_buffer("_arm_base", torch.as_tensor(to_action(base), dtype=torch.float32))
        scale = scratch_arm_scale if control == "scratch" else (0.0 if control == "planner_only" else arm_scale)
        self.register_buffer("_arm_gain", torch.as_tensor(2 * scale / (hi - lo), dtype=torch.float32))
        if self.reactive:
            hlo, hhi = hand_range[..., 0], hand_range[..., 1]
            self.register_buffer("_hand_base", torch.as_tensor(2 * (hand_targets - hlo) / (hhi - hlo) - 1,
                                                               dtype=torch.float32))
            self.register_buffer("_hand_gain", torch.as_tensor(2 * hand_scale / (hhi - hlo), dtype=torch.float32))
        self.per_hand = 7 + (20 if self.reactive else 0)
        self.step = 0

    @property
    def policy_action_dim(self) -> int:
        return self.n_hands * self.per_hand

    def _inv_call(self, td: TensorDictBase) -> TensorDictBase:
        a = td.get("action").reshape(*td.batch_size, self.n_hands, self.per_hand).clamp(-1.0, 1.0)
        # The stage's first step plays the plan's command 1 (command 0 is the starting posture).
        k = min(self.step + 1, self._arm_base.shape[0] - 1)
        arm = (self._arm_base[k] + self._arm_gain * a[..., :7]).clamp(-1.0, 1.0)
        parts = [arm]
        if self.reactive:
            h = min(self.step + 1, self._hand_base.shape[0] - 1)
            parts.append((self._hand_base[h] + self._hand_gain * a[..., 7:]).clamp(-1.0, 1.0))
        td.set("action", torch.cat(parts, dim=-1).reshape(*td.batch_size, -1))
        self.step += 1
        return td

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        self.step = 0
        return tensordict_reset

    def transform_input_spec(self, input_spec: Composite) -> Composite:
        spec = input_spec["full_action_spec", "action"]
        input_spec["full_action_spec", "action"] = Bounded(-1.0, 1.0, shape=(*spec.shape[:-1], self.policy_action_dim),
                                                           dtype=spec.dtype, device=spec.device)
        return input_spec


def check_nominal(control: str, planner, grasp_mode: str) -> None:
    """A ``ConfigError`` for a planner stroke that ``control`` or the grasp cannot take."""
    from dexdrummer.config import ConfigError

    if planner is None or planner.fingers is None:
        return
    if control == "scratch":
        raise ConfigError("control=scratch has no planner to take finger strokes from: planner.stroke=fingers "
                          "needs control=residual or planner_only")
    if grasp_mode != "reactive":
        raise ConfigError("planner.stroke=fingers needs the reactive grasp (grasp=reactive)")


def residual_for(env, control: str = "residual", arm_scale: float = 0.1, scratch_arm_scale: float = 1.0,
                 hand_scale: float = 0.2, planner=None) -> ResidualAction:
    """The ``ResidualAction`` of a stage env (a ``DrumEnv`` or a ``TransformedEnv`` over one) on
    the planner's nominal (``planner``: ``PlannerSettings``, by default arm strokes with
    ``conf/planner``'s costs), unless ``control`` needs no plan."""
    from dexdrummer.planning.actions import nominal_for

    base = env.base_env if hasattr(env, "base_env") else env
    task, physics = base.task, base.physics
    s = task.settled
    start = s.qpos[task._arm_joint_qadr]
    reactive = task.cfg.grasp_mode == "reactive"
    check_nominal(control, planner, task.cfg.grasp_mode)
    if control == "scratch":
        arm = np.repeat(start[None], task.n_steps + 1, axis=0)
        hand = np.repeat(s.hand_targets[None], task.n_steps + 1, axis=0)
    else:
        nominal = nominal_for(task, physics, planner)
        arm, hand = nominal.arm, nominal.hand
    return ResidualAction(arm, start, hand if reactive else None, task._arm_range,
                          task._hand_range if reactive else None, control, arm_scale, scratch_arm_scale, hand_scale)
