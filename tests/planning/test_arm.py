"""The arm optimiser carries the stick along its plan, within the Panda's limits."""

import numpy as np
import pytest

from dexdrummer.description.drumstick import BUTT_X, TIP_X
from dexdrummer.description.panda import DQ_MAX, Q_MAX, Q_MIN
from dexdrummer.envs.nominal import arm_frames
from dexdrummer.envs.torchrl_env import load_task_config, make_env
from dexdrummer.planning.arm import ArmCosts, PlannerError, plan_arm
from dexdrummer.planning.kinematics import flange_pose_function


@pytest.fixture(scope="module")
def setup():
    env = make_env(load_task_config(["task.segment_duration_s=2.0"], name="unimanual_exercise"), seed=0,
                   transforms=False)
    env.reset()
    base, grasp, q0 = arm_frames(env.task, env.physics, 0)
    return env.task.plan, base, grasp, q0


def test_the_plan_is_tracked_within_the_limits(setup):
    plan, base, grasp, q0 = setup
    Q = plan_arm(plan, 0, base, grasp, np.array([TIP_X, 0, 0]), np.array([BUTT_X, 0, 0]), q0)
    fk = flange_pose_function(base)
    tip = np.array([(np.asarray(fk(q)) @ grasp @ np.r_[TIP_X, 0, 0, 1])[:3] for q in Q])
    err = np.linalg.norm(tip - plan.tip[0], axis=1)
    assert err.mean() < 0.002 and err.max() < 0.01
    assert np.all(Q >= Q_MIN - 1e-6) and np.all(Q <= Q_MAX + 1e-6)
    assert np.all(np.abs(np.diff(Q, axis=0)) / plan.dt <= DQ_MAX + 1e-6)
    assert np.allclose(Q[0], q0)


def test_a_failed_solve_is_a_clear_error(setup):
    plan, base, grasp, q0 = setup
    with pytest.raises(PlannerError, match="optimiser failed"):
        plan_arm(plan, 0, base, grasp, np.array([TIP_X, 0, 0]), np.array([BUTT_X, 0, 0]), q0,
                 ArmCosts(max_iter=2))


def test_the_gauss_newton_solve_reaches_the_exact_hessian_optimum(setup):
    """The optimiser's Hessian is an approximation; its answer must be the problem's optimum,
    which an exact-Hessian IPOPT solve of the same problem (through casadi.Opti) finds."""
    import casadi as ca

    from dexdrummer.planning.kinematics import flange_pose_sx

    plan, base, grasp, q0 = setup
    costs = ArmCosts()
    Q = plan_arm(plan, 0, base, grasp, np.array([TIP_X, 0, 0]), np.array([BUTT_X, 0, 0]), q0, costs)
    T, dt = plan.n_steps, plan.dt
    q = ca.SX.sym("q", 7)
    stick = flange_pose_sx(q, base) @ ca.SX(grasp)
    points = ca.Function("p", [q], [ca.vertcat((stick @ ca.SX(np.r_[TIP_X, 0, 0, 1]))[:3],
                                                (stick @ ca.SX(np.r_[BUTT_X, 0, 0, 1]))[:3])]).map(T)
    opti = ca.Opti()
    Q_free = opti.variable(7, T - 1)
    Qs = ca.horzcat(ca.DM(q0), Q_free)
    dQ = (Qs[:, 1:] - Qs[:, :-1]) / dt
    ref = np.vstack([plan.tip[0].T, plan.tail[0].T])
    opti.minimize(costs.tracking * ca.sumsqr(points(Qs) - ref) + costs.velocity * ca.sumsqr(dQ)
                  + costs.acceleration * ca.sumsqr((dQ[:, 1:] - dQ[:, :-1]) / dt)
                  + costs.posture * ca.sumsqr(Q_free - q0[:, None]))
    ones = np.ones((1, T - 1))
    opti.subject_to(opti.bounded(Q_MIN[:, None] @ ones, Q_free, Q_MAX[:, None] @ ones))
    vmax = costs.velocity_margin * DQ_MAX[:, None] @ ones
    opti.subject_to(opti.bounded(-vmax, dQ, vmax))
    opti.set_initial(Q_free, Q[1:].T)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes"})
    exact = np.asarray(opti.solve().value(Q_free)).T
    assert np.abs(exact - Q[1:]).max() < 1e-4
