"""A 5A-like drumstick's dimensions (robot_specs.md section 3), as data.

The stick frame sits at the fulcrum (0.32 of the length from the butt) with +x toward the tip, so
``BUTT_X`` is negative and ``TIP_X`` is the bead's centre. ``envs.models.drumstick`` builds the
free body from these; the planner's stick plans use the same ``BUTT_X`` and ``TIP_X``.
"""

from __future__ import annotations

LENGTH = 0.41
RADIUS = 0.007
FULCRUM_FROM_BUTT = 0.32 * LENGTH
MASS = 0.050
BEAD_RADIUS = 0.0055
TAPER_START = 0.78 * LENGTH  # from the butt: where the shaft narrows toward the neck
NECK_RADIUS = 0.0042

BUTT_X = -FULCRUM_FROM_BUTT
TIP_X = LENGTH - FULCRUM_FROM_BUTT - BEAD_RADIUS  # the bead's centre
