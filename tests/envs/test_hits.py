"""Hit detection: one hit per strike, at the right time, on the right piece, at a plausible speed."""

from dataclasses import replace

import mujoco
import numpy as np
import pytest

from dexdrummer.envs.hits import speed_to_velocity
from dexdrummer.envs.models.drumstick import BEAD_RADIUS, TIP_X
from dexdrummer.description.panda import SERVO_LAG_S
from dexdrummer.envs.scripted import plan_stroke, stroke_targets

PIECES = ("snare", "tom_high", "tom_mid", "tom_floor", "hihat", "crash", "ride")


def _hand_for(task, piece):
    return 1 if task.layout.pieces[piece].position[1] > 0 else 0


@pytest.mark.parametrize("piece", PIECES)
def test_a_dropped_stick_hits_once_at_the_analytic_time_and_speed(bimanual_env, piece):
    env = bimanual_env
    env.reset()
    task, physics = env.task, env.physics
    m, d = physics.model.ptr, physics.data.ptr
    spec = task.layout.pieces[piece]
    n = np.asarray(spec.normal)
    gap, v0 = 0.03, 2.0
    # The stick points down along the surface normal, bead 3 cm above the strike point, falling at 2 m/s.
    tip = np.asarray(spec.strike_point) + n * (BEAD_RADIUS + gap)
    axis = -n
    fulcrum = tip - axis * TIP_X
    quat = np.zeros(4)
    ref = np.array([0.0, 0.0, 1.0]) if abs(axis[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    z = ref - (ref @ axis) * axis
    z /= np.linalg.norm(z)
    mujoco.mju_mat2Quat(quat, np.stack([axis, np.cross(z, axis), z], axis=1).reshape(-1))
    h = _hand_for(task, piece)
    adr = task._stick_qadr[h]
    d.qpos[adr:adr + 3] = fulcrum
    d.qpos[adr + 3:adr + 7] = quat
    dof = m.jnt_dofadr[m.body_jntadr[m.body_parentid[task._stick_body[h]]]]
    d.qvel[dof:dof + 6] = np.r_[-v0 * n, 0.0, 0.0, 0.0]
    mujoco.mj_forward(m, d)
    t0 = d.time
    for _ in range(2):  # 0.1 s
        task.control_step(physics, task.hold_action(), env.random_state)
    hits = [x for x in task.played if x.hand == h]
    assert len(hits) == 1 and hits[0].piece == piece
    g = 9.81 * n[2]
    t_contact = (-v0 + np.sqrt(v0 ** 2 + 2 * g * gap)) / g
    assert hits[0].time_s - t0 == pytest.approx(t_contact, abs=0.002)
    assert hits[0].speed == pytest.approx(v0 + g * t_contact, rel=0.05)
    assert hits[0].velocity == speed_to_velocity(hits[0].speed)


@pytest.mark.parametrize("piece", PIECES)
def test_scripted_strokes_give_one_hit_per_strike(bimanual_env, piece):
    env = bimanual_env
    env.reset()
    task, physics = env.task, env.physics
    h = _hand_for(task, piece)
    # 2 cm through the surface: at 3 cm the stick, which rolls freely in the five-finger grip, comes back
    # down 35-50 ms after the snare's and the floor tom's strikes for a second touch (0.25 m/s).
    stroke = plan_stroke(task, physics, h, piece, lift=0.12, press=0.02)
    hold = task.hold_action().reshape(task.n_hands, -1)
    start = task.settled.qpos[task._arm_joint_qadr[h]]
    task.set_stick_kit_contact(physics, False)  # the ramp to the top may pass through a cymbal
    for k in range(52):  # to t = 2.6 s
        t = (k + 1) * 0.05
        if t < 1.0:
            q = start + (stroke.q_top - start) * t
        else:  # strikes fall at t = 1.25, 1.75, 2.25 s
            q = stroke_targets(stroke, np.array([t - 1.0 + 0.25]), 2.0, 0.8 * SERVO_LAG_S)[0]
        if t >= 1.0:
            task.set_stick_kit_contact(physics, True)
        action = hold.copy()
        action[h, :7] = task.normalise_arm(np.stack([q, q]))[h]
        env.step(action.reshape(-1))
    hits = task.played
    assert [x.piece for x in hits] == [piece] * 3, [(x.time_s, x.piece, x.hand, x.speed) for x in hits]
    assert {x.hand for x in hits} == {h}
    assert np.allclose([x.time_s for x in hits], [1.25, 1.75, 2.25], atol=0.05)
    assert all(0.3 <= x.speed <= 6.0 for x in hits), [x.speed for x in hits]  # a strike, not a touch


def test_a_stick_resting_on_a_head_is_one_hit(bimanual_env):
    env = bimanual_env
    env.reset()
    task, physics = env.task, env.physics
    stroke = plan_stroke(task, physics, 1, "snare", lift=0.12, press=0.03)
    hold = task.hold_action().reshape(task.n_hands, -1)
    start = task.settled.qpos[task._arm_joint_qadr[1]]
    for k in range(60):  # slowly down onto the head, then lean on it for two seconds
        t = (k + 1) * 0.05
        q = start + (stroke.q_bottom - start) * min(t, 1.0)
        action = hold.copy()
        action[1, :7] = task.normalise_arm(np.stack([q, q]))[1]
        env.step(action.reshape(-1))
    assert task.sticks_touching()[1, 0], "the left stick should still lean on the snare"
    assert len([x for x in task.played if x.piece == "snare"]) == 1


def _strike(env, hand, piece, strikes):
    """Scripted strokes on ``piece`` (strikes at 1.25, 1.75, ... s), then a second of holding."""
    task, physics = env.task, env.physics
    stroke = plan_stroke(task, physics, hand, piece, lift=0.12, press=0.02)
    hold = task.hold_action().reshape(task.n_hands, -1)
    start = task.settled.qpos[task._arm_joint_qadr[hand]]
    task.set_stick_kit_contact(physics, False)
    for k in range(int(round((1.0 + 0.5 * strikes) / 0.05))):
        t = (k + 1) * 0.05
        q = start + (stroke.q_top - start) * t if t < 1.0 else stroke_targets(
            stroke, np.array([t - 1.0 + 0.25]), 2.0, 0.8 * SERVO_LAG_S)[0]
        if t >= 1.0:
            task.set_stick_kit_contact(physics, True)
        action = hold.copy()
        action[hand, :7] = task.normalise_arm(np.stack([q, q]))[hand]
        env.step(action.reshape(-1))


def test_played_hits_are_a_score(bimanual_env):
    from dexdrummer.music.metrics import match_hits
    from dexdrummer.music.score import Score

    env = bimanual_env
    env.reset()
    task = env.task
    assert len(task.played_score()) == 0  # a reset forgets the last episode's hits
    _strike(env, 1, "snare", 2)
    score = task.played_score()
    assert isinstance(score, Score) and score.end_s == pytest.approx(task.episode_s)
    # The score is the detector's hits, in order, each with its piece, time and speed's velocity.
    assert [(h.time_s, h.piece, h.velocity) for h in score] == \
        [(x.time_s, x.piece, x.velocity) for x in task.played]
    assert [h.piece for h in score] == ["snare", "snare"]
    assert np.allclose(score.times, [1.25, 1.75], atol=0.05)
    # Scored against strikes at the stroke bottoms, both match.
    target = Score(tuple(replace(h, time_s=t) for h, t in zip(score, (1.25, 1.75))), "target", 120.0, score.end_s)
    assert match_hits(target, score).f1 == 1.0
    env.reset()
    assert len(task.played_score()) == 0
