"""Cost of a log per tick: the JSON tick row alone, and with the robot's scene for Foxglove
(/tf every tick) and the ROS 2 bag beside it.

    .venv/bin/python benchmarks/bench_log.py [--rows 2000] [--repeats 3]

Writes ``rows`` copies of one tick row of the `rig` scene; prints the milliseconds per row, best
of the repeats; one core. The loop runs at 100 Hz, so 1 ms a row is 10 % of real time.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from samavatar.record.log import McapSink, SceneSink, tick_row
from samavatar.record.rosbag import Ros2BagSink
from samavatar.sim.simulator import Simulator


def per_row_ms(kind: str, rows: int, repeats: int) -> float:
    sim = Simulator("rig", seed=0)
    row = tick_row(sim, sim.state())
    best = float("inf")
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as d:
            if kind == "json":
                sink: SceneSink = McapSink(Path(d) / "r.mcap", {})
            elif kind == "scene":
                sink = McapSink(Path(d) / "r.mcap", {}, robot=sim.robot)
            else:
                sink = Ros2BagSink(Path(d) / "bag", sim.robot)
            t0 = time.perf_counter()
            for i in range(rows):
                row["t_s"] = 0.01 * i
                sink.write(row, 0.01 * i)
            sink.close()
            best = min(best, (time.perf_counter() - t0) / rows)
    return 1000.0 * best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rows", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    out = {k: round(per_row_ms(k, args.rows, args.repeats), 3) for k in ("json", "scene", "ros2_bag")}
    if args.json:
        print(json.dumps({"ms_per_row": out}))
    else:
        print("ms per logged tick (one core)")
        for k, v in out.items():
            print(f"  {k:<10} {v:7.3f}")


if __name__ == "__main__":
    main()
