"""The stick tracker: the painted butt of the stick in an RGB-D frame, in the robot frame.

The paper's real-world setup paints the stick's end and finds it by colour in a
RealSense frame, then deprojects it with the depth reading, the intrinsics and
the extrinsics. Here: an HSV threshold, the largest connected blob, its
coordinate-wise median pixel, the median valid depth over the blob, and a
correction from the paint's surface to its axis. When the paint cannot be seen
the last good estimate stands in for ``hold_s`` seconds; after that the stick
is reported lost.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import ndimage  # at import: the first frame should not wait for it

from dexdrummer.deploy.camera import CameraModel
from dexdrummer.errors import DexDrummerError

# A blob whose depth is mostly holes is measured at its edge, where depth cameras err most.
MIN_VALID_DEPTH_FRACTION = 0.5
# For a cylinder seen side-on, the depth along a ray at lateral offset s from the axis is
# sqrt(R^2 - s^2) short of the axis, and pixels fall uniformly in s: the median over the blob is
# at s = R / 2, sqrt(3) / 2 of the radius in front of the axis.
MEDIAN_SURFACE_DEPTH = np.sqrt(3) / 2


class TrackerConfigError(DexDrummerError):
    """Tracker settings that cannot work (thresholds out of range, a negative hold)."""


class FrameError(DexDrummerError):
    """An RGB or depth image that does not fit the camera (size, channels, type)."""


@dataclass(frozen=True)
class TrackerConfig:
    """HSV thresholds (hue in degrees, saturation and value in [0, 1]) and the tracker's limits."""

    hsv_low: tuple[float, float, float]
    hsv_high: tuple[float, float, float]
    min_pixels: int = 30
    hold_s: float = 0.2
    paint_radius_m: float = 0.0075
    depth_range_m: tuple[float, float] = (0.1, 3.0)

    def __post_init__(self):
        low, high = self.hsv_low, self.hsv_high
        if len(low) != 3 or len(high) != 3:
            raise TrackerConfigError(f"hsv thresholds need three values (hue, saturation, value): {low}, {high}")
        if not all(0 <= h <= 360 for h in (low[0], high[0])):
            raise TrackerConfigError(f"hue thresholds {low[0]}, {high[0]}: must lie in [0, 360] degrees")
        for i, what in ((1, "saturation"), (2, "value")):
            if not (0 <= low[i] <= high[i] <= 1):
                raise TrackerConfigError(f"{what} thresholds {low[i]}, {high[i]}: need 0 <= low <= high <= 1")
        if self.min_pixels < 1:
            raise TrackerConfigError(f"min_pixels {self.min_pixels}: must be at least 1")
        if self.hold_s < 0 or self.paint_radius_m < 0:
            raise TrackerConfigError(f"hold_s {self.hold_s} and paint_radius_m {self.paint_radius_m}: "
                                     "must not be negative")
        near, far = self.depth_range_m
        if not 0 <= near < far:
            raise TrackerConfigError(f"depth_range_m {near}, {far}: need 0 <= near < far")

    @classmethod
    def from_dict(cls, cfg: Mapping[str, Any]) -> TrackerConfig:
        """From a ``conf/deploy/tracker.yaml`` mapping (its camera and image keys are not the tracker's)."""
        try:
            return cls(hsv_low=tuple(float(x) for x in cfg["hsv"]["low"]),
                       hsv_high=tuple(float(x) for x in cfg["hsv"]["high"]),
                       min_pixels=int(cfg["min_pixels"]), hold_s=float(cfg["hold_s"]),
                       paint_radius_m=float(cfg["paint_radius_m"]),
                       depth_range_m=tuple(float(x) for x in cfg["depth_range_m"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise TrackerConfigError(f"tracker config: missing or malformed {exc}") from None


def load_deploy_config(overrides: Sequence[str] = ()) -> dict:
    """``conf/deploy/tracker.yaml`` as a plain dict, with ``deploy.KEY=VALUE`` overrides."""
    from omegaconf import OmegaConf

    from dexdrummer.config import compose

    return OmegaConf.to_container(compose(["+deploy=tracker", *overrides]).deploy, resolve=True)


def hsv_mask(rgb: np.ndarray, low: Sequence[float], high: Sequence[float]) -> np.ndarray:
    """Pixels of ``rgb`` (uint8, HxWx3) inside the HSV box; hue wraps through 0 when low > high."""
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    # Whole-frame work stays in uint8 (channel slices: numpy's max over the last axis is ~15x
    # slower). S >= s0 and V >= v0 imply max - min >= s0 * v0 * 255: a loose test that leaves a
    # small fraction of the frame for the exact float tests below.
    mx = np.maximum(np.maximum(r, g), b)
    delta = mx - np.minimum(np.minimum(r, g), b)
    loose = (mx >= int(low[2] * 255)) & (delta >= max(1, int(low[1] * low[2] * 255)))
    if high[2] < 1:
        loose &= mx <= int(np.ceil(high[2] * 255))
    idx = np.flatnonzero(loose)
    mask = np.zeros(rgb.shape[:2], dtype=bool)
    if len(idx) == 0:
        return mask
    c = rgb.reshape(-1, 3)[idx].astype(np.float64)
    m, d = mx.ravel()[idx].astype(np.float64), delta.ravel()[idx].astype(np.float64)
    s, v = d / m, m / 255
    hue = np.where(m == c[:, 0], ((c[:, 1] - c[:, 2]) / d) % 6,
                   np.where(m == c[:, 1], (c[:, 2] - c[:, 0]) / d + 2, (c[:, 0] - c[:, 1]) / d + 4)) * 60.0
    in_hue = (hue >= low[0]) & (hue <= high[0]) if low[0] <= high[0] else (hue >= low[0]) | (hue <= high[0])
    keep = in_hue & (s >= low[1]) & (s <= high[1]) & (v >= low[2]) & (v <= high[2])
    mask.ravel()[idx[keep]] = True
    return mask


def largest_blob(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns of the largest 8-connected blob of ``mask`` (empty arrays when there is none)."""
    v, u = np.nonzero(mask)
    if len(v) == 0:
        return v, u
    # Label only the box around the candidates: the paint fills a few hundred of 300 000 pixels.
    v0, u0 = v.min(), u.min()
    box = mask[v0:v.max() + 1, u0:u.max() + 1]
    labels, n = ndimage.label(box, structure=np.ones((3, 3), dtype=bool))
    if n > 1:
        biggest = np.argmax(np.bincount(labels.ravel())[1:]) + 1
        bv, bu = np.nonzero(labels == biggest)
        return bv + v0, bu + u0
    return v, u


@dataclass(frozen=True)
class Measurement:
    """What one frame shows: the paint's position (None when not measurable), its blob and pixel."""

    position: np.ndarray | None
    n_pixels: int
    pixel: tuple[float, float] | None  # (u, v) of the blob's median pixel
    blob: tuple[np.ndarray, np.ndarray]  # rows, columns


@dataclass(frozen=True)
class StickEstimate:
    """The tracker's answer for one frame.

    ``position``: the paint's centre in the robot frame, None once the stick is lost.
    ``confident``: measured in this frame; otherwise ``position`` is the last good one, ``age_s`` old.
    """

    position: np.ndarray | None
    confident: bool
    n_pixels: int
    age_s: float

    @property
    def lost(self) -> bool:
        return self.position is None


class StickTracker:
    """Tracks the painted end through frames of one calibrated RGB-D camera."""

    def __init__(self, camera: CameraModel, cfg: TrackerConfig):
        self.camera = camera
        self.cfg = cfg
        self._last: tuple[np.ndarray, float] | None = None  # last good position and its time

    def reset(self) -> None:
        self._last = None

    def _check_frame(self, rgb: np.ndarray, depth: np.ndarray) -> None:
        size = (self.camera.height, self.camera.width)
        if rgb.dtype != np.uint8 or rgb.shape != (*size, 3):
            raise FrameError(f"rgb image {rgb.shape} {rgb.dtype}: expected {size[0]}x{size[1]}x3 uint8")
        if depth.shape != size:
            raise FrameError(f"depth image {depth.shape}: expected {size[0]}x{size[1]} metres, aligned to the rgb")

    def measure(self, rgb: np.ndarray, depth: np.ndarray) -> Measurement:
        """The paint in one frame, without the hold: ``position`` None when it is not measurable."""
        self._check_frame(rgb, depth)
        cfg = self.cfg
        v, u = largest_blob(hsv_mask(rgb, cfg.hsv_low, cfg.hsv_high))
        n = len(v)
        if n == 0:
            return Measurement(None, 0, None, (v, u))
        # The coordinate-wise median: the centre of a centrally symmetric blob (a cylinder's image),
        # and unmoved by a few stray edge pixels, unlike the mean.
        uc, vc = float(np.median(u)), float(np.median(v))
        d = depth[v, u].astype(np.float64)
        near, far = cfg.depth_range_m
        d = d[np.isfinite(d) & (d >= near) & (d <= far)]
        if n < cfg.min_pixels or len(d) < max(1, MIN_VALID_DEPTH_FRACTION * n):
            return Measurement(None, n, (uc, vc), (v, u))
        surface = self.camera.deproject(uc, vc, np.median(d))
        # The depth camera sees the paint's near surface, not its centre on the stick's axis: push
        # the point on along the viewing ray by how far the median surface point lies in front of
        # the axis (MEDIAN_SURFACE_DEPTH of the radius); uncorrected, the estimate sits ~6 mm short.
        position = surface + MEDIAN_SURFACE_DEPTH * cfg.paint_radius_m * self.camera.ray(uc, vc)
        return Measurement(position, n, (uc, vc), (v, u))

    def update(self, rgb: np.ndarray, depth: np.ndarray, time_s: float) -> StickEstimate:
        """The estimate at ``time_s`` (seconds, any clock that does not go back) from one aligned frame."""
        m = self.measure(rgb, depth)
        if m.position is not None:
            self._last = (m.position, float(time_s))
            return StickEstimate(m.position, True, m.n_pixels, 0.0)
        if self._last is not None:
            age = float(time_s) - self._last[1]
            if age <= self.cfg.hold_s + 1e-9:  # frame clocks are floats: a hold of k frames lasts k frames
                return StickEstimate(self._last[0], False, m.n_pixels, age)
            return StickEstimate(None, False, m.n_pixels, age)
        return StickEstimate(None, False, m.n_pixels, float("inf"))


def overlay(rgb: np.ndarray, measurement: Measurement, marks: Sequence[tuple[float, float, tuple]] = ()) -> np.ndarray:
    """A copy of ``rgb`` with the blob outlined in magenta and ``marks`` ((u, v, rgb colour)) as crosses."""
    out = rgb.copy()
    mask = np.zeros(rgb.shape[:2], dtype=bool)
    mask[measurement.blob] = True
    # A two-pixel ring just outside the blob, so that the blob's own pixels stay visible.
    out[ndimage.binary_dilation(mask, iterations=2) & ~mask] = (255, 0, 255)
    h, w = mask.shape
    for u, v, colour in marks:
        u, v = round(u), round(v)
        for k in range(-6, 7):
            if 0 <= v < h and 0 <= u + k < w:
                out[v, u + k] = colour
            if 0 <= v + k < h and 0 <= u < w:
                out[v + k, u] = colour
    return out
