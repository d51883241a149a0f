"""What the 20 Hz loop talks to: a robot that reads joints, takes joint targets and has a camera.

``Robot`` is the interface (a ``typing.Protocol``); ``SimTwinRobot`` implements it on the
twin of the policy's task (``dexdrummer.deploy.camera.make_twin_env``), standing in for the
Panda, the hand (the task's ``HandModel``) and the RealSense:

- ``read_state()``: the joint readings, ``arm_q`` (n_hands, 7) and ``hand_q`` (n_hands, hand joints) in
  radians, with Gaussian noise of ``noise_std`` rad, and the robot's clock ``time_s``.
- ``send_targets(arm_q, hand_q)``: joint targets in radians. The robot's own PD (100 Hz) takes
  them from there. The twin delays the command stream by ``latency_s`` of simulated time (the
  joint set-points the task's PD interpolation produces reach the servos that much later, so
  for the first ``latency_s`` of a step the servos still follow the previous command) and then
  advances the simulation one control period. The delay is done in composer's step hooks round
  the task's own hooks: the physics is the task's.
- ``hold()``: the arm holds its present position, the fingers keep their last targets (the
  grasp keeps its squeeze); the robot takes no more targets until ``release_hold()``.
- ``camera_frame()``: an aligned RGB-D frame of the present state, ``(rgb uint8 HxWx3, depth
  float32 HxW metres along the optical axis, time_s)``, and ``camera``: its ``CameraModel``
  (intrinsics and the extrinsics in the robot frame). The camera is part of the robot here (one
  object to pass). The twin renders it at the tracker's resolution; as a real camera works
  beside the controller, it rasterises each step's frame on a thread of its own while the loop
  sleeps (``TwinCamera``), so the loop's tick holds only the wait for it, if any.

The twin is also the referee: its task detects the hits (``played_score()``) and records what
``dexdrummer.performance.performance_metrics`` scores (``record``), which a real robot cannot do.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from dexdrummer.deploy.camera import CameraModel
from dexdrummer.errors import DexDrummerError


class RobotError(DexDrummerError):
    """A robot that cannot do what it was asked (a target of the wrong shape, a command while holding)."""


@dataclass(frozen=True)
class RobotState:
    """Joint readings: ``arm_q`` (n_hands, 7), ``hand_q`` (n_hands, hand joints) radians, at ``time_s`` (robot clock)."""

    arm_q: np.ndarray
    hand_q: np.ndarray
    time_s: float


@dataclass(frozen=True)
class CameraFrame:
    rgb: np.ndarray
    depth: np.ndarray
    time_s: float

    def __iter__(self):  # rgb, depth, time_s = robot.camera_frame()
        return iter((self.rgb, self.depth, self.time_s))


@runtime_checkable
class Robot(Protocol):
    """A robot the deployment loop can drive (see the module docstring)."""

    n_hands: int
    camera: CameraModel

    def read_state(self) -> RobotState: ...

    def send_targets(self, arm_q: np.ndarray, hand_q: np.ndarray) -> None: ...

    def hold(self) -> None: ...

    def camera_frame(self) -> CameraFrame: ...


# The twin's camera ------------------------------------------------------------------------------

class TwinCamera:
    """RGB and depth of one MuJoCo camera from a single render pass, rasterised on a thread of its own.

    ``physics.render`` renders the scene twice for RGB and depth and builds a new camera each call
    (with shadows, reflections and 4x multisampling, about 250 ms a 640x480 frame pair on two
    software-rendering cores); this keeps one camera, renders once, reads both buffers, and can
    leave out shadows, reflections and the skybox. Multisampling is set by the model
    (``vis.quality.offsamples``) when the rendering context is made: ``SimTwinRobot`` sets it.

    ``capture()`` takes the scene as it is (cheap) and rasterises it on the camera's thread, as a
    real camera exposes a frame and delivers it later; ``result()`` waits for that frame. The
    simulation may step meanwhile: rasterising reads only the captured scene. dm_control keeps a
    rendering context current on the thread that first used it, so every rendering of this
    physics happens on the camera's thread.
    """

    def __init__(self, physics, name: str, width: int, height: int, shadows: bool = True,
                 reflections: bool = True, skybox: bool = True):
        from concurrent.futures import ThreadPoolExecutor

        import mujoco

        self._physics = physics
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="twin-camera")
        self._pending = None
        self._cam = self._pool.submit(self._make_camera, physics, name, width, height).result()
        flags = self._cam.scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = int(shadows)
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = int(reflections)
        flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = int(skybox)
        extent = physics.model.stat.extent
        self._near = physics.model.vis.map.znear * extent
        self._far = physics.model.vis.map.zfar * extent

    @staticmethod
    def _make_camera(physics, name, width, height):
        from dexdrummer.deploy.rgbd_camera import RGBDCamera

        return RGBDCamera(physics, height, width, name)  # makes the rendering context on this thread

    def render(self) -> tuple[np.ndarray, np.ndarray]:
        """A frame of the scene as it is now."""
        self.capture()
        return self.result()

    def capture(self) -> None:
        self.wait()
        self._cam.update()  # mjv_updateScene: the scene's copy of the state (no OpenGL)
        self._pending = self._pool.submit(self._rasterise)

    @property
    def pending(self) -> bool:
        return self._pending is not None

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        """The captured frame (waiting for it), or one rendered now if none is pending."""
        if self._pending is None:
            return self.render()
        frame, self._pending = self._pending.result(), None
        return frame

    def wait(self) -> None:
        if self._pending is not None:
            self._pending.result()

    def close(self) -> None:
        """Waits for a pending frame and frees the physics (its rendering contexts live on this
        camera's thread, where they must be freed)."""
        try:
            self.wait()
            self._pool.submit(self._physics.free).result()
        finally:
            self._pending = None
            self._pool.shutdown()

    def _rasterise(self) -> tuple[np.ndarray, np.ndarray]:
        rgb, depth_buffer = self._cam.rasterise()
        # As dm_control's Camera.render: the depth buffer's [0, 1] to metres, and the rows top-down.
        depth = self._near / (1 - depth_buffer * (1 - self._near / self._far))
        return np.flipud(rgb).copy(), np.flipud(depth).astype(np.float32)


# The twin -------------------------------------------------------------------------------------

@dataclass(frozen=True)
class TwinSettings:
    """How the twin departs from the training stage (``conf/deploy/sim_twin.yaml``)."""

    latency_s: float = 0.02
    noise_std: float = 0.0
    seed: int = 0
    camera: bool = True
    async_capture: bool = True  # rasterise each step's frame on the camera's thread while the loop waits
    msaa_samples: int = 0
    shadows: bool = False
    reflections: bool = False
    skybox: bool = False

    def __post_init__(self):
        if self.latency_s < 0 or self.noise_std < 0:
            raise RobotError(f"latency {self.latency_s} s and noise {self.noise_std} rad must not be negative")
        if self.msaa_samples < 0:
            raise RobotError(f"msaa_samples {self.msaa_samples}: must not be negative")

    @classmethod
    def from_dict(cls, cfg: Mapping[str, Any], **changes) -> TwinSettings:
        render = cfg.get("render", {}) or {}
        try:
            s = cls(latency_s=float(cfg.get("latency_ms", 20.0)) / 1000, noise_std=float(cfg.get("noise_std", 0.0)),
                    seed=int(cfg.get("seed", 0)), msaa_samples=int(render.get("msaa_samples", 0)),
                    shadows=bool(render.get("shadows", False)), reflections=bool(render.get("reflections", False)),
                    skybox=bool(render.get("skybox", False)),
                    async_capture=bool(render.get("async_capture", True)))
        except (TypeError, ValueError) as exc:
            raise RobotError(f"twin settings: {exc}") from None
        return dataclasses.replace(s, **changes)


class SimTwinRobot:
    """The policy's task in simulation behind the ``Robot`` interface (see the module docstring).

    Args:
        task_cfg: the policy's ``TaskConfig`` (its evaluation one: no randomisation).
        deploy_cfg: ``conf/deploy/sim_twin.yaml`` as a dict: the tracker camera (``camera``,
            ``width``, ``height``).
        settings: latency, noise, rendering.
    """

    def __init__(self, task_cfg, deploy_cfg: Mapping[str, Any], settings: TwinSettings = TwinSettings()):
        from dexdrummer.deploy.camera import camera_model_from_mujoco, make_twin_env

        self.settings = settings
        # The world does not end at a dropped stick: a real one falls and the robot plays on.
        self.env = make_twin_env(dataclasses.replace(task_cfg, terminate_on_drop=False), deploy_cfg["camera"],
                                 seed=settings.seed)
        self.env.reset()  # composer compiles the physics again at its first reset
        physics = self.env.physics
        physics.model.vis.quality.offsamples = settings.msaa_samples  # before the first render makes the context
        self.task = self.env.task
        self.physics = physics
        self.n_hands = self.task.n_hands
        self._arm_qadr, self._hand_qadr = self.task.arm_joint_qadr, self.task.hand_joint_qadr
        self._reactive = self.task.cfg.grasp_mode == "reactive"
        self._rng = np.random.default_rng(settings.seed)
        self.dt = self.task.control_timestep
        # The command delay line: one row per physics step of latency, filled with the settled command.
        self._delay = round(settings.latency_s / physics.model.opt.timestep)
        self._line = np.repeat(physics.data.ctrl.copy()[None], self._delay + 1, axis=0)
        self._k = 0
        self._undelayed = physics.data.ctrl.copy()
        self.env.add_extra_hook("before_substep", self._delay_command)
        self.env.add_extra_hook("after_substep", self._restore_command)
        self.holding = False
        self.finished = False  # the world's episode (the song and its tail) is over
        self.steps = 0
        self.record = {"tip_error": [], "energy": [], "held": [], "drift": [], "arm_speed_ratio": []}
        self._camera_name = deploy_cfg["camera"]["name"]
        self._width, self._height = int(deploy_cfg["width"]), int(deploy_cfg["height"])
        self.camera = camera_model_from_mujoco(physics, self._camera_name, self._width, self._height)
        self._render = (TwinCamera(physics, self._camera_name, self._width, self._height, settings.shadows,
                                   settings.reflections, settings.skybox) if settings.camera else None)

    # The command delay, around the task's own PD interpolation -------------------------------

    def _delay_command(self, physics, action, random_state) -> None:
        # The task has just written this physics step's set-point (or left the last one standing):
        # queue it, and let the servos see the one of ``latency`` steps ago.
        u = physics.data.ctrl
        self._undelayed[:] = u
        n = self._delay + 1
        self._line[self._k % n] = u
        physics.data.ctrl[:] = self._line[(self._k - self._delay) % n]
        self._k += 1

    def _restore_command(self, physics, random_state) -> None:
        # Between physics steps the task's own set-point stands, so its next interpolation starts there.
        physics.data.ctrl[:] = self._undelayed

    # Robot -----------------------------------------------------------------------------------

    def read_state(self) -> RobotState:
        q = self.physics.data.qpos
        arm, hand = q[self._arm_qadr].copy(), q[self._hand_qadr].copy()
        if self.settings.noise_std > 0:
            arm += self._rng.normal(0.0, self.settings.noise_std, arm.shape)
            hand += self._rng.normal(0.0, self.settings.noise_std, hand.shape)
        return RobotState(arm, hand, float(self.physics.data.time))

    def _action(self, arm_q, hand_q) -> np.ndarray:
        arm_q = np.asarray(arm_q, dtype=np.float64)
        if arm_q.shape != (self.n_hands, 7):
            raise RobotError(f"arm targets of shape {arm_q.shape}: expected ({self.n_hands}, 7)")
        parts = [self.task.normalise_arm(arm_q)]
        if self._reactive:
            hand_q = np.asarray(hand_q, dtype=np.float64)
            n = self.task.hand_model.n_joints
            if hand_q.shape != (self.n_hands, n):
                raise RobotError(f"hand targets of shape {hand_q.shape}: expected ({self.n_hands}, {n})")
            parts.append(self.task.normalise_hand(hand_q))
        return np.clip(np.concatenate(parts, axis=1).reshape(-1), -1.0, 1.0)

    def send_targets(self, arm_q: np.ndarray, hand_q: np.ndarray) -> None:
        if self.holding:
            raise RobotError("the robot is holding its position: release_hold() before sending targets")
        if self.finished:
            raise RobotError("the twin's song is over: no more control steps")
        action = self._action(arm_q, hand_q)
        ts = self.env.step(action)
        self.steps += 1
        self._record()
        self.finished = bool(ts.last())
        if self._render is not None and self.settings.async_capture:
            self._render.capture()  # the frame the next camera_frame() returns
            self._frame_time = float(self.physics.data.time)

    def _record(self) -> None:
        info = self.task.info(self.physics)
        r = self.record
        r["tip_error"].append(np.linalg.norm(info["stick_tip_pos"] - info["stick_tip_ref"], axis=-1))
        r["energy"].append(float(np.linalg.norm(info["arm_qfrc"]) + np.linalg.norm(info["arm_qvel"])))
        r["held"].append(np.asarray(info["stick_grasped"]).copy())
        r["drift"].append(np.asarray(info["fulcrum_drift"], dtype=np.float32))
        r["arm_speed_ratio"].append(float(np.max(info["arm_speed_ratio"])))

    def _ctrl_targets(self):
        ctrl = self.physics.data.ctrl
        arm = np.array([ctrl[self.physics.bind(a.actuators).element_id] for a in self.task.arms])
        hand = np.array([ctrl[self.physics.bind(h.actuators).element_id] for h in self.task.hands])
        return arm, hand

    def hold(self) -> None:
        """Hold the arm where it is now, the fingers at their last targets, effective at once."""
        arm = self.physics.data.qpos[self._arm_qadr].copy()
        hand = self._ctrl_targets()[1] if self._reactive else None
        action = self._action(arm, hand if hand is not None else np.zeros((self.n_hands, self.task.hand_model.n_joints)))
        self._hold_action = action
        # Robot-side: no command latency. Set the servos and the delay line to the hold.
        self.physics.data.ctrl[:] = self._ctrl_of(action)
        self._line[:] = self.physics.data.ctrl
        self._undelayed[:] = self.physics.data.ctrl
        self.holding = True

    def _ctrl_of(self, action: np.ndarray) -> np.ndarray:
        """The servo set-points the task makes of a stage action (its before_step's mapping)."""
        return self.task.servo_targets(action, self.physics.data.ctrl)

    def release_hold(self) -> None:
        self.holding = False

    def idle(self, seconds: float) -> None:
        """Let simulated time pass with the robot holding (after ``hold()``); stops at the song's end."""
        if not self.holding:
            raise RobotError("idle() is for a holding robot: hold() first")
        for _ in range(round(seconds / self.dt)):
            if self.finished:
                return
            self.finished = bool(self.env.step(self._hold_action).last())

    def camera_frame(self) -> CameraFrame:
        """The frame of the present state (captured at the end of the last step, or rendered now)."""
        if self._render is None:
            raise RobotError("this twin was built without its camera")
        if self._render.pending:
            rgb, depth = self._render.result()
            return CameraFrame(rgb, depth, self._frame_time)
        rgb, depth = self._render.render()
        return CameraFrame(rgb, depth, float(self.physics.data.time))

    # The referee -----------------------------------------------------------------------------

    def played_score(self):
        return self.task.played_score()

    def performance_record(self) -> dict:
        """What ``dexdrummer.performance.performance_metrics`` scores, as ``perform`` records it."""
        r = self.record
        from dexdrummer.performance.record import drift_array

        return {"tip_error": np.array(r["tip_error"]), "energy": np.array(r["energy"]), "held": np.array(r["held"]),
                "drift": drift_array(r["drift"], self.n_hands), "arm_speed_ratio": np.array(r["arm_speed_ratio"]), "reward_terms": {}, "video": None}

    @property
    def dropped(self) -> bool:
        return bool(np.any(self.task.dropped))

    def close(self) -> None:
        if self._render is not None:
            self._render.close()
        self.env.close()
