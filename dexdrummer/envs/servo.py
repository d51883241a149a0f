"""The stage's action mapping: actions in [-1, 1] to the arms' and hands' servo set-points.

A ``ServoMap`` is built once the physics is compiled (``SongTask`` makes one at every bind) from
the actuators' ids and control ranges. The policy, the planner and deployment all speak in
these normalised actions; a fixed grasp (``grasp_mode=fixed``) has no hand part, and its fingers
keep the settled grasp's targets.
"""

from __future__ import annotations

import numpy as np

from dexdrummer.description.panda import N_JOINTS as ARM_JOINTS  # per arm (Panda)


def action_dim(n_hands: int, n_hand_joints: int, reactive: bool) -> int:
    """The action's size: per hand the arm's joints, and the hand's too when the grasp is reactive."""
    return (ARM_JOINTS + (n_hand_joints if reactive else 0)) * n_hands


class ServoMap:
    """Normalised actions to servo set-points, and back, for the compiled stage.

    ``arm_act`` / ``hand_act``: (n_hands, joints) actuator ids; ``arm_range`` / ``hand_range``:
    (n_hands, joints, 2) their control ranges (radians); ``reactive``: whether actions drive the fingers.
    """

    def __init__(self, arm_act: np.ndarray, hand_act: np.ndarray, arm_range: np.ndarray, hand_range: np.ndarray,
                 reactive: bool):
        self.arm_act, self.hand_act = arm_act, hand_act
        self.arm_range, self.hand_range = arm_range, hand_range
        self.reactive = reactive
        self.n_hands = len(arm_act)

    def normalise_arm(self, q: np.ndarray) -> np.ndarray:
        """Arm joint targets (n_hands, 7) in radians to actions in [-1, 1]."""
        lo, hi = self.arm_range[..., 0], self.arm_range[..., 1]
        return 2 * (np.asarray(q) - lo) / (hi - lo) - 1

    def normalise_hand(self, q: np.ndarray) -> np.ndarray:
        lo, hi = self.hand_range[..., 0], self.hand_range[..., 1]
        return 2 * (np.asarray(q) - lo) / (hi - lo) - 1

    def hold_action(self, arm_q: np.ndarray, hand_targets: np.ndarray) -> np.ndarray:
        """The flat action that holds the arms at ``arm_q`` and the fingers at ``hand_targets``."""
        parts = [self.normalise_arm(arm_q)]
        if self.reactive:
            parts.append(self.normalise_hand(hand_targets))
        return np.concatenate(parts, axis=1).reshape(-1)

    def targets(self, action, ctrl: np.ndarray, fixed_hand_targets: np.ndarray) -> np.ndarray:
        """The servo set-points (a copy of ``ctrl`` with the arms' and hands' entries set) that a
        stage action in [-1, 1] asks for; a fixed grasp sets the hands to ``fixed_hand_targets``."""
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(self.n_hands, -1), -1.0, 1.0)
        target = np.array(ctrl, dtype=np.float64)
        lo, hi = self.arm_range[..., 0], self.arm_range[..., 1]
        target[self.arm_act] = lo + (a[:, :ARM_JOINTS] + 1) * 0.5 * (hi - lo)
        if self.reactive:
            hlo, hhi = self.hand_range[..., 0], self.hand_range[..., 1]
            target[self.hand_act] = hlo + (a[:, ARM_JOINTS:] + 1) * 0.5 * (hhi - hlo)
        else:
            target[self.hand_act] = fixed_hand_targets
        return target


class ServoActionsMixin:
    """The task's action methods, on its ``ServoMap`` (``self._servos``, made at every bind) and its
    settled grasp; a part of ``SongTask``."""

    @property
    def action_dim(self) -> int:
        return action_dim(self.n_hands, self.hand_model.n_joints, self.cfg.grasp_mode == "reactive")

    def action_spec(self, physics):
        from dm_env import specs

        return specs.BoundedArray((self.action_dim,), np.float64, -1.0, 1.0, name="joint_targets")

    def normalise_arm(self, q: np.ndarray) -> np.ndarray:
        """Arm joint targets (n_hands, 7) in radians to actions in [-1, 1]."""
        return self._servos.normalise_arm(q)

    def normalise_hand(self, q: np.ndarray) -> np.ndarray:
        return self._servos.normalise_hand(q)

    def hold_action(self) -> np.ndarray:
        """The action that holds the starting arm pose and the settled grasp."""
        s = self.settled
        return self._servos.hold_action(s.qpos[self._arm_joint_qadr], s.hand_targets)

    def servo_targets(self, action, ctrl: np.ndarray) -> np.ndarray:
        """The servo set-points (a copy of ``ctrl`` with the arms' and hands' entries set) that a
        stage action in [-1, 1] asks for; the fixed grasp keeps the settled finger targets."""
        return self._servos.targets(action, ctrl, self._settled.hand_targets if self._settled is not None else None)
