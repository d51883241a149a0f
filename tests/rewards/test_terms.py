"""Every reward term against a hand computation on crafted tensordicts (one and two hands, batched)."""

import math

import pytest
import torch
from omegaconf import OmegaConf
from tensordict import TensorDict

from dexdrummer.config import compose
from dexdrummer.rewards import (ArmEnergyPenalty, DrumHitReward, FingertipContactReward, FulcrumReward,
                                TrajectoryReward, make_reward, tolerance)


def gaussian_tolerance(d, bound, margin):
    """dm_control's gaussian sigmoid, written out: 1 inside the bound, 0.1 at bound + margin."""
    if d <= bound:
        return 1.0
    scale = math.sqrt(-2 * math.log(0.1))
    return math.exp(-0.5 * ((d - bound) / margin * scale) ** 2)


def info_td(batch=(), n=1, **values):
    base = {"fingertip_contacts": torch.zeros(*batch, n, dtype=torch.int64),
            "thumb_tip_pos": torch.zeros(*batch, n, 3), "index_tip_pos": torch.zeros(*batch, n, 3),
            "fulcrum_pos": torch.zeros(*batch, n, 3), "arm_qfrc": torch.zeros(*batch, n, 7),
            "arm_qvel": torch.zeros(*batch, n, 7), "stick_grasped": torch.ones(*batch, n, dtype=torch.bool),
            "stick_tip_pos": torch.zeros(*batch, n, 3), "stick_tail_pos": torch.zeros(*batch, n, 3),
            "stick_tip_ref": torch.zeros(*batch, n, 3), "stick_tail_ref": torch.zeros(*batch, n, 3),
            "correct_hits": torch.zeros(*batch, 1, dtype=torch.int64)}
    base.update(values)
    return TensorDict({"info": base}, batch_size=list(batch))


def test_tolerance_is_dm_controls_gaussian():
    d = torch.tensor([0.0, 0.01, 0.02, 0.05, 0.2])
    got = tolerance(d, 0.01, 0.04)
    assert torch.allclose(got, torch.tensor([gaussian_tolerance(x, 0.01, 0.04) for x in d.tolist()]), atol=1e-6)
    assert got[3] == pytest.approx(0.1)


def test_fingertip_contact_one_and_two_hands():
    td = FingertipContactReward()(info_td(n=2, fingertip_contacts=torch.tensor([0, 3])))
    expected = (math.exp(-1 / 1e-6) + math.exp(-1 / 3.000001)) / 2
    assert td["reward_terms", "fingertip"].item() == pytest.approx(expected)
    assert td["reward"].item() == pytest.approx(expected)  # weight 1.0
    none = FingertipContactReward()(info_td(n=1))["reward_terms", "fingertip"]
    assert none.item() == 0.0  # no contacts, no reward


def test_fulcrum_inside_and_outside_the_bound():
    thumb = torch.tensor([[0.0, 0.0, 0.03], [0.0, 0.0, 0.06]])
    index = torch.tensor([[0.03, 0.0, 0.0], [0.0, 0.1, 0.0]])
    td = FulcrumReward(bound=0.04, margin=0.04)(info_td(n=2, thumb_tip_pos=thumb, index_tip_pos=index))
    expected = (1.0 + gaussian_tolerance(0.08, 0.04, 0.04)) / 2  # means: 0.03 (inside), 0.08
    assert td["reward_terms", "fulcrum"].item() == pytest.approx(expected, abs=1e-6)


def test_arm_energy_is_a_negative_norm_over_all_arm_joints():
    qfrc = torch.tensor([[3.0, 4.0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0, 12.0]])
    qvel = torch.tensor([[1.0, 0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0, 0.0]])
    td = ArmEnergyPenalty()(info_td(n=2, arm_qfrc=qfrc, arm_qvel=qvel))
    assert td["reward_terms", "arm_energy"].item() == pytest.approx(-(13.0 + 1.0))
    assert td["reward"].item() == pytest.approx(-0.03 * 14.0)


def test_trajectory_needs_the_stick_grasped():
    tip = torch.tensor([[0.0, 0.0, 0.02], [0.0, 0.0, 0.0]])
    td = TrajectoryReward(bound=0.01, margin=0.05)(info_td(
        n=2, stick_tip_pos=tip, stick_grasped=torch.tensor([True, False])))
    expected = (gaussian_tolerance(0.01, 0.01, 0.05) + 0.0) / 2  # hand 1 is on plan but not holding
    assert td["reward_terms", "trajectory"].item() == pytest.approx(expected)
    assert td["reward"].item() == pytest.approx(2.0 * expected)


def test_drum_hit_counts_correct_hits():
    td = DrumHitReward()(info_td(n=2, correct_hits=torch.tensor([2])))
    assert td["reward_terms", "drum_hit"].item() == 2.0


def test_terms_sum_on_a_batch_and_keep_their_shapes():
    batch = (4, 3)
    td = info_td(batch, n=2, fingertip_contacts=torch.full((4, 3, 2), 2),
                 correct_hits=torch.ones(4, 3, 1, dtype=torch.int64),
                 arm_qvel=torch.ones(4, 3, 2, 7))
    reward = make_reward(OmegaConf.to_container(compose([]).reward))
    out = reward(td)
    assert out["reward"].shape == (4, 3, 1)
    terms = out["reward_terms"]
    assert set(terms.keys()) == {"fingertip", "fulcrum", "arm_energy", "trajectory", "drum_hit"}
    weights = {"fingertip": 1.0, "fulcrum": 1.0, "arm_energy": 0.03, "trajectory": 2.0, "drum_hit": 1.0}
    total = sum(w * terms[k] for k, w in weights.items())
    assert torch.allclose(out["reward"], total)
    assert torch.allclose(terms["arm_energy"], torch.full((4, 3, 1), -math.sqrt(14)))


def test_arm_driven_variant_drops_the_arm_penalty():
    reward = make_reward(OmegaConf.to_container(compose(["reward=arm_driven"]).reward))
    names = [t.NAME for t in reward]
    assert "arm_energy" not in names and "trajectory" in names and len(names) == 4


def test_defaults_are_the_papers_weights():
    assert [t().weight for t in (FingertipContactReward, FulcrumReward, ArmEnergyPenalty, TrajectoryReward,
                                 DrumHitReward)] == [1.0, 1.0, 0.03, 2.0, 1.0]


def test_tolerance_is_dm_controls_to_the_bit():
    from dexdrummer.rewards.terms import dm_tolerance

    torch.manual_seed(0)
    d = torch.cat([torch.rand(5000) * 0.3, torch.tensor([0.0, 0.01, 0.04, 0.05, 0.0100001, 1e-9])])
    for bound, margin in ((0.01, 0.05), (0.04, 0.04), (0.01, 0.0)):
        assert torch.equal(tolerance(d, bound, margin), dm_tolerance(d, bound, margin)), (bound, margin)
    assert torch.equal(tolerance(d[:5004].reshape(2, -1, 3)[..., 0], 0.01, 0.05),
                       dm_tolerance(d[:5004].reshape(2, -1, 3)[..., 0], 0.01, 0.05))
