"""The arm's controller compensates the hand's weight, as a Franka does its configured load."""

from dataclasses import replace

import mujoco
import numpy as np

from dexdrummer.envs.composer_env import make_composer_env


def test_a_still_arm_spends_no_torque_holding_the_hand_up_while_the_fingers_carry_their_weight(unimanual_cfg):
    env = make_composer_env(replace(unimanual_cfg, terminate_on_drop=False), seed=0)
    env.reset()
    task, physics = env.task, env.physics
    for _ in range(10):
        env.step(task.hold_action())
    m, d = physics.model, physics.data
    dofs = task._arm_joint_dadr[0]
    # The applied torque on the arm is the fingers' weight, summed here link by link.
    fingers = [b for b in range(m.nbody) if m.body_parentid[b] != b and m.body_gravcomp[b] == 0
               and m.body_rootid[b] == m.body_rootid[task._palm_body[0]] and b > task._palm_body[0]]
    assert len(fingers) == 20 and np.isclose(m.body_mass[fingers].sum(), 0.81, atol=0.01)
    expected = np.zeros(7)
    jac = np.zeros((3, m.nv))
    for b in fingers:
        mujoco.mj_jacBodyCom(m.ptr, d.ptr, jac, None, b)
        expected += m.body_mass[b] * -m.opt.gravity[2] * jac[2, dofs]
    assert np.linalg.norm(expected) > 1.0  # about 4 N m of holding torque
    np.testing.assert_allclose(d.qfrc_applied[dofs], expected, atol=0.05)
    # So the arm's servos only hold the stick (its weight, through the grip): well under the 4 N m.
    assert np.linalg.norm(d.actuator_force[task._arm_act[0]]) < 1.0
    # The fingers still hold their own weight on their joints (no gravcomp on them).
    assert np.all(m.body_gravcomp[fingers] == 0)
