"""A small search for a sturdier slow finger stroke: candidates scored by their worst case over perturbations.

Each candidate changes the default stroke's slow form (``planner.fingers``: ``lead_s``, ``shape``,
``lift``; the 4 Hz strokes use the fast form alone, so they are untouched) and is measured at 2 Hz
under each of ``perturbation.table_cases()`` (or the first ``--cases``), scored by the worst
normalised margin of issue 13's goals over the cases (``margin``: 0 on a goal's edge, negative
below it). Run from the repository root:

    python docs/scripts/finger_stroke_robust_search.py --task unimanual_exercise --duration 12 \
        --lead=-0.0677,-0.072,-0.063 --shape=1.382,1.30,1.45 --cases 0,1,2,12 --workers 2

A candidate found here replaces the default only if it keeps every unperturbed figure of docs/grip.md's
table (both tasks, both rates, 20 s, and the play rows).
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import sys
from dataclasses import replace
from multiprocessing import get_context

os.environ.setdefault("MUJOCO_GL", "egl")


def margin(report) -> float:
    """The worst of issue 13's goals, each as a relative margin (0 at its edge)."""
    from dexdrummer.envs import finger_robustness as g

    c = report.finger_contact_fraction
    if report.hold_ratio < g.HOLD_GOAL:  # held or not: no margin above 1.0 to weigh
        return report.hold_ratio - g.HOLD_GOAL - 1.0
    return min((report.tip_peak_to_peak_mm - g.SWING_GOAL_MM[report.rate_hz]) / g.SWING_GOAL_MM[report.rate_hz],
               (report.single_hit_cycles / report.cycles - g.ONE_HIT_GOAL) / (1.0 - g.ONE_HIT_GOAL),
               (report.impact_speed_mean - g.IMPACT_GOAL_M_S[report.rate_hz]) / g.IMPACT_GOAL_M_S[report.rate_hz],
               (g.DRIFT_GOAL_MM - report.max_drift_mm) / g.DRIFT_GOAL_MM,
               (min(c["middle"], c["ring"]) - g.BACK_CONTACT_GOAL) / g.BACK_CONTACT_GOAL)


def evaluate(job):
    task, duration, change, case = job
    from dexdrummer.config import compose
    from dexdrummer.envs.config import task_config_from
    from dexdrummer.envs.grasp_check import check_finger_strokes
    from dexdrummer.planning.actions import finger_params

    composed = compose([f"task={task}"])
    stroke = replace(finger_params(composed), **change)
    (r,) = check_finger_strokes(task_config_from(composed), rates_hz=(2.0,), duration_s=duration, stroke=stroke,
                                perturbation=case)
    return change, case.label(), margin(r), r.to_dict()


def main(argv=None) -> int:
    from dexdrummer.envs.perturbation import table_cases

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="unimanual_exercise")
    ap.add_argument("--duration", type=float, default=12.0)
    ap.add_argument("--lead", default="-0.0677", help="comma-separated slow-form lead_s values")
    ap.add_argument("--shape", default="1.382", help="comma-separated slow-form shapes")
    ap.add_argument("--lift", default="0.023", help="comma-separated lifts (m)")
    ap.add_argument("--cases", default="", help="comma-separated indices into the table's cases (default: all)")
    ap.add_argument("--workers", type=int, default=1)
    args = ap.parse_args(argv)
    cases = table_cases()
    cases = [cases[int(k)] for k in args.cases.split(",")] if args.cases else cases
    changes = [{"lead_s": float(a), "shape": float(b), "lift": float(c)} for a, b, c in itertools.product(
        args.lead.split(","), args.shape.split(","), args.lift.split(","))]
    jobs = [(args.task, args.duration, ch, case) for ch in changes for case in cases]
    with get_context("fork").Pool(args.workers) as pool:
        results = pool.map(evaluate, jobs, chunksize=1)
    for ch in changes:
        mine = [r for r in results if r[0] == ch]
        worst = min(mine, key=lambda r: r[2])
        rep = [r[3] for r in mine]
        print(json.dumps({"change": ch, "worst_margin": round(worst[2], 4), "worst_case": worst[1],
                          "swing_min_mm": min(r["tip_peak_to_peak_mm"] for r in rep),
                          "one_hit_min": min(r["single_hit_cycles"] / r["cycles"] for r in rep),
                          "impact_min": min(r["impact_speed_mean"] for r in rep),
                          "drift_max_mm": max(r["max_drift_mm"] for r in rep),
                          "back_min": min(min(r["finger_contact_fraction"]["middle"],
                                              r["finger_contact_fraction"]["ring"]) for r in rep)}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
