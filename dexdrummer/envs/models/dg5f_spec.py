"""The Tesollo DG-5F as plain data: its joints (robot_specs.md section 2), its ``HandModel`` and
the reduced model without the little finger.

Apart from the entity (``dg5f.DG5F``), so that a config's hand is known, and checked, without
importing dm_control: the refusals of a bad config come before the simulator is imported.
"""

from __future__ import annotations

from dataclasses import dataclass

from dexdrummer.description.hand import HandModel

PALM_Z = 0.0738  # palm frame above the mount
PHALANX_RADIUS = 0.010


@dataclass(frozen=True)
class JointSpec:
    name: str  # rj_dg_<finger>_<joint>
    axis: str  # "x", "y" or "z" in the mount frame convention
    range: tuple[float, float]
    pos: tuple[float, float, float]  # from the parent body (the palm for _1 joints)
    link_to: tuple[float, float, float]  # where this link's capsule ends (the next joint or the tip)
    mass: float
    kind: str  # "flex" (a squeezing flexion) or "pose" (a stiff positioning joint)


def _finger(f: int, knuckle, abd_range, mcp_range, masses=(0.053, 0.0362, 0.0362, 0.0266)):
    return (
        JointSpec(f"{f}_1", "x", abd_range, knuckle, (0.01765, 0, 0.0265), masses[0], "pose"),
        JointSpec(f"{f}_2", "y", mcp_range, (0.01765, 0, 0.0265), (0, 0, 0.0388), masses[1], "flex"),
        JointSpec(f"{f}_3", "y", (-1.571, 1.571), (0, 0, 0.0388), (0, 0, 0.0388), masses[2], "flex"),
        JointSpec(f"{f}_4", "y", (-1.571, 1.571), (0, 0, 0.0388), (0, 0, 0.0255), masses[3], "flex"),
    )


FINGERS: dict[int, tuple[JointSpec, ...]] = {
    1: (
        JointSpec("1_1", "x", (-0.384, 1.344), (-0.0162, 0.019, 0.0128), (0.04195, 0, 0), 0.053, "pose"),
        JointSpec("1_2", "z", (-2.705, 0.0), (0.04195, 0, 0), (0, 0.031, 0), 0.0362, "pose"),
        JointSpec("1_3", "x", (-1.571, 1.571), (0, 0.031, 0), (0, 0.0388, 0), 0.0362, "flex"),
        JointSpec("1_4", "x", (-1.571, 1.571), (0, 0.0388, 0), (0, 0.0363, 0), 0.0505, "flex"),
    ),
    2: _finger(2, (-0.0071, 0.027, 0.0661), (-0.541, 0.349), (0.0, 2.007)),
    3: _finger(3, (-0.0071, 0.0025, 0.0701), (-0.436, 0.436), (0.0, 2.007)),
    4: _finger(4, (-0.0071, -0.022, 0.0621), (-0.262, 0.559), (0.0, 1.920)),
    5: (
        JointSpec("5_1", "z", (0.0, 1.047), (0.0103, -0.0195, 0.0182), (0, -0.028, 0.0381), 0.053, "pose"),
        JointSpec("5_2", "x", (-0.262, 1.571), (0, -0.028, 0.0381), (0, 0, 0.031), 0.0362, "flex"),
        JointSpec("5_3", "y", (-1.571, 1.571), (0, 0, 0.031), (0, 0, 0.0388), 0.0362, "flex"),
        JointSpec("5_4", "y", (-1.571, 1.571), (0, 0, 0.0388), (0, 0, 0.0363), 0.0505, "flex"),
    ),
}
JOINT_NAMES: tuple[str, ...] = tuple(j.name for f in sorted(FINGERS) for j in FINGERS[f])
N_JOINTS = len(JOINT_NAMES)  # 20
FINGER_NAMES = {1: "thumb", 2: "index", 3: "middle", 4: "ring", 5: "little"}
FINGER_NUMBER = {name: f for f, name in FINGER_NAMES.items()}
# Hand links whose contact with the stick is sensed: the thumb's distal link (with its pad), then the
# middle phalanx and distal link of each finger, which is where a wrapped finger meets the shaft.
GRIP_LINKS = ("1_4", "2_3", "2_4", "3_3", "3_4", "4_3", "4_4", "5_3", "5_4")
# The fact sheet's joint torques (robot_specs.md 2d; a third-party listing, unverified): what a
# joint holds continuously, and its peak.
RATED_TORQUE, STALL_TORQUE = 0.4, 2.0


def hand_model(fingers: tuple[int, ...] = tuple(sorted(FINGERS)), name: str = "dg5f",
               title: str = "DG-5F") -> HandModel:
    """The ``HandModel`` of a DG-5F with the fingers ``fingers`` (1 thumb .. 5 little; all five by
    default): its joints in the vendor's order, those fingers' grip links, the thumb-index pinch."""
    specs = [(k, j) for k, f in enumerate(fingers) for j in FINGERS[f]]
    return HandModel(
        name=name, title=title, joint_names=tuple(j.name for _, j in specs),
        finger_names=tuple(FINGER_NAMES[f] for f in fingers), finger_of_joint=tuple(k for k, _ in specs),
        flex_mask=tuple(j.kind == "flex" for _, j in specs), pinch_fingers=("thumb", "index"),
        back_fingers=tuple(FINGER_NAMES[f] for f in fingers if f >= 3),
        grip_links=tuple(link for link in GRIP_LINKS if int(link[0]) in fingers),
        rated_torque=RATED_TORQUE, stall_torque=STALL_TORQUE, default_grip="five_finger")


DG5F_MODEL = hand_model()
# The DG-5F without its little finger (16 joints, 4 fingers): a reduced hand that tests that the
# stage, its observations and the planner take the hand from its model.
DG5F_NO_LITTLE_MODEL = hand_model((1, 2, 3, 4), name="dg5f_no_little", title="DG-5F without the little finger")
BACK_FINGERS = (3, 4, 5)  # middle, ring, little: those that close round the butt
# What the finger strokes need of the hand, in its joint order: each finger's flexion joints (the
# thumb's 1_3 and 1_4, the _2, _3 and _4 of the others) and each joint's finger (0 thumb .. 4 little).
STROKE_FINGERS = DG5F_MODEL.stroke_fingers
