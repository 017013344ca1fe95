"""What the link does under bad clients and a flood, and what a killed log keeps.

    .venv/bin/python benchmarks/bench_link.py [--json]

1. The operator's telemetry gaps (max, median) and video frames/s for 4 s alone, then for
   6 s with a never-reading, a half-closed, a 46-byte-garbage and a 1 MiB-frame client beside it.
2. A flood of valid input from another process for 3 s: sent and executed per second, what
   was dropped and why, and the age of each executed input when the robot took it.
3. ``samavatar sim --log`` killed with SIGKILL at t >= 8 s: how much of the run it lost.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.test_teleop_link import _masked_frame, _raw_upgrade  # noqa: E402
from tests.test_teleop_server import _input, _messages  # noqa: E402
from websockets.sync.client import connect  # noqa: E402

from samavatar.record.log import read_log  # noqa: E402
from samavatar.teleop.protocol import encode  # noqa: E402
from samavatar.teleop.server import TeleopServer  # noqa: E402
from samavatar.teleop.session import VideoConfig  # noqa: E402
from samavatar.teleop.side import RobotSide  # noqa: E402


def bad_clients() -> dict[str, Any]:
    s = TeleopServer(RobotSide("rig"), "127.0.0.1", 0, video=VideoConfig(width=320, height=180, fps=10.0))
    s.run_in_thread()
    assert s.bound_port is not None
    out: dict[str, Any] = {}
    bad: list[socket.socket] = []
    try:
        with connect(f"ws://127.0.0.1:{s.bound_port}/ws", max_size=2**22) as op:
            op.send(encode("hello", role="operator"))
            _messages(op, "welcome")

            def gaps(seconds: float) -> dict[str, float]:
                g: list[float] = []
                frames, last, t_end = 0, None, time.time() + seconds
                while time.time() < t_end:
                    op.send(_input(1))
                    m = op.recv(timeout=2.0)
                    if isinstance(m, bytes):
                        frames += 1
                    elif json.loads(m)["type"] == "telemetry":
                        now = time.time()
                        if last is not None:
                            g.append(now - last)
                        last = now
                g.sort()
                return {
                    "max_gap_ms": round(1000 * g[-1], 1),
                    "median_gap_ms": round(1000 * g[len(g) // 2], 1),
                    "frames_per_s": round(frames / seconds, 1),
                }

            out["alone"] = gaps(4.0)
            bad = [_raw_upgrade(s.bound_port) for _ in range(4)]
            bad[1].shutdown(socket.SHUT_WR)
            time.sleep(0.2)
            bad[2].sendall(bytes(range(46)))
            with contextlib.suppress(OSError):
                bad[3].sendall(_masked_frame(b"x" * (1 << 20)))
            out["with_4_bad_clients"] = gaps(6.0)
            out["telemetry_period_ms"] = 1000 * s.telemetry_period
    finally:
        for b in bad:
            b.close()
        s.shutdown()
    return out


def flood() -> dict[str, Any]:
    s = TeleopServer(RobotSide("rig"), "127.0.0.1", 0, video=VideoConfig(enabled=False))
    s.run_in_thread()
    executed: list[tuple[int, float]] = []
    take = s.robot.on_input

    def on_input(msg: Any) -> None:
        executed.append((msg.seq, time.time()))
        take(msg)

    s.robot.on_input = on_input  # type: ignore[method-assign]
    with tempfile.TemporaryDirectory() as tmp:
        out_file = Path(tmp) / "sent.json"
        url = f"ws://127.0.0.1:{s.bound_port}/ws"
        subprocess.run([sys.executable, str(ROOT / "tests" / "flood_client.py"), url, "3", str(out_file)], check=True)
        sent = {int(k): v for k, v in json.loads(out_file.read_text()).items()}
    s.shutdown()
    ages = sorted(t - sent[q] for q, t in executed)
    return {
        "sent_per_s": round(len(sent) / 3),
        "executed_per_s": round(len(executed) / 3),
        "dropped": s.dropped,
        "executed_age_median_ms": round(1000 * ages[len(ages) // 2], 1),
        "executed_age_max_ms": round(1000 * ages[-1], 1),
    }


def killed_log() -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "run.mcap"
        cmd = [sys.executable, "-m", "samavatar", "sim", "--duration", "600", "--log", str(path)]
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        assert p.stderr is not None
        seen, t = b"", 0.0
        while t < 8.0:
            seen += os.read(p.stderr.fileno(), 4096)
            ts = re.findall(rb"t=\s*([0-9.]+)s", seen)
            t = float(ts[-1]) if ts else 0.0
        p.send_signal(signal.SIGKILL)
        p.wait()
        log = read_log(path)
    return {
        "killed_at_s": t,
        "read_back_to_s": round(float(log.t_s[-1]), 2),
        "lost_s": round(t - float(log.t_s[-1]), 2),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    out = {"bad_clients": bad_clients(), "flood": flood(), "killed_log": killed_log()}
    print(json.dumps(out) if args.json else json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
