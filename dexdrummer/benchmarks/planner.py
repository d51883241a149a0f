"""How long planning takes, against the song's own duration.

The limit is the song: a plan should take well under the time it takes to play
(the goal is a tenth of it on one core). Each stage is timed on its own: hand
assignment, stick primitives, and the arm optimiser (both arms).
"""

from __future__ import annotations

import time

SONGS = ("rock_easy", "rock_hard")


def run(overrides: list[str]) -> dict:
    from dexdrummer.config import compose
    from dexdrummer.envs.config import task_config_from

    # The configs first: a bad override is refused before torch and the simulator are imported.
    configs = {song: compose(["task=bimanual_song", f"song={song}", *overrides]) for song in SONGS}
    tasks = {song: task_config_from(cfg) for song, cfg in configs.items()}
    import torch

    from dexdrummer.envs.nominal import arm_plan_for
    from dexdrummer.envs.torchrl_env import make_env
    from dexdrummer.planning.actions import arm_costs

    torch.set_num_threads(1)
    result = {}
    for song in SONGS:
        cfg = configs[song]
        env = make_env(tasks[song], seed=0, transforms=False)
        env.reset()
        task, physics = env.task, env.physics
        # The task's own planning steps, each timed: the plan they make is the one the stage plays.
        inputs = task.plan_inputs(physics)
        t0 = time.perf_counter()
        hands = task.plan_hands(inputs)
        t1 = time.perf_counter()
        task.plan_sticks(inputs, hands)
        t2 = time.perf_counter()
        arm_plan_for(task, physics, arm_costs(cfg))
        t3 = time.perf_counter()
        duration = task.episode_s
        result[song] = {"plan_time_s": t3 - t0, "song_duration_s": duration, "fraction": (t3 - t0) / duration,
                        "hands_s": t1 - t0, "primitives_s": t2 - t1, "optimiser_s": t3 - t2}
    return result


def describe(r: dict) -> str:
    return "\n".join(f"{song}: planned in {x['plan_time_s']:.2f} s for {x['song_duration_s']:.1f} s of song = "
                     f"{x['fraction']:.3f} of its duration (goal < 0.1): hands {x['hands_s'] * 1000:.0f} ms, "
                     f"primitives {x['primitives_s'] * 1000:.0f} ms, optimiser {x['optimiser_s']:.2f} s"
                     for song, x in r.items())
