"""``drift.png``: how far each stick's fulcrum slid from where it settled in the palm, over the
performance, with the first step each stick was not held marked. Where a long song loses its
stick, this shows whether it crept out slowly or went at once."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dexdrummer.performance.record import first_loss_s

HAND_COLOURS = ("tab:blue", "tab:purple")  # right, left (HAND_NAMES order)
# The "held" radius is drawn when the drift comes within this share of it; a performance that
# drifts a millimetre would otherwise be a flat line under a 20 mm threshold.
SHOW_RADIUS_FROM = 0.4


def drift_png(drift: np.ndarray, held: np.ndarray, task, path: Path) -> Path:
    """Each hand's fulcrum drift (mm) against episode time, from a performance's record."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dexdrummer.envs.stage_binding import HAND_NAMES

    dt = task.cfg.control_timestep
    drift_mm = np.asarray(drift, dtype=np.float64).reshape(-1, task.n_hands) * 1000.0  # (0, n) when nothing was played
    t = (np.arange(len(drift_mm)) + 1) * dt  # the end of each control step, when drift was measured
    radius_mm = task.grasp_spec.held_radius * 1000.0
    losses = first_loss_s(held, dt)
    fig, ax = plt.subplots(figsize=(11, 3.6))
    summary = []
    for h in range(drift_mm.shape[1]):
        name, colour = HAND_NAMES[h], HAND_COLOURS[h % len(HAND_COLOURS)]
        peak = drift_mm[:, h].max() if len(drift_mm) else 0.0
        ax.plot(t, drift_mm[:, h], color=colour, linewidth=1.0, label=f"{name} hand (max {peak:.1f} mm)")
        lost = losses[h] if h < len(losses) else None
        if lost is not None:
            k = int(round(lost / dt)) - 1
            ax.axvline(lost, color=colour, linestyle=":", linewidth=1.2)
            ax.plot([lost], [drift_mm[k, h]], marker="X", markersize=10, color=colour, markeredgecolor="black",
                    linestyle="none", label=f"{name} stick first lost at {lost:.2f} s")
        summary.append(f"{name} {'first lost at %.2f s' % lost if lost is not None else 'held throughout'}")
    top = float(drift_mm.max()) if drift_mm.size else 0.0
    if top >= SHOW_RADIUS_FROM * radius_mm:
        ax.axhline(radius_mm, color="grey", linestyle="--", linewidth=1.0,
                   label=f"held radius ({radius_mm:g} mm)")
    end_s = task.n_steps * dt
    if len(t) < task.n_steps:  # a dropped stick ended the episode (task.terminate_on_drop)
        ended = t[-1] if len(t) else 0.0
        ax.axvspan(ended, end_s, color="0.9", label=f"not played: the episode ended at {ended:.2f} s")
    ax.set_xlim(0.0, max(end_s, t[-1] if len(t) else dt))
    ax.set_ylim(0.0, max(top * 1.15, 0.1))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("fulcrum drift (mm)")
    # Two lines: a Groove file's name alone fills half the width.
    ax.set_title(f"{task.score.name}: fulcrum drift from the settled grasp, in the palm frame\n"
                 f"{'; '.join(summary)} (held: within {radius_mm:g} mm and pinched)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8, framealpha=0.85)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
