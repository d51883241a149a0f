"""``dexdrummer bench soak``'s parts on made-up samples: the RSS curve, its growth against the limit,
the files it writes. The soak itself (10 min of performance, about half an hour) is the bench's,
run by hand: ``dexdrummer bench soak``."""

import math

import pytest

from dexdrummer.benchmarks import soak


def test_the_sampler_takes_one_sample_per_period_and_the_last_step_and_writes_its_csv(tmp_path, monkeypatch):
    rss = iter(range(100, 10_000))
    monkeypatch.setattr(soak, "rss_bytes", lambda: next(rss) * 1_000_000)
    sampler = soak.RssSampler(every_s=1.0, n_steps=70, control_timestep=0.05)  # 3.5 s of performance
    for k in range(1, 71):
        sampler(k, k * 0.05)
    assert [t for t, _, _ in sampler.rows] == pytest.approx([0.05, 1.0, 2.0, 3.0, 3.5])  # step 1, then every 1 s
    assert [r for _, _, r in sampler.rows] == [100, 101, 102, 103, 104]
    lines = sampler.write_csv(tmp_path / "rss.csv").read_text().splitlines()
    assert lines[0] == "performance_s,wall_s,rss_mb,children_rss_mb" and len(lines) == 6
    assert lines[-1].startswith("3.500,") and lines[-1].split(",")[2] == "104.00"


def test_growth_runs_from_the_first_sample_at_the_first_minute_to_the_end():
    rows = [(t, t * 2.0, 500.0 + (t >= 60) * 10 + t / 60) for t in range(0, 601, 30)]
    g = soak.growth(rows, 60.0)
    assert g["from_s"] == 60 and g["rss_from_mb"] == pytest.approx(511.0) and g["rss_end_mb"] == pytest.approx(520.0)
    assert g["growth_mb"] == pytest.approx(9.0) and g["growth_over_limit"] == pytest.approx(0.09)
    assert g["peak_after_mb"] == pytest.approx(520.0)


def test_the_plot_and_the_description_say_the_growth_against_the_limit(tmp_path):
    rows = [(float(t), t * 2.0, 500.0 + math.sin(t)) for t in range(0, 121)]
    g = soak.growth(rows, 60.0)
    assert soak.rss_png(rows, g, tmp_path / "rss.png", "exercise_120 x20").stat().st_size > 1000
    result = {"song": "exercise_120", "repeat": 20, "task": "unimanual_exercise", "played_s": 120.0,
              "performance_s": 120.0, "wall_s": 300.0, "plan_s": 5.0, "f1": 0.95, "stick_hold_ratio": 1.0,
              "limit_mb": soak.LIMIT_MB, "out": str(tmp_path),
              "rss": {**g, "after_writing_mb": 700.0, "children_from_mb": 40.0, "children_end_mb": 41.0},
              "media": {"frame_s": 1 / 60, "wav": {"duration_s": 120.0, "within_one_frame": True},
                        "temporary_files": []}}
    text = soak.describe(result)
    assert f"of the limit ({soak.LIMIT_MB:g} MB" in text and "played.wav: 120.000 s; within one frame: yes" in text
    assert "temporary files left: none" in text


def test_bench_soak_refuses_a_bad_duration_in_one_line(capsys):
    from dexdrummer.cli import main

    assert main(["bench", "soak", "duration_s=abc"]) == 2
    assert main(["bench", "soak", "duration_s=0"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and all(line.startswith("dexdrummer: error: bench soak: duration_s") for line in err)
