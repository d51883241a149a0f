"""Drift in a performance's outputs: each fulcrum's drift from its settled place in the palm, and
when each stick was first lost, in ``metrics.json`` and ``drift.png``, against the simulator's truth."""

import json

import numpy as np
import pytest
import yaml

from dexdrummer.performance.record import drift_metrics, first_loss_s

DT = 0.05


def test_first_loss_is_the_end_of_the_first_step_a_stick_was_not_held():
    held = np.ones((10, 2), dtype=bool)
    assert first_loss_s(held, DT) == [None, None]
    held[3, 1] = False  # lost at step 4 (measured at its end, 0.2 s), held again after: still the first
    held[7:, 0] = False
    assert first_loss_s(held, DT) == [pytest.approx(0.4), pytest.approx(0.2)]
    assert first_loss_s(np.zeros((0, 2), dtype=bool), DT) == [None, None]


def test_drift_metrics_are_mean_max_and_last_per_hand_in_mm():
    drift = np.array([[0.001, 0.0], [0.003, 0.002], [0.002, 0.001]], dtype=np.float32)
    m = drift_metrics({"drift": drift, "held": np.ones((3, 2), dtype=bool)}, DT)
    assert m["fulcrum_drift_mean_mm"] == pytest.approx([2.0, 1.0], abs=1e-4)
    assert m["fulcrum_drift_max_mm"] == pytest.approx([3.0, 2.0], abs=1e-4)
    assert m["fulcrum_drift_end_mm"] == pytest.approx([2.0, 1.0], abs=1e-4)
    assert m["first_stick_loss_s"] == [None, None]
    json.dumps(m)  # metrics.json takes it as it is
    assert drift_metrics({"held": np.ones((3, 2), dtype=bool)}, DT) == {}  # a record without drift


def perform_with_truth(overrides):
    """A planner performance of ``overrides`` with the simulator's own drift and held flags read
    at every control step, beside what ``perform`` recorded."""
    from dexdrummer.envs.nominal import nominal_for, nominal_loop
    from dexdrummer.envs.torchrl_env import load_task_config, make_env
    from dexdrummer.performance import perform, performance_metrics

    env = make_env(load_task_config(["task=unimanual_exercise", "song=exercise_120", *overrides]), seed=0)
    env.reset()
    task, physics = env.base_env.task, env.base_env.physics
    play = nominal_loop(task, nominal_for(task, physics))
    truth = {"drift": [], "held": [], "time": []}

    def act(td, k):  # before step k: the state step k-1 left
        if k > 1:
            truth["drift"].append(task.fulcrum_drift(physics).copy())
            truth["held"].append(task.stick_held(physics).copy())
            truth["time"].append(float(physics.data.time))
        return play(td, k)

    record = perform(env, act, progress=False)
    truth["drift"].append(task.fulcrum_drift(physics).copy())  # after the last step
    truth["held"].append(task.stick_held(physics).copy())
    truth["time"].append(float(physics.data.time))
    metrics, match = performance_metrics(task, record)
    return task, record, metrics, match, {k: np.array(v) for k, v in truth.items()}


def test_the_recorded_drift_is_the_simulators_at_every_step_and_the_end():
    task, record, m, _, truth = perform_with_truth(["segment.duration_s=1.5"])
    assert record["drift"].dtype == np.float32 and record["drift"].shape == (task.n_steps, 1)
    np.testing.assert_allclose(record["drift"], truth["drift"], rtol=1e-6, atol=1e-9)
    # At the end: the stage's fulcrum_drift after the last control step.
    assert m["fulcrum_drift_end_mm"][0] == pytest.approx(1000 * truth["drift"][-1, 0], rel=1e-6)
    assert m["fulcrum_drift_max_mm"][0] == pytest.approx(1000 * truth["drift"].max(), rel=1e-6)
    assert m["fulcrum_drift_mean_mm"][0] == pytest.approx(1000 * truth["drift"].mean(), rel=1e-5)
    assert 0 < m["fulcrum_drift_max_mm"][0] < 20 and m["first_stick_loss_s"] == [None]  # held throughout


def weak_grip(tmp_path):
    """The default grip with its squeeze and flexion stiffness cut to a twentieth: the stick slips."""
    from dexdrummer.paths import conf_path

    grip = yaml.safe_load(conf_path("grasps", "five_finger.yaml").read_text())
    grip["squeeze_torque"] = [0.02, 0.02, 0.01, 0.01, 0.01]
    grip["flex_kp"] = [1, 1, 1, 1, 1]
    path = tmp_path / "weak_grip.yaml"
    path.write_text(yaml.safe_dump(grip))
    return path


def test_a_weak_grip_loses_its_stick_when_the_stage_says_and_drift_png_marks_it(tmp_path):
    from dexdrummer.performance import write_performance
    from dexdrummer.performance.outputs import MediaSettings
    from dexdrummer.performance.audio import AudioSettings
    from dexdrummer.performance.video import VideoSettings

    task, record, m, match, truth = perform_with_truth(["segment.duration_s=3", f"task.grasp={weak_grip(tmp_path)}"])
    lost = int(np.argmax(~truth["held"][:, 0]))
    assert not truth["held"][lost, 0] and truth["held"][:lost, 0].all()
    assert m["first_stick_loss_s"][0] == pytest.approx(truth["time"][lost], abs=1e-9)
    assert m["stick_hold_ratio"] < 1.0 and m["fulcrum_drift_max_mm"][0] > 20  # it slid out of the hand
    out = tmp_path / "run"
    out.mkdir()
    write_performance(out, task, record, m, match, MediaSettings(VideoSettings(enabled=False),
                                                                 AudioSettings(enabled=False)))
    assert (out / "drift.png").stat().st_size > 0 and (out / "timeline.png").is_file()
    saved = json.loads((out / "metrics.json").read_text())
    assert saved["first_stick_loss_s"] == m["first_stick_loss_s"] and len(saved["fulcrum_drift_end_mm"]) == 1
