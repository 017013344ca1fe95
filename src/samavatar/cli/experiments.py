"""`samavatar validate`, `calibrate` and `faults`: the studies of the paper's experiments and the fault suite."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from samavatar.cli.options import (
    SEED,
    AddParser,
    add_foxglove_options,
    add_jobs_option,
    add_world_option,
    float_in,
    int_in,
)


def _print_study(
    args: argparse.Namespace, result: dict[str, Any], text: Callable[[dict[str, Any]], str], out_dir: Any, name: str
) -> int:
    """A study's JSON (--json), or its table and where its files went."""
    if args.json:
        print(json.dumps(result))
    else:
        print(text(result))
        if out_dir is not None:
            files = [f"figure {result['figure']}"] + ([f"table {result['table']}"] if "table" in result else [])
            print(", ".join([*files, f"summary {out_dir / name}"]))
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:

    from samavatar.experiments.studies import sensitivity, sensitivity_table, sweep, sweep_table
    from samavatar.experiments.validation import A_C_FILTER_S, table, validate

    out_dir = None if args.no_output else Path(args.out)
    progress = not args.json
    if args.experiment == "push":
        from samavatar.experiments.push import push_experiment, push_table

        result = push_experiment(world=args.world, seed=args.seed, fast=args.fast, out_dir=out_dir)
        return _print_study(args, result, push_table, out_dir, "push.json")
    if args.sweep:
        result = sweep(
            fast=args.fast,
            seed=args.seed,
            error=args.error,
            world=args.world,
            flights=args.flights or 1,
            jobs=args.jobs,
            progress=progress,
            out_dir=out_dir,
        )
        return _print_study(args, result, sweep_table, out_dir, "sweep.json")
    study = {"fast": args.fast, "seed": args.seed, "world": args.world, "flights": args.flights, "jobs": args.jobs}
    if args.sensitivity:
        result = sensitivity(**study, progress=progress, out_dir=out_dir)
        return _print_study(args, result, sensitivity_table, out_dir, "sensitivity.json")
    live = None
    if args.foxglove:
        from samavatar.params import DEFAULT_ROBOT
        from samavatar.record.live import FoxgloveLive

        live = FoxgloveLive(DEFAULT_ROBOT, port=args.foxglove_port)
        sys.stderr.write(f"Foxglove: open connection {live.url} (the first flight of each controller, in real time)\n")
    try:
        summary = validate(**study, out_dir=out_dir, progress=progress, live=live)
    finally:
        if live is not None:
            live.close()
    if args.json:
        summary.pop("per_flight", None)
        print(json.dumps(summary))
        return 0
    print(
        f"Control validation (paper Sec. VI-B, Table IV) in the simulated test rig, world {summary['world']} "
        f"v{summary['world_version']}{' (fast mode)' if args.fast else ''}: {summary['flights']} flights per "
        f"controller, {summary['sim_seconds']:.0f} s simulated in {summary['wall_seconds']:.1f} s "
        f"({summary['real_time_factor']:.1f}x real time)"
    )
    print(table(summary))
    per = ", ".join(f"{k} {v:.3f}" for k, v in summary["max_counterweight_accel_by_controller"].items())
    print(f"max |a_c| of the counterweight: {summary['max_counterweight_accel_m_s2']:.3f} m/s^2 ({per}; paper: < 0.7)")
    raw = ", ".join(f"{k} {v:.3f}" for k, v in summary["max_counterweight_accel_raw_by_controller"].items())
    print(
        f"  (through a {1000 * A_C_FILTER_S:.0f} ms average; the raw 100 Hz finite difference: "
        f"{summary['max_counterweight_accel_raw_m_s2']:.3f} m/s^2, {raw})"
    )
    print(f"note: {summary['note']}")
    if out_dir is not None:
        print(f"figure {summary['figure']}, summary {out_dir / 'validation.json'}, logs {', '.join(summary['logs'])}")
    return 0


def _cmd_calibrate(args: argparse.Namespace) -> int:

    from samavatar.experiments.calibration import calibrate, report_text

    report = calibrate(
        fast=args.fast,
        flights=args.flights,
        jobs=args.jobs,
        out=None if args.no_output else Path(args.out),
        write=Path(args.write) if args.write else None,
        progress=not args.json,
    )
    if args.json:
        report.pop("history", None)
        print(json.dumps(report))
        return 0
    print(report_text(report))
    if "world_file" in report:
        print(f"world {report['world_file']}, figure {report['figure']}, report {Path(args.out) / 'calibration.json'}")
    if "written" in report:
        print(f"written to {report['written']}")
    return 0


def _cmd_faults_list(args: argparse.Namespace) -> int:
    from samavatar.sim.faults import FAULT_KINDS

    print("KIND[:TARGET][@START[+DURATION]][=MAGNITUDE], e.g. rotor_out:2@1.5, tether_slack@2=0.03")
    for kind, (what, target, mag, unit) in FAULT_KINDS.items():
        extra = f"; magnitude {mag:g} {unit}" if mag == mag else ""
        tgt = f"; target: {target}" if target != "-" else ""
        print(f"  {kind:18s} {what}{tgt}{extra}")
    return 0


def _cmd_faults_run(args: argparse.Namespace) -> int:
    from samavatar.experiments.faults import run_all, table
    from samavatar.sim.faults import FAULT_NAMES

    names: list[str] = []
    for n in args.names:
        if n not in ("all", "none", *FAULT_NAMES):
            raise ValueError(f"fault must be all, none or one of {', '.join(FAULT_NAMES)}; got {n!r}")
        for m in FAULT_NAMES if n == "all" else [n]:
            if m not in names:
                names.append(m)
    from samavatar.experiments.validation import default_jobs

    jobs = args.jobs if args.jobs is not None else min(default_jobs(cap=1024), len(names))
    results = run_all(names, seed=args.seed, after_s=args.after, progress=not args.json, jobs=jobs, world=args.world)
    print(json.dumps(results) if args.json else table(results))
    bad = [n for n, r in results.items() if n != "none" and not (r["detected"] and r["survived"])]
    if "none" in results and results["none"]["false_alarms"]:
        bad.append("none (false alarms)")
    if bad and not args.json:
        print(f"missed or not survived: {', '.join(bad)}", file=sys.stderr)
    return 1 if bad else 0


def register(add: AddParser) -> None:
    """This group's commands on the `samavatar` parser."""
    from samavatar.sim.faults import FAULT_NAMES

    p = add("validate", "the paper's control-validation experiment: DJI only vs proposed (and whole-body)")
    p.add_argument("--fast", action="store_true", help="a 4x faster, shorter sequence (what the tests run)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--seed", type=SEED, default=0, help="seed of the flights' noise (each flight draws its own)")
    p.add_argument("--out", default="runs/validation", help="where the figure, JSON, table and logs go")
    add_world_option(p)
    p.add_argument(
        "--flights", type=int_in(1, 1000), default=None, help="flights per controller (default 10; --fast: 3)"
    )
    add_jobs_option(p, 64, "the CPUs, <= 8")
    p.add_argument(
        "--sensitivity",
        action="store_true",
        help="how the proposed row moves with what the DJI row cannot tell: known CoM error, b_Phi error, PI loop",
    )
    p.add_argument("--no-output", action="store_true", help="write no files")
    p.add_argument(
        "--sweep", action="store_true", help="model-error study: the controller's mass, CoM and b_Phi off by +-error"
    )
    p.add_argument(
        "--error", type=float_in(0.0, 0.9, open_lo=True), default=0.2, help="relative model error of the sweep"
    )
    p.add_argument(
        "--experiment",
        choices=["table", "push"],
        default="table",
        help="table: the paper's Table IV flights; push: one hand pressed on a wall to 20 N, per base controller",
    )
    add_foxglove_options(p, "the first flight of each controller in real time (the table's flights)")
    p.set_defaults(func=_cmd_validate)

    p = add("calibrate", "fit the paper-rig world to the real rig: DJI-only experiments, the paper's DJI row")
    p.add_argument("--fast", action="store_true", help="a short, coarse fit (what the tests run)")
    p.add_argument(
        "--flights", type=int_in(1, 100), default=None, help="DJI flights per fit iteration (default 4; 1 with --fast)"
    )
    add_jobs_option(p, 64, "the CPUs, <= 8")
    p.add_argument("--out", default="runs/calibration", help="where the world file, report and figure go")
    p.add_argument("--write", default=None, metavar="FILE", help="also write the fitted world here")
    p.add_argument("--no-output", action="store_true", help="write no files (unless --write)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_calibrate)

    p = add("faults", "inject faults into the flying robot: detected, survived, and what the stack did")
    fsub = p.add_subparsers(dest="faults_command", required=True)
    p = add("list", "the fault kinds, their targets and magnitudes", fsub)
    p.set_defaults(func=_cmd_faults_list, command="faults")
    p = add("run", "run faults one at a time in the rig; exits 1 if one is missed or not survived", fsub)
    p.add_argument(
        "names", nargs="+", metavar="NAME", help=f"all, none (no fault), or any of: {', '.join(FAULT_NAMES)}"
    )
    p.add_argument("--seed", type=SEED, default=0, help="seed of the sensor noise")
    p.add_argument("--after", type=float_in(0.5, 60.0), default=3.0, help="seconds simulated after the fault begins")
    p.add_argument("--json", action="store_true", help="print one JSON object keyed by fault name")
    add_jobs_option(p, 1024, "one per CPU")
    add_world_option(p, default="ideal")
    p.set_defaults(func=_cmd_faults_run, command="faults")
