"""The stage: floor, lights, the robot's pedestal and the named cameras."""

from __future__ import annotations

import numpy as np
from dm_control import composer

from dexdrummer.envs.models import contact


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> tuple[float, ...]:
    """MJCF ``xyaxes`` for a camera at ``eye`` looking at ``target``."""
    eye, target, up = (np.asarray(v, float) for v in (eye, target, up))
    back = eye - target
    back /= np.linalg.norm(back)
    right = np.cross(up, back)
    right /= np.linalg.norm(right)
    return tuple(float(v) for v in (*right, *np.cross(back, right)))


DRUMMER_EYE = (0.3, 0.0, 1.9)
DRUMMER_TARGET = (0.7, 0.0, 0.74)
DRUMMER_FOVY = 60


class DrumStage(composer.Arena):
    """Floor, lighting and cameras: ``front``, ``overhead``, ``side``, ``behind``, ``drummer``."""

    def _build(self, name: str = "stage", pedestal_height: float = 0.6, arm_y=(0.0,)):
        super()._build(name=name)
        root = self._mjcf_root
        root.compiler.angle = "radian"
        root.visual.headlight.set_attributes(ambient=(0.35, 0.35, 0.35), diffuse=(0.5, 0.5, 0.5),
                                             specular=(0.1, 0.1, 0.1))
        root.visual.quality.shadowsize = 2048
        getattr(root.visual, "global").set_attributes(offwidth=1280, offheight=960)
        root.asset.add("texture", name="grid", type="2d", builtin="checker", width=512, height=512,
                       rgb1=(0.22, 0.24, 0.27), rgb2=(0.27, 0.29, 0.32))
        root.asset.add("material", name="floor", texture="grid", texrepeat=(8, 8), reflectance=0.05)
        root.asset.add("texture", name="sky", type="skybox", builtin="gradient", rgb1=(0.16, 0.17, 0.2),
                       rgb2=(0.05, 0.05, 0.07), width=256, height=256)
        root.worldbody.add("geom", name="floor", type="plane", size=(4, 4, 0.1), material="floor",
                           **contact.VISUAL)
        root.worldbody.add("light", name="key", pos=(1.6, -1.2, 2.8), dir=(-0.5, 0.4, -1), diffuse=(0.7, 0.7, 0.7),
                           castshadow=True)
        root.worldbody.add("light", name="fill", pos=(-1.0, 1.5, 2.5), dir=(0.4, -0.5, -1), diffuse=(0.3, 0.3, 0.3),
                           castshadow=False)
        # The robot's pedestal (visual only): the arms stand on it where a drummer would sit.
        for y in arm_y:
            root.worldbody.add("geom", type="cylinder", size=(0.09, pedestal_height / 2),
                               pos=(0, y, pedestal_height / 2), rgba=(0.25, 0.25, 0.28, 1), **contact.VISUAL)
        target = (0.55, 0.0, 0.75)
        for cam, eye in (("front", (1.9, 0.0, 2.0)), ("overhead", (0.5, 0.0, 2.9)),
                         ("side", (0.55, -2.0, 1.3)), ("behind", (-1.1, 0.35, 1.7))):
            up = (1.0, 0.0, 0.0) if cam == "overhead" else (0.0, 0.0, 1.0)
            root.worldbody.add("camera", name=cam, pos=eye, xyaxes=look_at(eye, target, up), fovy=50)
        # The drummer's view, the videos' default: from a drummer's head, high above the arms'
        # shoulders and between the two arms, looking down over the hands onto the kit. From
        # behind the bases (the ``behind`` camera) or lower, the Pandas' forearms hide the hands and
        # sticks for most of a song; from here both sticks, the hands beside the wrists and all seven
        # pieces stay in frame (chosen from rendered frames; a test checks both stick tips at every
        # hit of the demo song).
        root.worldbody.add("camera", name="drummer", pos=DRUMMER_EYE,
                           xyaxes=look_at(DRUMMER_EYE, DRUMMER_TARGET), fovy=DRUMMER_FOVY)
