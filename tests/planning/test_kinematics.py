"""The CasADi Panda kinematics equal MuJoCo's model to 1e-6 m over random configurations."""

import numpy as np
from dm_control import mjcf

from dexdrummer.envs.models import panda
from dexdrummer.planning.kinematics import flange_pose_function


def test_flange_pose_matches_mujoco():
    arm = panda.Panda()
    physics = mjcf.Physics.from_mjcf_model(arm.mjcf_model)
    fk = flange_pose_function()
    rng = np.random.default_rng(0)
    for _ in range(50):
        q = rng.uniform(panda.Q_MIN, panda.Q_MAX)
        physics.bind(arm.joints).qpos = q
        physics.forward()
        T = np.asarray(fk(q))
        site = physics.bind(arm.flange)
        assert np.allclose(T[:3, 3], site.xpos, atol=1e-6)
        assert np.allclose(T[:3, :3], site.xmat.reshape(3, 3), atol=1e-6)
