"""Policy fingerprints: what a policy was trained on, so that playing it on another plan is not silent.

A residual policy learns a correction to one nominal plan (``envs.nominal``: the arm commands and
the finger targets per control step). When the planner, the task or the song changes, the plan it
corrects is no longer there and the policy may play below the planner alone. Every checkpoint and
policy file therefore carries ``"fingerprint"``:

- ``planner``: the run's resolved ``planner`` block and its hash;
- ``plan``: a hash of the nominal plan's arrays of the run's deterministic evaluation stage (what
  ``eval`` builds), rounded to ``PLAN_TOLERANCE_RAD`` so that last-bit floating-point differences
  between hosts keep it, and a ``signature`` (a few seeded random projections of the arrays) that
  forgives the rare value that a host's rounding puts across a grid boundary;
- ``task``: the task's name and the hash of its config block (its song excepted);
- ``song``: its name and a hash of the score the stage plays (hit times and pieces);
- ``code``: ``dexdrummer.__version__`` and the git commit where there is one (informational:
  never compared).

``eval`` and ``play policy=`` compute today's fingerprint for the run's config (``check``): a policy
whose fingerprint differs is played with one warning, or refused with ``--strict``.
"""

from __future__ import annotations

import hashlib
import json
import logging

import numpy as np

from dexdrummer.errors import DexDrummerError

log = logging.getLogger(__name__)

FINGERPRINT_VERSION = 1
PLAN_TOLERANCE_RAD = 1e-6  # the grid the plan's arrays are rounded to before hashing
SIGNATURE_SIZE = 8  # random projections of the plan; each moves by about the rms change of the arrays
SCORE_TOLERANCE_S = 1e-6
# What differs, in the order the warning names it.
PARTS = ("planner", "plan", "task", "song")
PART_NAMES = {"planner": "planner config", "plan": "plan", "task": "task", "song": "song"}


class FingerprintMismatch(DexDrummerError):
    """A policy played on a plan other than the one it was trained on, with ``strict``."""


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def config_hash(block) -> str:
    """The hash of a plain (resolved) config block: its JSON with sorted keys."""
    return _digest(json.dumps(block, sort_keys=True, default=str).encode())


def rounded_hash(arrays, tolerance: float = PLAN_TOLERANCE_RAD) -> str:
    """The hash of ``arrays`` rounded to multiples of ``tolerance``, with their shapes."""
    h = hashlib.sha256()
    for a in arrays:
        a = np.asarray(a, dtype=np.float64)
        h.update(repr(a.shape).encode())
        grid = np.round(a / tolerance).astype(np.int64)
        h.update(np.ascontiguousarray(grid).tobytes())
    return h.hexdigest()


def plan_signature(arrays, size: int = SIGNATURE_SIZE) -> list[float]:
    """``size`` projections of the arrays (flattened, concatenated) on seeded unit-variance random
    directions scaled by 1/sqrt(n): each changes by about the rms change of the values."""
    x = np.concatenate([np.asarray(a, dtype=np.float64).ravel() for a in arrays])
    w = np.random.default_rng(0).standard_normal((size, x.size)) / np.sqrt(max(x.size, 1))
    return [float(v) for v in w @ x]


def plan_fingerprint(arm: np.ndarray, hand: np.ndarray) -> dict:
    """The ``plan`` part of a fingerprint for a nominal's arm commands and finger targets."""
    arrays = (arm, hand)
    return {"sha256": rounded_hash(arrays), "tolerance_rad": PLAN_TOLERANCE_RAD,
            "shapes": [list(np.shape(a)) for a in arrays], "signature": plan_signature(arrays)}


def score_hash(hits) -> str:
    """The hash of a score's hits (time, piece), times rounded to ``SCORE_TOLERANCE_S``."""
    rows = [[int(round(h.time_s / SCORE_TOLERANCE_S)), str(h.piece)] for h in hits]
    return _digest(json.dumps(rows).encode())


def code_version() -> dict:
    """``dexdrummer.__version__`` and the git commit of the checkout it runs from, if any."""
    import subprocess

    from dexdrummer.paths import CHECKOUT
    from dexdrummer.version import __version__

    commit = None
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=CHECKOUT, capture_output=True,
                             text=True, timeout=5)
        commit = out.stdout.strip() or None if out.returncode == 0 else None
    except (OSError, subprocess.SubprocessError):
        pass
    return {"version": __version__, "commit": commit}


def residual_of(env):
    """The ``ResidualAction`` among a (transformed) env's transforms."""
    from dexdrummer.agents.residual import ResidualAction

    for t in env.transform:
        if isinstance(t, ResidualAction):
            return t
    raise RuntimeError("no residual action in this env")


def fingerprint(cfg, env) -> dict:
    """The fingerprint of a run's config ``cfg`` on its deterministic evaluation stage ``env``
    (``make_eval_env``: one stage with the residual action on the planner's nominal)."""
    from omegaconf import OmegaConf

    arm, hand = residual_of(env).plan_arrays[0]
    task = env.base_env.task
    planner = OmegaConf.to_container(cfg.planner, resolve=True) if cfg.get("planner") is not None else None
    task_block = OmegaConf.to_container(cfg.task, resolve=True)
    task_block.pop("song", None)  # the song's own part says whether it changed
    return {"version": FINGERPRINT_VERSION,
            "planner": {"config": planner, "sha256": config_hash(planner)},
            "plan": plan_fingerprint(arm, hand),
            "task": {"name": task_block.get("name"), "sha256": config_hash(task_block)},
            "song": {"name": str(task.cfg.song), "n_hits": len(task.score.hits), "sha256": score_hash(task.score.hits)},
            "code": code_version()}


def same_plan(trained: dict, today: dict) -> bool:
    """The same plan: the same rounded hash, or (a host's rounding having put a value across the
    grid) the same shapes and signatures within the tolerance."""
    if trained.get("sha256") == today.get("sha256"):
        return True
    if trained.get("shapes") != today.get("shapes") or not trained.get("signature"):
        return False
    tol = float(trained.get("tolerance_rad", PLAN_TOLERANCE_RAD))
    return bool(np.max(np.abs(np.subtract(trained["signature"], today["signature"]))) <= tol)


def differences(trained: dict, today: dict) -> dict[str, str]:
    """The parts (``PARTS``) in which two fingerprints differ, each with what it was and is."""
    diff = {}
    if trained.get("planner", {}).get("sha256") != today["planner"]["sha256"]:
        diff["planner"] = f"planner {_short(trained.get('planner'))} now {_short(today['planner'])}"
    if not same_plan(trained.get("plan", {}), today["plan"]):
        diff["plan"] = f"plan {_short(trained.get('plan'))} now {_short(today['plan'])}"
    t_task, n_task = trained.get("task", {}), today["task"]
    if t_task.get("name") != n_task["name"] or t_task.get("sha256") != n_task["sha256"]:
        diff["task"] = f"task {t_task.get('name')} {_short(t_task)} now {n_task['name']} {_short(n_task)}"
    t_song, n_song = trained.get("song", {}), today["song"]
    if t_song.get("name") != n_song["name"] or t_song.get("sha256") != n_song["sha256"]:
        diff["song"] = (f"song {t_song.get('name')} ({t_song.get('n_hits')} hits) now {n_song['name']} "
                        f"({n_song['n_hits']} hits)")
    return diff


def _short(part) -> str:
    return str((part or {}).get("sha256") or "?")[:8]


def check(state: dict, today: dict, name: str, strict: bool = False) -> dict[str, str]:
    """Compares a checkpoint's fingerprint (``state["fingerprint"]``) with ``today``'s: one warning
    when they differ or it has none; with ``strict`` a ``FingerprintMismatch`` instead. Returns the
    differences (``{"fingerprint": ...}`` for a policy without one)."""
    trained = state.get("fingerprint")
    if trained is None:
        message = (f"policy {name} has no fingerprint (a file from before fingerprints): nothing says it was "
                   "trained on today's plan; retrain it, or --strict to refuse")
        diff = {"fingerprint": "none"}
    else:
        diff = differences(trained, today)
        if not diff:
            return {}
        parts = " / ".join(PART_NAMES[p] for p in PARTS if p in diff)
        message = (f"policy {name} was trained on another plan: {parts} differ ({'; '.join(diff.values())}); "
                   "it corrects a plan that is no longer there: retrain it, or --strict to refuse")
    if strict:
        raise FingerprintMismatch(message.replace("retrain it, or --strict to refuse", "refused (--strict)"))
    log.warning("%s", message)
    return diff
