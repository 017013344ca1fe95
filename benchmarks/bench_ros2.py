"""The ROS 2 bridge's added latency and the pace of software in the loop.

    .venv/bin/python benchmarks/bench_ros2.py [--images 0] [--sequence validation-fast]

Starts a Zenoh router on a free loopback port, `samavatar ros2 sim` and `samavatar ros2 onboard`
(each its own process, as a user runs them), flies the sequence and prints:

- latency: a setpoint's publication by the onboard side (its attachment's source time) to the
  simulator flying it (wall clock, one machine), p50 and p99 over every setpoint;
- the real-time factor of the simulator's run (it keeps to real time: 1.0 means it kept up);
- the onboard tick (state in, stack, commands out) p50 and p99, and how often it lost the robot
  (no `/clock` for 0.25 s);
- the flight's RMS figures (the simulator's log of the true state) against the same flight (seed
  0) flown in one process.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--images", type=float, default=0.0, help="the simulator's eye images per second (0: none)")
    ap.add_argument("--sequence", default="validation-fast", help="what the onboard side flies")
    args = ap.parse_args()

    import zenoh

    from samavatar.experiments.validation import METRICS, Sequence, rms_metrics, run_controller, settle_s
    from samavatar.ros2 import rmw_zenoh as rz
    from samavatar.sim.realism import load_world

    if args.sequence not in ("validation", "validation-fast"):
        raise SystemExit("--sequence: validation or validation-fast")
    seq = Sequence(1.0 if args.sequence == "validation" else 0.25)
    duration = settle_s(seq.time_scale) + seq.duration_s  # the simulator runs 1 s past it: the flight ends first

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        endpoint = f"tcp/127.0.0.1:{s.getsockname()[1]}"
    router = zenoh.open(rz.session_config("router", listen=endpoint))
    exe = [sys.executable, "-m", "samavatar", "ros2"]
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "osmesa")}
    with tempfile.TemporaryDirectory() as d:
        sim = subprocess.Popen(
            [
                *exe,
                "sim",
                "--router",
                endpoint,
                "--duration",
                str(duration + 1.0),
                "--images",
                str(args.images),
                "--log",
                "sim.mcap",
                "--json",
            ],
            cwd=d,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
            env=env,
        )
        t0 = time.perf_counter()
        onboard = subprocess.run(
            [*exe, "onboard", "--router", endpoint, "--sequence", args.sequence, "--json", "--quiet"],
            cwd=d,
            capture_output=True,
            text=True,
            env=env,
            check=True,
        )
        wall = time.perf_counter() - t0
        out, _ = sim.communicate(timeout=60)
        from samavatar.record.log import read_log

        settle = settle_s(seq.time_scale)
        sil_log = read_log(os.path.join(d, "sim.mcap")).window(settle + 0.005, settle + seq.duration_s)
    router.close()
    flight = json.loads(onboard.stdout)
    bridge = json.loads(out)
    print(f"machine: {os.cpu_count()} CPUs; router, simulator and onboard stack on it; images {args.images:g} Hz")
    print(f"onboard: {flight['ticks']} ticks in {wall:.1f} s wall (incl. start-up), mode at the end {flight['mode']}")
    print(f"onboard tick: p50 {flight['tick_ms']['p50']:.2f} ms, p99 {flight['tick_ms']['p99']:.2f} ms")
    print(f"onboard: robot lost (no /clock for 0.25 s) {flight['link_losses']} times")
    lat = bridge["latency_ms"]
    print(f"setpoint published -> flown: p50 {lat['p50']:.3f} ms, p99 {lat['p99']:.3f} ms over {lat['n']} setpoints")
    rtf = bridge["real_time_factor"]
    print(f"simulator: {bridge['sim_s']:g} s simulated in {bridge['wall_s']:.2f} s: real-time factor {rtf}")
    print(f"refused messages: {bridge['rejected'] or 'none'}; failsafe {bridge['failsafe_s']} s")
    # the flight over ROS 2 against the same flight (seed 0, paper-rig) in one process
    ref_log, _, ref = run_controller("proposed", seq, seed=0, world=load_world("paper-rig"))
    sil, here = rms_metrics(sil_log, ref), rms_metrics(ref_log, ref)
    print("RMS over ROS 2 vs in process (seed 0): " + ", ".join(
        f"{k} {sil[k]:.4g} / {here[k]:.4g} ({100 * (sil[k] / here[k] - 1):+.2f} %)" for k in METRICS
    ))  # fmt: skip


if __name__ == "__main__":
    main()
