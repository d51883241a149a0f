"""Checkpoints: everything a run needs to continue or to be evaluated, in one ``torch.save``.

A run's ``checkpoints/`` holds ``step_N.pt`` and ``last.pt`` (the latest) on the checkpoint
schedule and ``best.pt``, the state at its best evaluation (``evaluations.score``: the
deterministic F1, ties broken by the hold ratio), with that evaluation's figures under
``"evaluation"``. A policy file (``save_policy``) is a checkpoint without the value network and
the optimiser: enough to evaluate, not to resume. Every one of them carries the run's
``"fingerprint"`` (``agents.fingerprint``: the planner config, plan, task and song it was trained
on), which ``eval`` compares with today's.
"""

from __future__ import annotations

from pathlib import Path

from dexdrummer.errors import DexDrummerError

# What every checkpoint holds; a training checkpoint (one a run can resume from) also the critic
# and the optimiser.
POLICY_KEYS = ("frames", "actor", "vecnorm", "config")
TRAINING_KEYS = (*POLICY_KEYS, "critic", "optim")


class CheckpointError(DexDrummerError):
    """A missing or unreadable checkpoint."""


def checkpoint_state(frames: int, actor, critic, optim, env, cfg, fingerprint: dict | None = None) -> dict:
    """What a checkpoint holds: the networks, the optimiser, the normaliser, the curriculum, the config
    and the run's ``fingerprint`` (``agents.fingerprint``)."""
    from omegaconf import OmegaConf

    from dexdrummer.agents.setup import vecnorm_of
    from dexdrummer.rewards import ContactCurriculum

    state = {"frames": frames, "actor": actor.state_dict(), "critic": critic.state_dict(),
             "optim": optim.state_dict(), "vecnorm": vecnorm_of(env).state_dict(),
             "config": OmegaConf.to_container(cfg, resolve=True)}
    if fingerprint is not None:
        state["fingerprint"] = fingerprint
    for t in env.transform:
        if isinstance(t, ContactCurriculum):
            state["curriculum"] = t.state_dict()
    return state


def _save_atomic(state: dict, path: Path) -> None:
    """A run killed mid-save keeps the previous file."""
    import torch

    tmp = path.with_name(f".{path.name}.tmp")
    torch.save(state, tmp)
    tmp.replace(path)


def save_checkpoint(out: Path, frames: int, actor, critic, optim, env, cfg, fingerprint: dict | None = None) -> Path:
    """``checkpoints/step_N.pt`` and a copy as ``checkpoints/last.pt``."""
    import torch

    state = checkpoint_state(frames, actor, critic, optim, env, cfg, fingerprint)
    folder = out / "checkpoints"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"step_{frames}.pt"
    torch.save(state, path)
    _save_atomic(state, folder / "last.pt")
    return path


def save_best(out: Path, state: dict, evaluation: dict) -> Path:
    """``checkpoints/best.pt``: ``state`` (``checkpoint_state``) with the evaluation that made it best."""
    folder = out / "checkpoints"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "best.pt"
    _save_atomic({**state, "evaluation": evaluation}, path)
    return path


def checkpoint_file(path: str | Path, prefer: str = "last") -> Path:
    """The file ``path`` names: itself, or in a run directory ``checkpoints/last.pt`` (``prefer="last"``:
    what a resumed run continues) or ``checkpoints/best.pt`` (``prefer="best"``: the run's policy,
    what ``eval`` plays; ``last.pt`` when the run has none, as a run from before best.pt)."""
    path = Path(path)
    if not path.is_dir():
        return path
    folder = path / "checkpoints"
    if prefer == "best" and (folder / "best.pt").is_file():
        return folder / "best.pt"
    return folder / "last.pt"


def existing_checkpoint(path: str | Path, prefer: str = "last") -> Path:
    """The file ``path`` names (``checkpoint_file``), or a ``CheckpointError`` if there is none."""
    path = checkpoint_file(path, prefer)
    if not path.is_file():
        raise CheckpointError(f"no checkpoint at {path}")
    return path


def load_checkpoint(path: str | Path, prefer: str = "last", keys=POLICY_KEYS) -> dict:
    """The checkpoint at ``path`` (``checkpoint_file``), which must hold ``keys``."""
    path = existing_checkpoint(path, prefer)
    import torch  # here, not on import: a missing checkpoint is refused before torch is imported

    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as exc:  # torch raises many kinds for a corrupt file
        raise CheckpointError(f"{path}: not a readable checkpoint ({type(exc).__name__})") from None
    if not isinstance(state, dict) or not set(POLICY_KEYS) <= set(state):
        missing = sorted(set(POLICY_KEYS) - set(state)) if isinstance(state, dict) else ["all"]
        raise CheckpointError(f"{path}: not a dexdrummer checkpoint (missing {', '.join(missing)})")
    missing = sorted(set(keys) - set(state))
    if missing:
        raise CheckpointError(f"{path}: a policy file (no {', '.join(missing)}): it can be evaluated, not "
                              "trained on; give the run's checkpoint")
    return state


def save_policy(state: dict, path: str | Path, source: str | None = None) -> Path:
    """A policy file: ``state``'s policy, normaliser, config, frames, evaluation and fingerprint,
    without the value network and the optimiser (a fifth of a 3 x 512 checkpoint's size)."""
    path = Path(path)
    if path.is_dir():
        raise CheckpointError(f"{path} is a directory: out= names the policy file to write (e.g. policies/NAME.pt)")
    policy = {k: state[k] for k in POLICY_KEYS}
    policy["kind"] = "policy"
    for key in ("evaluation", "fingerprint"):
        if key in state:
            policy[key] = state[key]
    if source is not None:
        policy["source"] = source
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        _save_atomic(policy, path)
    except OSError as exc:
        raise CheckpointError(f"{path}: cannot write ({exc.strerror})") from None
    return path
