"""The compiled stage's ids: joints, actuators, sites, bodies, geoms and sensors, found once.

``StageBindingMixin`` is the part of ``SongTask`` that looks up, once per compiled physics
(composer's ``physics.bind`` at every step is a known cost), the index arrays the task's hooks
use, and that compensates the hand's weight on the arms. Other modules read these ids through
the read-only properties below (``arm_joint_qadr``, ``tip_site``, ...), never the task's own
attributes.
"""

from __future__ import annotations

import mujoco
import numpy as np
from dm_control import mjcf

from dexdrummer.envs.hits import HitDetector
from dexdrummer.envs.models import panda
from dexdrummer.envs.servo import ServoMap

HAND_NAMES = ("right", "left")


def _read_only(name: str, doc: str) -> property:
    """A public read-only view of the bound id array ``_NAME``."""
    return property(lambda self: getattr(self, "_" + name), doc=doc)


class StageBindingMixin:
    """The compiled model's ids (see the module docstring); a part of ``SongTask``."""

    # What other modules read (each set by ``_bind``).
    arm_joint_qadr = _read_only("arm_joint_qadr", "(n_hands, 7) qpos addresses of the arms' joints.")
    arm_joint_dadr = _read_only("arm_joint_dadr", "(n_hands, 7) dof addresses of the arms' joints.")
    hand_joint_qadr = _read_only("hand_joint_qadr", "(n_hands, hand joints) qpos addresses of the hands' joints.")
    arm_act = _read_only("arm_act", "(n_hands, 7) the arms' actuator ids.")
    hand_act = _read_only("hand_act", "(n_hands, hand joints) the hands' actuator ids.")
    arm_range = _read_only("arm_range", "(n_hands, 7, 2) the arms' servo control ranges (radians).")
    hand_range = _read_only("hand_range", "(n_hands, hand joints, 2) the hands' servo control ranges.")
    tip_site = _read_only("tip_site", "(n_hands,) the sticks' tip (bead centre) sites.")
    tail_site = _read_only("tail_site", "(n_hands,) the sticks' tail sites.")
    stick_body = _read_only("stick_body", "(n_hands,) the sticks' bodies.")
    stick_qadr = _read_only("stick_qadr", "(n_hands,) the qpos address of each stick's free joint.")
    stick_geoms = _read_only("stick_geoms", "per hand, the ids of its stick's geoms.")
    stick_geom_ids = _read_only("stick_geom_ids", "the ids of every stick geom, concatenated.")
    palm_body = _read_only("palm_body", "(n_hands,) the hands' palm bodies.")
    grasp_tip_site = _read_only("grasp_tip_site", "(n_hands,) palm sites at the settled stick's tip "
                                "(inverse kinematics on the arm places the stick with them).")
    grasp_fulcrum_site = _read_only("grasp_fulcrum_site", "(n_hands,) palm sites at the settled stick's fulcrum.")

    @property
    def servos(self) -> ServoMap:
        """The action mapping of the compiled stage (``dexdrummer.envs.servo``)."""
        return self._servos

    def _bind(self, physics) -> None:
        """Look up every id the hooks use (once per compiled physics)."""
        m = physics.model
        self._arm_joint_qadr = np.array([[m.jnt_qposadr[physics.bind(j).element_id] for j in a.joints]
                                         for a in self.arms])
        self._arm_joint_dadr = np.array([[m.jnt_dofadr[physics.bind(j).element_id] for j in a.joints]
                                         for a in self.arms])
        self._hand_joint_qadr = np.array([[m.jnt_qposadr[physics.bind(j).element_id] for j in h.joints]
                                          for h in self.hands])
        self._arm_act = np.array([physics.bind(a.actuators).element_id for a in self.arms])
        self._hand_act = np.array([physics.bind(h.actuators).element_id for h in self.hands])
        self._arm_range = np.array([m.actuator_ctrlrange[ids] for ids in self._arm_act])
        self._hand_range = np.array([m.actuator_ctrlrange[ids] for ids in self._hand_act])
        self._servos = ServoMap(self._arm_act, self._hand_act, self._arm_range, self._hand_range,
                                self.cfg.grasp_mode == "reactive")
        self._tip_site = np.array([physics.bind(s.tip).element_id for s in self.sticks])
        self._tail_site = np.array([physics.bind(s.tail).element_id for s in self.sticks])
        self._fulcrum_site = np.array([physics.bind(s.fulcrum).element_id for s in self.sticks])
        self._stick_body = np.array([physics.bind(s.body).element_id for s in self.sticks])
        # A free entity's joint sits on its attachment frame, not on the stick body inside it.
        self._stick_qadr = np.array([m.jnt_qposadr[physics.bind(mjcf.get_frame_freejoint(s.mjcf_model)).element_id]
                                     for s in self.sticks])
        self._stick_geoms = [physics.bind(s.geoms).element_id for s in self.sticks]
        self._palm_body = np.array([physics.bind(h.palm).element_id for h in self.hands])
        self._bind_hand_load(physics)
        # The pinch's two fingertips (thumb and index): the info's thumb_tip_pos, index_tip_pos.
        first, second = self.hand_model.pinch_fingers
        self._thumb_site = np.array([physics.bind(h.tip_site(first)).element_id for h in self.hands])
        self._index_site = np.array([physics.bind(h.tip_site(second)).element_id for h in self.hands])
        self._grasp_tip_site = np.array([m.name2id(f"panda_{s}/hand_{s}/grasp_tip", "site")
                                         for s in HAND_NAMES[: self.n_hands]])
        self._grasp_fulcrum_site = np.array([m.name2id(f"panda_{s}/hand_{s}/grasp_fulcrum", "site")
                                             for s in HAND_NAMES[: self.n_hands]])
        self._palm_site = np.array([physics.bind(h.palm_site).element_id for h in self.hands])
        self._weld_ids = np.array([physics.bind(w).element_id for w in self._welds])
        self._surface_geom = {p: physics.bind(g).element_id for p, g in self.kit.surfaces.items()}
        self._light_geom = {p: physics.bind(g).element_id for p, g in self.kit.lights.items()}
        self._stick_geom_ids = np.concatenate(self._stick_geoms)
        self._kit_geom_ids = np.array(list(self._surface_geom.values()))
        grip_adr = np.array([[m.sensor_adr[physics.bind(sen).element_id] for sen in row]
                             for row in self._grip_sensors])
        # The sensors were added in a block: a slice gives a view, with no copy per physics step.
        assert np.all(np.diff(grip_adr.reshape(-1)) == 1)
        self._grip_slice = slice(int(grip_adr.min()), int(grip_adr.max()) + 1)
        self._grip_count = np.zeros(grip_adr.size)
        # Per hand and finger, how many PD samples (10 ms) since the episode began found it touching.
        self.contact_samples = np.zeros((self.n_hands, self.hand_model.n_fingers))
        self.pd_samples = 0
        # The arms' joint speeds over the Panda's limits, the peak of each step's PD samples: MuJoCo
        # has no joint velocity limit, so the stage measures what a real Panda would refuse.
        self._inv_speed_limit = 1.0 / panda.DQ_MAX
        self._speed_peak = np.zeros((self.n_hands, 7))
        any_adr = [int(m.sensor_adr[physics.bind(sen).element_id]) for sen in self._any_hit_sensors]
        self._hits = HitDetector(m.ptr, self._stick_geoms, self._stick_body, self._surface_geom, any_adr,
                                 self.cfg.debounce_s)
        self._nominal_friction = m.geom_friction[self._stick_geom_ids, 0].copy()
        # The back fingers' softened links, per hand (none unless the grasp asks for them).
        tc = self.grasp_spec.back_timeconst
        self._soft_geoms = np.array([h.soften_back_fingers(physics, tc) for h in self.hands] if tc is not None else [])
        if self._soft_geoms.size:
            self._soft_friction = m.geom_friction[self._soft_geoms, 0].copy()
        self._bound = True

    def _bind_hand_load(self, physics) -> None:
        """The hand's fingers as the end-effector load the arm's controller compensates.

        A Franka's joint controller adds the gravity torque of its configured end-effector load to
        every command, so the torque it is commanded (and the arm energy of the paper's Fig. 6) is
        what moves the arm, not what holds the hand up. The arm links and the hand's wrist-side
        bodies are ``gravcomp`` bodies; the fingers cannot be (MuJoCo's ``gravcomp`` would also
        lift them off their own joints, which carry their weight on the real hand), so their
        weight is taken off the arm joints as an applied torque, recomputed at every PD update
        from where the fingers are. Without it a still arm under finger strokes spends 4.3 of its
        4.5 energy (``play ... planner.stroke=fingers`` on exercise_240) holding the fingers up."""
        m = physics.model
        self._load_dofs = self._arm_joint_dadr.reshape(-1)
        self._load_mass = np.array([[m.body_subtreemass[b], m.body_mass[b]] for b in self._palm_body])
        self._load_jac = np.zeros((2, 3, m.nv))
        self._load_torque = np.zeros((self.n_hands, 7))
        self._gravity = float(-m.opt.gravity[2])

    def _compensate_hand_load(self, m, d) -> None:
        """Set the arms' applied torque to the fingers' weight (``_bind_hand_load``): the palm's
        subtree (palm and fingers) less the palm, which is a gravcomp body itself."""
        jac, tau = self._load_jac, self._load_torque
        for h, palm in enumerate(self._palm_body):
            mujoco.mj_jacSubtreeCom(m, d, jac[0], palm)
            mujoco.mj_jacBodyCom(m, d, jac[1], None, palm)
            sub, own = self._load_mass[h]
            dofs = self._arm_joint_dadr[h]
            tau[h] = self._gravity * (sub * jac[0, 2, dofs] - own * jac[1, 2, dofs])
        d.qfrc_applied[self._load_dofs] = tau.reshape(-1)
