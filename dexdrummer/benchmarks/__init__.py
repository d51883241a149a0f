"""Benchmarks behind ``dexdrummer bench STAGE``: each times a stage against its own limit."""

from __future__ import annotations

import importlib
import json
from typing import Sequence

STAGES = {"music": "dexdrummer.benchmarks.music", "env": "dexdrummer.benchmarks.env",
          "planner": "dexdrummer.benchmarks.planner", "train": "dexdrummer.benchmarks.train",
          "tracker": "dexdrummer.benchmarks.tracker",
          "refusals": "dexdrummer.benchmarks.refusals", "soak": "dexdrummer.benchmarks.soak"}


def run_benchmark(stage: str, json_output: bool = False, overrides: Sequence[str] = ()) -> int:
    module = importlib.import_module(STAGES[stage])
    result = module.run(list(overrides))
    if json_output:
        print(json.dumps(result))
    else:
        print(module.describe(result))
    return 0
