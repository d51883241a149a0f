"""The grasp's state on the stage: settling the grip, and whether each stick is still held.

``GraspStateMixin`` is the part of ``SongTask`` that settles the grasp once per model (the
starting pose by inverse kinematics, fingers closed on welded sticks, released, left until
still) and, at every control step, measures it: the fulcrum's drift in the palm frame, which
fingers touch the stick, and "held" (grasp_probe.md, "What counts as held"). It reads the ids
the task binds (``StageBindingMixin``) and keeps its per-step state on the task.
"""

from __future__ import annotations

import logging

import mujoco
import numpy as np

from dexdrummer.envs import grasp as grasp_lib
from dexdrummer.envs.ik import AxisTarget, solve_site_ik
from dexdrummer.envs.stage_binding import HAND_NAMES
from dexdrummer.planning.primitives import stick_direction

log = logging.getLogger(__name__)

START_REACH = (0.57, 0.055, 0.615)  # forward, inward of the arm's base, height (m): above the kit's snare
START_HEIGHT = 0.12  # the stick tip starts this far above that point
START_PITCH_DEG = 25.0  # and points down toward the kit by this much
READY_Q = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785])


def pitch_meeting_head(forward, normal, head_pitch_deg: float) -> float:
    """The pitch (degrees below the horizontal, as ``SongTask.stick_pose_targets`` takes it) at
    which a stick pointing along the horizontal ``forward`` meets a head of unit ``normal`` at
    ``head_pitch_deg``. The full kit's toms tilt about 15 degrees toward the player, so a stick
    pitched as over the flat snare meets them 10 degrees steeper."""
    forward, normal = np.asarray(forward, float), np.asarray(normal, float)
    # -axis . normal = sin(head pitch) for axis = cos(p) forward - sin(p) z, that is
    # a sin(p) + b cos(p) = sin(head pitch) with a = z . normal and b = -forward . normal.
    a, b = float(normal[2]), float(-forward @ normal)
    return float(np.degrees(np.arcsin(np.sin(np.radians(head_pitch_deg)) / np.hypot(a, b)) - np.arctan2(b, a)))


class GraspStateMixin:
    """Settling and measuring the grasp (see the module docstring); a part of ``SongTask``."""

    def _start_pose(self, physics) -> np.ndarray:
        """Arm joint angles that put each stick above its home strike point."""
        m, d = physics.model.ptr, physics.data.ptr
        q_start = np.zeros((self.n_hands, 7))
        homes = self._home_points()
        for h, arm in enumerate(self.arms):
            joint_ids = physics.bind(arm.joints).element_id
            d.qpos[m.jnt_qposadr[joint_ids]] = READY_Q
            target = homes[h] + np.array([0.0, 0.0, START_HEIGHT])
            q, err = solve_site_ik(m, d, joint_ids, int(self._grasp_tip_site[h]), target,
                                   self.stick_pose_targets(h, target), rest_q=READY_Q)
            if err > 0.02:
                log.warning("starting pose of the %s hand is %.0f mm from its target", HAND_NAMES[h], err * 1000)
            q_start[h] = q
        return q_start

    def arm_base_xy(self, hand: int) -> np.ndarray:
        """(2,) where a hand's arm stands in the horizontal plane (the right arm at negative y)."""
        return np.array([0.0, (-1 if hand == 0 else 1) * self.cfg.arm_spacing / 2])

    def stick_pose_targets(self, hand: int, tip_point, pitch_deg: float = START_PITCH_DEG) -> tuple[AxisTarget, ...]:
        """How a stick should point to strike at ``tip_point``: away from its arm's base and down
        by ``pitch_deg``, with the palm facing down and a little inward, as a drummer's does.
        For inverse kinematics on the grasp sites (``_grasp_tip_site`` is the position target)."""
        axis = stick_direction(np.asarray(tip_point, float), self.arm_base_xy(hand), np.radians(pitch_deg))
        palm_down = np.array([0.0, 0.35 if hand == 0 else -0.35, -1.0])
        return (AxisTarget(int(self._grasp_fulcrum_site[hand]), axis, 0.5, to_site=int(self._grasp_tip_site[hand])),
                AxisTarget(int(self._palm_site[hand]), palm_down, 0.15, axis=0))

    def _home_points(self) -> np.ndarray:
        """Where each stick tip starts (below ``START_HEIGHT``): the same place relative to each
        arm's base in every task, so the grasp settles under the same pull of gravity everywhere."""
        points = []
        for h in range(self.n_hands):
            inward = 1.0 if h == 0 else -1.0  # the right arm (h = 0) stands at negative y
            base_y = -inward * self.cfg.arm_spacing / 2
            points.append([START_REACH[0], base_y + inward * START_REACH[1], START_REACH[2]])
        return np.array(points)

    def _settle(self, physics) -> grasp_lib.SettledGrasp:
        """Close the fingers on welded sticks, release, wait until still, then set the squeeze that
        every episode starts from (``GraspSpec.squeeze``: relocked stiff, or a set torque)."""
        m, d = physics.model, physics.data
        spec_of = [self.grasp_spec if h == 0 else self.grasp_spec.mirrored() for h in range(self.n_hands)]
        q_arm = self._start_pose(physics)
        for h in range(self.n_hands):
            spec = spec_of[h]
            d.qpos[self._arm_joint_qadr[h]] = q_arm[h]
            d.ctrl[self._arm_act[h]] = q_arm[h]
            d.qpos[self._hand_joint_qadr[h]] = spec.hand_qpos
            if spec.squeeze == "torque":
                grasp_lib.set_torque_squeeze_servos(m, self._hand_act[h], spec)
            d.ctrl[self._hand_act[h]] = grasp_lib.closing_targets(spec)
        mujoco.mj_kinematics(m.ptr, d.ptr)
        mujoco.mj_comPos(m.ptr, d.ptr)
        for h in range(self.n_hands):
            spec = spec_of[h]
            P, R = d.xpos[self._palm_body[h]], d.xmat[self._palm_body[h]].reshape(3, 3)
            R_stick = spec.stick_rotation_in_palm()
            free_adr = self._stick_qadr[h]
            d.qpos[free_adr:free_adr + 3] = P + R @ spec.fulcrum_in_palm
            d.qpos[free_adr + 3:free_adr + 7] = grasp_lib.quat_from_matrix(R @ R_stick)
            w = self._weld_ids[h]
            m.eq_data[w, :] = 0.0
            m.eq_data[w, 3:6] = spec.fulcrum_in_palm  # the stick frame in the palm frame
            m.eq_data[w, 6:10] = grasp_lib.quat_from_matrix(R_stick)
            m.eq_data[w, 10] = 1.0
            d.eq_active[w] = 1
        d.qvel[:] = 0.0
        spec = spec_of[0]
        self._set_stick_kit_contact(physics, False)  # nothing but the hand touches the sticks while settling
        dt = m.opt.timestep
        for _ in range(int(round(spec.close_s / dt))):
            self._compensate_hand_load(m.ptr, d.ptr)
            mujoco.mj_step(m.ptr, d.ptr)

        d.eq_active[self._weld_ids] = 0
        steps = self._wait_until_still(physics, spec)
        targets = np.zeros((self.n_hands, self.hand_model.n_joints))
        for h in range(self.n_hands):
            acts = self._hand_act[h]
            targets[h] = grasp_lib.settled_targets(m, acts, d.qpos[self._hand_joint_qadr[h]], d.ctrl[acts],
                                                   d.actuator_force[acts], spec_of[h])
            d.ctrl[acts] = targets[h]
        if spec.squeeze == "torque":
            steps += self._wait_until_still(physics, spec)
        self._set_stick_kit_contact(physics, True)
        mujoco.mj_forward(m.ptr, d.ptr)
        rel = self.stick_in_palm(d)
        moved = np.linalg.norm(rel[:, :3] - np.array([s.fulcrum_in_palm for s in spec_of]), axis=1)
        settled = grasp_lib.SettledGrasp(
            qpos=d.qpos.copy(), qvel=np.zeros_like(d.qvel), ctrl=d.ctrl.copy(), act=d.act.copy(),
            hand_targets=targets, fulcrum_in_palm=rel[:, :3].copy(), tip_in_palm=self._tip_in_palm(d),
            settle_s=float(spec.close_s + steps * dt), settle_move_m=moved)
        log.info("grasp settled after %.2f s (stick moved %s mm while settling)", settled.settle_s,
                 np.round(moved * 1000, 1).tolist())
        # The grasp sites now mark where the settled stick's fulcrum and tip sit in each palm, so that
        # inverse kinematics on the arm can place the real stick.
        for h in range(self.n_hands):
            m.site_pos[self._grasp_fulcrum_site[h]] = rel[h, :3]
            m.site_pos[self._grasp_tip_site[h]] = settled.tip_in_palm[h]
        self._settled_model_arrays = {"actuator_forcerange": m.actuator_forcerange.copy(),
                                      "site_pos": m.site_pos.copy()}
        self._settled_gain = m.actuator_gainprm[:, 0].copy()
        self._settled_bias = m.actuator_biasprm[:, :3].copy()
        return settled

    def _wait_until_still(self, physics, spec: grasp_lib.GraspSpec) -> int:
        """Steps until every stick is still in its palm frame for ``still_window_s``; the steps taken."""
        m, d = physics.model, physics.data
        dt = m.opt.timestep
        window = int(round(spec.still_window_s / dt))
        still, prev = 0, self.stick_in_palm(d)
        for steps in range(1, int(round(spec.settle_max_s / dt)) + 1):
            self._compensate_hand_load(m.ptr, d.ptr)
            mujoco.mj_step(m.ptr, d.ptr)
            cur = self.stick_in_palm(d)
            speed = np.linalg.norm(cur[:, :3] - prev[:, :3], axis=1) / dt
            ang = np.linalg.norm(cur[:, 3:] - prev[:, 3:], axis=1) / dt  # tip direction change ~ rad/s
            prev = cur
            still = still + 1 if np.all(speed < spec.still_speed) and np.all(ang < spec.still_angular) else 0
            if still >= window:
                return steps
        log.warning("the grasp did not come to rest within %.1f s", spec.settle_max_s)
        return steps

    def _in_palm(self, d, points: np.ndarray) -> np.ndarray:
        """(n_hands, 3): world points, one per hand, in each palm's frame."""
        P, R = d.xpos[self._palm_body], d.xmat[self._palm_body].reshape(-1, 3, 3)
        return np.einsum("hji,hj->hi", R, points - P)

    def stick_in_palm(self, d) -> np.ndarray:
        """(n_hands, 6): fulcrum position and stick direction in each palm frame."""
        R = d.xmat[self._palm_body].reshape(-1, 3, 3)
        axis = d.xmat[self._stick_body].reshape(-1, 3, 3)[:, :, 0]
        return np.concatenate([self._in_palm(d, d.site_xpos[self._fulcrum_site]),
                               np.einsum("hji,hj->hi", R, axis)], axis=1)

    def _tip_in_palm(self, d) -> np.ndarray:
        return self._in_palm(d, d.site_xpos[self._tip_site])

    @property
    def settled(self) -> grasp_lib.SettledGrasp:
        if self._settled is None:
            raise RuntimeError("the grasp settles at the first episode: reset the environment first")
        return self._settled

    def fulcrum_drift(self, physics) -> np.ndarray:
        """(n_hands,) distance of each fulcrum from where it settled, in the palm frame."""
        d = physics.data
        return np.linalg.norm(self._in_palm(d, d.site_xpos[self._fulcrum_site]) - self._settled.fulcrum_in_palm,
                              axis=1)

    def finger_contacts(self, physics) -> np.ndarray:
        """(n_hands, fingers) bool: which fingers (the hand model's, thumb first) touch their stick now."""
        return self._fingers(physics.data.sensordata[self._grip_slice] > 0)

    def _fingers(self, link_touch: np.ndarray) -> np.ndarray:
        """Per-link contact flags (the hand model's grip links, all hands) to (n_hands, fingers) per finger."""
        hand = self.hand_model
        t = link_touch.reshape(self.n_hands, len(hand.grip_links))
        return np.logical_or.reduceat(t, hand.grip_finger_starts, axis=1)

    def finger_contact_fraction(self) -> np.ndarray:
        """(n_hands, fingers): the share of PD samples since the episode began with each finger touching."""
        return self.contact_samples / max(self.pd_samples, 1)

    def stick_held(self, physics) -> np.ndarray:
        """(n_hands,) bool: whether each stick was held over the last control step."""
        return self._held.copy()

    def _sample_contacts(self, d) -> None:
        self.contact_samples += self._fingers(d.sensordata[self._grip_slice] > 0)
        self.pd_samples += 1

    def _update_grasp_state(self, physics) -> None:
        """Finger contacts, fulcrum drift and "held", computed once per control step.

        Held: the fulcrum within ``held_radius`` of where it settled in the palm frame, and the pinch
        (thumb and index) touching the stick during the step (grasp_probe.md, "What counts as held")."""
        self._touch = self.finger_contacts(physics)
        self._drift = self.fulcrum_drift(physics)
        seen = self._fingers(np.maximum(self._grip_count, physics.data.sensordata[self._grip_slice]) > 0)
        first, second = self.hand_model.pinch_index
        self._held = (self._drift <= self.grasp_spec.held_radius) & seen[:, first] & seen[:, second]
