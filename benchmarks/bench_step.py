"""The physics step a scene can afford: the same flights (or tasks) at 1 ms and at 2 ms.

    .venv/bin/python benchmarks/bench_step.py [--seeds 5] [--jobs 2] [--scene rig|crane|free] [--world W]
    .venv/bin/python benchmarks/bench_step.py --tasks [--seeds 30] [--world ideal]

Flies the fast validation sequence (paper-rig world) for each controller and seed at both steps
(at 2 ms the 200 Hz motor bus ticks on its own clock: 0, 6, 10, 16, 20 ms) and prints, per
controller, each RMS figure's mean at both steps, its paired change seed for seed (in % and in
units of the seed-to-seed spread; for the crane and the free scene also the largest), and the
flights' wall time. In the crane and the free scene the same arm motions are flown by the stack
with that scene's design model (samavatar.experiments.validation.scene_flight), the errors about
where the record starts. With ``--tasks``, the five tasks (the rig with their props, the scripted
operators) at both steps instead: per task the successes, the seeds that failed, the largest
tilt and hand contact, MuJoCo's warnings and the runs' real-time factor. The evidence for
choosing a scene's step (issue 16, item 3; samavatar.sim.core.SCENE_STEP_S says what it
chose and why).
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


def _task(job: tuple[str, int, float, str]) -> dict[str, Any]:
    from samavatar.tasks.runner import run_task

    task, seed, dt, world = job
    return run_task(task, seed=seed, world=load_world(world), physics_dt_s=dt)


def _tasks(args: argparse.Namespace) -> None:
    from samavatar.tasks.scenes import TASKS

    plan = [(t, s, dt, args.world) for t in TASKS for dt in STEPS for s in range(args.seeds)]
    res = run_many(_task, plan, jobs=args.jobs)
    out: dict[str, Any] = {"world": args.world, "seeds": args.seeds}
    for t in TASKS:
        row = {}
        for dt in STEPS:
            runs = [r for j, r in zip(plan, res, strict=True) if j[0] == t and j[2] == dt]
            row[f"{1000 * dt:g}ms"] = {
                "successes": sum(bool(r["success"]) for r in runs),
                "failed_seeds": [r["seed"] for r in runs if not r["success"]],
                "peak_tilt_deg": max(r["peak_tilt_deg"] for r in runs),
                "peak_hand_contact_n": max(r["peak_hand_contact_n"] for r in runs),
                "mujoco_warnings": sorted({w for r in runs for w in r["mujoco_warnings"]}),
                "sim_s_per_wall_s": round(
                    sum(r["sim_seconds"] for r in runs) / sum(r["wall_seconds"] for r in runs), 1
                ),
            }
        out[t] = row
    if args.json:
        print(json.dumps(out))
        return
    print(f"tasks, world {args.world}, seeds 0-{args.seeds - 1}")
    for t in TASKS:
        for step, r in out[t].items():
            print(
                f"  {t:13s} {step}: {r['successes']:3d}/{args.seeds} failed {r['failed_seeds']}"
                f"  peak tilt {r['peak_tilt_deg']:.2f} deg, hand contact {r['peak_hand_contact_n']:.0f} N,"
                f" {r['sim_s_per_wall_s']}x real time, warnings {r['mujoco_warnings'] or 'none'}"
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--scene", choices=["rig", "crane", "free"], default="rig")
    ap.add_argument("--world", default="paper-rig", help="the world the flights are flown in")
    ap.add_argument("--tasks", action="store_true", help="the five tasks instead of validation flights")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    if args.tasks:
        _tasks(args)
        return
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
