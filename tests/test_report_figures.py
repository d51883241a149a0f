"""The paper's figures and numbers in the report, from run directories of each ablation (synthetic
runs: no training), and from the smoke sweep's real runs in test_sweep.py."""

import json

import numpy as np
import pytest
import yaml

from dexdrummer.report import write_report


def _run(sweep, name, cfg, f1s, hold=1.0, tip=0.02, energy=10.0):
    run = sweep / name
    (run / "eval").mkdir(parents=True)
    (run / "config.yaml").write_text(yaml.safe_dump(cfg))
    for i, f1 in enumerate(f1s):
        (run / "eval" / f"step_{1000 * i}.json").write_text(json.dumps(
            {"f1": f1, "stick_hold_ratio": hold, "stick_tip_trajectory_error_m": tip, "arm_energy": energy}))
    (run / "DONE").write_text("{}")


def _cfg(ablation, seed, song, grasp="reactive", drive="finger", control="residual", curriculum=10000):
    return {"ablation": ablation, "seed": seed, "song": song, "grasp": grasp, "drive": drive, "control": control,
            "agent": {"curriculum_frames": curriculum}, "task": {"name": "x"}}


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    """Runs of every condition of the three ablations, two seeds each."""
    sweep = tmp_path_factory.mktemp("ablations") / "all"
    rng = np.random.default_rng(0)
    for seed in (0, 1):
        for genre in ("rock", "funk", "jazz"):
            for difficulty, base in (("easy", 0.4), ("hard", 0.6)):
                for grasp, gain in (("fixed", 1.0), ("reactive", 1.5 if difficulty == "easy" else 1.2)):
                    _run(sweep, f"g_{genre}_{difficulty}_{grasp}_{seed}",
                         _cfg("fixed_vs_reactive", seed, f"{genre}_{difficulty}", grasp=grasp),
                         [0.1, base * gain + rng.uniform(-0.05, 0.05)], hold=0.7 if grasp == "fixed" else 0.95)
        for bpm in (60, 120, 180, 240):
            for cond, drive, cur, tip, energy in (("finger", "finger", 10000, 0.01 + bpm / 4e4, 3.0),
                                                   ("arm", "arm", 10000, 0.01 + bpm / 1e4, 12.0),
                                                   ("finger_no_curriculum", "finger", 0, 0.04, 3.5)):
                f1 = 0.9 if cond != "finger_no_curriculum" or bpm == 240 else 0.3
                _run(sweep, f"f_{bpm}_{cond}_{seed}", _cfg("finger_vs_arm", seed, f"exercise_{bpm}", drive=drive,
                                                           curriculum=cur),
                     [f1 + rng.uniform(-0.05, 0.05)], tip=tip + rng.uniform(0, 0.002), energy=energy)
        for control, f1 in (("planner_only", 0.8), ("residual", 0.97), ("scratch", 0.5)):
            _run(sweep, f"c_{control}_{seed}", _cfg("arm_control", seed, "ccccdddd", control=control),
                 [f1 + 0.02 * seed])
    write_report(sweep)
    return sweep / "report"


def test_every_figure_of_a_full_grid_is_drawn_and_embedded(full):
    report = (full / "report.md").read_text()
    for name in ("fig_grasp.png", "fig_finger_vs_arm.png", "fig_arm_control.png", "learning_curves.png"):
        assert (full / name).stat().st_size > 10_000, name
        assert f"]({name})" in report


def test_the_paper_numbers_sit_beside_ours(full):
    report = (full / "report.md").read_text()
    row = next(line for line in report.splitlines() if line.startswith("| Fig. 5 | Easy, reactive / fixed"))
    paper, ours = row.split("|")[4:6]
    assert paper.strip() == "1.87x"
    ratio = float(ours.split("x")[0])
    assert 1.3 < ratio < 1.7  # the synthetic runs' 1.5x, seeds' noise aside
    assert "| arm control | planner only | F1 | 0.8 | 0.81 ± 0.01 (n=2) |" in report
    assert "| arm control | scratch | F1 | 0.5 | 0.51 ± 0.01 (n=2) |" in report
    assert "| Fig. 6 | 240 BPM | F1 |" in report and "abstract:" in report and "Ablations for Arm Control" in report


def test_a_figure_is_drawn_only_when_its_ablation_has_runs(tmp_path):
    sweep = tmp_path / "control_only"
    for seed in (0, 1):
        _run(sweep, f"c_{seed}", _cfg("arm_control", seed, "ccccdddd", control="residual"), [0.9])
    write_report(sweep)
    out = sweep / "report"
    assert (out / "fig_arm_control.png").is_file()
    assert not (out / "fig_grasp.png").exists() and not (out / "fig_finger_vs_arm.png").exists()
    assert "| arm control | scratch | F1 | 0.5 | not run |" in (out / "report.md").read_text()


class _FakeRun:
    def __init__(self, name, config, f1):
        self.name, self.state, self.config = name, "finished", config
        self._history = [{"eval/step": 0, "eval/f1": f1, "eval/stick_hold_ratio": 1.0,
                          "eval/stick_tip_trajectory_error_m": 0.02, "eval/arm_energy": 5.0}]

    def scan_history(self, keys):
        return [{k: h[k] for k in keys if k in h} for h in self._history]


class _FakeApi:
    def __init__(self, runs):
        self._runs = runs

    def runs(self, path, filters=None):
        return self._runs


def test_the_figures_come_from_a_wandb_projects_runs_too(tmp_path):
    runs = [_FakeRun(f"{c}-{s}", _cfg("arm_control", s, "ccccdddd", control=c), f1)
            for s in (0, 1) for c, f1 in (("planner_only", 0.8), ("residual", 0.9), ("scratch", 0.4))]
    path = write_report("wandb:lab/dexdrummer", tmp_path / "r", group="residual", api=_FakeApi(runs))
    assert (tmp_path / "r" / "fig_arm_control.png").stat().st_size > 10_000
    assert "| arm control | residual | F1 | 1.0 | 0.90 ± 0.00 (n=2) |" in path.read_text()
