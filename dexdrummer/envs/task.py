"""``SongTask``: arms, hands, sticks and a kit playing a score, as a dm_control composer task.

One task covers the three presets (``conf/task/``): the number of hands, the
kit and the song are parameters. The task owns what composer leaves to it:
the 100 Hz command interpolation, hit detection at every physics step, the grasp
settle (once per model), the observations of the paper's Table II, and the
privileged ``info`` quantities the reward transforms read.

This module holds the model, the composer hooks, the episode's start and the control step; the
rest of the task is in parts of their own, each a mixin of ``SongTask``: the compiled model's
ids (``stage_binding``), the grasp's settle and state (``grasp_state``), the observations and
info (``observations``), the target score and plans (``stage_plan``); the action mapping is a
``ServoMap`` it owns (``servo``).
"""

from __future__ import annotations

import logging
from typing import Any, Callable

import mujoco
import numpy as np
from dm_control import composer
from dm_control.composer.variation import distributions

from dexdrummer.envs import grasp as grasp_lib
from dexdrummer.envs.config import TaskConfig
from dexdrummer.envs.grasp_state import (READY_Q, START_HEIGHT, START_PITCH_DEG, START_REACH,  # noqa: F401
                                         GraspStateMixin, pitch_meeting_head)
from dexdrummer.envs.models import contact, drumstick, panda
from dexdrummer.envs.models.arena import DrumStage
from dexdrummer.envs.models.drum_kit import HIT_RGBA, DrumKit
from dexdrummer.envs.models.hands import build_hand
from dexdrummer.envs.observations import ObservationsMixin, observation_dims  # noqa: F401
from dexdrummer.envs.servo import ServoActionsMixin
from dexdrummer.envs.stage_binding import HAND_NAMES, StageBindingMixin
from dexdrummer.envs.stage_plan import PlanInputs, StagePlanMixin, build_score  # noqa: F401
from dexdrummer.kit import PIECE_INDEX, load_kit_layout
from dexdrummer.music.score import Score
from dexdrummer.planning.types import StickPlan

log = logging.getLogger(__name__)

FRAME_TIME_TOLERANCE_S = 1e-9  # a frame due at t is rendered at the step whose time reaches t, less rounding
LIGHT_S = 0.15  # how long a piece stays lit after a hit in renders


class SongTask(StageBindingMixin, GraspStateMixin, ObservationsMixin, StagePlanMixin, ServoActionsMixin,
               composer.Task):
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
        # The hand's joints, fingers and grip links (``dexdrummer.description.hand``; ``task.hand``).
        self.hand_model = cfg.hand_model
        self.grasp_spec = grasp_lib.load_grasp(cfg.grasp, self.hand_model).for_stroke(cfg.stroke)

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
            hand = build_hand(cfg.hand, side, name=f"hand_{side}")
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
        # And per hand, stick against each of the hand model's grip links (on the default hand each
        # fingertip link and the index's middle phalanx, which carries the fulcrum): finger contacts, and "thumb and index touching",
        # which is judged over a whole control step so that the millisecond a finger bounces off
        # the stick at an impact does not count as a lost grasp.
        self._grip_sensors = [[self._arena.mjcf_model.sensor.add(
            "contact", name=f"grip_{HAND_NAMES[h]}_{link}", body1=self.sticks[h].body,
            body2=self.hands[h].body(link), data="found", num=1) for link in self.hand_model.grip_links]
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
    def _add_grasp_sites(hand, spec: grasp_lib.GraspSpec) -> None:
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
        from dexdrummer.envs.config import camera_names

        return camera_names(self.n_hands)

    @property
    def step_index(self) -> int:
        """Control steps taken since the episode began."""
        return self._step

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

    def settled_state(self) -> dict[str, Any] | None:
        """What another task of the same config takes instead of settling (``SETTLED_STATE``), or
        None before this one has settled."""
        if self._settled is None:
            return None
        return {name: getattr(self, name) for name in self.SETTLED_STATE}

    def after_compile(self, physics, random_state):
        # Composer evaluates observables right after compiling, so bind, settle and plan here.
        # The settled grasp depends only on the model, so a recompiled copy of the same model
        # (composer compiles again at the first reset) reuses it.
        self._bind(physics)
        source = self._settled_from
        shared = source.settled_state() if source is not None else None
        if self._settled is None and shared is not None:
            if source.cfg != self.cfg:
                raise ValueError("a settled grasp comes only from a task of the same config")
            for name, value in shared.items():
                setattr(self, name, value)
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


    def _sample_arm_speed(self, d) -> None:
        np.maximum(self._speed_peak, np.abs(d.qvel[self._arm_joint_dadr]) * self._inv_speed_limit,
                   out=self._speed_peak)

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
