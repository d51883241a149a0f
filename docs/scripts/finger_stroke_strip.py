"""Renders docs/finger_stroke_strip.png: one 2 Hz finger stroke of the default grip, the arm still.

    MUJOCO_GL=egl .venv/bin/python docs/scripts/finger_stroke_strip.py [OVERRIDES] [out=FILE]

(config overrides choose another grip, ``task.grasp=PATH``, and its stroke, ``planner.fingers.*``;
``out=`` another file).

Frames every 0.1 s from 1.0 s into the strokes (the first cycles set the stroke in), seen from the
side of the stick's swing; the snare lights at the hit.
"""

import sys
from dataclasses import replace
from pathlib import Path

import imageio.v3 as iio
import mujoco
import numpy as np

from dexdrummer.config import compose
from dexdrummer.envs.grasp_check import RAMP_S, check_finger_strokes
from dexdrummer.envs.torchrl_env import task_config_from
from dexdrummer.planning.actions import finger_params

OUT = Path(__file__).resolve().parents[1] / "finger_stroke_strip.png"


def main(args: list[str]) -> None:
    out = Path(next((a.split("=", 1)[1] for a in args if a.startswith("out=")), OUT))
    root = compose(["task=unimanual_exercise", *(a for a in args if not a.startswith("out="))])
    cfg = replace(task_config_from(root), grasp_mode="reactive")
    first = int(round(RAMP_S / cfg.control_timestep)) + 20
    wanted = range(first, first + 11, 2)
    frames, renderer = [], []

    def record(rate, k, env):
        if k not in wanted:
            return
        physics, task = env.physics, env.task
        if not renderer:
            renderer.append(mujoco.Renderer(physics.model.ptr, 360, 480))
        tip = physics.data.site_xpos[task._tip_site[0]]
        fulcrum = physics.data.site_xpos[task._fulcrum_site[0]]
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.lookat[:] = 0.5 * (tip + fulcrum) - [0.0, 0.0, 0.03]
        cam.distance, cam.azimuth, cam.elevation = 0.6, 90.0, -10.0
        renderer[0].update_scene(physics.data.ptr, cam)
        frames.append(renderer[0].render().copy())

    check_finger_strokes(cfg, rates_hz=(2.0,), duration_s=3.0, record=record, stroke=finger_params(root))
    iio.imwrite(out, np.concatenate(frames, axis=1))
    print(f"wrote {out} ({len(frames)} frames)")


if __name__ == "__main__":
    main(sys.argv[1:])
