"""Checkpoints: everything a run needs to continue or to be evaluated, in one ``torch.save``."""

from __future__ import annotations

from pathlib import Path

import torch

from dexdrummer.errors import DexDrummerError


class CheckpointError(DexDrummerError):
    """A missing or unreadable checkpoint."""


def save_checkpoint(out: Path, frames: int, actor, critic, optim, env, cfg) -> Path:
    """``checkpoints/step_N.pt`` and a copy as ``checkpoints/last.pt``."""
    from omegaconf import OmegaConf

    from dexdrummer.agents.setup import vecnorm_of
    from dexdrummer.rewards import ContactCurriculum

    state = {"frames": frames, "actor": actor.state_dict(), "critic": critic.state_dict(),
             "optim": optim.state_dict(), "vecnorm": vecnorm_of(env).state_dict(),
             "config": OmegaConf.to_container(cfg, resolve=True)}
    for t in env.transform:
        if isinstance(t, ContactCurriculum):
            state["curriculum"] = t.state_dict()
    folder = out / "checkpoints"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"step_{frames}.pt"
    tmp = folder / ".last.pt.tmp"
    torch.save(state, path)
    torch.save(state, tmp)
    tmp.replace(folder / "last.pt")  # atomic: a run killed mid-save keeps its previous last.pt
    return path


def load_checkpoint(path: str | Path) -> dict:
    path = Path(path)
    if path.is_dir():
        path = path / "checkpoints" / "last.pt"
    if not path.is_file():
        raise CheckpointError(f"no checkpoint at {path}")
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as exc:  # torch raises many kinds for a corrupt file
        raise CheckpointError(f"{path}: not a readable checkpoint ({type(exc).__name__})") from None
    missing = {"frames", "actor", "critic", "vecnorm", "config"} - set(state) if isinstance(state, dict) else {"all"}
    if missing:
        raise CheckpointError(f"{path}: not a dexdrummer checkpoint (missing {', '.join(sorted(missing))})")
    return state
