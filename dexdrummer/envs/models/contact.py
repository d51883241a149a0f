"""Contact settings shared by the models: who touches whom, and how.

Collision filtering is by bit masks, so that a contact exists only where it
matters (the grasp, the strikes, the arm against the kit) and the hand's
self-collisions are off, as the grasp probe recommends. Two geoms collide when
``(contype1 & conaffinity2) or (contype2 & conaffinity1)``.
"""

STICK_BIT = 1
HAND_BIT = 2
KIT_BIT = 4
ARM_BIT = 8

STICK = dict(contype=STICK_BIT, conaffinity=HAND_BIT | KIT_BIT)
HAND = dict(contype=HAND_BIT, conaffinity=STICK_BIT)
KIT = dict(contype=KIT_BIT, conaffinity=STICK_BIT | ARM_BIT)
ARM = dict(contype=ARM_BIT, conaffinity=KIT_BIT)
VISUAL = dict(contype=0, conaffinity=0, group=1)
# The contact curriculum turns stick-kit contact off by clearing these bits at run time.
STICK_NO_KIT = dict(contype=STICK_BIT, conaffinity=HAND_BIT)
KIT_NO_STICK = dict(contype=KIT_BIT, conaffinity=ARM_BIT)

# Hand-stick contacts (grasp_probe.md, round two): torsional and rolling friction against the
# stick rolling out of the grip, stiff pads so it does not sink in. The torsional coefficient
# (a length: the largest torque about the contact normal per newton) belongs to the grip, since
# it is the pad's contact patch and it decides whether the stick can pivot in the fulcrum:
# ``GraspSpec.pad_torsion`` replaces it on the stage (``set_grip_contacts``), and ``pad_rolling`` the
# rolling one.
GRIP = dict(condim=6, friction=(1.0, 0.01, 0.005), solref=(0.002, 1.0), solimp=(0.99, 0.999, 0.001, 0.5, 2))


def grip_solref(timestep: float) -> tuple[float, float]:
    """The hand-stick contacts' solref for a physics step: the stiffest MuJoCo accepts (it clamps
    the time constant to twice the step). Stiffer pads creep less: a 0.5 ms step with 1 ms pads
    took grasp-check's drift over 20 s from 16.9 to 5.8 mm (docs/notes/developers_log.md)."""
    return (2.0 * timestep, GRIP["solref"][1])


def set_grip_contacts(geoms, timestep: float, torsion: float | None = None, rolling: float | None = None) -> None:
    """Gives the hand-stick geoms among ``geoms`` (MJCF elements, those built with ``GRIP``) the
    stiffest pads for ``timestep`` and, when given, the grip's torsional and rolling friction (m).
    MuJoCo takes the larger coefficient of the two geoms, so both the hand's and the stick's are set."""
    for geom in geoms:
        if geom.solref is None or tuple(geom.solref) != GRIP["solref"]:
            continue
        geom.solref = grip_solref(timestep)
        slide, spin, roll = geom.friction
        geom.friction = (slide, spin if torsion is None else torsion, roll if rolling is None else rolling)


def soften_contacts(model, geom_ids, timeconst: float) -> None:
    """Gives the geoms ``geom_ids`` of a compiled model (``mujoco.MjModel``; a hand's back-finger
    links) contacts of time constant ``timeconst`` (s) with the stick: a pad that yields, where the
    grip's stiff default chatters. A geom of higher priority sets all of a contact's parameters
    (solref, solimp, friction, condim), so these links' friction must follow the stick's where it
    is varied (``SongTask`` takes the larger of the two, as MuJoCo does between equals)."""
    model.geom_solref[geom_ids] = (float(timeconst), GRIP["solref"][1])
    model.geom_priority[geom_ids] = SOFT_PRIORITY


SOFT_PRIORITY = 2  # above the stick's 0 (and the drum heads' 1, which a hand never touches)


# Drum heads (robot_specs.md section 4): about 4 ms of contact and a restitution near 0.6.
# priority makes the head's settings win over the stick's in stick-head contacts.
HEAD = dict(condim=3, friction=(0.6, 0.005, 0.0001), solref=(0.008, 0.16), solimp=(0.95, 0.99, 0.001),
            priority=1)
CYMBAL = dict(condim=3, friction=(0.4, 0.005, 0.0001), solref=(0.006, 0.3), solimp=(0.95, 0.99, 0.001),
              priority=1)

# Physics options of the recipe that held a stick through strikes. One noslip iteration, not five:
# on the five-finger grip noslip was 80 % of mj_step (the exercise played at 135 control steps/s
# with 5, 252 with 1, 323 with 0), and 1 holds as 5 did (play-all held 1.0 on all 22, Hard F1
# 0.86-1.0, arm strokes drift 8.2-9.5 mm against 8.3-9.5 mm, finger strokes 4.6-5.6 mm at 2 Hz),
# where 0 let the arm strokes drift 10.7 mm and lose two of 38 strikes (docs/notes/developers_log.md).
PHYSICS_OPTIONS = dict(timestep=0.001, integrator="implicitfast", cone="elliptic", noslip_iterations=1,
                       impratio=1)


def add_position_servo(root, name: str, joint, kp: float, kv: float, ctrlrange, force: float):
    """A position servo as MuJoCo's ``general`` actuator (Menagerie's form): force =
    kp (target - q) - kv qdot, clipped to +-force. Its gains live in ``gainprm``/``biasprm``,
    where the grasp's relock and the gain variation change them at run time."""
    return root.actuator.add("general", name=name, joint=joint, biastype="affine", gainprm=(kp,),
                             biasprm=(0, -kp, -kv), ctrlrange=tuple(ctrlrange), ctrllimited=True,
                             forcerange=(-force, force), forcelimited=True)
