"""Measure each shipped policy against its planner on today's plan; stamp the ones that hold up.

    python docs/scripts/stamp_policy_fingerprints.py [policies/NAME.pt ...] [--write] [--json OUT.json]

For each policy file (default: every ``policies/*.pt``) this builds the policy's deterministic
evaluation stage from its own config, as ``dexdrummer eval`` does, computes today's fingerprint of
that config (``dexdrummer.agents.fingerprint``: planner config, nominal plan, task, song, code
version), and plays one deterministic episode with the policy and one with the planner alone (the
zero residual) on the same stage. It prints a markdown table of both F1s, the hold ratios and
whether the file's fingerprint (if any) matches today's.

With ``--write``, a policy that plays at least its planner's F1 (and holds its sticks as well) gets
today's fingerprint written into its file; the others are left untouched, to be retrained or
removed. NOTE: the policies in ``policies/`` were trained before fingerprints existed, so their
fingerprint is stamped here, AFTER this measurement on today's plan, not at training: it says
"measured to play at least its planner on this plan", not "trained on exactly this plan". A policy
trained since carries the fingerprint its run wrote (``agents/ppo.py``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import torch

from dexdrummer.agents.checkpoint import load_checkpoint
from dexdrummer.agents.evaluate import episode, policy_on_stage
from dexdrummer.agents.fingerprint import differences, fingerprint

ROOT = Path(__file__).resolve().parents[2]


def measure(path: Path) -> tuple[dict, dict]:
    """(the row of ``path``'s figures, today's fingerprint for its config)."""
    state = load_checkpoint(path)
    run_cfg, env, actor = policy_on_stage(state)
    try:
        today = fingerprint(run_cfg, env)
        policy = episode(env, actor)[0]
        planner = episode(env, None)[0]
    finally:
        env.close()
    trained = state.get("fingerprint")
    match = "none" if trained is None else (", ".join(differences(trained, today)) or "matches")
    row = {"policy": path.name, "song": policy["song"], "f1": policy["f1"], "planner_f1": planner["f1"],
           "held": policy["stick_hold_ratio"], "planner_held": planner["stick_hold_ratio"],
           "n_matched": policy["n_matched"], "planner_n_matched": planner["n_matched"],
           "n_reference": policy["n_reference"], "plan": today["plan"]["sha256"][:12], "fingerprint": match}
    row["keeps"] = row["f1"] >= row["planner_f1"] and row["held"] >= row["planner_held"]
    return row, today


def stamp(path: Path, today: dict) -> None:
    """Writes ``today`` into the policy file as its fingerprint (atomically: a tmp file, then rename)."""
    state = torch.load(path, map_location="cpu", weights_only=False)
    state["fingerprint"] = today
    tmp = path.with_name(f".{path.name}.tmp")
    torch.save(state, tmp)
    tmp.replace(path)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("policies", nargs="*", type=Path)
    parser.add_argument("--write", action="store_true", help="stamp the policies that play at least their planner")
    parser.add_argument("--json", type=Path, default=None, help="also write the rows here")
    args = parser.parse_args(argv)
    paths = args.policies or sorted((ROOT / "policies").glob("*.pt"))
    rows = []
    print("| policy | song | policy F1 | planner F1 | held (policy / planner) | hits matched (policy / planner / score) "
          "| today's plan | file's fingerprint | verdict |")
    print("|---|---|---:|---:|---|---|---|---|---|")
    for path in paths:
        row, today = measure(path)
        rows.append(row)
        verdict = "keep" if row["keeps"] else "below its planner: remove or retrain"
        if row["keeps"] and args.write:
            stamp(path, today)
            verdict += " (stamped)"
        print(f"| {row['policy']} | {row['song']} | {row['f1']:.3f} | {row['planner_f1']:.3f} | {row['held']:.2f} / "
              f"{row['planner_held']:.2f} | {row['n_matched']} / {row['planner_n_matched']} / {row['n_reference']} | "
              f"{row['plan']} | {row['fingerprint']} | {verdict} |", flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
