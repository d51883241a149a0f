"""How fast the stage steps, against raw MuJoCo stepping of the same model.

The limit is ``mujoco.mj_step`` on the same model and state for the same number
of physics steps: the env cannot beat it, so ``ratio`` (env physics throughput
over raw) says what composer, the task's hooks and the TorchRL wrapper cost.
``parallel_scaling`` is the throughput of a 2-worker ``ParallelEnv`` over a
1-worker one (goal >= 1.7 on two cores).
"""

from __future__ import annotations

import time

import mujoco
import torch

TASKS = ("unimanual_exercise", "bimanual_song")
DEFAULT_STEPS = 200


ROUNDS = 3


def _env_rate(env, action: torch.Tensor, steps: int) -> float:
    """Control steps per second within one episode (resets are not timed)."""
    td = env.reset()
    td["action"] = action
    steps = min(steps, env.task.n_steps - 2)
    td = env.step(td)["next"]  # warm-up
    td["action"] = action
    t0 = time.perf_counter()
    for _ in range(steps):
        td = env.step(td)["next"]
        td["action"] = action
    return steps / (time.perf_counter() - t0)


def _raw_rate(model, qpos, ctrl, steps: int) -> float:
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    data.ctrl[:] = ctrl
    mujoco.mj_forward(model, data)
    t0 = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    return steps / (time.perf_counter() - t0)


def _parallel_rate(task: str, workers: int, steps: int, hold: torch.Tensor) -> float:
    from dexdrummer.envs.torchrl_env import load_task_config, make_parallel_env

    cfg = load_task_config(name=task)
    env = make_parallel_env(cfg, workers, transforms=False)
    try:
        env.set_seed(0)
        best = 0.0
        for _ in range(ROUNDS):  # within one episode each round; the best round, as the machine wanders
            td = env.reset()
            action = hold.expand(env.action_spec.shape).clone()
            td["action"] = action
            n = min(steps, cfg_steps(cfg) - 2)
            t0 = time.perf_counter()
            for _ in range(n):
                td = env.step(td)["next"]
                td["action"] = action
            best = max(best, workers * n / (time.perf_counter() - t0))
        return best
    finally:
        env.close()


def cfg_steps(cfg) -> int:
    """Control steps in one episode of a task config."""
    from dexdrummer.envs.task import build_score
    from dexdrummer.kit import load_kit_layout

    score, _ = build_score(cfg, load_kit_layout(cfg.kit).piece_names)
    return int((score.end_s + cfg.tail_s) / cfg.control_timestep)


def run(overrides: list[str]) -> dict:
    from dexdrummer.envs.torchrl_env import load_task_config, make_env

    torch.set_num_threads(1)
    steps = DEFAULT_STEPS
    for o in overrides:
        if o.startswith("steps="):
            steps = int(o.split("=", 1)[1])
    result: dict = {}
    for name in TASKS:
        cfg = load_task_config(name=name)
        env = make_env(cfg, seed=0, transforms=False)
        action = env.hold_action()
        n_sub = cfg.n_substeps
        s = env.task.settled
        # This machine's speed wanders: interleave the two measurements and keep the median round.
        rounds = []
        for _ in range(ROUNDS):
            env_rate = _env_rate(env, action, steps)
            raw = _raw_rate(env.physics.model.ptr, s.qpos, s.ctrl, min(steps, env.task.n_steps - 2) * n_sub)
            rounds.append((env_rate * n_sub / raw, env_rate, raw))
        ratio, env_rate, raw = sorted(rounds)[len(rounds) // 2]
        result[name] = {"env_steps_per_s": env_rate, "physics_steps_per_s": raw, "ratio": ratio,
                        "substeps": n_sub, "raw_env_equivalent_steps_per_s": raw / n_sub}
    hold = make_env(load_task_config(name="unimanual_exercise"), transforms=False).hold_action()
    one = _parallel_rate("unimanual_exercise", 1, steps, hold)
    two = _parallel_rate("unimanual_exercise", 2, steps, hold)
    result["parallel_scaling"] = two / one
    result["parallel_env_steps_per_s"] = {"1": one, "2": two}
    return result


def describe(r: dict) -> str:
    lines = []
    for name in TASKS:
        x = r[name]
        lines.append(f"{name}: {x['env_steps_per_s']:.1f} env steps/s ({x['substeps']} physics steps each); raw "
                     f"mj_step {x['physics_steps_per_s']:.0f} steps/s = {x['raw_env_equivalent_steps_per_s']:.1f} "
                     f"env steps/s; ratio {x['ratio']:.2f} (goal >= 0.75)")
    lines.append(f"ParallelEnv 2 workers over 1: {r['parallel_scaling']:.2f}x (goal >= 1.7)")
    return "\n".join(lines)
