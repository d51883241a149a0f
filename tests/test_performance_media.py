"""A performance you can watch and hear: the drummer's view, 60 fps from the physics, the sound of
the hits (FluidSynth) in ``played.wav`` and ``video.mp4``, and the same outputs for every job."""

import ast
import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from dexdrummer.cli import main

REPO = Path(__file__).resolve().parents[1]
HAS_FLUIDSYNTH = shutil.which("fluidsynth") is not None
needs_fluidsynth = pytest.mark.skipif(not HAS_FLUIDSYNTH, reason="FluidSynth is not installed (make sysdeps as root)")
ONSET_TOLERANCE_S = 0.020


# What a listener (and ffprobe) finds in the files --------------------------------------------------

def envelope_onsets(x: np.ndarray, rate: int, rise: float, refractory_s: float) -> np.ndarray:
    """Onset times (s) of a mono signal by its energy envelope: the 2 ms energy, every 1 ms, jumping
    ``rise`` times above its mean over the 25 ms before (a drum hit starts abruptly, louder than
    the previous hit's tail); one onset per ``refractory_s`` (a chord is one onset)."""
    hop, win = rate // 1000, 2 * rate // 1000
    c = np.concatenate([[0.0], np.cumsum(x.astype(np.float64) ** 2)])
    starts = np.arange(0, len(x) - win, hop)
    energy = (c[starts + win] - c[starts]) / win
    e = np.concatenate([[0.0], np.cumsum(energy)])
    i = np.arange(len(energy))
    lo, hi = np.maximum(i - 25, 0), np.maximum(i - 3, 0)
    before = np.where(hi > lo, (e[hi] - e[lo]) / np.maximum(hi - lo, 1), 0.0)
    floor = 1e-4 * energy.max()  # -40 dB under the loudest hit: silence between hits is not a hit
    found, last = [], -np.inf
    for k in np.flatnonzero(energy > rise * before + floor):
        t = k * hop / rate
        if t - last >= refractory_s:  # the frames after an onset, while the attack lasts, are the same hit
            found.append(t)
            last = t
    return np.array(found)


ONSET_BANDS_HZ = ((0, 300), (300, 3000), (3000, 8000), (8000, None))


def onsets(x: np.ndarray, rate: int, rise: float = 8.0, refractory_s: float = 0.03) -> np.ndarray:
    """Onsets in four bands, merged: each piece's attack is a sharp rise in its own band (a hi-hat's
    in the highs, a tom's in the lows), which a louder piece's tail hides in the whole band."""
    spectrum, freqs = np.fft.rfft(x), np.fft.rfftfreq(len(x), 1 / rate)
    found = [envelope_onsets(np.fft.irfft(np.where((freqs >= lo) & (freqs < (hi or np.inf)), spectrum, 0), len(x)),
                             rate, rise, refractory_s) for lo, hi in ONSET_BANDS_HZ]
    return unique_times(np.concatenate(found), refractory_s)


def unique_times(times, merge_s: float = 0.03) -> np.ndarray:
    """Hit times with those closer than ``merge_s`` (a chord, a flam) merged: what is heard as one."""
    out = []
    for t in sorted(times):
        if not out or t - out[-1] >= merge_s:
            out.append(t)
    return np.array(out)


def onset_errors(found: np.ndarray, hits: np.ndarray) -> tuple[float, float]:
    """The worst distance from a hit to its nearest onset, and from an onset to its nearest hit."""
    assert len(found) and len(hits)
    to_onset = np.abs(hits[:, None] - found[None, :]).min(axis=1)
    to_hit = np.abs(found[:, None] - hits[None, :]).min(axis=1)
    return float(to_onset.max()), float(to_hit.max())


def probe(path: Path) -> dict:
    """ffprobe's figures from the bundled ffmpeg: each stream's kind, codec and size or rate, and
    each stream's duration measured by decoding it (frames / fps, samples / rate)."""
    import imageio_ffmpeg

    exe = imageio_ffmpeg.get_ffmpeg_exe()
    info = subprocess.run([exe, "-hide_banner", "-i", str(path)], capture_output=True, text=True).stderr
    streams = re.findall(r"Stream #\d+:\d+.*?: (Video|Audio): (\w+)(.*)", info)
    out = {"streams": [(kind, codec) for kind, codec, _ in streams]}
    for kind, codec, rest in streams:
        if kind == "Video":
            w, h = re.search(r" (\d{2,5})x(\d{2,5})", rest).groups()
            out.update(width=int(w), height=int(h), fps=float(re.search(r"([\d.]+) fps", rest).group(1)))
            frames, _ = imageio_ffmpeg.count_frames_and_secs(str(path))
            out["video_s"] = frames / out["fps"]
        else:
            out["audio_codec"] = codec
            out["audio"], out["audio_rate"] = decoded_audio(path)
            out["audio_s"] = len(out["audio"]) / out["audio_rate"]
    return out


def decoded_audio(path: Path, rate: int = 44100) -> tuple[np.ndarray, int]:
    """A file's sound track decoded to float samples ``(n, 2)``."""
    import imageio_ffmpeg

    raw = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-i", str(path), "-map", "0:a:0", "-f",
                          "s16le", "-ac", "2", "-ar", str(rate), "-"], capture_output=True, check=True).stdout
    return np.frombuffer(raw, dtype="<i2").reshape(-1, 2).astype(np.float32) / 32768.0, rate


# The sound on its own --------------------------------------------------------------------------

@needs_fluidsynth
def test_the_sound_of_a_score_has_its_onsets_where_its_hits_are_and_the_reference_on_the_right(tmp_path):
    """FluidSynth's rendering of hits at known times, loud and quiet, on several pieces: the left
    channel's onsets are the played hits, the right channel's the reference's, within 20 ms."""
    from dexdrummer.music.score import Hit, Score
    from dexdrummer.performance.audio import AudioSettings, performance_wav, read_wav

    pieces = ["snare", "hihat", "tom_high", "ride", "tom_floor", "crash", "tom_mid"]
    played = Score(tuple(Hit(0.3 + 0.25 * i + 0.004 * (i % 3), pieces[3 * i % 7], 60 + 9 * (i % 8))
                         for i in range(24)), name="played", tempo_bpm=120.0)
    reference = Score(tuple(Hit(0.25 + 0.25 * i, pieces[(i + 2) % 7], 100) for i in range(22)), name="score",
                      tempo_bpm=120.0)
    stats = performance_wav(played, reference, tmp_path / "played.wav", AudioSettings(reference=True), 6.5)
    samples, rate = read_wav(stats.path)
    assert samples.shape == (int(6.5 * rate), 2) and stats.duration_s == 6.5
    for channel, score in ((0, played), (1, reference)):
        hit_to_onset, onset_to_hit = onset_errors(onsets(samples[:, channel], rate), unique_times(score.times))
        assert hit_to_onset <= ONSET_TOLERANCE_S and onset_to_hit <= ONSET_TOLERANCE_S, (channel, hit_to_onset,
                                                                                        onset_to_hit)


# A performance's files -----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def performed(tmp_path_factory):
    """The demo's song, its first bars, performed with two tiled views and the reference sound."""
    out = tmp_path_factory.mktemp("perf") / "run"
    assert main(["play", "segment.duration_s=3.0", "video.cameras=drummer,front", "audio.reference=true",
                 "progress=false", f"out={out}"]) == 0
    return out


@needs_fluidsynth
def test_a_performance_video_is_60_fps_from_the_physics_with_its_sound_as_long_as_the_video(performed):
    p = probe(performed / "video.mp4")
    assert p["streams"] == [("Video", "h264"), ("Audio", "aac")]
    assert (p["width"], p["height"]) == (2 * 640, 480) and p["fps"] == 60  # two views side by side
    m = json.loads((performed / "metrics.json").read_text())
    video, audio = m["video"], m["audio"]
    # The 4 s episode (3 s of song after a 0.5 s lead-in, 0.5 s of tail) from the physics at 60 frames
    # a second, not at the 20 Hz control steps.
    assert video["frames"] == 240 and abs(p["video_s"] - 4.0) < 1e-6
    assert abs(p["audio_s"] - p["video_s"]) <= 0.03  # AAC frames are 23 ms
    assert video["render_s"] > 0 and video["cameras"] == ["drummer", "front"] and audio["reference"] is True
    # The sound in the video is played.wav's: its onsets are still the played hits.
    from dexdrummer.music.midi import read_midi

    hits = unique_times(read_midi(performed / "played.mid").score.times)
    assert len(hits) >= 3
    assert max(onset_errors(onsets(p["audio"][:, 0], p["audio_rate"]), hits)) <= ONSET_TOLERANCE_S


@needs_fluidsynth
def test_played_wav_sounds_the_played_hits_on_the_left_and_the_score_on_the_right(performed):
    from omegaconf import OmegaConf

    from dexdrummer.envs.task import build_score
    from dexdrummer.envs.torchrl_env import task_config_from
    from dexdrummer.kit import load_kit_layout
    from dexdrummer.music.midi import read_midi
    from dexdrummer.performance.audio import read_wav

    samples, rate = read_wav(performed / "played.wav")
    # The robot strikes softly (MIDI velocities of 10 to 30): each channel is brought to -1 dBFS to be heard.
    assert np.allclose(np.abs(samples).max(axis=0), 10 ** (-1 / 20), atol=1e-3)
    played = unique_times(read_midi(performed / "played.mid").score.times)
    task_cfg = task_config_from(OmegaConf.load(performed / "config.yaml"))
    score = unique_times(build_score(task_cfg, load_kit_layout(task_cfg.kit).piece_names)[0].times)
    left, right = onsets(samples[:, 0], rate), onsets(samples[:, 1], rate)
    assert max(onset_errors(left, played)) <= ONSET_TOLERANCE_S, (left, played)
    assert max(onset_errors(right, score)) <= ONSET_TOLERANCE_S, (right, score)


def test_without_fluidsynth_one_line_says_so_and_the_video_is_silent(tmp_path, monkeypatch, caplog):
    import dexdrummer.performance.audio as audio

    monkeypatch.setattr(audio.shutil, "which", lambda name: None)
    out = tmp_path / "run"
    with caplog.at_level("WARNING"):
        assert main(["play", "task=unimanual_exercise", "song=exercise_120", "segment.duration_s=1.0",
                     "video.fps=30", "progress=false", f"out={out}"]) == 0
    lines = [r.getMessage() for r in caplog.records if r.name.startswith("dexdrummer.performance")]
    assert len(lines) == 1 and "FluidSynth is not installed" in lines[0] and "the video is silent" in lines[0], lines
    assert not (out / "played.wav").exists()
    p = probe(out / "video.mp4")
    assert p["streams"] == [("Video", "h264")] and p["fps"] == 30 and (p["width"], p["height"]) == (640, 480)
    m = json.loads((out / "metrics.json").read_text())
    assert m["audio"] is None and m["video"]["frames"] == 60  # the 2 s episode at 30 fps


@pytest.mark.parametrize("override, needle", [
    ("video.bogus=1", "unknown key 'video.bogus'"),
    ("video.fps=0", "video.fps must be above 0"),
    ("video.width=641", "multiples of 8"),
    ("video.quality=ultra", "video.quality must be fast or full"),
    ("audio.soundfont=/no/such.sf2", "audio.soundfont: no file /no/such.sf2"),
    ("video.cameras=drummer,nope", "video.cameras: unknown camera nope"),
    ("video.width=1600", "at most 1280 x 960"),
])
def test_a_bad_video_or_audio_setting_is_one_line_and_writes_nothing(capsys, tmp_path, override, needle):
    out = tmp_path / "out"
    rc = main(["play", "task=unimanual_exercise", "song=exercise_120", override, f"out={out}"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and needle in err[0], err
    assert not out.exists()


def test_video_and_audio_settings_read_booleans_lists_and_comma_separated_cameras():
    from dexdrummer.config import compose
    from dexdrummer.performance import media_settings

    assert media_settings(compose([])).video.cameras == ("drummer",)
    assert media_settings(compose(["video.cameras=drummer,front,hand_right"])).video.cameras == (
        "drummer", "front", "hand_right")
    off = media_settings(compose(["video=false", "audio=false"]))
    assert not off.video.enabled and not off.audio.enabled and off.recorder(Path("v.mp4")) is None
    assert media_settings(compose(["video=true"])).video.fps == 60


def test_views_tile_side_by_side_then_in_a_grid():
    from dexdrummer.performance.video import tile, tile_shape

    assert [tile_shape(n) for n in (1, 2, 3, 4, 5)] == [(1, 1), (1, 2), (2, 2), (2, 2), (2, 3)]
    views = [np.full((4, 6, 3), v, np.uint8) for v in (1, 2, 3)]
    image = tile(views, *tile_shape(3))
    assert image.shape == (8, 12, 3) and image[0, 0, 0] == 1 and image[0, 6, 0] == 2 and image[4, 0, 0] == 3
    assert image[4, 6, 0] == 0  # the grid's empty cell


# The drummer's view --------------------------------------------------------------------------------

@pytest.mark.slow
def test_the_drummer_view_shows_both_stick_tips_at_every_hit_of_the_demo_song():
    """The demo's whole song: at every control step with a hit of the score, a segmentation frame of
    the drummer camera at the video's size holds pixels of each stick's tip (its bead and taper)."""
    import mujoco

    from dexdrummer.config import compose
    from dexdrummer.envs.torchrl_env import make_env, task_config_from
    from dexdrummer.envs.nominal import arm_plan_for, open_loop
    from dexdrummer.planning.actions import arm_costs

    cfg = compose([])
    env = make_env(task_config_from(cfg), seed=0)
    env.reset()
    task, physics = env.base_env.task, env.base_env.physics
    act = open_loop(task, arm_plan_for(task, physics, arm_costs(cfg)))
    renderer = mujoco.Renderer(physics.model.ptr, cfg.video.height, cfg.video.width)
    renderer.enable_segmentation_rendering()
    tips = [np.asarray(geoms[1:]) for geoms in task._stick_geoms]  # (shaft, taper, bead): the tip end
    at_hits = sorted({int(np.ceil(h.time_s / task.cfg.control_timestep - 1e-9)) for h in task.score.hits})
    seen = {}
    td = env.reset()
    for k in range(1, max(at_hits) + 1):
        td = env.step(act(td, k))["next"]
        if k in at_hits:
            renderer.update_scene(physics.data.ptr, camera="drummer")
            ids = renderer.render()
            geom = np.where(ids[..., 1] == mujoco.mjtObj.mjOBJ_GEOM, ids[..., 0], -1)
            seen[k] = [int(np.isin(geom, t).sum()) for t in tips]
    renderer.close()
    hidden = {k: px for k, px in seen.items() if min(px) < 10}
    assert len(seen) == len(at_hits) >= 20 and not hidden, hidden


# One place for a performance's outputs ----------------------------------------------------------

def test_jobs_write_their_performances_through_dexdrummer_performance_not_the_play_command():
    """Only the command (``play``, ``warn_if_long``) is imported from ``dexdrummer.play_song``; the record,
    metrics and files come from ``dexdrummer.performance``, the plan from ``dexdrummer.planning``."""
    offenders = []
    for path in [*(REPO / "dexdrummer").rglob("*.py"), *(REPO / "tests").rglob("*.py")]:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module == "dexdrummer.play_song":
                offenders += [f"{path.relative_to(REPO)}: {a.name}" for a in node.names
                              if a.name not in ("play", "warn_if_long")]
            elif isinstance(node, ast.Import) and any(a.name == "dexdrummer.play_song" for a in node.names):
                offenders.append(f"{path.relative_to(REPO)}: import dexdrummer.play_song")
    assert not offenders, offenders
    for module in ("agents/evaluate.py", "agents/ppo.py", "deploy/loop.py", "play_song.py"):
        assert "dexdrummer.performance" in (REPO / "dexdrummer" / module).read_text(), module


def test_mujoco_renders_offscreen_whichever_module_imports_it_first():
    """MuJoCo picks its GL backend on import: a module that imports it before ``dexdrummer.envs``
    must still get EGL (a training run's last video once fell back to GLFW, with no display)."""
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    code = "import dexdrummer.agents.ppo, os, sys; assert 'mujoco' in sys.modules; print(os.environ['MUJOCO_GL'])"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "egl"


def test_the_hold_ratio_counts_the_steps_an_early_end_left_unplayed():
    from dexdrummer.performance.record import hold_ratio

    held = np.ones((100, 2), dtype=bool)
    assert hold_ratio(held, 100) == 1.0
    # The right hand's stick dropped at step 10 and the episode ended there (terminate_on_drop):
    # the 90 steps not played count as the end left them, the left hand holding, the right not.
    early = held[:10].copy()
    early[9, 0] = False
    assert hold_ratio(early, 100) == pytest.approx((19 + 90) / 200)
    assert hold_ratio(held[:40], 100) == 1.0  # ended early but held (a truncation): still held
    assert hold_ratio(np.zeros((0, 2), dtype=bool), 100) == 0.0
