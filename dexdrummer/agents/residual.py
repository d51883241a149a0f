"""The policy's action space: residual arm targets on the planner's nominal, finger targets
around the settled grasp.

``ResidualAction`` is an inverse transform, so the policy stays a plain MLP with outputs in
[-1, 1]. Per hand, the policy gives 7 arm values (and, with the reactive grasp, one per hand joint, finger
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

from dexdrummer.agents.controls import CONTROLS  # noqa: F401 (read from here too)


class ResidualAction(Transform):
    """Maps the policy's action onto the stage's joint targets (see the module docstring).

    Args:
        nominal: (T, n_hands, 7) the arm commands per control step (the planner's, servo lead
            included), in radians; (S, T, n_hands, 7) for a ``StageBatch`` of S stages, one
            plan each.
        start: (n_hands, 7) the starting arm posture ((S, n_hands, 7) for S stages).
        hand_targets: (T, n_hands, J) the planner's finger targets per control step, J the hand's
            joints (``HandModel.n_joints``; the reactive grasp; (S, T, n_hands, J) for S stages), or
            None (the fixed grasp: no finger actions).
        arm_range, hand_range: (n_hands, 7 | J, 2) the servos' control ranges (for normalising).
    """

    def __init__(self, nominal: np.ndarray, start: np.ndarray, hand_targets: np.ndarray | None,
                 arm_range: np.ndarray, hand_range: np.ndarray | None, control: str = "residual",
                 arm_scale: float = 0.1, scratch_arm_scale: float = 1.0, hand_scale: float = 0.2):
        super().__init__(in_keys=[], out_keys=[], in_keys_inv=["action"], out_keys_inv=["action"])
        if control not in CONTROLS:
            raise ValueError(f"control must be one of {', '.join(CONTROLS)}, not {control!r}")
        self.control = control
        # Each stage's plan (arm, finger targets) in radians, which residual_for sets: what a policy's
        # fingerprint hashes (agents/fingerprint.py).
        self.plan_arrays: list = []
        # One stage or a batch of them: the buffers always carry a leading stage axis.
        self.stages = nominal.shape[0] if nominal.ndim == 4 else None
        if self.stages is None:
            nominal, start = nominal[None], start[None]
            hand_targets = None if hand_targets is None else hand_targets[None]
        self.n_hands = start.shape[1]
        self.reactive = hand_targets is not None
        lo, hi = arm_range[..., 0], arm_range[..., 1]
        to_action = lambda q: 2 * (q - lo) / (hi - lo) - 1  # noqa: E731 - radians to the stage's [-1, 1]
        base = np.repeat(start[:, None], nominal.shape[1], axis=1) if control == "scratch" else nominal
        self.register_buffer("_arm_base", torch.as_tensor(to_action(base), dtype=torch.float32))
        scale = scratch_arm_scale if control == "scratch" else (0.0 if control == "planner_only" else arm_scale)
        self.register_buffer("_arm_gain", torch.as_tensor(2 * scale / (hi - lo), dtype=torch.float32))
        if self.reactive:
            hlo, hhi = hand_range[..., 0], hand_range[..., 1]
            # Within the stage's [-1, 1], where the stage clips it anyway: a finger stroke's target
            # past a servo's range (the ring's squeeze against its joint limits) would otherwise
            # swallow a residual that pulls it back. (The arm's nominal, which the servo lead takes
            # a little past the range on fast moves, stays as the shipped policies learned on it.)
            hand_base = np.clip(2 * (hand_targets - hlo) / (hhi - hlo) - 1, -1.0, 1.0)
            self.register_buffer("_hand_base", torch.as_tensor(hand_base, dtype=torch.float32))
            self.register_buffer("_hand_gain", torch.as_tensor(2 * hand_scale / (hhi - hlo), dtype=torch.float32))
        self.per_hand = 7 + (hand_targets.shape[-1] if self.reactive else 0)
        n = base.shape[0]
        self._stage_index = torch.arange(n)
        self._steps = torch.zeros(n, dtype=torch.long)  # control steps since each stage's reset (state, not a parameter)

    @property
    def step(self) -> int:
        """Control steps since the (first) stage's reset."""
        return int(self._steps[0])

    @step.setter
    def step(self, value: int) -> None:
        """Puts every stage's plan at control step ``value``."""
        self._steps.fill_(int(value))

    @property
    def policy_action_dim(self) -> int:
        return self.n_hands * self.per_hand

    def _at(self, base: torch.Tensor) -> torch.Tensor:
        # The stage's first step plays the plan's command 1 (command 0 is the starting posture).
        rows = base[self._stage_index, (self._steps + 1).clamp(max=base.shape[1] - 1)]
        return rows if self.stages is not None else rows[0]

    def _inv_call(self, td: TensorDictBase) -> TensorDictBase:
        a = td.get("action").reshape(*td.batch_size, self.n_hands, self.per_hand).clamp(-1.0, 1.0)
        arm = (self._at(self._arm_base) + self._arm_gain * a[..., :7]).clamp(-1.0, 1.0)
        parts = [arm]
        if self.reactive:
            parts.append((self._at(self._hand_base) + self._hand_gain * a[..., 7:]).clamp(-1.0, 1.0))
        td.set("action", torch.cat(parts, dim=-1).reshape(*td.batch_size, -1))
        self._steps += 1
        return td

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        mask = None if tensordict is None else tensordict.get("_reset", None)
        if mask is None or self.stages is None:
            self._steps.zero_()
        else:
            self._steps[mask.reshape(self.stages)] = 0  # a partial reset restarts only those stages' plans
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
    """The ``ResidualAction`` of a stage env (a ``DrumEnv``, a ``StageBatch`` or a
    ``TransformedEnv`` over one) on the planner's nominal (``planner``: ``PlannerSettings``, by
    default arm strokes with ``conf/planner``'s costs), unless ``control`` needs no plan."""
    base = env.base_env if hasattr(env, "base_env") else env
    stages = getattr(base, "stages", None)  # a StageBatch: one plan per stage, stacked
    if stages is None:
        *arrays, plan = _residual_arrays(base, control, planner)
        residual = ResidualAction(*arrays, control, arm_scale, scratch_arm_scale, hand_scale)
        residual.plan_arrays = [plan]
        return residual
    parts = [_residual_arrays(s, control, planner) for s in stages]
    for p in parts[1:]:  # the servo ranges are the model's: the same in every stage
        if not all(np.array_equal(a, b) for a, b in zip(p[3:5], parts[0][3:5]) if a is not None):
            raise RuntimeError("the stages of a batch have different servo ranges")
    nominal, start = np.stack([p[0] for p in parts]), np.stack([p[1] for p in parts])
    hand = None if parts[0][2] is None else np.stack([p[2] for p in parts])
    residual = ResidualAction(nominal, start, hand, parts[0][3], parts[0][4], control, arm_scale, scratch_arm_scale,
                              hand_scale)
    residual.plan_arrays = [p[5] for p in parts]
    return residual


def _residual_arrays(stage, control: str, planner):
    """A stage's (nominal, start, hand targets or None, arm range, hand range or None, plan): ``plan``
    the (arm, finger targets) in radians that the residual corrects, the fixed grasp's held fingers
    included (what a policy's fingerprint hashes, ``agents.fingerprint``)."""
    from dexdrummer.envs.nominal import nominal_for

    task, physics = stage.task, stage.physics
    s = task.settled
    start = s.qpos[task.arm_joint_qadr]
    reactive = task.cfg.grasp_mode == "reactive"
    check_nominal(control, planner, task.cfg.grasp_mode)
    if control == "scratch":
        arm = np.repeat(start[None], task.n_steps + 1, axis=0)
        hand = np.repeat(s.hand_targets[None], task.n_steps + 1, axis=0)
    else:
        nominal = nominal_for(task, physics, planner)
        arm, hand = nominal.arm, nominal.hand
    return (arm, start, hand if reactive else None, task.arm_range, task.hand_range if reactive else None,
            (arm, hand))
