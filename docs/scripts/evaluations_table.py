"""The evaluations of a training run as a markdown table: python docs/scripts/evaluations_table.py RUN_DIR

One row per ``RUN_DIR/eval/step_N.json``: the deterministic episode's F1 and hold ratio, the
randomised episodes' mean F1 (min-max), and the planner alone on the same episodes.
"""

import json
import sys
from pathlib import Path


def rows(run: Path):
    for path in sorted((run / "eval").glob("step_*.json"), key=lambda p: int(p.stem.split("_")[1])):
        d = json.loads(path.read_text())
        r, pr = d.get("randomised", {}).get("f1"), d.get("planner_only_randomised", {}).get("f1")
        yield (f"| {d['frames']} | {d['f1']:.3f} | {d['stick_hold_ratio']:.3f} | "
               + (f"{r['mean']:.3f} ({r['min']:.3f}-{r['max']:.3f})" if r else "-")
               + f" | {d['planner_only_f1']:.3f} | " + (f"{pr['mean']:.3f}" if pr else "-") + " |")


if __name__ == "__main__":
    print("| frames | F1 | held | randomised F1: mean (min-max) | planner F1 | planner randomised |")
    print("|---:|---:|---:|---|---:|---:|")
    for row in rows(Path(sys.argv[1])):
        print(row)
