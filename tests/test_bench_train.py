"""`dexdrummer bench train`: the issue's figures, each the ratio it says it is (no timings asserted)."""

import json

import pytest

from dexdrummer.cli import main

FIELDS = ("collect_frames_per_s", "train_frames_per_s", "training_over_collection", "learner_share", "cores_used",
          "raw_frames_per_s_per_core", "physics_limit_frames_per_s", "train_over_physics_limit",
          "bare_env_frames_per_s", "collect_over_bare_env", "parent_us_per_frame_1024",
          "projected_frames_per_s_64_cores")


@pytest.mark.slow
def test_bench_train_reports_its_ratios_against_its_own_limit(capsys):
    assert main(["bench", "--json", "train", "agent.frames_per_batch=64", "agent.minibatch_size=32",
                 "agent.epochs=1", "agent.cells=[32,32]"]) == 0
    r = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert all(r[k] > 0 for k in FIELDS), {k: r.get(k) for k in FIELDS}
    from dexdrummer.agents.setup import cores

    # preset=cpu's layout: 32 environments, one worker process per core (2 x 16 on two cores)
    assert r["num_envs"] == r["num_workers"] * r["envs_per_worker"] == 32 and r["num_workers"] <= cores()
    assert r["physics_limit_frames_per_s"] == pytest.approx(r["cores_used"] * r["raw_frames_per_s_per_core"])
    assert r["train_over_physics_limit"] == pytest.approx(r["train_frames_per_s"] / r["physics_limit_frames_per_s"])
    assert r["collect_over_bare_env"] == pytest.approx(r["collect_frames_per_s"] / r["bare_env_frames_per_s"])
    assert r["training_over_collection"] == pytest.approx(r["train_frames_per_s"] / r["collect_frames_per_s"])
