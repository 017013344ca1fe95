"""Latency and video rate of the teleoperation link on this machine (loopback).

    .venv/bin/python benchmarks/bench_teleop.py [--seconds 10] [--width 320 --height 240 --fps 10]

A scripted operator drives the robot at 50 Hz for the given time. Printed: WebSocket round
trip (ping), input-to-command latency (arrival of an input to the control tick that used
it, measured on the robot side), received video frame rate and frame age at the operator
(robot capture time to receipt, clocks aligned by the ping), and the robot loop's missed
real-time ticks. Rendering uses MUJOCO_GL (osmesa on a CPU).
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("MUJOCO_GL", "osmesa")

import numpy as np

from samavatar.teleop.client import OperatorClient
from samavatar.teleop.server import RobotSide, TeleopServer, VideoConfig


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=240)
    ap.add_argument("--fps", type=float, default=10.0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    server = TeleopServer(RobotSide("rig"), "127.0.0.1", 0, video=VideoConfig(args.width, args.height, args.fps))
    server.run_in_thread()
    try:
        url = f"ws://127.0.0.1:{server.bound_port}/ws"
        with OperatorClient(url) as op:
            op.hold_for(1.0)
            rtts, i2c = [], []
            t0 = time.perf_counter()
            n_frames0 = len(op.frames)
            offset = None
            while time.perf_counter() - t0 < args.seconds:
                op.right.p[1] = 1.0 + 0.05 * np.sin(time.perf_counter())
                op.right.grip = 1.0
                op.hold_for(0.2)
                rtt = op.ping()
                rtts.append(rtt)
                tel = op.telemetry()
                i2c.append(tel["input_to_command_ms"])
                offset = tel["t_s"] - time.time()  # robot clock minus wall clock (after the ping)
            elapsed = time.perf_counter() - t0
            frames = op.frames[n_frames0:]
            ages = [1000.0 * (t_rx + (offset or 0.0) - h["t_capture_s"]) for h, t_rx in frames]
        out = {
            "ping_rtt_ms_median": round(float(np.median(rtts)), 2),
            "input_to_command_ms_median": round(float(np.median(i2c)), 2),
            "input_to_command_ms_max": round(float(np.max(i2c)), 2),
            "video_fps_received": round(len(frames) / elapsed, 2),
            "video_frame_age_ms_median": round(float(np.median(ages)), 1) if ages else None,
            "video_size_per_eye": [args.width, args.height],
            "robot_missed_ticks": server.robot.lag_ticks,
            "robot_ticks": round(server.robot.sim.time / server.robot.sim.control_dt),
        }
    finally:
        server.shutdown()
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:30s} {v}")


if __name__ == "__main__":
    main()
