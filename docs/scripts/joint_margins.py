"""How far the scripted strokes' arm poses sit from the Panda's joint limits, per piece and hand.

    .venv/bin/python docs/scripts/joint_margins.py [OVERRIDES]

(config overrides, e.g. ``task=unimanual_exercise`` or ``task.kit=PATH`` for a moved kit; the
default is the full kit of ``task=bimanual_song``).

For every piece and hand: the smallest margin (rad) of any arm joint to its limit, and which
joint, at the finger strokes' still pose (``planner.fingers.lift`` above the head) and at the
arm strokes' top and bottom (``grasp-check``'s lift and press), each solved by
``scripted.plan_stroke``. A margin near 0 is a pose the IK clipped at a limit: a real Panda
would stop there (DEVELOPERS.md, "The near, low pieces fold the elbow to its limit").
"""

import sys

import numpy as np

from dexdrummer.config import compose
from dexdrummer.envs.composer_env import make_composer_env
from dexdrummer.envs.grasp_check import DEFAULT_LIFT, DEFAULT_PRESS
from dexdrummer.envs.models import panda
from dexdrummer.envs.scripted import plan_stroke
from dexdrummer.envs.task import HAND_NAMES
from dexdrummer.envs.torchrl_env import task_config_from
from dexdrummer.planning.actions import finger_params


def margin(q: np.ndarray) -> str:
    m = np.minimum(q - panda.Q_MIN, panda.Q_MAX - q)
    return f"{m.min():.3f} (joint {m.argmin() + 1})"


def main(args: list[str]) -> None:
    root = compose(["task=bimanual_song", *args])
    cfg = task_config_from(root)
    env = make_composer_env(cfg, seed=0)
    env.reset()
    task, physics = env.task, env.physics
    still_lift = finger_params(root).lift
    print(f"{cfg.name}, kit {cfg.kit}: the smallest joint margin (rad) of each pose")
    print(f"{'piece':10s} {'hand':5s} {'finger still':>16s} {'arm top':>16s} {'arm bottom':>16s}")
    for piece in task.layout.pieces:
        for hand in range(task.n_hands):
            still = plan_stroke(task, physics, hand, piece, lift=still_lift, press=0.0)
            arm = plan_stroke(task, physics, hand, piece, lift=DEFAULT_LIFT, press=DEFAULT_PRESS)
            print(f"{piece:10s} {HAND_NAMES[hand]:5s} {margin(still.q_top):>16s} {margin(arm.q_top):>16s} "
                  f"{margin(arm.q_bottom):>16s}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
