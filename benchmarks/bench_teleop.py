"""The teleoperation link on this machine, measured where the operator sits: at the page.

    .venv/bin/python benchmarks/bench_teleop.py [--seconds 60] [--width 640 --height 360 --fps 15]
    .venv/bin/python benchmarks/bench_teleop.py --client script   # a Python client instead of Chromium

The server runs as `samavatar teleop` does (robot loop locked to the wall clock, video from
its render process). The operator is the real page in headless Chromium (Debian's, driven by
Playwright), sending input at 50 Hz with the right hand dragged up and down; or, with
``--client script``, the Python scripted operator. Printed after ``--seconds``:

- frames/s received at the page and frame age p50/p95 (robot capture time to the page
  drawing it, clocks aligned by the page's ping), the video rate the server settled at;
- input-to-command p50/p99 (arrival of an input to the control tick that used it);
- late control ticks (ticks that ended after their real-time deadline) and ticks in all.

Everything shares this machine's cores (browser included), so it is the worst case of a
station and a robot on one computer. Rendering uses MUJOCO_GL (osmesa on a CPU).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from typing import Any

os.environ.setdefault("MUJOCO_GL", "osmesa")

import numpy as np

from samavatar.teleop.headless import CHROMIUM, HEADLESS_ARGS
from samavatar.teleop.server import TeleopServer
from samavatar.teleop.session import VideoConfig
from samavatar.teleop.side import RobotSide


def _pct(xs: list[float], q: float) -> float | None:
    return round(float(np.percentile(xs, q)), 2) if xs else None


def with_page(server: TeleopServer, seconds: float) -> dict[str, Any]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=list(HEADLESS_ARGS))
        page = browser.new_page()
        page.goto(server.url)
        page.wait_for_function("window.samavatar && window.samavatar.role === 'operator'", timeout=30000)
        page.wait_for_function("window.samavatar.offsetS !== null && window.samavatar.frames > 0", timeout=30000)
        time.sleep(2.0)  # settle
        page.evaluate("window.samavatar.frameAges.length = 0")
        f0, lag0, ticks0 = page.evaluate("window.samavatar.frames"), server.robot.lag_ticks, server.robot.ticks
        server.robot.input_to_command_samples.clear()
        t0 = time.perf_counter()
        up = True
        while time.perf_counter() - t0 < seconds:  # drag the right hand up and down, 1 s each way
            key = "KeyU" if up else "KeyO"
            page.keyboard.down(key)
            time.sleep(1.0)
            page.keyboard.up(key)
            up = not up
        elapsed = time.perf_counter() - t0
        frames = page.evaluate("window.samavatar.frames") - f0
        ages = page.evaluate("window.samavatar.frameAges")
        browser.close()
    return {
        "client": "page (headless Chromium)",
        "seconds": round(elapsed, 1),
        "frames_per_s_at_page": round(frames / elapsed, 2),
        "frame_age_ms_p50": _pct(ages, 50),
        "frame_age_ms_p95": _pct(ages, 95),
        "late_ticks": server.robot.lag_ticks - lag0,
        "ticks": server.robot.ticks - ticks0,
    }


def with_script(server: TeleopServer, seconds: float) -> dict[str, Any]:
    from samavatar.teleop.client import OperatorClient

    url = f"ws://127.0.0.1:{server.bound_port}/ws"
    with OperatorClient(url) as op:
        op.hold_for(1.0)
        n0, lag0, ticks0 = len(op.frames), server.robot.lag_ticks, server.robot.ticks
        server.robot.input_to_command_samples.clear()
        t0 = time.perf_counter()
        offset = None
        while time.perf_counter() - t0 < seconds:
            op.right.p[1] = 1.0 + 0.05 * np.sin(time.perf_counter())
            op.right.grip = 1.0
            op.hold_for(0.2)
            op.ping()
            offset = op.telemetry()["t_s"] - time.time()  # robot clock minus wall clock
        elapsed = time.perf_counter() - t0
        frames = op.frames[n0:]
        ages = [1000.0 * (t_rx + (offset or 0.0) - h["t_capture_s"]) for h, t_rx in frames]
    return {
        "client": "scripted (Python)",
        "seconds": round(elapsed, 1),
        "frames_per_s_at_page": round(len(frames) / elapsed, 2),
        "frame_age_ms_p50": _pct(ages, 50),
        "frame_age_ms_p95": _pct(ages, 95),
        "late_ticks": server.robot.lag_ticks - lag0,
        "ticks": server.robot.ticks - ticks0,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=360)
    ap.add_argument("--fps", type=float, default=15.0)
    ap.add_argument("--client", choices=["page", "script"], default="page")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    server = TeleopServer(RobotSide("rig"), "127.0.0.1", 0, video=VideoConfig(args.width, args.height, args.fps))
    server.run_in_thread()
    try:
        out = (with_page if args.client == "page" else with_script)(server, args.seconds)
        i2c = list(server.robot.input_to_command_samples)
        out.update(
            {
                "video_size_per_eye": [args.width, args.height],
                "video_fps_asked": args.fps,
                "video_fps_settled": round(server.video_state.fps, 2),
                "render_ms_last": round(server.video_state.render_ms, 1),
                "video_note": server.video_state.note,
                "input_to_command_ms_p50": _pct(i2c, 50),
                "input_to_command_ms_p99": _pct(i2c, 99),
            }
        )
    finally:
        server.shutdown()
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:26s} {v}")


if __name__ == "__main__":
    main()
