"""``RGBDCamera``: RGB and depth of one MuJoCo camera from a single render pass.

This is the one adapter onto dm_control's ``Camera`` internals (its viewport ``_rect``, scene
``_scene`` and read buffers ``_rgb_buffer`` / ``_depth_buffer``), kept in a subclass so nothing
else reads them. Why not the public APIs: ``Camera.render`` (and ``physics.render``) renders the
scene once for RGB and again for depth; ``mujoco.Renderer`` also takes a render per buffer and
a rendering context of its own besides the physics' one. The tracker needs both buffers of the
same frame at the cost of one pass (``dexdrummer.deploy.robot.TwinCamera``). Written against
dm_control 1.0's ``Camera``; a change there shows in tests/deploy.
"""

from __future__ import annotations

import mujoco
import numpy as np
from dm_control.mujoco.engine import Camera


class RGBDCamera(Camera):
    """A dm_control ``Camera`` that rasterises its scene once and reads colour and depth together."""

    def rasterise(self) -> tuple[np.ndarray, np.ndarray]:
        """Renders the scene as the last ``update()`` captured it and reads both buffers: the RGB
        (H, W, 3) uint8 and the depth buffer (H, W) in [0, 1], both bottom row first, both this
        camera's own buffers (the next call overwrites them). Call on any thread: the rendering
        runs on the physics' GL thread."""
        physics = self._physics

        def on_gl_thread():
            mujoco.mjr_render(self._rect, self._scene.ptr, physics.contexts.mujoco.ptr)
            mujoco.mjr_readPixels(self._rgb_buffer, self._depth_buffer, self._rect, physics.contexts.mujoco.ptr)

        with physics.contexts.gl.make_current() as ctx:
            ctx.call(on_gl_thread)
        return self._rgb_buffer, self._depth_buffer
