"""A 5A-like drumstick as a free body (robot_specs.md section 3).

The stick frame sits at the fulcrum (0.32 of the length from the butt) with +x
toward the tip, so a grasp is a pose of this frame in the palm. Collision
geometry is a 14 mm shaft, a taper to the neck and a 5.5 mm bead. Mass and
inertia are set explicitly (50 g, centre of mass 0.46 L from the butt). The
dimensions are ``dexdrummer.description.drumstick``'s.
"""

from __future__ import annotations

import numpy as np
from dm_control import composer, mjcf

from dexdrummer.description.drumstick import (BEAD_RADIUS, BUTT_X, FULCRUM_FROM_BUTT, LENGTH, MASS,  # noqa: F401
                                              NECK_RADIUS, RADIUS, TAPER_START, TIP_X)
from dexdrummer.envs.models import contact


class Drumstick(composer.Entity):
    """A drumstick; ``tip`` and ``tail`` sites mark the bead and the butt."""

    def _build(self, name: str = "stick", friction: float = 1.0, rgba=(0.86, 0.72, 0.5, 1)):
        self._mjcf_root = mjcf.RootElement(model=name)
        self._mjcf_root.compiler.angle = "radian"
        body = self._mjcf_root.worldbody.add("body", name="stick")
        com = 0.46 * LENGTH - FULCRUM_FROM_BUTT
        i_transverse = MASS * LENGTH**2 / 12  # a uniform rod about its centre of mass
        body.add("inertial", pos=(com, 0, 0), mass=MASS,
                 diaginertia=(MASS * RADIUS**2 / 2, i_transverse, i_transverse))
        grip = dict(contact.GRIP)
        grip["friction"] = (friction, *contact.GRIP["friction"][1:])
        taper = BUTT_X + TAPER_START
        self._geoms = [
            body.add("geom", name="shaft", type="capsule", fromto=(BUTT_X + RADIUS, 0, 0, taper, 0, 0),
                     size=(RADIUS,), rgba=rgba, mass=0, **contact.STICK, **grip),
            body.add("geom", name="taper", type="capsule", fromto=(taper, 0, 0, TIP_X - 0.006, 0, 0),
                     size=(NECK_RADIUS + 0.001,), rgba=rgba, mass=0, **contact.STICK, **grip),
            body.add("geom", name="bead", type="sphere", pos=(TIP_X, 0, 0), size=(BEAD_RADIUS,),
                     rgba=rgba, mass=0, **contact.STICK, **grip),
        ]
        self._tip = body.add("site", name="tip", pos=(TIP_X, 0, 0), size=(0.004,), group=3)
        self._tail = body.add("site", name="tail", pos=(BUTT_X, 0, 0), size=(0.004,), group=3)
        self._fulcrum = body.add("site", name="fulcrum", pos=(0, 0, 0), size=(0.004,), group=3)
        # The painted end that the real-world tracker follows (the paper's RealSense setup).
        body.add("geom", name="paint", type="cylinder", size=(RADIUS + 0.0005, 0.012),
                 pos=(BUTT_X + 0.012, 0, 0), quat=(np.sqrt(0.5), 0, np.sqrt(0.5), 0),
                 rgba=(0.1, 0.8, 0.2, 1), mass=0, **contact.VISUAL)
        self._body = body

    @property
    def mjcf_model(self):
        return self._mjcf_root

    @property
    def body(self):
        return self._body

    @property
    def geoms(self):
        return tuple(self._geoms)

    @property
    def tip(self):
        return self._tip

    @property
    def tail(self):
        return self._tail

    @property
    def fulcrum(self):
        return self._fulcrum
