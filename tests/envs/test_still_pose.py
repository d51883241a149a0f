"""The finger strokes' still pose: the stick meets its piece's head at the planner's angle."""

import mujoco
import numpy as np
import pytest

from dexdrummer.envs.scripted import plan_stroke
from dexdrummer.envs.task import pitch_meeting_head


def _head_pitch(axis, normal) -> float:
    return float(np.degrees(np.arcsin(-np.asarray(axis) @ np.asarray(normal))))


def test_the_pitch_that_meets_a_head_at_an_angle():
    rng = np.random.default_rng(0)
    for _ in range(200):
        yaw, tilt, tilt_dir = rng.uniform(-1.2, 1.2), rng.uniform(0.0, 0.35), rng.uniform(-np.pi, np.pi)
        forward = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        normal = np.array([np.sin(tilt) * np.cos(tilt_dir), np.sin(tilt) * np.sin(tilt_dir), np.cos(tilt)])
        want = rng.uniform(10.0, 45.0)
        pitch = np.radians(pitch_meeting_head(forward, normal, want))
        axis = np.cos(pitch) * forward - np.sin(pitch) * np.array([0.0, 0.0, 1.0])
        assert _head_pitch(axis, normal) == pytest.approx(want, abs=1e-9)
    # A level head: the pitch is the angle to it.
    assert pitch_meeting_head([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], 30.0) == pytest.approx(30.0)
    # A head tilted 15 degrees toward the player (as the full kit's toms) takes a stick 15 flatter.
    toward = np.array([-np.sin(np.radians(15.0)), 0.0, np.cos(np.radians(15.0))])
    assert pitch_meeting_head([1.0, 0.0, 0.0], toward, 30.0) == pytest.approx(15.0)


def test_the_still_stick_meets_a_tilted_tom_as_it_meets_the_snare(bimanual_env):
    """The right hand over the full kit's mid tom (tilted toward the player) and the left over the
    snare (almost level), both asked for 30 degrees to the head: pitched 25 degrees below the
    horizontal, as the arm strokes' poses are, the stick met the tom 9 degrees steeper than the
    snare, and the tom's finger strokes swung the tip less for it (bimanual_song's 2 Hz check)."""
    env = bimanual_env
    env.reset()
    task, physics = env.task, env.physics
    m = physics.model.ptr
    d = mujoco.MjData(m)

    def meets(hand, piece, **pitch):
        stroke = plan_stroke(task, physics, hand, piece, lift=0.023, press=0.0, **pitch)
        d.qpos[:] = task.settled.qpos
        d.qpos[task.arm_joint_qadr[hand]] = stroke.q_top
        mujoco.mj_kinematics(m, d)
        axis = d.site_xpos[task.grasp_tip_site[hand]] - d.site_xpos[task.grasp_fulcrum_site[hand]]
        return _head_pitch(axis / np.linalg.norm(axis), task.layout.pieces[piece].normal)

    # The inverse kinematics weighs the stick's axis against the palm's facing, which leaves the
    # stick a degree or two flatter (measured 28.8 on the tom, 28.0 on the snare).
    tom, snare = meets(0, "tom_mid", head_pitch_deg=30.0), meets(1, "snare", head_pitch_deg=30.0)
    assert tom == pytest.approx(30.0, abs=2.5) and snare == pytest.approx(30.0, abs=2.5)
    assert abs(tom - snare) < 1.5
    assert meets(0, "tom_mid") > tom + 7.0  # pitched 25 degrees below the horizontal: measured 37.4
