"""The physics step a validation flight can afford: the same flights at 1 ms and at 2 ms.

    .venv/bin/python benchmarks/bench_step.py [--seeds 5] [--jobs 2] [--scene rig|crane|free] [--world W]

Flies the fast validation sequence (paper-rig world) for each controller and seed at both steps
(at 2 ms the 200 Hz motor bus ticks on its own clock: 0, 6, 10, 16, 20 ms) and prints, per
controller, each RMS figure's mean at both steps, its paired change seed for seed (in % and in
units of the seed-to-seed spread; for the crane and the free scene also the largest), and the
flights' wall time. In the crane and the free scene the same arm motions are flown by the stack
with that scene's design model (samavatar.experiments.validation.scene_flight), the errors about
where the record starts. The evidence for choosing a scene's step (issue 16, item 3;
samavatar.sim.simulator.SCENE_STEP_S says what it chose and why).
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

import numpy as np

from samavatar.experiments.validation import Flight, fly, scene_flight
from samavatar.parallel import run_many
from samavatar.sim.realism import load_world

KEYS = ("theta_deg", "phi_deg", "psi_deg", "px_m", "py_m", "pz_m", "max_counterweight_accel_m_s2")
SCENE_KEYS = ("theta_deg", "phi_deg", "psi_deg", "px_m", "py_m", "pz_m", "max_tilt_deg")
STEPS = (0.001, 0.002)


def _fly(f: Flight) -> dict[str, Any]:
    t0 = time.perf_counter()
    return {**fly(f), "flight_wall_s": time.perf_counter() - t0}


def _fly_scene(job: tuple[str, str, int, float, str]) -> dict[str, Any]:
    scene, mode, seed, dt, world = job
    t0 = time.perf_counter()
    r = scene_flight(scene, mode, seed, load_world(world), physics_dt_s=dt)  # type: ignore[arg-type]
    return {**r, "flight_wall_s": time.perf_counter() - t0}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--scene", choices=["rig", "crane", "free"], default="rig")
    ap.add_argument("--world", default="paper-rig", help="the world the flights are flown in")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    world = load_world(args.world)
    modes: tuple[str, ...] = ("dji", "proposed", "whole-body")
    keys = KEYS
    if args.scene == "rig":
        plan: list[Any] = [
            Flight(m, s, 0.25, world, physics_dt_s=dt)  # type: ignore[arg-type]
            for m in modes
            for dt in STEPS
            for s in range(args.seeds)
        ]
        res = run_many(_fly, plan, jobs=args.jobs)
        which = [(f.mode, f.physics_dt_s) for f in plan]
    else:
        modes, keys = ("dji", "proposed"), SCENE_KEYS
        plan = [(args.scene, m, s, dt, args.world) for m in modes for dt in STEPS for s in range(args.seeds)]
        res = run_many(_fly_scene, plan, jobs=args.jobs)
        which = [(j[1], j[3]) for j in plan]
    out: dict[str, Any] = {"scene": args.scene, "world": args.world}
    for m in modes:
        by = {dt: [r for w, r in zip(which, res, strict=True) if w == (m, dt)] for dt in STEPS}
        a, b = by[STEPS[0]], by[STEPS[1]]
        row: dict[str, Any] = {}
        for k in keys:
            x, y = np.array([r[k] for r in a]), np.array([r[k] for r in b])
            spread = float(np.std(x, ddof=1)) if len(x) > 1 else float("nan")
            change = (y - x) / x * 100.0
            row[k] = {
                "1ms": round(float(x.mean()), 5),
                "2ms": round(float(y.mean()), 5),
                "paired_change_pct": round(float(np.mean(change)), 2),
                "largest_change_pct": round(float(change[np.argmax(np.abs(change))]), 2),
                "paired_change_in_spreads": round(float(np.mean(y - x)) / spread, 3) if spread > 0 else None,
            }
        if args.scene == "rig":  # flights whose counterweight passed the paper's bound (0.7 m/s^2)
            row["over_0.7_m_s2"] = {f"{1000 * dt:g}ms": sum(r[KEYS[-1]] > 0.7 for r in by[dt]) for dt in STEPS}
        walls = {dt: float(np.mean([r["flight_wall_s"] for r in by[dt]])) for dt in STEPS}
        row["flight_wall_s"] = {f"{1000 * dt:g}ms": round(w, 2) for dt, w in walls.items()}
        out[m] = row
    if args.json:
        print(json.dumps(out))
        return
    print(f"scene {args.scene}, world {args.world}, {args.seeds} seeds")
    for m in modes:
        row = out[m]
        over = f", over 0.7 m/s^2: {row['over_0.7_m_s2']}" if "over_0.7_m_s2" in row else ""
        print(f"{m}: flight wall {row['flight_wall_s']}{over}")
        for k in keys:
            r = row[k]
            print(
                f"  {k:30s} 1 ms {r['1ms']:9.5f}  2 ms {r['2ms']:9.5f}  paired {r['paired_change_pct']:+6.2f} %"
                f" (largest {r['largest_change_pct']:+6.2f} %, {r['paired_change_in_spreads']} spreads)"
            )


if __name__ == "__main__":
    main()
