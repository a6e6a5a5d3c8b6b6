"""A ROS-mode runner for the ``--verify-ros`` test: ``navloop run`` on the task's scenario with the
filter's pseudorange sigma nudged by one part in 1e12, so the estimator output differs from the batch
task's in its last bits (what a broken node adapter would do), and nothing else changes.

Called as the sweep calls a runner: CASE.yaml --seed N --out DIR.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import yaml


def main() -> None:
    case = Path(sys.argv[1])
    scenario = yaml.safe_load(case.read_text())
    geons = scenario.setdefault("geons", {})
    geons["sigma_pseudorange_m"] = geons.get("sigma_pseudorange_m", 40.0) * (1.0 + 1e-12)
    case.write_text(yaml.safe_dump(scenario, sort_keys=False))
    os.execv(sys.executable, [sys.executable, "-m", "nodes.cli", "run", *sys.argv[1:]])


if __name__ == "__main__":
    main()
