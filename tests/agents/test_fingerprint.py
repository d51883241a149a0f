"""Policy fingerprints: a policy knows the plan it corrects, eval says when today's differs.

A tiny policy (an untrained 16-cell actor on a 1 s segment of exercise_120) is written as training
would write it; eval and play policy= play it without a word when the plan is today's, warn in one
line when its fingerprint says otherwise or it has none, and refuse with --strict.
"""

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from dexdrummer.agents import fingerprint as fp
from dexdrummer.cli import main

REPO = Path(__file__).resolve().parents[2]
TINY = ["preset=smoke", "segment.duration_s=1.0", "agent.cells=[16]", "progress=false"]


def test_the_plan_hash_keeps_last_bit_differences_and_sees_real_ones():
    rng = np.random.default_rng(3)
    arm, hand = rng.uniform(-2, 2, (301, 2, 7)), rng.uniform(-1, 1, (301, 2, 20))
    base = fp.plan_fingerprint(arm, hand)
    # A host's last-bit difference (1e-12 rad) keeps the hash.
    noisy = fp.plan_fingerprint(arm + 1e-12 * rng.standard_normal(arm.shape), hand - 1e-12)
    assert noisy["sha256"] == base["sha256"] and fp.same_plan(base, noisy)
    # A value that sits on the rounding grid's boundary may flip the hash: the signature forgives it.
    edge = arm.copy()
    edge[5, 0, 0] = 0.5e-6 * 2001  # exactly between two multiples of 1e-6
    below, above = edge.copy(), edge.copy()
    below[5, 0, 0] -= 1e-12
    above[5, 0, 0] += 1e-12
    a, b = fp.plan_fingerprint(below, hand), fp.plan_fingerprint(above, hand)
    assert a["sha256"] != b["sha256"] and fp.same_plan(a, b)
    # A real change of the plan, even one joint of one step by 1 mrad, is another plan.
    moved = arm.copy()
    moved[100, 1, 3] += 1e-3
    assert not fp.same_plan(base, fp.plan_fingerprint(moved, hand))
    assert not fp.same_plan(base, fp.plan_fingerprint(arm[:-1], hand[:-1]))  # a shorter plan


def warnings(caplog) -> list[str]:
    """The fingerprint's warnings among the captured log lines."""
    return [r.getMessage() for r in caplog.records if r.name == fp.log.name]


@pytest.fixture(scope="module")
def tiny_policy(tmp_path_factory):
    """A policy file as training writes it (with its fingerprint), for a 1 s segment."""
    from omegaconf import OmegaConf

    from dexdrummer.agents.checkpoint import save_policy
    from dexdrummer.agents.setup import agent_config, make_eval_env, make_policy, planner_for, reward_config, task_configs
    from dexdrummer.config import compose

    cfg = compose(TINY)
    agent = agent_config(cfg)
    _, task, _ = task_configs(cfg)
    torch.manual_seed(0)
    env = make_eval_env(task, reward_config(cfg, agent), agent, planner_for(cfg, agent, task), 0)
    actor = make_policy(agent, task, env.observation_spec["observation"].shape[-1], env.action_spec.shape[-1])
    obs_dim = env.observation_spec["observation"].shape[-1]
    # The normaliser as if it had seen observations of mean 0 and variance 1 (a fresh one normalises to NaN).
    vecnorm = {"initialized": torch.tensor(True),
               "_extra_state": {"loc": {"observation": torch.zeros(obs_dim)}, "var": {"observation": torch.ones(obs_dim)},
                                "count": {"observation": torch.tensor(100)}}}
    state = {"frames": 0, "actor": actor.state_dict(), "vecnorm": vecnorm,
             "config": OmegaConf.to_container(cfg, resolve=True), "fingerprint": fp.fingerprint(cfg, env)}
    env.close()
    folder = tmp_path_factory.mktemp("policy")
    path = save_policy(state, folder / "tiny.pt")
    # The same policy trained on another plan (the fingerprint of other arm costs), and one from before fingerprints.
    other = {**state, "fingerprint": json.loads(json.dumps(state["fingerprint"]))}
    other["fingerprint"]["plan"]["sha256"] = "0" * 64
    other["fingerprint"]["plan"]["signature"] = [s + 1e-3 for s in other["fingerprint"]["plan"]["signature"]]
    other["fingerprint"]["planner"]["sha256"] = "1" * 64
    bare = {k: v for k, v in state.items() if k != "fingerprint"}
    return path, save_policy(other, folder / "other.pt"), save_policy(bare, folder / "bare.pt")


def test_a_policy_file_carries_its_fingerprint(tiny_policy):
    state = torch.load(tiny_policy[0], weights_only=False)
    f = state["fingerprint"]
    from dexdrummer.config import compose

    assert f["task"]["name"] == compose(TINY).task.name and len(f["task"]["sha256"]) == 64
    assert f["song"]["name"] == "exercise_120" and f["song"]["n_hits"] == 2
    assert len(f["plan"]["sha256"]) == 64 and f["plan"]["shapes"][0][1:] == [1, 7]
    assert f["planner"]["config"]["stroke"] == "arm" and f["code"]["version"]


@pytest.mark.slow
def test_eval_plays_todays_plan_silently_warns_on_another_and_strict_refuses(tiny_policy, tmp_path, caplog):
    import dexdrummer

    same, other, bare = tiny_policy
    with caplog.at_level("WARNING", logger="dexdrummer.agents.fingerprint"):
        m = dexdrummer.evaluate([f"checkpoint={same}", "video=false", f"out={tmp_path / 'same'}"])
    assert m["fingerprint_differs"] == [] and not warnings(caplog)
    with caplog.at_level("WARNING", logger="dexdrummer.agents.fingerprint"):
        m = dexdrummer.play([f"policy={other}", "video=false", f"out={tmp_path / 'other'}"])
    assert m["fingerprint_differs"] == ["plan", "planner"] and len(warnings(caplog)) == 1
    line = warnings(caplog)[0]
    assert "was trained on another plan: planner config / plan differ" in line and "--strict to refuse" in line
    assert "\n" not in line
    # --strict refuses before anything is played or written.
    assert main(["eval", "--strict", f"checkpoint={other}", "video=false", f"out={tmp_path / 'strict'}"]) == 2
    assert main(["play", "--strict", f"policy={other}", "video=false", f"out={tmp_path / 'strict2'}"]) == 2
    assert not (tmp_path / "strict").exists() and not (tmp_path / "strict2").exists()
    with pytest.raises(fp.FingerprintMismatch, match="refused"):
        dexdrummer.evaluate({"checkpoint": str(other), "video": False, "strict": True})
    # A policy from before fingerprints: it says it has none, and strict refuses it.
    caplog.clear()
    with caplog.at_level("WARNING", logger="dexdrummer.agents.fingerprint"):
        m = dexdrummer.evaluate([f"checkpoint={bare}", "video=false", f"out={tmp_path / 'bare'}"])
    assert m["fingerprint_differs"] == ["fingerprint"] and "has no fingerprint" in warnings(caplog)[0]
    assert main(["eval", "--strict", f"checkpoint={bare}", "video=false", f"out={tmp_path / 'bare2'}"]) == 2


def test_check_compares_the_parts_and_names_what_differs(caplog):
    arm, hand = np.zeros((11, 1, 7)), np.zeros((11, 1, 20))
    today = {"planner": {"sha256": "p"}, "plan": fp.plan_fingerprint(arm, hand),
             "task": {"name": "t", "sha256": "t1"}, "song": {"name": "s", "n_hits": 3, "sha256": "s1"},
             "code": {"version": "0", "commit": None}}
    assert fp.check({"fingerprint": today}, today, "x.pt") == {}
    moved = {**today, "song": {"name": "other", "n_hits": 4, "sha256": "s2"}, "code": {"version": "9"}}
    with caplog.at_level("WARNING", logger="dexdrummer.agents.fingerprint"):
        assert set(fp.check({"fingerprint": moved}, today, "x.pt")) == {"song"}  # the code version is not compared
    assert "policy x.pt was trained on another plan: song differ (song other (4 hits) now s (3 hits))" in caplog.text
    with pytest.raises(fp.FingerprintMismatch, match="no fingerprint"):
        fp.check({}, today, "old.pt", strict=True)
    with pytest.raises(fp.FingerprintMismatch):
        fp.check({"fingerprint": moved}, today, "x.pt", strict=True)


def test_strict_takes_true_or_false_and_needs_a_policy_on_play():
    import dexdrummer
    from dexdrummer.errors import DexDrummerError

    with pytest.raises(DexDrummerError, match="strict= is true or false"):
        dexdrummer.evaluate(["checkpoint=nowhere.pt", "strict=maybe"])
    with pytest.raises(DexDrummerError, match="needs policy="):
        dexdrummer.play(["strict=true"])


def shipped_policies():
    return sorted((REPO / "policies").glob("*.pt"))


@pytest.mark.parametrize("path", shipped_policies(), ids=lambda p: p.stem)
def test_each_shipped_policy_carries_the_fingerprint_of_todays_plan_for_its_config(path):
    """Each policy in policies/ was measured on today's plan to play at least its planner and stamped
    (docs/scripts/stamp_policy_fingerprints.py): a change of the planner, the task or the song that
    moves its plan shows here, and the policy must be retrained (or removed)."""
    from dexdrummer.agents.checkpoint import load_checkpoint
    from dexdrummer.agents.evaluate import policy_on_stage

    state = load_checkpoint(path)
    assert "fingerprint" in state, f"{path.name} has no fingerprint"
    run_cfg, env, _ = policy_on_stage(state)
    try:
        today = fp.fingerprint(run_cfg, env)
    finally:
        env.close()
    assert fp.differences(state["fingerprint"], today) == {}


@pytest.mark.slow
@pytest.mark.parametrize("path", shipped_policies(), ids=lambda p: p.stem)
def test_each_shipped_policy_plays_at_least_its_planner_on_its_song(path):
    """What the fingerprint stands for: on today's plan the policy plays at least the planner alone
    (the zero residual on the same stage), sticks held."""
    from dexdrummer.agents.checkpoint import load_checkpoint
    from dexdrummer.agents.evaluate import episode, policy_on_stage

    _, env, actor = policy_on_stage(load_checkpoint(path))
    try:
        policy, planner = episode(env, actor)[0], episode(env, None)[0]
    finally:
        env.close()
    assert policy["f1"] >= planner["f1"] and policy["stick_hold_ratio"] == 1.0
