"""A stand-in for ``navloop run`` in the sweep tests: CASE.yaml --seed N --out DIR -> a small synthetic bag.

The clock error of the estimates scales with the case's ``uso_clock.case`` (x1 for "baseline", x100
otherwise) and with the seed, so tasks differ in the summary. Environment:

- FAKE_RUNNER_CALLS: a file to which each call appends "<scenario name> <seed> <ROS_DOMAIN_ID or ->";
- FAKE_RUNNER_FAIL: the scenario name whose runs fail (exit 3, after writing a partial bag);
- FAKE_RUNNER_SLEEP: the scenario name whose runs first touch "<calls>.sleeping", then sleep a minute
  (to be interrupted);
- FAKE_RUNNER_KILL_WORKER: the scenario name whose first run kills its parent (the sweep's worker)
  with SIGKILL, as an out-of-memory kill would, then sleeps a minute (it should get SIGTERM at once, its
  parent being dead); later runs (marker "<calls>.killed") go on normally.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))  # the synthetic bag writer
from synthetic import SyntheticSpacecraft, kepler_states, write_bag

from nodes.astro.constants import RE
from nodes.astro.time import Epoch


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("scenario", type=Path)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args()
    scenario = yaml.safe_load(args.scenario.read_text())
    calls = Path(os.environ["FAKE_RUNNER_CALLS"])
    with calls.open("a") as f:
        f.write(f"{scenario['name']} {args.seed} {os.environ.get('ROS_DOMAIN_ID', '-')}\n")
    if os.environ.get("FAKE_RUNNER_SLEEP") == scenario["name"]:
        calls.with_suffix(".sleeping").touch()
        time.sleep(60.0)
    killed = calls.with_suffix(".killed")
    if os.environ.get("FAKE_RUNNER_KILL_WORKER") == scenario["name"] and not killed.exists():
        killed.touch()
        os.kill(os.getppid(), signal.SIGKILL)
        time.sleep(60.0)  # the sweep's runner set SIGTERM on its parent's death: that ends this sleep
        return 9
    scale = 1.0 if scenario.get("uso_clock", {}).get("case", "baseline") == "baseline" else 100.0
    t_truth = np.arange(0.0, scenario["duration_s"] + 1.0, 10.0)
    t_est = np.arange(0.0, scenario["duration_s"] - 60.0, 60.0) + 3.6e-3
    a, e = 13.1 * RE, 0.9084
    truth = kepler_states(t_truth, a, e, 0.5, 0.2, 0.3, 0.0)
    x = np.zeros((len(t_est), 9))
    x[:, :6] = kepler_states(t_est, a, e, 0.5, 0.2, 0.3, 0.0) + 1.0
    x[:, 6] = scale * 1e-6 * (1 + args.seed)
    sc = SyntheticSpacecraft("mms1", t_truth, truth, np.zeros((len(t_truth), 3)), t_est, x, np.eye(9) * 4.0)
    failing = os.environ.get("FAKE_RUNNER_FAIL") == scenario["name"]
    if failing:  # an interrupted run: a bag with only part of the data, then a non-zero exit
        sc.truth_t, sc.truth_rv, sc.clock = sc.truth_t[:20], sc.truth_rv[:20], sc.clock[:20]
    epoch = Epoch.from_iso(scenario["epoch"], "GPS")
    write_bag(args.out / "bag", epoch, scenario, [sc], for_tools=False)
    return 3 if failing else 0


if __name__ == "__main__":
    sys.exit(main())
