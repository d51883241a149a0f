"""The procedural models match the fact sheet (shared/reference/robot_specs.md)."""

import numpy as np
import pytest
from dm_control import mjcf

from dexdrummer.envs.models import dg5f, drumstick, panda
from dexdrummer.envs.models.drum_kit import DrumKit
from dexdrummer.kit import load_kit_layout


def test_panda_ready_pose_puts_the_flange_where_franka_does():
    arm = panda.Panda()
    physics = mjcf.Physics.from_mjcf_model(arm.mjcf_model)
    physics.bind(arm.joints).qpos = [0, -np.pi / 4, 0, -3 * np.pi / 4, 0, np.pi / 2, np.pi / 4]
    physics.forward()
    # libfranka's "ready" pose: the flange 0.307 m ahead and 0.590 m above the base.
    assert np.allclose(physics.bind(arm.flange).xpos, [0.307, 0.0, 0.590], atol=2e-3)


def test_panda_limits_gains_and_masses():
    arm = panda.Panda()
    physics = mjcf.Physics.from_mjcf_model(arm.mjcf_model)
    assert np.allclose(physics.bind(arm.joints).range, np.stack([panda.Q_MIN, panda.Q_MAX], axis=1))
    assert np.allclose(physics.bind(arm.actuators).forcerange[:, 1], [87, 87, 87, 87, 12, 12, 12])
    assert np.allclose(physics.bind(arm.actuators).gainprm[:, 0], [4500, 4500, 3500, 3500, 2000, 2000, 2000])
    link_mass = physics.model.body_mass[2:9]  # world, link0, then link1..link7
    assert np.allclose(link_mass, [4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522])


@pytest.mark.parametrize("side", ["right", "left"])
def test_dg5f_has_twenty_joints_in_the_vendor_layout(side):
    hand = dg5f.DG5F(side)
    physics = mjcf.Physics.from_mjcf_model(hand.mjcf_model)
    assert physics.model.nv == 20 and physics.model.nu == 20
    names = [j.name for j in hand.joints]
    assert names == [f"rj_dg_{n}" for n in dg5f.JOINT_NAMES]
    ranges = physics.bind(hand.joints).range
    assert np.allclose(ranges[1], [-2.705, 0.0]) and np.allclose(ranges[4], [-0.541, 0.349])
    physics.forward()
    sign = 1 if side == "right" else -1
    # Zero-pose tip frames of the fact sheet: middle (10.5, 2.5, 273.5) mm, thumb (25.8, 125.1, 86.6) mm.
    assert np.allclose(physics.bind(hand.tip_site(3)).xpos, [0.0105, sign * 0.0025, 0.2735], atol=1e-3)
    assert np.allclose(physics.bind(hand.tip_site(1)).xpos, [0.0258, sign * 0.1251, 0.0866], atol=1e-3)
    assert 1.6 < physics.model.body_mass.sum() < 1.9  # the URDF's 1.7735 kg


def test_left_hand_mirrors_the_right():
    right, left = dg5f.DG5F("right"), dg5f.DG5F("left")
    pr, pl = (mjcf.Physics.from_mjcf_model(h.mjcf_model) for h in (right, left))
    q = np.random.default_rng(0).uniform(pr.bind(right.joints).range[:, 0], pr.bind(right.joints).range[:, 1])
    pr.bind(right.joints).qpos = q
    pl.bind(left.joints).qpos = q
    pr.forward()
    pl.forward()
    for f in range(1, 6):
        assert np.allclose(pl.bind(left.tip_site(f)).xpos, pr.bind(right.tip_site(f)).xpos * [1, -1, 1], atol=1e-9)


def test_drumstick_is_a_5a_stick():
    stick = drumstick.Drumstick()
    physics = mjcf.Physics.from_mjcf_model(stick.mjcf_model)
    physics.forward()
    assert physics.model.body_mass.sum() == pytest.approx(0.050)
    length = np.linalg.norm(physics.bind(stick.tip).xpos - physics.bind(stick.tail).xpos) + drumstick.BEAD_RADIUS
    assert length == pytest.approx(0.41, abs=1e-3)
    assert drumstick.FULCRUM_FROM_BUTT / drumstick.LENGTH == pytest.approx(0.32)


@pytest.mark.parametrize("kit", ["full", "single_drum", "pad_cymbal"])
def test_kit_variants_build_with_thick_collision_surfaces(kit):
    layout = load_kit_layout(kit)
    model = DrumKit(layout)
    physics = mjcf.Physics.from_mjcf_model(model.mjcf_model)
    for piece, geom in model.surfaces.items():
        half_height = physics.bind(geom).size[1]
        assert 2 * half_height >= 0.04, f"{piece}: a thin surface lets a fast stick tunnel through"
    cymbals = [p for p in layout.piece_names if layout.pieces[p].kind == "cymbal"]
    assert physics.model.njnt == 2 * len(cymbals)  # two felted tilt hinges per cymbal
    expected = {"full": 7, "single_drum": 1, "pad_cymbal": 2}[kit]
    assert len(model.surfaces) == expected
