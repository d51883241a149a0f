"""The hand comes from one ``HandModel`` (``task.hand``): a reduced hand, the DG-5F without its
little finger (16 joints, 4 fingers), builds, settles, plays, and shrinks the stage's action and
observations by its 4 missing joints per hand."""

import numpy as np
import pytest

from dexdrummer.config import ConfigError, compose

SHORT = ["task=unimanual_exercise", "song=exercise_240", "segment.duration_s=1.0"]
REDUCED = "dg5f_no_little"


def _task_config(hand: str, *overrides: str):
    from dexdrummer.envs.torchrl_env import task_config_from

    return task_config_from(compose([*SHORT, f"task.hand={hand}", *overrides]))


@pytest.fixture(scope="module")
def stages():
    from dexdrummer.envs.torchrl_env import make_env

    envs = {hand: make_env(_task_config(hand), seed=0) for hand in ("dg5f", REDUCED)}
    for env in envs.values():
        env.reset()
    yield envs
    for env in envs.values():
        env.close()


def test_the_hand_models_differ_by_the_little_finger():
    from dexdrummer.envs.models.hands import hand_model

    full, reduced = hand_model("dg5f"), hand_model(REDUCED)
    assert (full.n_joints, reduced.n_joints) == (20, 16)
    assert reduced.finger_names == ("thumb", "index", "middle", "ring") and reduced.back_fingers == ("middle", "ring")
    assert reduced.joint_names == full.joint_names[:16] and reduced.flex_mask == full.flex_mask[:16]
    assert reduced.stroke_fingers.n_joints == 16 and "little" not in reduced.stroke_fingers.flexion


def test_the_reduced_hand_shrinks_the_action_and_observations_by_its_joints(stages):
    full, reduced = stages["dg5f"], stages[REDUCED]
    dims = {hand: env.base_env.task.observation_dims() for hand, env in stages.items()}
    assert dims["dg5f"]["hand_qpos"] - dims[REDUCED]["hand_qpos"] == 4  # one hand
    assert {k: v for k, v in dims[REDUCED].items() if k != "hand_qpos"} == \
        {k: v for k, v in dims["dg5f"].items() if k != "hand_qpos"}
    assert full.action_spec.shape[-1] - reduced.action_spec.shape[-1] == 4
    assert full.observation_spec["observation"].shape[-1] - reduced.observation_spec["observation"].shape[-1] == 4
    task, physics = reduced.base_env.task, reduced.base_env.physics
    assert physics.model.nu == 7 + 16 and len(task.hands[0].joints) == 16
    assert task.hand_joint_qadr.shape == (1, 16) and task.hand_range.shape == (1, 16, 2)
    assert task.finger_contact_fraction().shape == (1, 4)
    assert len(task.grasp_spec.squeeze_torque) == 4 and task.grasp_spec.hand_qpos.shape == (16,)


def test_the_reduced_hand_settles_with_the_grip_of_its_fingers(stages):
    task, physics = stages[REDUCED].base_env.task, stages[REDUCED].base_env.physics
    settled = task.settled
    assert settled.hand_targets.shape == (1, 16)
    assert settled.settle_move_m.max() < 0.005  # the stick stays in the palm while the fingers close
    assert task.stick_held(physics).all()
    # The default grip's per-finger values, the little finger's left out.
    full = stages["dg5f"].base_env.task.grasp_spec
    assert task.grasp_spec.squeeze_torque == full.squeeze_torque[:4] and task.grasp_spec.flex_kp == full.flex_kp[:4]


@pytest.mark.parametrize("stroke", ["fingers", "arm"])
def test_the_planner_plays_a_few_steps_with_the_reduced_hand(stroke):
    from dexdrummer.envs.composer_env import make_composer_env
    from dexdrummer.envs.nominal import nominal_for
    from dexdrummer.planning.actions import planner_settings

    cfg = compose([*SHORT, f"task.hand={REDUCED}", f"planner.stroke={stroke}"])
    task_cfg = _task_config(REDUCED, f"planner.stroke={stroke}")
    env = make_composer_env(task_cfg, seed=0)
    env.reset()
    task, physics = env.task, env.physics
    nominal = nominal_for(task, physics, planner_settings(cfg))
    assert nominal.hand.shape[1:] == (1, 16)  # finger targets (and a finger stroke's offsets) 16 wide
    if stroke == "fingers":
        assert np.ptp(nominal.hand[:, 0], axis=0).max() > 0.05  # the fingers stroke
    hold = task.hold_action().reshape(1, -1)
    assert hold.shape == (1, 7 + 16)
    for k in range(1, 6):
        arm, hand = nominal.at(k)
        action = hold.copy()
        action[:, :7], action[:, 7:] = task.normalise_arm(arm), task.normalise_hand(hand)
        env.step(np.clip(action, -1.0, 1.0).reshape(-1))
    assert task.step_index == 5 and task.stick_held(physics).all()


def test_an_unknown_hand_is_refused_in_one_line():
    with pytest.raises(ConfigError) as err:
        _task_config("shadow")
    assert str(err.value) == "task.hand: unknown hand 'shadow' (hands: dg5f, dg5f_no_little)"


def test_a_grip_file_without_a_joint_of_the_hand_is_refused(tmp_path):
    from dexdrummer.envs.grasp import CONF_DIR, load_grasp

    text = (CONF_DIR / "five_finger.yaml").read_text()
    grip = tmp_path / "grip.yaml"
    grip.write_text(text.replace('  "4_4": 1.4329\n', ""))
    with pytest.raises(ConfigError, match=r"hand_qpos lacks joints \['4_4'\]"):
        load_grasp(str(grip), REDUCED)
    grip.write_text(text.replace('  "5_4": 1.3655\n', ""))  # the reduced hand has no 5_4
    assert load_grasp(str(grip), REDUCED).hand_qpos.shape == (16,)
