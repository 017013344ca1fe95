"""Speed of the simulator: bare physics step and the closed-loop real-time factor.

    .venv/bin/python benchmarks/bench_sim.py [--seconds 10] [--repeats 3]

Prints the bare MuJoCo step time of the `rig` scene (1 ms step), the closed-loop
real-time factor (hold controller at 100 Hz, autopilot, motor bus, sensors, logging in
memory) and the same with MCAP logging. Best of the repeats; one core.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import mujoco

from samavatar.cli.sim import hold_controller_for
from samavatar.record.loop import run
from samavatar.sim.simulator import Simulator


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    out: dict[str, object] = {"mujoco": mujoco.__version__}
    for scene in ("rig", "crane", "free"):
        sim = Simulator(scene)
        m, d = sim.model, sim.data
        n = 5000
        best = float("inf")
        for _ in range(args.repeats):
            mujoco.mj_resetDataKeyframe(m, d, 0)
            t0 = time.perf_counter()
            mujoco.mj_step(m, d, nstep=n)
            best = min(best, (time.perf_counter() - t0) / n)
        out[f"{scene}_bare_step_us"] = round(best * 1e6, 2)
        out[f"{scene}_bare_rtf"] = round(m.opt.timestep / best, 1)

    sim = Simulator("rig")
    rtf = 0.0
    for _ in range(args.repeats):
        sim.reset()
        _, wall = run(sim, hold_controller_for(sim), args.seconds)
        rtf = max(rtf, args.seconds / wall)
    out["rig_closed_loop_rtf"] = round(rtf, 1)
    with tempfile.TemporaryDirectory() as tmp:
        sim.reset()
        _, wall = run(sim, hold_controller_for(sim), args.seconds, log_path=Path(tmp) / "b.mcap")
        out["rig_closed_loop_rtf_with_mcap"] = round(args.seconds / wall, 1)
    out["physics_dt_s"] = sim.dt
    out["control_rate_hz"] = 1.0 / sim.control_dt
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:32s} {v}")


if __name__ == "__main__":
    main()
