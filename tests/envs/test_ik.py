"""The stage's inverse kinematics gives the same posture when its inputs move in the last bits.

Before the fix a 1e-15 m move of the settled grasp's tip site (an einsum that rounded differently)
turned the crash stroke's top pose by 1.07 rad: one restart wandered without settling and won
with wherever its last step landed.
"""

import mujoco
import numpy as np
import pytest

import dexdrummer.envs.scripted as scripted
import dexdrummer.envs.grasp_state as grasp_state
from dexdrummer.envs import ik


def _perturbed(monkeypatch, module, d_target, d_joints):
    """Wraps ``module.solve_site_ik`` to move its target and starting joints; records the answers."""
    answers = []

    def solve(model, data, joint_ids, site_id, target_pos, *args, **kwargs):
        data.qpos[model.jnt_qposadr[np.asarray(joint_ids)]] += d_joints
        q, err = ik.solve_site_ik(model, data, joint_ids, site_id, np.asarray(target_pos) + d_target, *args,
                                  **kwargs)
        answers.append(q.copy())
        return q, err

    monkeypatch.setattr(module, "solve_site_ik", solve)
    return answers


PERTURBATIONS = [(1e-12, 0.0), (-1e-12, 0.0), (np.array([1e-12, -1e-12, 1e-12]), 0.0), (0.0, 1e-12),
                 (0.0, -1e-12)]


@pytest.mark.parametrize("piece", ["crash", "snare"])
def test_stroke_poses_do_not_flip_under_rounding(bimanual_env, monkeypatch, piece):
    env = bimanual_env
    env.reset()
    task, physics = env.task, env.physics
    hand = 1 if task.layout.pieces[piece].position[1] > 0 else 0
    base = scripted.plan_stroke(task, physics, hand, piece, lift=0.12, press=0.03)
    for d_target, d_joints in PERTURBATIONS:
        with monkeypatch.context() as mp:
            _perturbed(mp, scripted, d_target, d_joints)
            s = scripted.plan_stroke(task, physics, hand, piece, lift=0.12, press=0.03)
        assert np.abs(s.q_top - base.q_top).max() < 1e-6, (d_target, d_joints, s.q_top - base.q_top)
        assert np.abs(s.q_bottom - base.q_bottom).max() < 1e-6


def test_the_start_pose_does_not_flip_under_rounding(bimanual_env, monkeypatch):
    env = bimanual_env
    task, physics = env.task, env.physics
    base = task._start_pose(physics)
    for d_target, d_joints in PERTURBATIONS[:2] + PERTURBATIONS[3:4]:
        with monkeypatch.context() as mp:
            _perturbed(mp, grasp_state, d_target, d_joints)
            q = task._start_pose(physics)
        assert np.abs(q - base).max() < 1e-6, (d_target, d_joints, q - base)
    env.reset()  # _start_pose moved the live arms


def _candidate(q, cost, settled=True):
    return ik._Candidate(np.asarray(q, float), pos_err=cost, ang_err=0.0, cost=cost, settled=settled)


def test_a_restart_that_never_settled_does_not_win():
    q0 = np.zeros(2)
    wanderer = _candidate([3.0, 3.0], 0.010, settled=False)
    settled = _candidate([0.1, 0.0], 0.012)
    assert ik._choose([settled, wanderer], q0) is settled
    # Only if nothing settled does the best unsettled answer stand.
    assert ik._choose([wanderer, _candidate([1.0, 1.0], 0.02, settled=False)], q0) is wanderer


def test_costs_within_the_tie_go_to_the_posture_nearest_the_start():
    q0 = np.zeros(2)
    far = _candidate([2.0, 0.0], 0.0100)
    near = _candidate([0.5, 0.0], 0.0100 + ik.TIE_COST / 2)
    assert ik._choose([far, near], q0) is near
    assert ik._choose([near, far], q0) is near
    clearly_better = _candidate([2.0, 0.0], 0.0100 - 2 * ik.TIE_COST)
    assert ik._choose([near, clearly_better], q0) is clearly_better


def test_solve_site_ik_reaches_a_reachable_point_and_leaves_it_in_data(bimanual_env):
    env = bimanual_env
    env.reset()
    task, physics = env.task, env.physics
    m = physics.model.ptr
    d = mujoco.MjData(m)
    d.qpos[:] = task.settled.qpos
    mujoco.mj_kinematics(m, d)
    site = int(task.grasp_tip_site[0])
    joint_ids = physics.bind(task.arms[0].joints).element_id
    target = d.site_xpos[site] + np.array([0.03, -0.02, 0.05])
    q, err = ik.solve_site_ik(m, d, joint_ids, site, target)
    assert err < 1e-4
    assert np.allclose(d.qpos[m.jnt_qposadr[joint_ids]], q)
    assert np.linalg.norm(d.site_xpos[site] - target) == pytest.approx(err, abs=1e-12)
