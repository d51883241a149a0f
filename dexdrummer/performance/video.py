"""A performance's video: frames rendered from the physics at the video's own rate, while the
episode runs, tiled when there are several views, and streamed to the encoder.

The stage steps its policy at 20 Hz, which shows a stroke in two or three frames. The recorder
asks the task for a frame at every ``1 / fps`` of simulated time instead (``SongTask.frame_hook``):
the physics step (1 ms) that reaches a frame's time renders it, from inside the control step.
Frames go to ffmpeg as they are rendered, so a long song at 60 fps never sits in memory.
"""

from __future__ import annotations

import math
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dexdrummer.config import ConfigError, typed

# Short names for the hands' close-up cameras (the model names them by the arm they hang from).
CAMERA_ALIASES = {"hand_right": "panda_right/hand_right/closeup", "hand_left": "panda_left/hand_left/closeup"}
QUALITIES = ("fast", "full")


@dataclass(frozen=True)
class VideoSettings:
    """``conf/config.yaml``'s ``video``. ``quality``: ``fast`` renders without shadows, reflections
    or multisampling, about a third of ``full``'s cost on a software renderer (Mesa's llvmpipe)."""

    enabled: bool = True
    cameras: tuple[str, ...] = ("drummer",)
    fps: float = 60.0
    width: int = 640  # of each view
    height: int = 480
    quality: str = "fast"

    def __post_init__(self):
        if not self.cameras:
            raise ConfigError("video.cameras: name at least one camera")
        if not 0 < self.fps <= 1000:
            raise ConfigError(f"video.fps must be above 0 and at most the physics rate (1000), not {self.fps:g}")
        if self.width < 16 or self.height < 16 or self.width % 8 or self.height % 8:
            raise ConfigError(f"video.width and video.height must be multiples of 8 of at least 16, not "
                              f"{self.width} x {self.height}")
        if self.quality not in QUALITIES:
            raise ConfigError(f"video.quality must be {' or '.join(QUALITIES)}, not {self.quality!r}")

    @classmethod
    def from_config(cls, node) -> "VideoSettings":
        """From the config's ``video``: ``true``/``false`` (the defaults, on or off) or its keys;
        ``cameras`` a list or one comma-separated string."""
        from omegaconf import DictConfig, OmegaConf

        if node is None or isinstance(node, bool):
            return cls(enabled=node is not False)
        if not isinstance(node, (DictConfig, dict)):
            raise ConfigError(f"video must be true, false or a mapping of its keys, not {node!r}")
        data = OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else dict(node)
        if isinstance(data.get("cameras"), str):
            data["cameras"] = [c.strip() for c in data["cameras"].split(",") if c.strip()]
        return typed(cls, data, "video")

    def check_cameras(self, known: list[str]) -> list[str]:
        """The model's names of the views, in tile order, each one of ``known`` (a task's
        ``camera_names``), or a ``ConfigError``: what ``check`` asks of the names, which a job asks
        before it builds the stage (``envs.config.camera_names``)."""
        names = [CAMERA_ALIASES.get(c, c) for c in self.cameras]
        unknown = [c for c, n in zip(self.cameras, names) if n not in known]
        if unknown:
            aliases = [a for a, n in CAMERA_ALIASES.items() if n in known]
            raise ConfigError(f"video.cameras: unknown camera {', '.join(unknown)} (cameras: "
                              f"{', '.join([*known, *aliases])})")
        return names

    def check(self, task, physics) -> list[str]:
        """The model's names of the views, in tile order; an unknown camera, or a view larger than
        the stage's offscreen buffer, is a ``ConfigError`` (a job checks before it plans)."""
        names = self.check_cameras(task.camera_names())
        vis = physics.model.ptr.vis.global_
        if self.width > vis.offwidth or self.height > vis.offheight:
            raise ConfigError(f"video.width x video.height is at most {vis.offwidth} x {vis.offheight} (the "
                              f"stage's offscreen buffer), not {self.width} x {self.height}")
        return names


def tile_shape(n: int) -> tuple[int, int]:
    """(rows, columns) for ``n`` views: side by side up to two, then as square a grid as fits."""
    cols = n if n <= 2 else math.ceil(math.sqrt(n))
    return math.ceil(n / cols), cols


def tile(views: list[np.ndarray], rows: int, cols: int) -> np.ndarray:
    h, w = views[0].shape[:2]
    out = np.zeros((rows * h, cols * w, 3), dtype=np.uint8)  # a grid's empty cells stay black
    for i, v in enumerate(views):
        r, c = divmod(i, cols)
        out[r * h:(r + 1) * h, c * w:(c + 1) * w] = v
    return out


@dataclass
class VideoStats:
    """What a recorded video came to: the silent stream at ``silent_path``, to be muxed with its
    sound into ``path`` (``outputs.write_media``)."""

    path: Path
    silent_path: Path
    frames: int
    fps: float
    width: int
    height: int
    cameras: tuple[str, ...]
    render_s: float  # rendering and reading back the views, summed over the frames
    encode_s: float  # handing the frames to the encoder (which runs beside the simulation)
    extra: dict = field(default_factory=dict)

    @property
    def duration_s(self) -> float:
        return self.frames / self.fps

    def to_dict(self) -> dict:
        return {"path": self.path.name, "frames": self.frames, "fps": self.fps, "width": self.width,
                "height": self.height, "duration_s": self.duration_s, "cameras": list(self.cameras),
                "render_s": self.render_s, "encode_s": self.encode_s, **self.extra}


class VideoRecorder:
    """Renders a performance's frames at ``settings.fps`` of simulated time into ``path``.

    ``start(task, physics)`` after the episode's reset renders the first frame and hooks into the
    task's control step; ``stop()`` unhooks, closes the stream and returns the ``VideoStats``."""

    def __init__(self, settings: VideoSettings, path: str | Path):
        self.settings = settings
        self.path = Path(path)
        self.silent_path = self.path.with_name(self.path.stem + ".silent.mp4")

    def start(self, task, physics) -> None:
        import imageio.v2 as imageio
        import mujoco

        s = self.settings
        self._cameras = s.check(task, physics)
        model = physics.model.ptr
        # A renderer of its own: its multisampling is fixed when its context is made, and the
        # stage's other renders (the tracker's camera, figures) keep the model's settings.
        samples = model.vis.quality.offsamples
        if s.quality == "fast":
            model.vis.quality.offsamples = 0
        try:
            self._renderer = mujoco.Renderer(model, s.height, s.width)
        finally:
            model.vis.quality.offsamples = samples
        flags = self._renderer.scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = s.quality == "full"
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = s.quality == "full"
        self._grid = tile_shape(len(self._cameras))
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._writer = imageio.get_writer(self.silent_path, format="FFMPEG", fps=s.fps, codec="libx264", quality=None,
                                          pixelformat="yuv420p", macro_block_size=8, ffmpeg_log_level="error",
                                          output_params=["-preset", "veryfast", "-crf", "20"])
        self._task, self._data = task, physics.data.ptr
        self._end_s = task.n_steps * task.cfg.control_timestep
        self._frames, self._render_s, self._encode_s = 0, 0.0, 0.0
        self._held, self._written = None, 0
        task.frame_hook = self._frame
        task.next_frame_s = self._frame(physics)  # the first frame: the stage as the episode starts

    def _frame(self, physics) -> float:
        """Renders and streams one frame; returns the next one's time (infinite after the last)."""
        t0 = time.perf_counter()
        views = []
        for camera in self._cameras:
            self._renderer.update_scene(self._data, camera=camera)
            views.append(self._renderer.render())
        image = views[0] if len(views) == 1 else tile(views, *self._grid)
        t1 = time.perf_counter()
        # Each frame is written once the next one is rendered: ``stop`` leaves out a frame of the very
        # moment the episode stopped (an interrupted or dropped performance's), which would make the
        # video a frame longer than what was played.
        if self._held is not None:
            self._writer.append_data(self._held)
            self._written += 1
        self._held = image
        self._render_s += t1 - t0
        self._encode_s += time.perf_counter() - t1
        self._frames += 1
        due = self._frames / self.settings.fps
        return due if due < self._end_s - 1e-9 else float("inf")

    def stop(self) -> VideoStats:
        self._task.frame_hook = None
        self._task.next_frame_s = float("inf")
        t0 = time.perf_counter()
        held_s = (self._frames - 1) / self.settings.fps
        if self._held is not None and (held_s < self._data.time - 1e-6 or not self._written):
            self._writer.append_data(self._held)  # (a frame of the stop's moment only as a video's one frame)
            self._written += 1
        self._held = None
        self._writer.close()  # the encoder's last frames
        self._renderer.close()
        rows, cols = self._grid
        s = self.settings
        return VideoStats(self.path, self.silent_path, self._written, s.fps, cols * s.width, rows * s.height,
                          s.cameras, self._render_s, self._encode_s + time.perf_counter() - t0)


def mux(stats: VideoStats, wav: Path | None) -> Path:
    """The silent stream with ``wav`` as its AAC sound track, as ``stats.path`` (or the stream
    alone without a ``wav``); the silent stream is removed."""
    import imageio_ffmpeg

    if wav is None:
        stats.silent_path.replace(stats.path)
        return stats.path
    # Into a file beside it, moved into place when whole: a mux cut by a signal leaves no broken
    # video.mp4 (the ".part." name keeps the extension ffmpeg picks the container by).
    part = stats.path.with_name(f"{stats.path.stem}.part{stats.path.suffix}")
    cmd = [imageio_ffmpeg.get_ffmpeg_exe(), "-y", "-loglevel", "error", "-i", str(stats.silent_path), "-i", str(wav),
           "-map", "0:v:0", "-map", "1:a:0", "-c:v", "copy", "-c:a", "aac", "-b:a", "192k", str(part)]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode:
        part.unlink(missing_ok=True)
        raise RuntimeError(f"ffmpeg could not mux {wav.name} into {stats.path.name}: {done.stderr.strip()}")
    part.replace(stats.path)
    stats.silent_path.unlink()
    return stats.path
