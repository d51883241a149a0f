"""Whether a run's media are whole and playable, read back as a player would: the video decoded
to its end by the ffmpeg that imageio-ffmpeg bundles (no ``ffprobe`` needed), the WAV read by
``wave``. What ``dexdrummer bench soak`` and the interruption tests check a run's files with."""

from __future__ import annotations

import re
import subprocess
import wave
from dataclasses import asdict, dataclass
from pathlib import Path

_DURATION = re.compile(r"Duration: (\d+):(\d\d):(\d\d(?:\.\d+)?)")
_FRAME = re.compile(r"frame=\s*(\d+)")
_TIME = re.compile(r"time=\s*(\d+):(\d\d):(\d\d(?:\.\d+)?)")


def _seconds(match) -> float:
    h, m, s = match.groups()
    return int(h) * 3600 + int(m) * 60 + float(s)


@dataclass(frozen=True)
class VideoProbe:
    """A video file as decoded to its end: the container's duration (what ``ffprobe`` says), its
    video frames and the sound track's decoded length (``None``: no sound track), and any errors
    the decoder reported (none: playable)."""

    container_s: float | None
    frames: int
    sound_s: float | None
    errors: list

    @property
    def playable(self) -> bool:
        return not self.errors and self.frames > 0

    def to_dict(self) -> dict:
        return {**asdict(self), "playable": self.playable}


def _ffmpeg(*args: str) -> subprocess.CompletedProcess:
    import imageio_ffmpeg

    return subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-nostdin", *args], capture_output=True,
                          text=True)


def _decode(path: Path, stream: str) -> tuple[str, list[str], int]:
    """Decodes one stream of ``path`` to nothing: ffmpeg's log, its error lines, its exit status."""
    done = _ffmpeg("-xerror", "-i", str(path), "-map", stream, "-f", "null", "-")
    errors = [line for line in done.stderr.splitlines()
              if re.search(r"error|invalid|corrupt|truncat|moov atom not found", line, re.IGNORECASE)]
    return done.stderr, errors, done.returncode


def probe_video(path: str | Path) -> VideoProbe:
    """``path`` decoded: the video stream to count its frames, then the sound track (if any)."""
    path = Path(path)
    if not path.is_file():
        return VideoProbe(None, 0, None, [f"no file {path}"])
    log, errors, rc = _decode(path, "0:v:0")
    duration = _DURATION.search(log)
    frames = [int(f) for f in _FRAME.findall(log)]
    if rc and not errors:
        errors = [log.strip().splitlines()[-1] if log.strip() else f"ffmpeg exited {rc}"]
    sound_s = None
    if re.search(r"Stream #0:\d+.*: Audio:", log):
        alog, aerrors, arc = _decode(path, "0:a:0")
        times = [_seconds(m) for m in _TIME.finditer(alog)]
        sound_s = times[-1] if times else None
        errors += aerrors or ([f"ffmpeg exited {arc} decoding the sound"] if arc else [])
    return VideoProbe(_seconds(duration) if duration else None, frames[-1] if frames else 0, sound_s, errors)


def wav_seconds(path: str | Path) -> float:
    """A WAV file's length (s) from its header's frame count; a truncated or broken file raises."""
    with wave.open(str(path), "rb") as f:
        n, rate, read = f.getnframes(), f.getframerate(), 0
        while chunk := f.readframes(rate * 10):  # ten seconds at a time: a long song's WAV is 100 MB
            read += len(chunk) // (f.getsampwidth() * f.getnchannels())
        if read != n:
            raise wave.Error(f"{Path(path).name}: {read} sample frames, its header says {n}")
        return n / rate
