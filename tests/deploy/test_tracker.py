"""The stick tracker on the twin's own rendered RGB-D frames, against the simulator's truth."""

import dataclasses

import numpy as np
import pytest
from dm_control.mujoco.engine import Camera
from scipy import ndimage

from dexdrummer.benchmarks.tracker import sweep_targets
from dexdrummer.deploy.camera import CameraError, camera_model_from_mujoco, make_twin_env
from dexdrummer.deploy.tracker import (
    FrameError,
    StickTracker,
    TrackerConfig,
    TrackerConfigError,
    load_deploy_config,
)
from dexdrummer.envs.torchrl_env import load_task_config
from dexdrummer.errors import DexDrummerError


@pytest.fixture(scope="module")
def deploy():
    return load_deploy_config()


@pytest.fixture(scope="module")
def twin(deploy):
    """The two-drum twin with the tracker's camera (building it settles the grasp: ~4 s)."""
    env = make_twin_env(load_task_config(name="unimanual_two_drum"), deploy["camera"], seed=0)
    env.reset()
    return env


def _camera(twin, deploy):
    return camera_model_from_mujoco(twin.physics, deploy["camera"]["name"], deploy["width"], deploy["height"])


def _frame(twin, deploy):
    name, h, w = deploy["camera"]["name"], deploy["height"], deploy["width"]
    physics = twin.physics
    return physics.render(h, w, camera_id=name), physics.render(h, w, camera_id=name, depth=True)


def _paint(twin):
    return twin.physics.model.name2id(f"{twin.task.sticks[0].mjcf_model.model}/paint", "geom")


def test_deprojection_inverts_mujocos_projection_of_known_points(twin, deploy):
    physics = twin.physics
    cam = _camera(twin, deploy)
    # dm_control's camera matrix, the projection behind MuJoCo's own rendering, on points round the stick.
    matrix = Camera(physics, deploy["height"], deploy["width"], deploy["camera"]["name"]).matrix
    rng = np.random.default_rng(0)
    points = physics.data.geom_xpos[_paint(twin)] + rng.uniform(-0.3, 0.3, size=(50, 3))
    image = np.c_[points, np.ones(len(points))] @ matrix.T
    u, v = image[:, 0] / image[:, 2], image[:, 1] / image[:, 2]
    depth = (points - cam.position) @ cam.extrinsics[:3, 2]  # along the optical axis, as rendered
    assert np.allclose(cam.deproject(u, v, depth), points, atol=1e-9)
    assert np.allclose(np.stack(cam.project(points)[:2], axis=1), np.c_[u, v], atol=1e-9)
    # MuJoCo's camera axes: right of and above the image centre is +x and +y, and it looks along -z.
    in_mujoco_camera = (cam.deproject(cam.cx + 100, cam.cy - 50, 1.0) - cam.position) @ \
        physics.data.cam_xmat[physics.model.name2id(deploy["camera"]["name"], "camera")].reshape(3, 3)
    assert in_mujoco_camera[0] > 0 and in_mujoco_camera[1] > 0 and np.isclose(in_mujoco_camera[2], -1.0)


def test_rendered_depth_of_the_floor_deprojects_onto_the_floor(twin, deploy):
    # The rendered depth is along the optical axis: read as a distance along each ray, the floor
    # would bend by tens of centimetres at the image's corners.
    physics = twin.physics
    _, depth = _frame(twin, deploy)
    seg = physics.render(deploy["height"], deploy["width"], camera_id=deploy["camera"]["name"], segmentation=True)
    floor = (seg[..., 0] == physics.model.name2id("floor", "geom")) & (seg[..., 1] == 5)  # 5: mjOBJ_GEOM
    # Away from silhouettes (where the id and the depth may come from different sides) and in range.
    v, u = np.nonzero(ndimage.binary_erosion(floor, iterations=2) & (depth < 2.5))
    assert len(v) > 10_000
    z = _camera(twin, deploy).deproject(u, v, depth[v, u])[:, 2]
    assert np.abs(z).max() < 0.003 and np.abs(np.median(z)) < 0.002


def test_tracked_paint_is_within_5mm_of_the_truth_while_the_arm_sweeps(twin, deploy):
    task, physics = twin.task, twin.physics
    tracker = StickTracker(_camera(twin, deploy), TrackerConfig.from_dict(deploy))
    q0 = physics.bind(task.arms[0].joints).qpos.copy()
    action = task.hold_action().reshape(1, -1)
    errors, truth = [], []
    for k in range(12):
        action[0, :7] = task.normalise_arm(sweep_targets(q0, physics.data.time + task.control_timestep)[None])[0]
        twin.step(action.reshape(-1))
        if k % 3 == 2:
            estimate = tracker.update(*_frame(twin, deploy), physics.data.time)
            assert estimate.confident and estimate.age_s == 0 and estimate.n_pixels >= tracker.cfg.min_pixels
            truth.append(physics.data.geom_xpos[_paint(twin)].copy())
            errors.append(np.linalg.norm(estimate.position - truth[-1]))
    assert max(errors) < 0.005
    assert np.linalg.norm(truth[-1] - truth[0]) > 0.03  # the frames saw the stick in different places


def test_hidden_paint_is_held_for_hold_s_then_lost(twin, deploy):
    physics = twin.physics
    cfg = TrackerConfig.from_dict(deploy)
    tracker = StickTracker(_camera(twin, deploy), cfg)
    rgb, depth = _frame(twin, deploy)
    good = tracker.update(rgb, depth, 10.0)
    assert good.confident
    paint = _paint(twin)
    alpha = physics.model.geom_rgba[paint, 3]
    physics.model.geom_rgba[paint, 3] = 0.0
    try:
        hidden_rgb, hidden_depth = _frame(twin, deploy)
    finally:
        physics.model.geom_rgba[paint, 3] = alpha
    dt = 1 / deploy["fps"]
    n_held = round(cfg.hold_s / dt)
    for k in range(1, n_held + 1):
        held = tracker.update(hidden_rgb, hidden_depth, 10.0 + k * dt)
        assert not held.confident and not held.lost and held.n_pixels == 0
        assert np.array_equal(held.position, good.position) and held.age_s == pytest.approx(k * dt)
    lost = tracker.update(hidden_rgb, hidden_depth, 10.0 + (n_held + 1) * dt)
    assert lost.lost and not lost.confident
    # Seen again, it is tracked again at once.
    assert tracker.update(rgb, depth, 10.0 + (n_held + 2) * dt).confident


def test_a_blob_under_min_pixels_is_not_trusted(twin, deploy):
    rgb, depth = _frame(twin, deploy)
    cfg = TrackerConfig.from_dict(deploy)
    n = StickTracker(_camera(twin, deploy), cfg).update(rgb, depth, 0.0).n_pixels
    strict = StickTracker(_camera(twin, deploy), dataclasses.replace(cfg, min_pixels=n + 1))
    estimate = strict.update(rgb, depth, 0.0)
    assert not estimate.confident and estimate.lost and estimate.n_pixels == n


def test_a_frame_without_valid_depth_is_not_trusted(twin, deploy):
    # A RealSense reports 0 where it has no depth.
    rgb, depth = _frame(twin, deploy)
    estimate = StickTracker(_camera(twin, deploy), TrackerConfig.from_dict(deploy)).update(rgb, 0 * depth, 0.0)
    assert not estimate.confident and estimate.n_pixels > 0


@pytest.mark.parametrize("change, words", [
    ({"hsv_low": (95.0, 0.9, 0.15), "hsv_high": (155.0, 0.5, 1.0)}, "saturation"),
    ({"hsv_low": (95.0, 0.45, 0.15), "hsv_high": (400.0, 1.0, 1.0)}, "hue"),
    ({"hsv_low": (95.0, 0.45), "hsv_high": (155.0, 1.0, 1.0)}, "three values"),
    ({"min_pixels": 0}, "min_pixels"),
    ({"hold_s": -0.1}, "hold_s"),
])
def test_bad_thresholds_raise_one_clear_line(deploy, change, words):
    cfg = TrackerConfig.from_dict(deploy)
    with pytest.raises(TrackerConfigError, match=words) as info:
        dataclasses.replace(cfg, **change)
    assert isinstance(info.value, DexDrummerError) and "\n" not in str(info.value)


def test_bad_thresholds_from_the_command_line_are_caught(deploy):
    with pytest.raises(TrackerConfigError, match="value"):
        TrackerConfig.from_dict(load_deploy_config(["deploy.hsv.low=[95,0.45,1.5]"]))


def test_frames_that_do_not_fit_the_camera_and_unknown_cameras_are_errors(twin, deploy):
    rgb, depth = _frame(twin, deploy)
    tracker = StickTracker(_camera(twin, deploy), TrackerConfig.from_dict(deploy))
    with pytest.raises(FrameError, match="depth"):
        tracker.update(rgb, depth[:, :-1], 0.0)
    with pytest.raises(FrameError, match="uint8"):
        tracker.update(rgb.astype(np.float32), depth, 0.0)
    with pytest.raises(CameraError, match="front"):
        camera_model_from_mujoco(twin.physics, "realsense", 640, 480)
