"""Finger strokes under perturbation: issue 13's goals measured on a stage a little off (issue 37).

``grasp-check mode=fingers perturb=table`` runs ``check_finger_strokes`` under each of
``perturbation.table_cases()`` at each rate and prints, per case and rate, the swing, the hits, the
share of cycles with exactly one hit, the impact speed, the hold, the drift and the back fingers'
contact, and which goals hold (``FINGER_GOALS``). No MuJoCo import at the top: the CLI validates
its options first.
"""

from __future__ import annotations

from dataclasses import dataclass

# Issue 13's finger-stroke goals, as docs/grip.md's table states them: per rate the tip's swing
# (mm, peak to peak along the piece's normal) and impact speed (m/s); at every rate 95 % of the
# cycles with exactly one hit, a hold of 1.0, a drift of at most 5 mm, and the middle and ring on
# the shaft at least half the time. Issue 37 asks the swing and the one hit per stroke of a
# perturbed stage; the rest are measured as well.
SWING_GOAL_MM = {2.0: 50.0, 4.0: 30.0}
IMPACT_GOAL_M_S = {2.0: 0.5, 4.0: 0.4}
ONE_HIT_GOAL = 0.95
HOLD_GOAL = 1.0
DRIFT_GOAL_MM = 5.0
BACK_CONTACT_GOAL = 0.5
GOAL_NAMES = ("swing", "one_hit", "impact", "hold", "drift", "back_contact")
ISSUE_37_GOALS = ("swing", "one_hit")


def goals_met(report) -> dict[str, bool]:
    """Which of issue 13's goals a ``FingerStrokeReport`` meets (its rate's goals: 2 or 4 Hz)."""
    if report.rate_hz not in SWING_GOAL_MM:
        raise ValueError(f"finger-stroke goals are set at {sorted(SWING_GOAL_MM)} Hz, not {report.rate_hz:g}")
    contact = report.finger_contact_fraction
    return {"swing": report.tip_peak_to_peak_mm >= SWING_GOAL_MM[report.rate_hz],
            "one_hit": report.single_hit_cycles >= ONE_HIT_GOAL * report.cycles,
            "impact": report.impact_speed_mean >= IMPACT_GOAL_M_S[report.rate_hz],
            "hold": report.hold_ratio >= HOLD_GOAL,
            "drift": report.max_drift_mm <= DRIFT_GOAL_MM,
            "back_contact": min(contact.get("middle", 0.0), contact.get("ring", 0.0)) >= BACK_CONTACT_GOAL}


@dataclass
class RobustnessRow:
    case: str
    perturbation: dict
    report: dict  # FingerStrokeReport.to_dict()
    goals: dict[str, bool]


def run_table(cfg, cases, rates_hz=(2.0, 4.0), duration_s: float = 20.0, stroke=None, lift=None,
              progress=None) -> list[RobustnessRow]:
    """``check_finger_strokes`` of ``cfg`` under each ``Perturbation`` of ``cases``, each rate on the
    same stage (one settle per case); ``progress(row)`` after each row."""
    from dataclasses import asdict

    from dexdrummer.envs.grasp_check import check_finger_strokes

    rows = []
    for case in cases:
        for report in check_finger_strokes(cfg, rates_hz=rates_hz, duration_s=duration_s, lift=lift, stroke=stroke,
                                           perturbation=case):
            row = RobustnessRow(case.label(), asdict(case), report.to_dict(), goals_met(report))
            rows.append(row)
            if progress is not None:
                progress(row)
    return rows


def _mark(ok: bool) -> str:
    return "" if ok else " **x**"


def markdown_table(rows: list[RobustnessRow]) -> str:
    """The rows as a markdown table, each figure marked **x** where it misses its goal."""
    lines = ["| case | Hz | swing mm | one hit / cycles | hits | impact m/s | hold | drift mm | middle / ring | "
             "issue 37 (swing, one hit) | issue 13 (all) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        r, g = row.report, row.goals
        c = r["finger_contact_fraction"]
        issue37 = all(g[k] for k in ISSUE_37_GOALS)
        lines.append(
            f"| {row.case} | {r['rate_hz']:g} | {r['tip_peak_to_peak_mm']}{_mark(g['swing'])} | "
            f"{r['single_hit_cycles']} / {r['cycles']}{_mark(g['one_hit'])} | {r['hits']} | "
            f"{r['impact_speed_mean']}{_mark(g['impact'])} | {r['hold_ratio']}{_mark(g['hold'])} | "
            f"{r['max_drift_mm']}{_mark(g['drift'])} | {c.get('middle', 0.0)} / {c.get('ring', 0.0)}"
            f"{_mark(g['back_contact'])} | {'met' if issue37 else 'NOT met'} | "
            f"{'met' if all(g.values()) else 'not met: ' + ', '.join(k for k in GOAL_NAMES if not g[k])} |")
    return "\n".join(lines)


def summary(rows: list[RobustnessRow]) -> str:
    """Per rate, each goal's worst figure over the cases and how many cases meet it."""
    out = []
    for rate in sorted({row.report["rate_hz"] for row in rows}):
        mine = [row for row in rows if row.report["rate_hz"] == rate]
        rep = [row.report for row in mine]
        met = {k: sum(row.goals[k] for row in mine) for k in GOAL_NAMES}
        worst_one_hit = min(r["single_hit_cycles"] / r["cycles"] for r in rep)
        back = min(min(r["finger_contact_fraction"].get("middle", 0), r["finger_contact_fraction"].get("ring", 0))
                   for r in rep)
        out.append(
            f"{rate:g} Hz over {len(mine)} cases: swing >= {min(r['tip_peak_to_peak_mm'] for r in rep)} mm "
            f"(goal {SWING_GOAL_MM[rate]:g}; met {met['swing']}), one hit in >= {worst_one_hit:.3f} of cycles "
            f"(goal {ONE_HIT_GOAL:g}; met {met['one_hit']}), impact >= {min(r['impact_speed_mean'] for r in rep)} m/s "
            f"(met {met['impact']}), hold >= {min(r['hold_ratio'] for r in rep)} (met {met['hold']}), drift <= "
            f"{max(r['max_drift_mm'] for r in rep)} mm (met {met['drift']}), middle / ring >= "
            f"{back} (met {met['back_contact']})")
    return "\n".join(out)
