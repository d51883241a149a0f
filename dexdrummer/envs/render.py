"""Offscreen frames of the stage from its named cameras."""

from __future__ import annotations

from pathlib import Path

import numpy as np

DEFAULT_VIEWS = ("front", "side", "overhead")


def render_views(physics, cameras, width: int = 640, height: int = 480) -> np.ndarray:
    """The named cameras' frames side by side, as one ``(height, width * n, 3)`` image."""
    return np.concatenate([physics.render(height, width, camera_id=c) for c in cameras], axis=1)


def write_png(image: np.ndarray, path: str | Path) -> Path:
    import imageio.v3 as iio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(path, image)
    return path
