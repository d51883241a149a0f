"""The drum kit: drums as shells with springy heads, cymbals on felted tilt joints.

Collision geometry is chosen against tunnelling (grasp_probe.md: a 2 cm head let
a 5 m/s stick through): heads and cymbals collide as cylinders 5 cm thick whose
top face is the playing surface, while the visuals stay thin. Each piece has a
visual ``light`` geom whose colour the task brightens when the piece is hit.
"""

from __future__ import annotations

import numpy as np
from dm_control import composer, mjcf

from dexdrummer.envs.models import contact
from dexdrummer.kit import KitLayout, PieceLayout

COLLISION_THICKNESS = 0.05
CYMBAL_TILT_RANGE = 0.3  # rad, felts allow about +-17 degrees
CYMBAL_STIFFNESS = 3.0  # N m / rad at the felt
CYMBAL_DAMPING = 0.05
CYMBAL_MASS = {"hihat": 0.9, "crash": 1.3, "ride": 2.0}
STAND_RGBA = (0.6, 0.6, 0.62, 1)
HEAD_RGBA = (0.93, 0.92, 0.88, 1)
SHELL_RGBA = {"snare": (0.7, 0.1, 0.1, 1), "tom_high": (0.15, 0.25, 0.6, 1), "tom_mid": (0.15, 0.25, 0.6, 1),
              "tom_floor": (0.15, 0.25, 0.6, 1)}
CYMBAL_RGBA = (0.85, 0.68, 0.25, 1)
HIT_RGBA = np.array([1.0, 0.95, 0.35, 1.0])


def _quat_z_to(normal) -> tuple[float, float, float, float]:
    """The rotation taking +z to ``normal``."""
    n = np.asarray(normal, float)
    n /= np.linalg.norm(n)
    axis = np.cross([0.0, 0.0, 1.0], n)
    s = np.linalg.norm(axis)
    if s < 1e-9:
        return (1.0, 0.0, 0.0, 0.0)
    angle = np.arctan2(s, n[2])
    axis /= s
    return (float(np.cos(angle / 2)), *(float(v) for v in np.sin(angle / 2) * axis))


class DrumKit(composer.Entity):
    """The pieces of a ``KitLayout``; ``surfaces[piece]`` is the geom a stick strikes."""

    def _build(self, layout: KitLayout, name: str = "kit"):
        self.layout = layout
        self._mjcf_root = mjcf.RootElement(model=name)
        self._mjcf_root.compiler.angle = "radian"
        self._surfaces, self._lights, self._base_rgba = {}, {}, {}
        for piece in layout.piece_names:
            spec = layout.pieces[piece]
            if spec.kind == "drum":
                self._add_drum(spec)
            else:
                self._add_cymbal(spec)

    def _stand(self, x: float, y: float, top: float) -> None:
        self._mjcf_root.worldbody.add("geom", type="cylinder", size=(0.012, top / 2), pos=(x, y, top / 2),
                                      rgba=STAND_RGBA, **contact.VISUAL)

    def _add_drum(self, spec: PieceLayout) -> None:
        body = self._mjcf_root.worldbody.add("body", name=spec.piece, pos=spec.position,
                                             quat=_quat_z_to(spec.normal))
        r, depth = spec.radius, spec.depth
        body.add("geom", name=f"{spec.piece}_shell", type="cylinder", size=(r + 0.006, depth / 2),
                 pos=(0, 0, -depth / 2 - 0.003), rgba=SHELL_RGBA.get(spec.piece, (0.3, 0.3, 0.3, 1)),
                 **contact.VISUAL)
        self._surfaces[spec.piece] = body.add(
            "geom", name=f"{spec.piece}_head", type="cylinder", size=(r, COLLISION_THICKNESS / 2),
            pos=(0, 0, -COLLISION_THICKNESS / 2), rgba=(0, 0, 0, 0), group=3, **contact.KIT, **contact.HEAD)
        self._lights[spec.piece] = body.add("geom", name=f"{spec.piece}_skin", type="cylinder",
                                            size=(r, 0.0015), pos=(0, 0, -0.0015), rgba=HEAD_RGBA,
                                            **contact.VISUAL)
        self._base_rgba[spec.piece] = HEAD_RGBA
        self._stand(spec.position[0], spec.position[1], spec.position[2] - depth - 0.01)

    def _add_cymbal(self, spec: PieceLayout) -> None:
        pivot = self._mjcf_root.worldbody.add("body", name=spec.piece, pos=spec.position,
                                              quat=_quat_z_to(spec.normal))
        # Two tilt hinges at the bell stand in for the felts: springy, lightly damped, bounded.
        for axis, label in (((1, 0, 0), "tilt_x"), ((0, 1, 0), "tilt_y")):
            pivot.add("joint", name=f"{spec.piece}_{label}", type="hinge", axis=axis,
                      range=(-CYMBAL_TILT_RANGE, CYMBAL_TILT_RANGE), limited=True, stiffness=CYMBAL_STIFFNESS,
                      damping=CYMBAL_DAMPING, armature=0.002)
        r = spec.radius
        mass = CYMBAL_MASS.get(spec.piece, 1.0)
        pivot.add("inertial", pos=(0, 0, -0.004), mass=mass,
                  diaginertia=(mass * r * r / 4, mass * r * r / 4, mass * r * r / 2))
        self._surfaces[spec.piece] = pivot.add(
            "geom", name=f"{spec.piece}_surface", type="cylinder", size=(r, COLLISION_THICKNESS / 2),
            pos=(0, 0, -COLLISION_THICKNESS / 2), rgba=(0, 0, 0, 0), group=3, mass=0,
            **contact.KIT, **contact.CYMBAL)
        self._lights[spec.piece] = pivot.add("geom", name=f"{spec.piece}_metal", type="cylinder",
                                             size=(r, 0.0012), pos=(0, 0, -0.0012), rgba=CYMBAL_RGBA, mass=0,
                                             **contact.VISUAL)
        pivot.add("geom", name=f"{spec.piece}_bell", type="sphere", size=(0.03,), pos=(0, 0, -0.012),
                  rgba=CYMBAL_RGBA, mass=0, **contact.VISUAL)
        self._base_rgba[spec.piece] = CYMBAL_RGBA
        self._stand(spec.position[0], spec.position[1], spec.position[2] - 0.03)

    @property
    def mjcf_model(self):
        return self._mjcf_root

    @property
    def surfaces(self):
        """Piece name to the collision geom of its playing surface."""
        return dict(self._surfaces)

    @property
    def lights(self):
        """Piece name to the visual geom that lights up on a hit."""
        return dict(self._lights)

    def base_rgba(self, piece: str) -> np.ndarray:
        return np.asarray(self._base_rgba[piece], dtype=np.float64)
