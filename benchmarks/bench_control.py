"""Cost of one control tick of the whole onboard stack, and the validation run's speed.

    .venv/bin/python benchmarks/bench_control.py [--ticks 3000]

One tick = supervisor + planner + proposed base outer loop (mass model c(q), I(q)) + CLIK
of both arms (position task) + tendon map + head IK + hands. Prints the median and 99th
percentile in microseconds and that as a share of the 10 ms control period, then the
real-time factor of `samavatar validate --fast` (both controllers).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from samavatar.control.base import ControllerModel
from samavatar.control.planner import OperatorIntent
from samavatar.control.stack import OnboardStack
from samavatar.experiments.validation import validate
from samavatar.sim.simulator import Simulator


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ticks", type=int, default=3000)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    sim = Simulator("rig")
    stack = OnboardStack(ControllerModel.nominal(sim.robot, sim.world.tether_force_n), "proposed")
    state = sim.state()
    stack.start(state)
    shoulder = np.array(stack.mounts[0][:3, 3])
    rng = np.random.default_rng(0)
    times = []
    for _ in range(args.ticks):
        targets = np.array([shoulder + [0.2, 0.0, -0.3], shoulder * [1, -1, 1] + [0.2, 0.0, -0.3]])
        targets += rng.normal(0.0, 0.02, (2, 3))
        intent = OperatorIntent(state.t_s, 0.01, 0.05, targets, np.array([0.1, 0.2]), np.array([0.3, 0.5]))
        t0 = time.perf_counter()
        cmd = stack.tick(state, intent)
        times.append(time.perf_counter() - t0)
        state = sim.step(cmd)  # real sensor samples each tick (a state fed twice looks like a stuck sensor)
    us = np.array(times[100:]) * 1e6
    out: dict[str, float | str] = {
        "tick_median_us": round(float(np.median(us)), 1),
        "tick_p99_us": round(float(np.percentile(us, 99)), 1),
        "tick_share_of_10ms_percent": round(float(np.median(us)) / 100.0, 2),
        "mode_at_end": stack.supervisor.mode,
    }
    v = validate(fast=True, out_dir=None)
    out["validate_fast_real_time_factor"] = round(v["real_time_factor"], 1)
    if args.json:
        print(json.dumps(out))
    else:
        for k, val in out.items():
            print(f"{k:34s} {val}")


if __name__ == "__main__":
    main()
