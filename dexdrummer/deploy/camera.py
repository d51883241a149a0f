"""A pinhole RGB-D camera: pixels and depths to points in the robot frame.

``CameraModel`` works in the optical frame a RealSense (and OpenCV) reports: x
right, y down, z forward along the optical axis, pixel centres at integer (u, v)
with u to the right and v down, depth the distance along the optical axis. A
real camera plugs in its own intrinsics and hand-eye extrinsics; the twin's
cameras come from MuJoCo (``camera_model_from_mujoco``), whose camera frame has
y up and looks along -z, so that function flips y and z.

In the twin the robot frame is the simulator's world frame: the frame of the
policy's ``stick_tail_pos`` observation, which the tracker stands in for.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dexdrummer.errors import DexDrummerError

# A MuJoCo camera's axes (x right, y up, looking along -z) to the optical frame's (x right, y down, z forward).
MUJOCO_TO_OPTICAL = np.diag([1.0, -1.0, -1.0])


class CameraError(DexDrummerError):
    """A camera that cannot be modelled (a missing name, an unsupported projection, a bad size)."""


def intrinsics_from_fovy(fovy_deg: float, width: int, height: int) -> tuple[float, float, float, float]:
    """``(fx, fy, cx, cy)`` in pixels of a centred pinhole with vertical field of view ``fovy_deg``.

    MuJoCo's ``fovy`` is vertical and its pixels square, so one focal length serves both axes. The
    frustum spans the image's outer edges, so the principal point sits between the middle pixels:
    (W - 1) / 2 in integer pixel-centre coordinates.
    """
    if width < 1 or height < 1:
        raise CameraError(f"image size {width}x{height}: both must be at least 1 pixel")
    if not 0 < fovy_deg < 180:
        raise CameraError(f"fovy {fovy_deg} degrees: must lie strictly between 0 and 180")
    f = (height / 2) / np.tan(np.radians(fovy_deg) / 2)
    return float(f), float(f), (width - 1) / 2, (height - 1) / 2


@dataclass(frozen=True)
class CameraModel:
    """Intrinsics in pixels and ``extrinsics``, the 4x4 pose of the optical frame in the robot frame."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    extrinsics: np.ndarray

    @property
    def position(self) -> np.ndarray:
        """The camera's centre in the robot frame."""
        return self.extrinsics[:3, 3]

    def deproject_camera(self, u, v, depth) -> np.ndarray:
        """Points ``(..., 3)`` in the optical frame at pixels ``(u, v)`` and optical-axis depths."""
        u, v, z = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in (u, v, depth)))
        return np.stack([(u - self.cx) / self.fx * z, (v - self.cy) / self.fy * z, z], axis=-1)

    def deproject(self, u, v, depth) -> np.ndarray:
        """Points ``(..., 3)`` in the robot frame at pixels ``(u, v)`` and optical-axis depths."""
        p = self.deproject_camera(u, v, depth)
        return p @ self.extrinsics[:3, :3].T + self.extrinsics[:3, 3]

    def ray(self, u, v) -> np.ndarray:
        """Unit directions ``(..., 3)`` in the robot frame from the camera through pixels ``(u, v)``."""
        d = self.deproject_camera(u, v, 1.0) @ self.extrinsics[:3, :3].T
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def project(self, points) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pixels ``u, v`` and optical-axis depths of robot-frame points ``(..., 3)``."""
        p = (np.asarray(points, dtype=np.float64) - self.extrinsics[:3, 3]) @ self.extrinsics[:3, :3]
        z = p[..., 2]
        return self.fx * p[..., 0] / z + self.cx, self.fy * p[..., 1] / z + self.cy, z


def camera_model_from_mujoco(physics, camera: str, width: int, height: int) -> CameraModel:
    """The model of a named perspective camera of a (forwarded) dm_control physics, robot frame = world."""
    import mujoco

    m = physics.model
    cam_id = mujoco.mj_name2id(m.ptr, mujoco.mjtObj.mjOBJ_CAMERA, camera)
    if cam_id < 0:
        names = [m.id2name(i, "camera") for i in range(m.ncam)]
        raise CameraError(f"no camera {camera!r} in the model (it has {', '.join(names)})")
    if m.cam_projection[cam_id] != 0:  # mjPROJ_PERSPECTIVE
        raise CameraError(f"camera {camera!r} is orthographic: the tracker needs a perspective camera")
    if np.any(m.cam_sensorsize[cam_id] > 0):
        # A sensor-size camera projects through cam_intrinsic, not fovy: not what real cameras here use.
        raise CameraError(f"camera {camera!r} is defined by a sensor size: give it a fovy instead")
    fx, fy, cx, cy = intrinsics_from_fovy(float(m.cam_fovy[cam_id]), width, height)
    pose = np.eye(4)
    # cam_xmat's columns are the MuJoCo camera's axes in the world.
    pose[:3, :3] = physics.data.cam_xmat[cam_id].reshape(3, 3) @ MUJOCO_TO_OPTICAL
    pose[:3, 3] = physics.data.cam_xpos[cam_id]
    return CameraModel(width, height, fx, fy, cx, cy, pose)


# The twin's tracking camera ---------------------------------------------------------------------

def add_tracker_camera(mjcf_model, name: str, pos, target, fovy_deg: float) -> None:
    """A fixed camera at ``pos`` looking at ``target`` (world frame), world z up in its image."""
    from dexdrummer.envs.models.arena import look_at

    if np.linalg.norm(np.subtract(pos, target)) < 1e-6:
        raise CameraError(f"camera {name!r}: its position and target coincide")
    mjcf_model.worldbody.add("camera", name=name, pos=tuple(float(x) for x in pos),
                             xyaxes=look_at(pos, target), fovy=float(fovy_deg))


def make_twin_env(task_cfg, camera_cfg, seed: int | None = None):
    """The task's composer environment with the tracker's camera added to the stage.

    The stage's own cameras stand about 2 m from the stick; the RealSense stands about 1 m from it,
    so the twin adds one where ``camera_cfg`` (``name``, ``pos``, ``target``, ``fovy_deg``) says,
    before composer compiles the model. Built as ``make_composer_env`` builds the task's env.
    """
    from dm_control import composer

    from dexdrummer.envs.task import SongTask

    task = SongTask(task_cfg)
    add_tracker_camera(task.root_entity.mjcf_model, camera_cfg["name"], camera_cfg["pos"], camera_cfg["target"],
                       camera_cfg["fovy_deg"])
    return composer.Environment(task, time_limit=task.episode_s, random_state=seed,
                                strip_singleton_obs_buffer_dim=True, recompile_mjcf_every_episode=False,
                                raise_exception_on_physics_error=True)
