"""``SongTask``: arms, hands, sticks and a kit playing a score, as a dm_control composer task.

One task covers the three presets (``conf/task/``): the number of hands, the
kit and the song are parameters. The task owns what composer leaves to it:
the 100 Hz command interpolation, hit detection at every physics step, the grasp
settle (once per model), the observations of the paper's Table II, and the
privileged ``info`` quantities the reward transforms read.
"""

from __future__ import annotations

import logging
from collections import Counter
from dataclasses import dataclass
from typing import Any, Callable

import mujoco
import numpy as np
from dm_control import composer, mjcf
from dm_control.composer.observation import observable
from dm_control.composer.variation import distributions

from dexdrummer.envs import grasp as grasp_lib
from dexdrummer.envs.config import TaskConfig
from dexdrummer.envs.hits import HitDetector
from dexdrummer.envs.ik import AxisTarget, solve_site_ik
from dexdrummer.envs.models import contact, dg5f, drumstick, panda
from dexdrummer.envs.models.arena import DrumStage
from dexdrummer.envs.models.drum_kit import HIT_RGBA, DrumKit
from dexdrummer.kit import PIECE_INDEX, PIECES, get_mapping, load_kit_layout
from dexdrummer.music.library import resolve_song
from dexdrummer.music.score import Hit, Score, ScoreError
from dexdrummer.planning.hands import HandAssignment, assign_hands, assign_one_hand
from dexdrummer.planning.primitives import kit_surfaces, move_climb, stick_direction, stick_plan, unshared_pieces
from dexdrummer.planning.types import StickPlan

log = logging.getLogger(__name__)

HAND_NAMES = ("right", "left")
FRAME_TIME_TOLERANCE_S = 1e-9  # a frame due at t is rendered at the step whose time reaches t, less rounding
LIGHT_S = 0.15  # how long a piece stays lit after a hit in renders
START_REACH = (0.57, 0.055, 0.615)  # forward, inward of the arm's base, height (m): above the kit's snare
START_HEIGHT = 0.12  # the stick tip starts this far above that point
START_PITCH_DEG = 25.0  # and points down toward the kit by this much
READY_Q = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785])
# Hand links whose contact with the stick is sensed: the thumb's distal link (with its pad), then the
# middle phalanx and distal link of each finger, which is where a wrapped finger meets the shaft
# (SongTask._fingers maps them onto the five fingers; they are grouped by finger).
GRIP_LINKS = ("1_4", "2_3", "2_4", "3_3", "3_4", "4_3", "4_4", "5_3", "5_4")
_FINGER_FIRST_LINK = [0, 1, 3, 5, 7]  # where each finger's columns start in GRIP_LINKS


def observation_dims(n_hands: int, lookahead: int) -> dict[str, int]:
    """Table II's observation sizes for ``n_hands`` hands and a plan ``lookahead`` steps ahead."""
    n, L = n_hands, lookahead
    return {"arm_qpos": 7 * n, "hand_qpos": 20 * n, "stick_head_pos": 3 * n, "stick_tail_pos": 3 * n,
            "plan_stick_head": 3 * n * L, "plan_stick_tail": 3 * n * L, "stick_grasped": n,
            "prev_drum": 7, "next_drum": 7, "time_to_next_hit": 1}


def build_score(cfg: TaskConfig, piece_names: tuple[str, ...]) -> tuple[Score, dict[str, int]]:
    """The target score of an episode: the song slowed, cut, mapped, merged, after a lead-in."""
    mapping = get_mapping(cfg.mapping)
    score = resolve_song(cfg.song, mapping).stretch(cfg.tempo_factor)
    if not len(score):
        # A file of kick drums (or of notes the mapping does not know) would otherwise play
        # nothing and score F1 1.0 against its empty score.
        raise ScoreError(f"{cfg.song}: no playable drums (kick and hi-hat pedal are not played; the mapping "
                         f"{cfg.mapping!r} maps none of its notes to a piece)")
    score = score.segment(cfg.segment_start_s, cfg.segment_duration_s)
    score = score.merge_flams(cfg.flam_window_s)
    kept = [h for h in score if h.piece in piece_names]
    dropped = dict(Counter(h.piece for h in score if h.piece not in piece_names))
    if dropped and not kept:
        raise ScoreError(f"{cfg.song}: the kit {cfg.kit!r} has none of its pieces ({', '.join(dropped)})")
    if dropped:
        log.warning("kit %s has no %s: %d hits dropped", cfg.kit, ", ".join(dropped), sum(dropped.values()))
    elif not kept:
        log.warning("%s: no hits between %g s and the segment's end: nothing to play", cfg.song,
                    cfg.segment_start_s)
    shifted = tuple(Hit(h.time_s + cfg.lead_in_s, h.piece, h.velocity) for h in kept)
    return Score(shifted, score.name, score.tempo_bpm, score.end_s + cfg.lead_in_s), dropped


@dataclass(frozen=True)
class PlanInputs:
    """What the planner reads off the stage (``SongTask.plan_inputs``)."""

    points: dict  # piece -> where its strokes aim (world frame)
    start_tips: np.ndarray  # (n_hands, 3)
    surfaces: list  # the kit's playing surfaces (primitives.Surface)
    bases: np.ndarray  # (n_hands, 2): each arm's base in the horizontal plane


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


class SongTask(composer.Task):
    """Play a score on the kit with one or two arms."""

    def __init__(self, cfg: TaskConfig, settled_from: "SongTask | None" = None):
        """``settled_from``: a task of the same config whose settled grasp and plan this one takes
        instead of settling again (a ``StageBatch``'s stages: the settle, its inverse kinematics
        above all, was 0.66 of the 0.8 s a stage took to build; it depends only on the model)."""
        self.cfg = cfg
        self._settled_from = settled_from
        self.n_hands = cfg.n_hands
        self.layout = load_kit_layout(cfg.kit)
        self.score, self.dropped_hits = build_score(cfg, self.layout.piece_names)
        self.episode_s = self.score.end_s + cfg.tail_s
        # The score as arrays, fixed for the task's life: the hit reward's matching and the
        # schedule observations read them at every step.
        self._target_t = self.score.times
        self._target_p = self.score.piece_indices
        self._onehot_at = self._chord_one_hots()
        self.n_steps = int(np.ceil(self.episode_s / cfg.control_timestep))
        self.grasp_spec = grasp_lib.load_grasp(cfg.grasp).for_stroke(cfg.stroke)

        ys = [-cfg.arm_spacing / 2, cfg.arm_spacing / 2][: self.n_hands]
        self._arena = DrumStage(pedestal_height=cfg.pedestal_height, arm_y=ys)
        self._arena.mjcf_model.option.set_attributes(**contact.PHYSICS_OPTIONS)
        self._arena.mjcf_model.option.timestep = cfg.physics_timestep
        self.kit = DrumKit(self.layout)
        self._kit_frame = self._arena.attach(self.kit)
        self.arms, self.hands, self.sticks, self._welds = [], [], [], []
        for h in range(self.n_hands):
            side = HAND_NAMES[h]
            arm = panda.Panda(name=f"panda_{side}")
            hand = dg5f.DG5F(side, name=f"hand_{side}")
            spec = self.grasp_spec if side == "right" else self.grasp_spec.mirrored()
            self._add_grasp_sites(hand, spec)
            arm.flange.attach(hand.mjcf_model)
            frame = self._arena.attach(arm)
            frame.pos = (0.0, ys[h], cfg.pedestal_height)
            stick = drumstick.Drumstick(name=f"stick_{side}", friction=cfg.stick_friction)
            self._arena.add_free_entity(stick)
            weld = self._arena.mjcf_model.equality.add(
                "weld", name=f"hold_{side}", body1=hand.palm, body2=stick.body, solref=(0.002, 1.0), active=False)
            contact.set_grip_contacts([*hand.mjcf_model.find_all("geom"), *stick.mjcf_model.find_all("geom")],
                                      cfg.physics_timestep, spec.pad_torsion, spec.pad_rolling)
            self.arms.append(arm)
            self.hands.append(hand)
            self.sticks.append(stick)
            self._welds.append(weld)
        self._add_hand_cameras()
        # One contact sensor per stick against the whole kit: hit detection reads a single number per
        # stick at every physics step and scans the contact list only when one fires.
        self._any_hit_sensors = [self._arena.mjcf_model.sensor.add(
            "contact", name=f"hit_{HAND_NAMES[h]}_any", body1=self.sticks[h].body, subtree2=self._kit_frame,
            data="found", num=1) for h in range(self.n_hands)]
        # And per hand, stick against each fingertip link (and the index's middle phalanx, which
        # carries the fulcrum in this grip): fingertip contacts, and "thumb and index touching",
        # which is judged over a whole control step so that the millisecond a finger bounces off
        # the stick at an impact does not count as a lost grasp.
        self._grip_sensors = [[self._arena.mjcf_model.sensor.add(
            "contact", name=f"grip_{HAND_NAMES[h]}_{link}", body1=self.sticks[h].body,
            body2=self.hands[h].body(link), data="found", num=1) for link in GRIP_LINKS]
            for h in range(self.n_hands)]

        self._friction_dist = (distributions.Uniform(-cfg.variation.stick_friction, cfg.variation.stick_friction)
                               if cfg.variation.stick_friction > 0 else None)
        self._gain_dist = (distributions.Uniform(1 - cfg.variation.gain_scale, 1 + cfg.variation.gain_scale)
                           if cfg.variation.gain_scale > 0 else None)
        self.set_timesteps(control_timestep=cfg.control_timestep, physics_timestep=cfg.physics_timestep)
        self._task_observables = self._build_observables()
        self._bound = False
        self._settled: grasp_lib.SettledGrasp | None = None
        self.plan: StickPlan | None = None
        self.stick_kit_contact = True
        self._kept_variation: tuple[float, float] | None = None  # (friction offset, gain scale)
        # A video's frames are rendered from inside the control step, at the physics step that
        # reaches each frame's time (``dexdrummer.performance.video``): ``frame_hook(physics)``
        # renders one and returns the next frame's time.
        self.frame_hook: Callable[[Any], float] | None = None
        self.next_frame_s = float("inf")

    # Model ---------------------------------------------------------------------------------------

    @staticmethod
    def _add_grasp_sites(hand: dg5f.DG5F, spec: grasp_lib.GraspSpec) -> None:
        """Sites at the designed stick fulcrum and tip, for the starting-pose IK."""
        f = spec.fulcrum_in_palm
        tip = f + spec.axis_in_palm / np.linalg.norm(spec.axis_in_palm) * drumstick.TIP_X
        hand.palm.add("site", name="grasp_fulcrum", pos=tuple(f), size=(0.004,), group=4)
        hand.palm.add("site", name="grasp_tip", pos=tuple(tip), size=(0.004,), group=4)

    def _add_hand_cameras(self) -> None:
        from dexdrummer.envs.models.arena import look_at

        for hand, side in zip(self.hands, HAND_NAMES):
            eye = np.array([0.30, 0.14 if side == "right" else -0.14, 0.02])
            target = np.array([0.06, 0.03 if side == "right" else -0.03, 0.06])
            hand.palm.add("camera", name="closeup", pos=tuple(eye), xyaxes=look_at(eye, target, (0, 0, 1)), fovy=55)

    @property
    def root_entity(self):
        return self._arena

    @property
    def task_observables(self):
        return self._task_observables

    def camera_names(self) -> list[str]:
        return ["drummer", "front", "overhead", "side", "behind"] + [f"panda_{s}/hand_{s}/closeup" for s in HAND_NAMES[: self.n_hands]]

    # Binding (once per compiled physics: composer's bind per step is a known cost) -------------

    def _bind(self, physics) -> None:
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
        self._thumb_site = np.array([physics.bind(h.tip_site(1)).element_id for h in self.hands])
        self._index_site = np.array([physics.bind(h.tip_site(2)).element_id for h in self.hands])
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
        self.contact_samples = np.zeros((self.n_hands, 5))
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

    # Settling the grasp --------------------------------------------------------------------------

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
        targets = np.zeros((self.n_hands, dg5f.N_JOINTS))
        for h in range(self.n_hands):
            acts = self._hand_act[h]
            targets[h] = grasp_lib.settled_targets(m, acts, d.qpos[self._hand_joint_qadr[h]], d.ctrl[acts],
                                                   d.actuator_force[acts], spec_of[h])
            d.ctrl[acts] = targets[h]
        if spec.squeeze == "torque":
            steps += self._wait_until_still(physics, spec)
        self._set_stick_kit_contact(physics, True)
        mujoco.mj_forward(m.ptr, d.ptr)
        rel = self._stick_in_palm(d)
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
        still, prev = 0, self._stick_in_palm(d)
        for steps in range(1, int(round(spec.settle_max_s / dt)) + 1):
            self._compensate_hand_load(m.ptr, d.ptr)
            mujoco.mj_step(m.ptr, d.ptr)
            cur = self._stick_in_palm(d)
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

    def _stick_in_palm(self, d) -> np.ndarray:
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

    # Contact curriculum switch -------------------------------------------------------------------

    def _set_stick_kit_contact(self, physics, enabled: bool) -> None:
        m = physics.model
        stick = contact.STICK if enabled else contact.STICK_NO_KIT
        kit = contact.KIT if enabled else contact.KIT_NO_STICK
        m.geom_conaffinity[self._stick_geom_ids] = stick["conaffinity"]
        m.geom_conaffinity[self._kit_geom_ids] = kit["conaffinity"]

    def set_stick_kit_contact(self, physics, enabled: bool) -> None:
        """Turns stick-kit contact off or on at run time (the contact curriculum)."""
        self.stick_kit_contact = bool(enabled)
        if self._bound:
            self._set_stick_kit_contact(physics, enabled)

    # Episode -------------------------------------------------------------------------------------

    def initialize_episode_mjcf(self, random_state):
        pass

    # What _settle and _make_plan leave on the task, all of which a task settled from another takes
    # (the finger strokes' nominal reads the hand assignment: missing it, every finger-driven
    # batch of stages failed at its first reset).
    SETTLED_STATE = ("_settled", "_settled_model_arrays", "_settled_gain", "_settled_bias", "plan", "hands_of_hits")

    def after_compile(self, physics, random_state):
        # Composer evaluates observables right after compiling, so bind, settle and plan here.
        # The settled grasp depends only on the model, so a recompiled copy of the same model
        # (composer compiles again at the first reset) reuses it.
        self._bind(physics)
        source = self._settled_from
        if self._settled is None and source is not None and source._settled is not None:
            if source.cfg != self.cfg:
                raise ValueError("a settled grasp comes only from a task of the same config")
            for name in self.SETTLED_STATE:
                setattr(self, name, getattr(source, name))
        if self._settled is None or self._settled.qpos.shape != physics.data.qpos.shape:
            self._settled = self._settle(physics)
            self.plan = self._make_plan(physics)
        else:
            for name, value in self._settled_model_arrays.items():
                getattr(physics.model, name)[:] = value
        # Observables are evaluated right after compiling: give them a state, without drawing
        # from the random state (a seeded episode must not depend on when the model compiled).
        self._start_episode(physics, friction_offset=0.0, gain_scale=1.0)

    def initialize_episode(self, physics, random_state):
        if self.cfg.variation.per == "episode" or self._kept_variation is None:
            scale = self._gain_dist(random_state=random_state) if self._gain_dist else 1.0
            df = self._friction_dist(random_state=random_state) if self._friction_dist else 0.0
            self._kept_variation = (df, scale)
        df, scale = self._kept_variation
        self._start_episode(physics, friction_offset=df, gain_scale=scale)

    def _start_episode(self, physics, friction_offset: float, gain_scale: float) -> None:
        s = self._settled
        d, m = physics.data, physics.model
        d.qpos[:] = s.qpos
        d.qvel[:] = 0.0
        d.act[:] = s.act
        d.ctrl[:] = s.ctrl
        d.time = 0.0
        d.eq_active[self._weld_ids] = 0
        m.actuator_gainprm[:, 0] = self._settled_gain * gain_scale
        m.actuator_biasprm[:, :3] = self._settled_bias * gain_scale
        m.geom_friction[self._stick_geom_ids, 0] = np.maximum(self._nominal_friction + friction_offset, 0.05)
        if self._soft_geoms.size:  # their priority makes their friction the contact's: the larger, as between equals
            stick = np.array([m.geom_friction[ids, 0].max() for ids in self._stick_geoms])
            m.geom_friction[self._soft_geoms, 0] = np.maximum(self._soft_friction, stick[:, None])
        self._set_stick_kit_contact(physics, self.stick_kit_contact)
        for piece, g in self._light_geom.items():
            m.geom_rgba[g] = self.kit.base_rgba(piece)
        self._lit_until: dict[str, float] = {}  # the pieces lit by a hit, and until when
        self._hits.reset()
        self._matched = np.zeros(len(self.score), dtype=bool)
        self._step_hits: list = []
        self._correct_this_step = 0
        self._step = 0
        self._substep = 0
        self._cmd_prev = d.ctrl.copy()
        self._cmd_next = d.ctrl.copy()
        self.dropped = np.zeros(self.n_hands, dtype=bool)
        self._grip_count[:] = 0.0
        self._speed_peak[:] = 0.0
        self.contact_samples[:] = 0.0
        self.pd_samples = 0
        mujoco.mj_forward(m.ptr, d.ptr)  # contacts of the restored state, for the grasp state
        self._update_grasp_state(physics)
        self._update_score_state(0.0)

    def _make_plan(self, physics) -> StickPlan:
        """Hands for the hits, then stick tip and tail per control step (dexdrummer.planning)."""
        inputs = self.plan_inputs(physics)
        self.hands_of_hits = self.plan_hands(inputs)
        if self.hands_of_hits.n_dropped:
            log.warning("%d hits no hand can play are left out of the plan: %s", self.hands_of_hits.n_dropped,
                        self.hands_of_hits.dropped_by_piece)
        return self.plan_sticks(inputs, self.hands_of_hits)

    def plan_inputs(self, physics) -> PlanInputs:
        """What the planner's steps read off the stage: where strokes aim, where the tips start, the
        surfaces to clear and the arms' bases."""
        # The tip site is the bead's centre: aim it one bead radius above the strike point, less the
        # press-through that makes a stroke reverse on the head rather than above it.
        def aim(piece) -> float:
            press = self.cfg.strike_press
            if self.layout.pieces[piece].kind == "cymbal" and self.cfg.cymbal_strike_press is not None:
                press = self.cfg.cymbal_strike_press
            press = self.cfg.piece_strike_press.get(piece, press)
            return drumstick.BEAD_RADIUS - press

        points = {p: tuple(np.asarray(self.layout.pieces[p].strike_point) + aim(p) * np.asarray(self.layout.pieces[p].normal))
                  for p in self.layout.piece_names}
        bases = np.array([self.arm_base_xy(h) for h in range(self.n_hands)])
        return PlanInputs(points, physics.data.site_xpos[self._tip_site].copy(), kit_surfaces(self.layout), bases)

    def plan_hands(self, inputs: PlanInputs) -> HandAssignment:
        """Which hand plays which hit (``planning.hands``): moves over the kit count their climb, and
        two hands do not take turns where their grips would meet."""
        climb = move_climb(inputs.surfaces, self.cfg.primitives)
        if self.n_hands == 2:
            tips = inputs.start_tips
            return assign_hands(self.score, inputs.points, (tuple(tips[0]), tuple(tips[1])), self.cfg.hands,
                                climb=climb, unshared=unshared_pieces(inputs.points, inputs.bases, self.cfg.primitives))
        return assign_one_hand(self.score, self.cfg.hands, strike_points=inputs.points, climb=climb)

    def plan_sticks(self, inputs: PlanInputs, hands: HandAssignment) -> StickPlan:
        """Stick tips and tails per control step for an assignment (``planning.primitives``)."""
        return stick_plan(self.score, hands.hand_of_hit, inputs.points, inputs.start_tips, inputs.bases,
                          self.n_steps + self.cfg.lookahead + 1, self.cfg.control_timestep, self.cfg.primitives,
                          surfaces=inputs.surfaces)

    # Actions -------------------------------------------------------------------------------------

    @property
    def action_dim(self) -> int:
        per_hand = 7 + (dg5f.N_JOINTS if self.cfg.grasp_mode == "reactive" else 0)
        return per_hand * self.n_hands

    def action_spec(self, physics):
        from dm_env import specs

        return specs.BoundedArray((self.action_dim,), np.float64, -1.0, 1.0, name="joint_targets")

    def normalise_arm(self, q: np.ndarray) -> np.ndarray:
        """Arm joint targets (n_hands, 7) in radians to actions in [-1, 1]."""
        lo, hi = self._arm_range[..., 0], self._arm_range[..., 1]
        return 2 * (np.asarray(q) - lo) / (hi - lo) - 1

    def normalise_hand(self, q: np.ndarray) -> np.ndarray:
        lo, hi = self._hand_range[..., 0], self._hand_range[..., 1]
        return 2 * (np.asarray(q) - lo) / (hi - lo) - 1

    def hold_action(self) -> np.ndarray:
        """The action that holds the starting arm pose and the settled grasp."""
        s = self.settled
        arm = self.normalise_arm(s.qpos[self._arm_joint_qadr])
        parts = [arm]
        if self.cfg.grasp_mode == "reactive":
            parts.append(self.normalise_hand(s.hand_targets))
        return np.concatenate(parts, axis=1).reshape(-1)

    def servo_targets(self, action, ctrl: np.ndarray) -> np.ndarray:
        """The servo set-points (a copy of ``ctrl`` with the arms' and hands' entries set) that a
        stage action in [-1, 1] asks for; the fixed grasp keeps the settled finger targets."""
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(self.n_hands, -1), -1.0, 1.0)
        target = np.array(ctrl, dtype=np.float64)
        lo, hi = self._arm_range[..., 0], self._arm_range[..., 1]
        target[self._arm_act] = lo + (a[:, :7] + 1) * 0.5 * (hi - lo)
        if self.cfg.grasp_mode == "reactive":
            hlo, hhi = self._hand_range[..., 0], self._hand_range[..., 1]
            target[self._hand_act] = hlo + (a[:, 7:] + 1) * 0.5 * (hhi - hlo)
        else:
            target[self._hand_act] = self._settled.hand_targets
        return target

    def before_step(self, physics, action, random_state):
        self._cmd_prev = physics.data.ctrl.copy()
        self._cmd_next = self.servo_targets(action, self._cmd_prev)
        self._substep = 0
        self._grip_count[:] = 0.0
        self._speed_peak[:] = 0.0
        self._step_hits = []
        self._correct_this_step = 0
        if self._lit_until:  # hits light their piece for LIGHT_S
            t = physics.data.time
            for piece in [p for p, until in self._lit_until.items() if until < t]:
                physics.model.geom_rgba[self._light_geom[piece]] = self.kit.base_rgba(piece)
                del self._lit_until[piece]

    def before_substep(self, physics, action, random_state):
        # The 20 Hz command reaches the servos through 100 Hz PD updates, interpolated or held.
        pd = self.cfg.pd_substeps
        if self._substep % pd == 0:
            k = self._substep // pd + 1
            n = self.cfg.n_substeps // pd
            frac = k / n if self.cfg.pd_interpolate else 1.0
            physics.data.ctrl[:] = self._cmd_prev + frac * (self._cmd_next - self._cmd_prev)
            self._compensate_hand_load(physics.model.ptr, physics.data.ptr)
            self._sample_arm_speed(physics.data)  # at the PD updates, as control_step samples it
            self._sample_contacts(physics.data)
        self._substep += 1

    def after_substep(self, physics, random_state):
        np.maximum(self._grip_count, physics.data.sensordata[self._grip_slice], out=self._grip_count)
        new = self._hits.update(physics.model.ptr, physics.data.ptr)
        if new:
            self._on_hits(physics, new)
        if physics.data.time + FRAME_TIME_TOLERANCE_S >= self.next_frame_s:
            self.next_frame_s = self.frame_hook(physics)

    def _on_hits(self, physics, new) -> None:
        for hit in new:
            self._step_hits.append(hit)
            self._correct_this_step += self._match(hit)
            g = self._light_geom.get(hit.piece)
            if g is not None:
                physics.model.geom_rgba[g] = HIT_RGBA
                self._lit_until[hit.piece] = hit.time_s + LIGHT_S

    def _match(self, hit) -> int:
        """Online one-to-one matching against the score, for the drum-hit reward."""
        p = PIECE_INDEX[hit.piece]
        cand = np.flatnonzero((self._target_p == p) & ~self._matched
                              & (np.abs(self._target_t - hit.time_s) <= self.cfg.hit_window_s))
        if len(cand) == 0:
            return 0
        best = cand[np.argmin(np.abs(self._target_t[cand] - hit.time_s))]
        self._matched[best] = True
        return 1

    def after_step(self, physics, random_state):
        self._step += 1
        self._sample_arm_speed(physics.data)
        self._update_grasp_state(physics)
        self._update_score_state(physics.data.time)
        self.dropped |= self._drift > self.cfg.drop_radius

    def _sample_contacts(self, d) -> None:
        self.contact_samples += self._fingers(d.sensordata[self._grip_slice] > 0)
        self.pd_samples += 1

    def _sample_arm_speed(self, d) -> None:
        np.maximum(self._speed_peak, np.abs(d.qvel[self._arm_joint_dadr]) * self._inv_speed_limit,
                   out=self._speed_peak)

    def _update_grasp_state(self, physics) -> None:
        """Finger contacts, fulcrum drift and "held", computed once per control step.

        Held: the fulcrum within ``held_radius`` of where it settled in the palm frame, and thumb
        and index touching the stick during the step (grasp_probe.md, "What counts as held")."""
        self._touch = self.finger_contacts(physics)
        self._drift = self.fulcrum_drift(physics)
        seen = self._fingers(np.maximum(self._grip_count, physics.data.sensordata[self._grip_slice]) > 0)
        self._held = (self._drift <= self.grasp_spec.held_radius) & seen[:, 0] & seen[:, 1]

    def control_step(self, physics, action, random_state) -> bool:
        """One control step with the task's own hooks, stepping MuJoCo directly.

        Does what ``composer.Environment.step`` does for this task (``before_step``, per physics
        step ``before_substep`` and ``after_substep``, then ``after_step``), without composer's
        per-substep wrappers and observation buffers, which cost more than the physics here
        (anchors.md: composer's overhead is about 40% on small tasks). Returns whether the
        episode is over (the song's end or, if configured, a dropped stick).
        """
        m, d = physics.model.ptr, physics.data.ptr
        self.before_step(physics, action, random_state)
        pd = self.cfg.pd_substeps
        n_pd = self.cfg.n_substeps // pd
        hits, step = self._hits, mujoco.mj_step
        sensordata, grip, count = d.sensordata, self._grip_slice, self._grip_count
        # The hit sensors (one per stick), read through a memoryview as Python floats: the
        # cheapest test there is, and it runs after every physics step.
        found = memoryview(sensordata)[hits.sensor_slice]
        last = len(found) - 1  # one or two sticks
        cmd_prev, cmd_delta = self._cmd_prev, self._cmd_next - self._cmd_prev
        frame_due = self.next_frame_s - FRAME_TIME_TOLERANCE_S  # infinite without a video
        for k in range(1, n_pd + 1):
            d.ctrl[:] = cmd_prev + (k / n_pd if self.cfg.pd_interpolate else 1.0) * cmd_delta
            self._compensate_hand_load(m, d)
            # Thumb and index contact and the arms' speed, sampled at every PD update (10 ms):
            # cheaper than every step.
            np.maximum(count, sensordata[grip], out=count)
            self._sample_arm_speed(d)
            self._sample_contacts(d)
            for _ in range(pd):
                step(m, d)
                # The hot path: nothing touches a surface now and nothing did a step ago.
                if hits.touching_any or found[0] or found[last]:
                    new = hits.update(m, d)
                    if new:
                        self._on_hits(physics, new)
                if d.time >= frame_due:  # after the hits: a frame at a hit shows its piece lit
                    self.next_frame_s = self.frame_hook(physics)
                    frame_due = self.next_frame_s - FRAME_TIME_TOLERANCE_S
        if d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number:
            raise RuntimeError("the physics diverged (bad accelerations); check the config")
        self._substep = self.cfg.n_substeps
        self.after_step(physics, random_state)
        return self.should_terminate_episode(physics) or d.time >= self.episode_s - 1e-9

    def observation(self, physics) -> dict[str, np.ndarray]:
        """The Table II observations now (what the composer observables return)."""
        return {name: np.asarray(ob.observation_callable(physics)()) for name, ob in self._task_observables.items()}

    # Grasp state ---------------------------------------------------------------------------------

    def fulcrum_drift(self, physics) -> np.ndarray:
        """(n_hands,) distance of each fulcrum from where it settled, in the palm frame."""
        d = physics.data
        return np.linalg.norm(self._in_palm(d, d.site_xpos[self._fulcrum_site]) - self._settled.fulcrum_in_palm,
                              axis=1)

    def finger_contacts(self, physics) -> np.ndarray:
        """(n_hands, 5) bool: which fingers (thumb..little) touch their stick now."""
        return self._fingers(physics.data.sensordata[self._grip_slice] > 0)

    def _fingers(self, link_touch: np.ndarray) -> np.ndarray:
        """Per-link contact flags (GRIP_LINKS order, all hands) to (n_hands, 5) per finger."""
        t = link_touch.reshape(self.n_hands, len(GRIP_LINKS))
        return np.logical_or.reduceat(t, _FINGER_FIRST_LINK, axis=1)

    def finger_contact_fraction(self) -> np.ndarray:
        """(n_hands, 5): the share of PD samples since the episode began with each finger touching."""
        return self.contact_samples / max(self.pd_samples, 1)

    def stick_held(self, physics) -> np.ndarray:
        """(n_hands,) bool: whether each stick was held over the last control step."""
        return self._held.copy()

    # Observations --------------------------------------------------------------------------------

    def _build_observables(self):
        def arm_qpos(physics):
            return physics.data.qpos[self._arm_joint_qadr].reshape(-1)

        def hand_qpos(physics):
            return physics.data.qpos[self._hand_joint_qadr].reshape(-1)

        def stick_head_pos(physics):
            return physics.data.site_xpos[self._tip_site].reshape(-1)

        def stick_tail_pos(physics):
            return physics.data.site_xpos[self._tail_site].reshape(-1)

        # The rest is computed once per control step, in _update_step_state.
        def plan_stick_head(physics):
            return self._plan_ahead[0].reshape(-1)

        def plan_stick_tail(physics):
            return self._plan_ahead[1].reshape(-1)

        def stick_grasped(physics):
            return self._held.astype(np.float64)

        def prev_drum(physics):
            return self._prev_drum

        def next_drum(physics):
            return self._next_drum

        def time_to_next_hit(physics):
            return self._time_to_next

        self._observation_fns = {}
        obs = {}
        for name, fn in (("arm_qpos", arm_qpos), ("hand_qpos", hand_qpos), ("stick_head_pos", stick_head_pos),
                         ("stick_tail_pos", stick_tail_pos), ("plan_stick_head", plan_stick_head),
                         ("plan_stick_tail", plan_stick_tail), ("stick_grasped", stick_grasped),
                         ("prev_drum", prev_drum), ("next_drum", next_drum),
                         ("time_to_next_hit", time_to_next_hit)):
            ob = observable.Generic(fn)
            ob.enabled = True
            obs[name] = ob
            self._observation_fns[name] = fn
        return obs

    @property
    def observation_names(self) -> tuple[str, ...]:
        """The Table II observations' names, in the order of ``observation_parts``."""
        return tuple(self._observation_fns)

    def observation_parts(self, physics) -> list[np.ndarray]:
        """The Table II observations now, each flat, in ``observation_names`` order: what the
        composer observables return, without building their callables at every step."""
        return [fn(physics) for fn in self._observation_fns.values()]

    def observation_dims(self) -> dict[str, int]:
        return observation_dims(self.n_hands, self.cfg.lookahead)

    def schedule_features(self, step: int, t: float) -> dict[str, np.ndarray]:
        """The plan and score features of control step ``step`` at time ``t``, touching no physics.

        ``plan_ahead``: the stick plan's (tip, tail) for steps ``step+1 .. step+lookahead``, each
        (n_hands, lookahead, 3); ``plan_ref``: the plan's (tip, tail) at ``step``, each (n_hands, 3);
        ``prev_drum`` / ``next_drum``: the piece(s) of the last target hit at or before ``t`` and of
        the next one (simultaneous hits set several entries); ``time_to_next_hit``: (1,) seconds.
        What the observations ``plan_stick_*``, ``prev_drum``, ``next_drum`` and
        ``time_to_next_hit`` hold after step ``step`` (a deployment computes them from its clock).
        """
        if self.plan is None:
            raise RuntimeError("the stick plan is made at the first episode: reset the environment first")
        times, onehot = self._target_t, self._onehot_at
        tip_ref, tail_ref = self.plan.window(step - 1, 1)
        k = int(np.searchsorted(times, t, side="right"))  # the next target hit
        none = np.zeros(len(PIECES))
        return {
            "plan_ahead": self.plan.window(step, self.cfg.lookahead),
            "plan_ref": (tip_ref[:, 0], tail_ref[:, 0]),
            "prev_drum": onehot[k - 1] if k > 0 else none,
            "next_drum": onehot[k] if k < len(times) else none,
            "time_to_next_hit": np.array([times[k] - t if k < len(times) else self.episode_s - t]),
        }

    def _update_score_state(self, t: float) -> None:
        """The plan ahead and the score around time ``t`` (``schedule_features`` of this step)."""
        f = self.schedule_features(self._step, t)
        self._plan_ahead = f["plan_ahead"]
        self._plan_ref = f["plan_ref"]
        self._prev_drum = f["prev_drum"]
        self._next_drum = f["next_drum"]
        self._time_to_next = f["time_to_next_hit"]

    def _chord_one_hots(self) -> np.ndarray:
        """For each target hit, the one-hot of every piece struck at the same time."""
        times, pieces = self.score.times, self.score.piece_indices
        out = np.zeros((len(times), len(PIECES)))
        for k in range(len(times)):
            out[k, pieces[np.abs(times - times[k]) < 1e-9]] = 1.0
        return out

    # Privileged info for the rewards -------------------------------------------------------------

    def info(self, physics) -> dict[str, np.ndarray]:
        d = physics.data  # (indexing with id arrays copies: the arrays below are the caller's)
        touch, held = self._touch, self._held
        tip_ref, tail_ref = self._plan_ref
        k_max = 2 * self.n_hands
        step_hits = np.full((k_max, 4), -1.0)
        for i, hit in enumerate(self._step_hits[:k_max]):
            step_hits[i] = (hit.time_s, PIECE_INDEX[hit.piece], hit.hand, hit.velocity)
        return {
            "fingertip_contacts": touch.sum(axis=1).astype(np.int64),
            "thumb_tip_pos": d.site_xpos[self._thumb_site],
            "index_tip_pos": d.site_xpos[self._index_site],
            "fulcrum_pos": d.site_xpos[self._fulcrum_site],
            "arm_qfrc": d.actuator_force[self._arm_act],
            "arm_qvel": d.qvel[self._arm_joint_dadr],
            "arm_speed_ratio": self._speed_peak.max(axis=1),
            "stick_grasped": held,
            "stick_tip_pos": d.site_xpos[self._tip_site],
            "stick_tail_pos": d.site_xpos[self._tail_site],
            "stick_tip_ref": tip_ref.copy(),
            "stick_tail_ref": tail_ref.copy(),
            "correct_hits": np.array([self._correct_this_step], dtype=np.int64),
            "step_hits": step_hits,
            "n_step_hits": np.array([len(self._step_hits)], dtype=np.int64),
            "fulcrum_drift": self._drift.copy(),
            "stick_kit_contact": np.array([self.stick_kit_contact]),
        }

    def info_shapes(self) -> dict[str, tuple[tuple[int, ...], type]]:
        n = self.n_hands
        f, i, b = np.float32, np.int64, bool
        return {"fingertip_contacts": ((n,), i), "thumb_tip_pos": ((n, 3), f), "index_tip_pos": ((n, 3), f),
                "fulcrum_pos": ((n, 3), f), "arm_qfrc": ((n, 7), f), "arm_qvel": ((n, 7), f),
                "arm_speed_ratio": ((n,), f),
                "stick_grasped": ((n,), b), "stick_tip_pos": ((n, 3), f), "stick_tail_pos": ((n, 3), f),
                "stick_tip_ref": ((n, 3), f), "stick_tail_ref": ((n, 3), f), "correct_hits": ((1,), i),
                "step_hits": ((2 * n, 4), f), "n_step_hits": ((1,), i), "fulcrum_drift": ((n,), f),
                "stick_kit_contact": ((1,), b)}

    # Rewards and termination: rewards are TorchRL transforms (dexdrummer.rewards) -------------

    def get_reward(self, physics):
        return 0.0

    def should_terminate_episode(self, physics):
        return bool(self.cfg.terminate_on_drop and self.dropped.any())

    def get_discount(self, physics):
        return 0.0 if self.should_terminate_episode(physics) else 1.0

    def sticks_touching(self) -> np.ndarray:
        """(n_hands, 7) bool: which stick touches which piece (in ``PIECES`` order) now."""
        return self._hits.touching()

    @property
    def played(self):
        """The hits detected so far this episode."""
        return list(self._hits.hits)

    def played_score(self) -> Score:
        return self._hits.score(f"{self.score.name}_played", self.episode_s, self.score.tempo_bpm)
