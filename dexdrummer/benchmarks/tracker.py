"""How closely the stick tracker follows the painted end, and whether it keeps up with the camera.

The limits are the tracker's use: it stands in for the policy's stick observation on the real
robot, so its error against the simulator's own paint position should be small beside the
stick's motions (goal: mean <= 5 mm at about 1 m from the camera); and it must finish a frame
before the next arrives (``tracker_ms_per_frame`` over the 33.3 ms budget at 30 Hz).

The twin (``task=unimanual_two_drum`` with the tracker's camera added) sweeps three arm joints
sinusoidally round the starting pose through the env's actions; an ``after_substep`` hook renders
an aligned RGB-D frame whenever simulated time passes a 1/30 s boundary, and runs the tracker on it.
Overrides are hydra's: ``task.KEY=VALUE`` or ``deploy.KEY=VALUE`` (conf/deploy/tracker.yaml).
"""

from __future__ import annotations

import time

import numpy as np

DURATION_S = 3.0
# (arm joint, amplitude in rad, frequency in Hz, phase in rad): base yaw, elbow and wrist pitch, at
# unrelated rates, so the stick both moves across the image and changes its distance and angle.
SWEEP = ((0, 0.25, 0.5, 0.0), (3, 0.20, 0.7, 0.0), (5, 0.20, 0.6, 1.0))


def sweep_targets(q0: np.ndarray, t: float) -> np.ndarray:
    """Arm joint targets (7,) at time ``t``: ``q0`` plus the sweep."""
    q = np.array(q0, dtype=np.float64)
    for joint, amplitude, hz, phase in SWEEP:
        q[joint] += amplitude * np.sin(2 * np.pi * hz * t + phase) - amplitude * np.sin(phase)
    return q


def run(overrides: list[str]) -> dict:
    from omegaconf import OmegaConf

    from dexdrummer.config import compose
    from dexdrummer.deploy.camera import camera_model_from_mujoco, make_twin_env
    from dexdrummer.deploy.tracker import StickTracker, TrackerConfig
    from dexdrummer.envs.torchrl_env import task_config_from

    cfg = compose(["task=unimanual_two_drum", "+deploy=tracker", *overrides])
    deploy = OmegaConf.to_container(cfg.deploy, resolve=True)
    width, height, fps, camera_name = deploy["width"], deploy["height"], deploy["fps"], deploy["camera"]["name"]
    env = make_twin_env(task_config_from(cfg), deploy["camera"], seed=0)
    env.reset()
    physics, task = env.physics, env.task
    tracker = StickTracker(camera_model_from_mujoco(physics, camera_name, width, height),
                           TrackerConfig.from_dict(deploy))
    paint = physics.model.name2id(f"{task.sticks[0].mjcf_model.model}/paint", "geom")
    half_step = physics.model.opt.timestep / 2
    rows, tracker_s = [], []  # (time, estimate, truth) per frame

    def frame(physics, random_state=None):
        if physics.data.time < len(rows) / fps - half_step:
            return
        rgb = physics.render(height, width, camera_id=camera_name)
        depth = physics.render(height, width, camera_id=camera_name, depth=True)
        t0 = time.perf_counter()
        estimate = tracker.update(rgb, depth, physics.data.time)
        tracker_s.append(time.perf_counter() - t0)
        # The render and this truth both read the same forward kinematics (geom_xpos).
        rows.append((physics.data.time, estimate, physics.data.geom_xpos[paint].copy()))

    frame(physics)
    env.add_extra_hook("after_substep", frame)
    q0 = physics.bind(task.arms[0].joints).qpos.copy()
    action = task.hold_action().reshape(task.n_hands, -1)
    dt = task.control_timestep
    while physics.data.time < DURATION_S - half_step:
        action[0, :7] = task.normalise_arm(sweep_targets(q0, physics.data.time + dt)[None])[0]
        if env.step(action.reshape(-1)).last():  # the stick dropped: the sweep ends here
            break

    truth = np.array([r[2] for r in rows])
    confident = np.array([r[1].confident for r in rows])
    errors = np.array([np.linalg.norm(r[1].position - r[2]) for r in rows if r[1].confident]) * 1000
    ms = 1000 * float(np.mean(tracker_s))
    return {
        "mean_error_mm": float(errors.mean()) if len(errors) else float("nan"),
        "p95_error_mm": float(np.percentile(errors, 95)) if len(errors) else float("nan"),
        "max_error_mm": float(errors.max()) if len(errors) else float("nan"),
        "n_frames": len(rows), "fps": fps, "duration_s": float(rows[-1][0]),
        "confident_fraction": float(confident.mean()),
        "lost_frames": int(sum(r[1].lost for r in rows)),
        "camera_distance_m": float(np.linalg.norm(truth - physics.data.cam_xpos[physics.model.name2id(
            camera_name, "camera")], axis=1).mean()),
        "mean_pixels": float(np.mean([r[1].n_pixels for r in rows])),
        "tracker_ms_per_frame": ms, "tracker_p95_ms": 1000 * float(np.percentile(tracker_s, 95)),
        "frame_budget_ms": 1000 / fps, "tracker_over_budget": ms * fps / 1000,
        "stick_drift_m": float(task.fulcrum_drift(physics)[0]),
    }


def describe(r: dict) -> str:
    return (f"tracker: mean error {r['mean_error_mm']:.2f} mm (p95 {r['p95_error_mm']:.2f}, max "
            f"{r['max_error_mm']:.2f}) over {r['n_frames']} frames at {r['fps']} Hz, the paint "
            f"{r['camera_distance_m']:.2f} m from the camera (goal: mean <= 5 mm at about 1 m); confident in "
            f"{r['confident_fraction']:.3f} of frames, lost in {r['lost_frames']}; "
            f"{r['tracker_ms_per_frame']:.2f} ms per frame (p95 {r['tracker_p95_ms']:.2f}) = "
            f"{r['tracker_over_budget']:.3f} of the {r['frame_budget_ms']:.1f} ms frame budget")
