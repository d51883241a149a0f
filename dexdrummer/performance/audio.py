"""A performance's sound: the played hits (and, on request, the score beside them) rendered with
FluidSynth and a General MIDI soundfont.

The played MIDI carries each hit's velocity from the stick's impact speed, so the sound is as loud
as the robot hit. With ``audio.reference`` the played hits sound on the left channel and the
score's on the right: a listener hears whether the robot is in time. Without FluidSynth or a
soundfont there is no sound: one line says so and the video stays silent.
"""

from __future__ import annotations

import logging
import shutil
import subprocess
import tempfile
import time
import wave
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dexdrummer.config import ConfigError, typed

log = logging.getLogger(__name__)

SAMPLE_RATE = 44100
# Where Debian's GM soundfonts land (timgm6mb-soundfont, fluid-soundfont-gm; default-GM.sf2 is
# the alternatives link to whichever is installed), first found first used.
SOUNDFONTS = ("/usr/share/sounds/sf2/default-GM.sf2", "/usr/share/sounds/sf2/TimGM6mb.sf2",
              "/usr/share/sounds/sf2/FluidR3_GM.sf2", "/usr/share/soundfonts/default.sf2")
INSTALL_HINT = "`make sysdeps` as root installs fluidsynth and timgm6mb-soundfont"
SYNTH_GAIN = 0.5  # FluidSynth's master gain: room for a chord of full-velocity hits before clipping
# Each track's peak is brought here: the planner's strokes land at MIDI velocities of 10 to 30,
# about -35 dBFS as rendered, too quiet to hear; the dynamics within a track stay as played.
PEAK_DBFS = -1.0


@dataclass(frozen=True)
class AudioSettings:
    """``conf/config.yaml``'s ``audio``."""

    enabled: bool = True
    reference: bool = False  # the score's own sound on the right channel, the played hits on the left
    soundfont: str | None = None  # a General MIDI .sf2; null: the system's (SOUNDFONTS)

    def __post_init__(self):
        if self.soundfont is not None and not Path(self.soundfont).is_file():
            raise ConfigError(f"audio.soundfont: no file {self.soundfont}")

    @classmethod
    def from_config(cls, node) -> "AudioSettings":
        from omegaconf import DictConfig, OmegaConf

        if node is None or isinstance(node, bool):
            return cls(enabled=node is not False)
        if not isinstance(node, (DictConfig, dict)):
            raise ConfigError(f"audio must be true, false or a mapping of its keys, not {node!r}")
        data = OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else dict(node)
        return typed(cls, data, "audio")


def synthesizer(settings: AudioSettings) -> tuple[str, Path] | str:
    """FluidSynth's executable and the soundfont, or why there is none (a sentence)."""
    exe = shutil.which("fluidsynth")
    if exe is None:
        return f"FluidSynth is not installed ({INSTALL_HINT})"
    if settings.soundfont is not None:
        return exe, Path(settings.soundfont)
    for path in map(Path, SOUNDFONTS):
        if path.is_file():
            return exe, path
    return f"no General MIDI soundfont in {', '.join(SOUNDFONTS)} ({INSTALL_HINT}, or audio.soundfont=FILE.sf2)"


def render_midi(midi: Path, synth: tuple[str, Path], gain: float = SYNTH_GAIN) -> np.ndarray:
    """A MIDI file's sound as float samples ``(n, 2)`` in [-1, 1] at ``SAMPLE_RATE``. Reverb and
    chorus off: a dry hit is heard (and found by an onset detector) where it lands."""
    exe, soundfont = synth
    with tempfile.TemporaryDirectory() as tmp:
        wav = Path(tmp) / "out.wav"
        cmd = [exe, "-ni", "-q", "-R", "0", "-C", "0", "-g", str(gain), "-r", str(SAMPLE_RATE), "-T", "wav",
               "-O", "s16", "-F", str(wav), str(soundfont), str(midi)]
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode or not wav.is_file():
            raise RuntimeError(f"FluidSynth could not render {midi.name}: {(done.stderr or done.stdout).strip()}")
        return read_wav(wav)[0]


def read_wav(path: Path) -> tuple[np.ndarray, int]:
    """A 16-bit WAV file as float samples ``(n, channels)`` and its sample rate."""
    with wave.open(str(path), "rb") as f:
        raw = np.frombuffer(f.readframes(f.getnframes()), dtype="<i2")
        return raw.reshape(-1, f.getnchannels()).astype(np.float32) / 32768.0, f.getframerate()


def write_wav(path: Path, samples: np.ndarray, rate: int = SAMPLE_RATE) -> Path:
    """Float samples ``(n, channels)`` as a 16-bit WAV file. Written beside it first and moved into
    place: a write cut by a signal leaves no truncated ``path`` (``interrupt`` removes the rest)."""
    path = Path(path)
    pcm = (np.clip(samples, -1.0, 1.0) * 32767).astype("<i2")
    part = path.with_name(path.name + ".part")
    with wave.open(str(part), "wb") as f:
        f.setnchannels(pcm.shape[1])
        f.setsampwidth(2)
        f.setframerate(rate)
        f.writeframes(pcm.tobytes())
    part.replace(path)
    return path


def normalised(samples: np.ndarray, peak_dbfs: float = PEAK_DBFS) -> tuple[np.ndarray, float]:
    """``samples`` scaled to a peak of ``peak_dbfs``, and the gain applied (dB); silence as it is."""
    peak = float(np.abs(samples).max()) if samples.size else 0.0
    if peak == 0.0:
        return samples, 0.0
    gain = 10 ** (peak_dbfs / 20) / peak
    return samples * gain, float(20 * np.log10(gain))


def fit(samples: np.ndarray, n: int) -> np.ndarray:
    """``samples`` cut or padded with silence to ``n`` frames: the sound as long as its video."""
    if len(samples) >= n:
        return samples[:n]
    return np.concatenate([samples, np.zeros((n - len(samples), samples.shape[1]), samples.dtype)])


@dataclass(frozen=True)
class AudioStats:
    path: Path
    duration_s: float
    reference: bool
    soundfont: str
    gain_db: list  # brought to PEAK_DBFS: the played track's gain (and the reference's)
    render_s: float

    def to_dict(self) -> dict:
        return {"path": self.path.name, "duration_s": self.duration_s, "reference": self.reference,
                "soundfont": self.soundfont, "gain_db": self.gain_db, "render_s": self.render_s}


def performance_wav(played, reference, path: Path, settings: AudioSettings, duration_s: float) -> AudioStats | None:
    """The played score's sound (with ``settings.reference``, the reference score's on the right
    channel) as ``path``, ``duration_s`` long; ``None``, with one warning line, without FluidSynth."""
    from dexdrummer.music.midi import save_midi

    synth = synthesizer(settings)
    if isinstance(synth, str):
        log.warning("no sound: %s; %s not written and the video is silent", synth, path.name)
        return None
    t0 = time.perf_counter()
    n = int(round(duration_s * SAMPLE_RATE))
    with tempfile.TemporaryDirectory() as tmp:
        sound = fit(render_midi(save_midi(played, Path(tmp) / "played.mid"), synth), n)
        if settings.reference:  # each in mono, on a channel of its own
            score = fit(render_midi(save_midi(reference, Path(tmp) / "score.mid"), synth), n)
            sound = np.stack([sound.mean(axis=1), score.mean(axis=1)], axis=1)
    if settings.reference:
        (left, left_db), (right, right_db) = normalised(sound[:, 0]), normalised(sound[:, 1])
        sound, gains = np.stack([left, right], axis=1), [left_db, right_db]
    else:
        sound, gain_db = normalised(sound)
        gains = [gain_db]
    write_wav(path, sound)
    return AudioStats(path, n / SAMPLE_RATE, settings.reference, synth[1].resolve().name, gains,
                      time.perf_counter() - t0)
