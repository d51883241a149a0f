"""The contact curriculum: no hits while contact is off, hits again after the switch."""

import numpy as np
import torch

from dexdrummer.description.panda import SERVO_LAG_S
from dexdrummer.envs.scripted import plan_stroke, stroke_targets
from dexdrummer.envs.torchrl_env import load_task_config, make_env
from dexdrummer.rewards.curriculum import ContactCurriculum


def test_sticks_pass_through_until_the_switch_then_hit():
    env = make_env(load_task_config(name="unimanual_exercise"), seed=0)
    # 2.75 s of 20 Hz frames: the switch comes with the stick at the top of a stroke (a stick inside
    # a head when contact returns is pushed out by the contact, which is not what this tests).
    curriculum = ContactCurriculum(disable_for_frames=55)
    env.append_transform(curriculum)
    td = env.reset()
    task, physics = env.base_env.task, env.base_env.physics
    stroke = plan_stroke(task, physics, 0, "snare")
    hold = env.base_env.hold_action()
    hits_per_step, contact = [], []
    for k in range(120):  # strikes every 0.5 s from t = 0.5 s
        q = stroke_targets(stroke, np.array([(k + 1) * 0.05]), 2.0, 0.8 * SERVO_LAG_S)[0]
        action = hold.clone()
        action[:7] = torch.as_tensor(task.normalise_arm(q[None])[0], dtype=torch.float32)
        td["action"] = action
        td = env.step(td)["next"]
        hits_per_step.append(int(td["info", "n_step_hits"]))
        contact.append(bool(td["info", "stick_kit_contact"]))
    assert curriculum.frames == 120
    assert not any(contact[:55]) and all(contact[55:])
    assert sum(hits_per_step[:55]) == 0, "with contact off the stick passes through the head"
    assert sum(hits_per_step[55:]) >= 5, "after the switch the strikes register again"


def test_the_switch_reaches_every_worker_and_counts_all_their_frames():
    from torchrl.envs import TransformedEnv

    from dexdrummer.envs.torchrl_env import make_parallel_env

    env = TransformedEnv(make_parallel_env(load_task_config(name="unimanual_exercise"), 2),
                         ContactCurriculum(disable_for_frames=4))
    try:
        td = env.reset()
        seen = []
        for _ in range(4):
            td["action"] = torch.zeros(2, 27)
            td = env.step(td)["next"]
            seen.append(td["info", "stick_kit_contact"].reshape(-1).tolist())
        # Two workers, two frames a step: off for the first two steps, then on in both.
        assert seen == [[False, False], [False, False], [True, True], [True, True]]
        assert env.transform.frames == 8
    finally:
        env.close()


def test_curriculum_frames_survive_a_checkpoint():
    a = ContactCurriculum(disable_for_frames=100)
    a.frames = 42
    b = ContactCurriculum(disable_for_frames=100)
    b.load_state_dict(a.state_dict())
    assert b.frames == 42 and not b.contact
