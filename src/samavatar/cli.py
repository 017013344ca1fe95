"""The `samavatar` command line."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from samavatar import __version__

if TYPE_CHECKING:
    from samavatar.control.base import BaseMode
    from samavatar.control.hold import HoldController
    from samavatar.sim.simulator import Simulator


def _cmd_model(args: argparse.Namespace) -> int:
    from samavatar.model_report import format_summary, model_summary
    from samavatar.params import DEFAULT_ROBOT

    robot = DEFAULT_ROBOT.without_rod() if args.no_rod else DEFAULT_ROBOT
    summary = model_summary(robot, pose=args.pose, tethered=not args.untethered)
    if args.json:
        print(json.dumps(summary))
    else:
        print(format_summary(summary))
    return 0


def hold_controller_for(sim: Simulator) -> HoldController:
    """The simple hold controller with the simulator's nominal model (mass, tether force)."""
    from samavatar.control.base import ControllerModel
    from samavatar.control.hold import HoldController

    origin = sim.world.layout.body_origin_W
    return HoldController(
        ControllerModel.nominal(sim.cad, sim.cad_tether_force_n),
        z_ref_m=float(origin[2]),
        hold_xy_W=None if sim.scene == "rig" else (float(origin[0]), float(origin[1])),
    )


def _cmd_sim(args: argparse.Namespace) -> int:
    if args.log_images > 0.0 and (args.log or args.log_ros2 or args.foxglove or args.ros2):
        _default_gl_backend()  # the eyes' images
    from samavatar.record.loop import hover_summary, run
    from samavatar.sim.simulator import Simulator
    from samavatar.sim.world import write_assets

    if args.export:
        for path in write_assets(args.export):
            print(path)
        return 0
    sim = Simulator(args.scene, generator=args.generator, seed=args.seed, spec=args.world)
    for fault in args.fault:
        sim.inject(fault)
    controller = hold_controller_for(sim)
    lives: list[Any] = []
    if args.foxglove:
        from samavatar.record.live import FoxgloveLive

        lives.append(FoxgloveLive(sim.robot, port=args.foxglove_port))
        sys.stderr.write(f"Foxglove: open connection {lives[-1].url} (the run keeps to real time)\n")
    if args.ros2:
        try:
            from samavatar.ros2.live import Ros2LiveSink
        except ImportError as exc:
            raise SystemExit(f"--ros2 needs the ros2 extra: pip install -e '.[ros2]' ({exc})") from None
        lives.append(Ros2LiveSink(sim.robot, router=args.ros2_router, domain_id=args.ros2_domain))
        sys.stderr.write(
            f"ROS 2: node samavatar_sim (zenoh session {lives[-1].node.zid}) on router {args.ros2_router}, "
            f"domain {args.ros2_domain} (the run keeps to real time)\n"
        )
    try:
        log, wall = run(
            sim,
            controller,
            args.duration,
            log_path=args.log,
            progress=not args.json and not args.quiet,
            label=f"sim {args.scene}",
            images_hz=args.log_images if args.log or lives or args.log_ros2 else 0.0,
            live=lives,
            ros2_log=args.log_ros2,
            meta={
                "seed": args.seed,
                "controller": "hold",
                "world": args.world.label,
                "faults": [f.describe() for f in args.fault],
            },
        )
    finally:
        for x in lives:
            x.close()
    summary = hover_summary(log, sim, wall, args.duration)
    if args.log:
        summary["log"] = str(args.log)
    if args.json:
        print(json.dumps(summary))
    else:
        print(
            f"scene {summary['scene']}, world {args.world.label}: {args.duration:.1f} s simulated in {wall:.2f} s "
            f"({summary['real_time_factor']:.1f}x real time)"
        )
        print(
            f"  tether tension   {summary['tether_tension_n']:8.2f} N   (expected {summary['expected_tether_n']:.2f})"
        )
        print(
            f"  rotor thrust     {summary['thrust_n']:8.2f} N   (expected {summary['expected_thrust_n']:.2f}, "
            f"{100 * summary['thrust_fraction']:.1f} % of max)"
        )
        print(f"  max tilt         {summary['max_tilt_deg']:8.2f} deg")
        print(f"  max radial       {summary['max_radial_m']:8.4f} m")
        print(f"  MuJoCo warnings  {summary['mujoco_warnings'] or 'none'}")
        print(f"  inner loops      {'C, in the physics step' if summary['native'] else 'Python (the reference)'}")
        if args.log:
            print(f"  log              {args.log}")
    return 0


def _cmd_view(args: argparse.Namespace) -> int:
    import os

    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        print(
            "samavatar view: no display here (DISPLAY is not set). Run it on a desktop, or use "
            "`samavatar sim` for a headless run and `samavatar sim --export DIR` to get the MJCF files "
            "for another viewer.",
            file=sys.stderr,
        )
        return 3
    import mujoco.viewer

    from samavatar.sim.simulator import Simulator

    sim = Simulator(args.scene, generator=args.generator, spec=args.world)
    controller = hold_controller_for(sim)
    with mujoco.viewer.launch_passive(sim.model, sim.data) as viewer:
        import time as _time

        state = sim.state()
        while viewer.is_running():
            t0 = _time.perf_counter()
            state = sim.step(controller(state))
            viewer.sync()
            _time.sleep(max(0.0, sim.control_dt - (_time.perf_counter() - t0)))
    return 0


def _world_arg(text: str) -> Any:
    """argparse type of --world: a shipped world's name or a world file."""
    from samavatar.params import ParameterError
    from samavatar.sim.realism import load_world

    try:
        return load_world(text)
    except ParameterError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def add_world_option(p: argparse.ArgumentParser, default: str = "paper-rig") -> None:
    from samavatar.sim.realism import world_names

    p.add_argument(
        "--world",
        type=_world_arg,
        default=default,
        help=f"the simulated world: {' or '.join(world_names())} (shipped) or a world file (.toml); default {default}",
    )


def add_jobs_option(p: argparse.ArgumentParser, most: int, default_text: str) -> None:
    p.add_argument(
        "--jobs",
        type=int_in(1, most),
        default=None,
        # the variable is samavatar.experiments.validation.JOBS_ENV (not imported: the parser stays light)
        help=f"processes in parallel (default: $SAMAVATAR_JOBS, else {default_text})",
    )
    p.add_argument(
        "--engine",
        choices=["local", "ray"],
        default=None,
        help="where the runs go: processes here (local, the default) or Ray tasks (the ray extra)",
    )
    p.add_argument(
        "--address",
        default=None,
        help="with ray: an existing cluster (auto, or ray://HOST:10001); without: a local Ray instance of --jobs CPUs",
    )


def add_controller_option(p: argparse.ArgumentParser) -> None:
    from samavatar.control.base import BASE_MODES

    p.add_argument(
        "--controller",
        choices=list(BASE_MODES),
        default="proposed",
        help="the base controller: the paper's law (proposed), DJI's alone (dji), or whole-body",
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
    from pathlib import Path

    from samavatar.experiments.validation import (
        sensitivity,
        sensitivity_table,
        sweep,
        sweep_table,
        table,
        validate,
    )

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
    print(f"note: {summary['note']}")
    if out_dir is not None:
        print(f"figure {summary['figure']}, summary {out_dir / 'validation.json'}, logs {', '.join(summary['logs'])}")
    return 0


def _cmd_calibrate(args: argparse.Namespace) -> int:
    from pathlib import Path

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


def _cmd_export(args: argparse.Namespace) -> int:
    from samavatar.params import DEFAULT_ROBOT
    from samavatar.urdf import write_urdf

    robot = DEFAULT_ROBOT.without_rod() if args.no_rod else DEFAULT_ROBOT
    print(write_urdf(args.urdf, robot))
    return 0


def _cmd_worlds(args: argparse.Namespace) -> int:
    from dataclasses import fields

    from samavatar.params import ParameterError
    from samavatar.sim.realism import Imperfections, load_world, world_names

    if args.name is None:
        bad = 0
        for name in world_names():
            try:
                w = load_world(name)
            except ParameterError as e:
                print(f"{name:12s} INVALID: {e}")
                bad += 1
                continue
            print(f"{w.name:12s} v{w.version}  {w.description}")
        return 1 if bad else 0
    w = args.name
    if args.json:
        print(json.dumps(w.summary()))
        return 0
    print(f"world {w.name} v{w.version}: {w.description}")
    for k, v in w.provenance:
        print(f"  {k}: {v}")
    for f in fields(Imperfections):
        print(f"  {f.metadata['group']}.{f.name} = {getattr(w.imperfections, f.name)}  ({f.metadata['why']})")
    return 0


def robot_side_for(
    scene: str,
    seed: int = 0,
    scale: float = 1.0,
    arm_task: str = "position",
    world: Any = None,
    controller: BaseMode = "proposed",
) -> Any:
    """The robot for `samavatar teleop --scene`: a plain scene, or a task scene in the rig."""
    from samavatar.tasks.scenes import TASKS, build
    from samavatar.teleop.side import RobotSide

    if scene in TASKS:
        from samavatar.tasks.monitor import TaskMonitor

        layout = build(scene, seed)
        robot = RobotSide(
            "rig",
            seed=seed,
            props_xml=layout.props_xml,
            extra_xml=layout.extra_xml,
            scale=scale,
            arm_task=arm_task,  # type: ignore[arg-type]
            world=world,
            controller=controller,
        )
        # the referee runs for a person too: plugs mate, the hook snaps on, the switch latches
        monitor = TaskMonitor(robot.simulator("a task scene"), layout)
        robot.on_step = monitor.step
        robot.task_status = lambda: {
            "name": scene,
            "success": monitor.succeeded(),
            "events": [[round(t, 2), e] for t, e in monitor.events[-8:]],
        }
        return robot
    return RobotSide(scene, seed=seed, scale=scale, arm_task=arm_task, world=world, controller=controller)  # type: ignore[arg-type]


def _default_gl_backend() -> None:
    """Off-screen rendering without a display: OSMesa, unless MUJOCO_GL says otherwise (before mujoco loads)."""
    import os

    os.environ.setdefault("MUJOCO_GL", "osmesa" if not os.environ.get("DISPLAY") else "glfw")


def _cmd_teleop(args: argparse.Namespace) -> int:
    import asyncio

    _default_gl_backend()
    from samavatar.teleop.server import TeleopServer, VideoConfig

    video = VideoConfig(args.video_width, args.video_height, args.fps, enabled=not args.no_video)
    robot = robot_side_for(
        args.scene,
        seed=args.seed,
        scale=args.scale,
        arm_task=args.arm_task,
        world=args.world,
        controller=args.controller,
    )
    for fault in args.fault:
        robot.sim.inject(fault)
    if args.log:
        robot.start_log(Path(args.log), {"scene": args.scene, "seed": args.seed})
    if args.foxglove:
        print(f"Foxglove: open connection {robot.start_live(args.foxglove_port)}", flush=True)
    server = TeleopServer(
        robot,
        args.host,
        args.port,
        certfile=args.cert,
        keyfile=args.key,
        video=video,
        record=Path(args.record) if args.record else None,
    )
    server.start_robot()

    def ready() -> None:
        print(
            f"samavatar teleop: scene {args.scene}, world {args.world.label}, controller {robot.stack.base.mode}, "
            f"arm task {args.arm_task}, hand scale {args.scale:g}; "
            f"operator page at {server.url}",
            flush=True,
        )
        if server.token:
            print("  (an access token is required on this address: use the URL above)", flush=True)
        if args.host in ("0.0.0.0", "::"):
            print(f"  bound to every address of this machine (port {server.bound_port})", flush=True)

    try:
        asyncio.run(server.serve(on_ready=ready))
    except KeyboardInterrupt:
        pass
    finally:
        server.shutdown()
    return 0


def _cmd_replay(args: argparse.Namespace) -> int:
    from samavatar.teleop.replay import replay

    n = replay(args.file, args.url, speed=args.speed, insecure=args.insecure)
    print(f"replayed {n} messages into {args.url}")
    return 0


def _cmd_tasks(args: argparse.Namespace) -> int:
    if args.video is not None:
        _default_gl_backend()
    from samavatar.tasks.runner import run_task
    from samavatar.tasks.scenes import TASKS

    names = list(TASKS) if args.name == "all" else [args.name]
    results = {}
    for name in names:
        video = None
        if args.video is not None:  # several tasks: one file each, the task's name before the suffix
            path = Path(args.video)
            video = path if len(names) == 1 else path.with_name(f"{path.stem}_{name}{path.suffix or '.mp4'}")
        r = run_task(
            name,
            seed=args.seed,
            operator=args.operator,
            timeout_s=args.timeout,
            video=video,
            video_camera=args.camera,
            faults=args.fault,
            world=args.world,
            controller=args.controller,
            foxglove_port=args.foxglove_port if args.foxglove else None,
            log=None
            if args.log is None
            else (
                Path(args.log) if len(names) == 1 else Path(args.log).with_name(f"{Path(args.log).stem}_{name}.mcap")
            ),
        )
        results[name] = r
        if not args.json:
            extra = f"  ({r['note']})" if "note" in r else ""
            if r.get("faults_seen"):
                extra += "  faults seen: " + ", ".join(f"{c} at {t:.2f} s" for c, t in r["faults_seen"].items())
            print(
                f"{name:13s} {'SUCCESS' if r['success'] else 'fail   '}  {r['duration_s']:6.1f} s  "
                f"peak tilt {r['peak_tilt_deg']:5.2f} deg  peak hand contact {r['peak_hand_contact_n']:6.1f} N  "
                f"tether {r['tether_tension_range_n'][0]:.1f}-{r['tether_tension_range_n'][1]:.1f} N{extra}",
                flush=True,
            )
    if args.json:
        print(json.dumps(results))
    failed = [name for name, r in results.items() if not r["success"]]
    if failed and not args.json:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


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


def parse_seeds(text: str) -> list[int]:
    """``"0-9"``, ``"3"`` or ``"0,2,5-7"`` -> the seeds, in order, each once."""
    seeds: list[int] = []
    try:
        for part in text.split(","):
            lo, _, hi = part.strip().partition("-")
            first, last = int(lo), int(hi) if hi else int(lo)
            if first < 0 or last < first:
                raise ValueError
            seeds += [s for s in range(first, last + 1) if s not in seeds]
    except ValueError:
        raise ValueError(f"--seeds must look like 0-9 or 0,2,5-7 (non-negative, low-high); got {text!r}") from None
    return seeds


def _cmd_tasks_sweep(args: argparse.Namespace) -> int:
    from samavatar.experiments.validation import default_jobs
    from samavatar.tasks.runner import sweep
    from samavatar.tasks.scenes import TASKS

    seeds = parse_seeds(args.seeds)
    names = list(TASKS) if args.name == "all" else [args.name]
    jobs = args.jobs if args.jobs is not None else min(default_jobs(cap=1024), len(names) * len(seeds))

    def progress(done: int, total: int, r: dict[str, Any]) -> None:
        if not args.quiet:
            verdict = "SUCCESS" if r["success"] else "fail"
            how = f"{r['duration_s']:.1f} s" if "error" not in r else f"did not come back ({r['error']})"
            print(f"[{done}/{total}] {r['task']} seed {r['seed']}: {verdict} {how}", file=sys.stderr)

    out = sweep(
        names,
        seeds,
        operator=args.operator,
        timeout_s=args.timeout,
        jobs=jobs,
        progress=progress,
        world=args.world,
        controller=args.controller,
    )
    if args.json:
        print(json.dumps(out))
        return 0
    head = f"{'task':13s} {'success':>8s}  {'duration':>11s}  {'peak tilt':>9s}  {'hand contact':>12s}"
    print(f"{head}  tether range  failed seeds")
    for name, r in out.items():
        dur = f"{r['duration_s'][0]:.1f}-{r['duration_s'][1]:.1f} s" if r["duration_s"] else "-"
        lo, hi = r["tether_tension_range_n"]
        failed = ", ".join(map(str, r["failed_seeds"])) or "-"
        print(
            f"{name:13s} {r['successes']:>3d}/{r['runs']:<4d}  {dur:>11s}  {r['peak_tilt_deg']:5.2f} deg  "
            f"{r['peak_hand_contact_n']:9.1f} N  {lo:5.1f}-{hi:5.1f} N  {failed}"
        )
    return 0


class _Help(argparse.ArgumentDefaultsHelpFormatter):
    """Every option's help ends with its default."""


TASK_NAMES = ["debris", "retrieval", "reconnection", "securing", "power"]


def add_foxglove_options(p: argparse.ArgumentParser, how: str, port: int = 8765) -> None:
    p.add_argument(
        "--foxglove",
        action="store_true",
        help=f"serve the run live to Foxglove (WebSocket, ws://127.0.0.1:PORT), {how}",
    )
    p.add_argument("--foxglove-port", type=int_in(0, 65535), default=port, help="its port (0: any free one)")


def float_in(lo: float, hi: float, *, open_lo: bool = False) -> Any:
    """An argparse type: a number in [lo, hi] (or (lo, hi] with open_lo), said in the error."""
    import math

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
        if not math.isfinite(v) or v > hi or v < lo or (open_lo and v == lo):
            bracket = "(" if open_lo else "["
            raise argparse.ArgumentTypeError(f"must be in {bracket}{lo:g}, {hi:g}], got {text!r}")
        return v

    parse.__name__ = "number"
    return parse


def int_in(lo: int, hi: int) -> Any:
    """An argparse type: a whole number in [lo, hi], said in the error."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"must be in {lo}..{hi}, got {text!r}")
        return v

    parse.__name__ = "integer"
    return parse


def add_fault_option(p: argparse.ArgumentParser, when: str) -> None:
    """``--fault SPEC`` (repeatable) for a command that runs the world."""
    p.add_argument(
        "--fault",
        action="append",
        type=_fault_spec,
        default=[],
        metavar="SPEC",
        help=f"inject a fault, KIND[:TARGET][@START[+DURATION]][=MAGNITUDE], {when} "
        "(repeatable; `samavatar faults list`)",
    )


def _fault_spec(text: str) -> Any:
    from samavatar.sim.faults import Fault, FaultError

    try:
        return Fault.parse(text)
    except FaultError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


SEED = int_in(0, 2**32 - 1)
DAY_S = 86400.0


def _ros2_bridge() -> Any:
    try:
        from samavatar.ros2 import bridge
    except ImportError as exc:
        raise SystemExit(f"samavatar ros2 needs the ros2 extra: pip install -e '.[ros2]' ({exc})") from None
    return bridge


def _ros2_link(args: argparse.Namespace) -> dict[str, Any]:
    """The options every `samavatar ros2` program joins the ROS 2 graph with."""
    return {"router": args.router, "domain_id": args.domain, "quiet": args.quiet, "distro": args.distro}


def _cmd_ros2_sim(args: argparse.Namespace) -> int:
    if args.images > 0.0:
        _default_gl_backend()  # the eyes' images
    run = _ros2_bridge().run_sim
    summary = run(
        args.scene, world=args.world, seed=args.seed, duration_s=args.duration, wait_s=args.wait,
        images_hz=args.images, log_path=args.log, **_ros2_link(args),
    )  # fmt: skip
    print(json.dumps(summary) if args.json else _ros2_text(summary))
    return 0


def _cmd_ros2_onboard(args: argparse.Namespace) -> int:
    run = _ros2_bridge().run_onboard
    summary = run(
        args.scene, controller=args.controller, sequence=args.sequence, duration_s=args.duration,
        connect_timeout_s=args.connect_timeout, link_timeout_s=args.link_timeout, **_ros2_link(args),
    )  # fmt: skip
    print(json.dumps(summary) if args.json else _ros2_text(summary))
    return 0


def _cmd_ros2_router(args: argparse.Namespace) -> int:
    _ros2_bridge().run_router(args.listen, args.duration)
    return 0


def _ros2_text(summary: dict[str, Any]) -> str:
    return "\n".join(f"{k}: {v}" for k, v in summary.items())


def build_parser() -> argparse.ArgumentParser:
    from samavatar.params import POSES
    from samavatar.sim.faults import FAULT_NAMES

    parser = argparse.ArgumentParser(
        prog="samavatar",
        description="Suspended Aerial Manipulation Avatar: model, simulator, controllers.",
        formatter_class=_Help,
    )
    parser.add_argument("--version", action="version", version=f"samavatar {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    def add(name: str, help_: str, parent: Any = sub) -> argparse.ArgumentParser:
        p: argparse.ArgumentParser = parent.add_parser(name, help=help_, description=help_, formatter_class=_Help)
        return p

    p = add("model", "print the robot at a glance (masses, CoM, inertia, hover thrust)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.add_argument("--pose", choices=sorted(POSES), default="home", help="joint configuration")
    p.add_argument("--no-rod", action="store_true", help="the robot without the test rig's rod")
    p.add_argument("--untethered", action="store_true", help="no tether: the drone lifts everything")
    p.set_defaults(func=_cmd_model)

    scenes = ["rig", "crane", "free"]
    p = add("sim", "run the simulator with a simple hold controller and print a summary")
    p.add_argument("--scene", choices=scenes, default="rig", help="the test rig, a crane's tether, or no tether")
    p.add_argument("--duration", type=float_in(0.0, DAY_S, open_lo=True), default=10.0, help="simulated seconds")
    p.add_argument("--seed", type=SEED, default=0, help="seed of the sensor noise")
    p.add_argument(
        "--generator",
        choices=["counterweight", "springs"],
        default=None,
        help="force generator of the tether (None: the robot's, a counterweight)",
    )
    p.add_argument(
        "--log", default=None, help="write every signal at 100 Hz, the robot's frames and model to this MCAP file"
    )
    p.add_argument(
        "--log-ros2",
        default=None,
        metavar="DIR",
        help="also write the ROS 2 flavour of the log: a rosbag2 (CDR, MCAP storage) that `ros2 bag play` replays",
    )
    p.add_argument(
        "--log-images",
        type=float_in(0.0, 100.0),
        default=5.0,
        metavar="HZ",
        help="with --log, --log-ros2 or --foxglove: both eyes' images (320 x 180 JPEG) this often; 0: none",
    )
    add_foxglove_options(p, "in real time")
    p.add_argument(
        "--ros2",
        action="store_true",
        help="publish the robot live to ROS 2 over Zenoh (rmw_zenoh's conventions; the ros2 extra), in real time",
    )
    p.add_argument("--ros2-router", default="tcp/localhost:7447", help="the Zenoh router to join (rmw_zenoh's default)")
    p.add_argument("--ros2-domain", type=int_in(0, 232), default=0, help="ROS_DOMAIN_ID")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--export", metavar="DIR", default=None, help="write the MJCF files to DIR and exit")
    add_world_option(p)
    add_fault_option(p, "its start in simulated seconds")
    p.set_defaults(func=_cmd_sim)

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

    p = add("export", "write the robot's description for other tools (URDF for RViz, Foxglove, ROS)")
    p.add_argument("--urdf", metavar="DIR", required=True, help="write DIR/sam_a.urdf (the directory is created)")
    p.add_argument("--no-rod", action="store_true", help="the robot without the test rig's rod")
    p.set_defaults(func=_cmd_export)

    p = add("worlds", "list the shipped worlds, or show one world's figures with their reasons")
    p.add_argument("name", nargs="?", type=_world_arg, default=None, help="a world name or file")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_worlds)

    p = add("teleop", "serve the operator station: simulator in real time, web page, WebSocket")
    p.add_argument(
        "--scene", choices=[*scenes, *TASK_NAMES], default="rig", help="a scene, or one of the five tasks (in the rig)"
    )
    p.add_argument("--host", default="127.0.0.1", help="address to bind (other than loopback: a token is required)")
    p.add_argument("--port", type=int_in(0, 65535), default=8765, help="TCP port (0: any free one)")
    p.add_argument("--cert", default=None, help="TLS certificate (PEM); with --key serves HTTPS/WSS")
    p.add_argument("--key", default=None, help="TLS private key (PEM)")
    p.add_argument("--record", default=None, help="record the operator's messages to this file (JSON lines)")
    p.add_argument("--seed", type=SEED, default=0, help="seed of the sensor noise and of a task scene's layout")
    p.add_argument(
        "--video-width", type=int_in(16, 2560), default=480, help="per-eye image width (16:9 with the height)"
    )
    p.add_argument("--video-height", type=int_in(16, 1440), default=270, help="per-eye image height")
    p.add_argument(
        "--fps",
        type=float_in(0.0, 60.0, open_lo=True),
        default=10.0,
        help="video frames per second (it gives way if the CPU cannot)",
    )
    p.add_argument("--no-video", action="store_true", help="send no video (telemetry only)")
    p.add_argument(
        "--scale",
        type=float_in(0.1, 10.0),
        default=1.0,
        help="hand motion scale, robot reach / operator reach (0.47 / your arm length)",
    )
    p.add_argument(
        "--arm-task",
        choices=["position", "pose"],
        default="position",
        help="what the arms follow: the palm position (the paper's CLIK) or position and orientation",
    )
    add_fault_option(p, "its start in seconds after the server starts")
    p.add_argument(
        "--log", default=None, help="write every signal at 100 Hz, the robot's frames and model to this MCAP file"
    )
    add_foxglove_options(p, "beside the operator page (on loopback)", port=8766)
    add_world_option(p)
    add_controller_option(p)
    p.set_defaults(func=_cmd_teleop)

    p = add("replay", "send a recorded operator session to a running `samavatar teleop`")
    p.add_argument("file", help="a session recorded with `samavatar teleop --record`")
    p.add_argument("--url", default="ws://127.0.0.1:8765/ws", help="the server's WebSocket URL (with ?token=)")
    p.add_argument(
        "--speed", type=float_in(0.0, 100.0, open_lo=True), default=1.0, help="playback speed (2: twice as fast)"
    )
    p.add_argument("--insecure", action="store_true", help="accept a self-signed TLS certificate")
    p.set_defaults(func=_cmd_replay)

    p = add("tasks", "the five post-disaster tasks of the paper, as simulated scenarios")
    tsub = p.add_subparsers(dest="tasks_command", required=True)
    p = add("run", "run one task or all, with the scripted operator (or none); exits 1 if a task fails", tsub)
    p.add_argument("name", nargs="?", default="all", choices=["all", *TASK_NAMES], help="which task")
    p.add_argument("--seed", type=SEED, default=0, help="seed of the scene's layout and the sensor noise")
    p.add_argument("--operator", choices=["scripted", "none"], default="scripted", help="who acts")
    p.add_argument(
        "--timeout", type=float_in(0.0, DAY_S, open_lo=True), default=60.0, help="simulated seconds per task"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object keyed by task")
    p.add_argument("--video", metavar="PATH", help="write an MP4 of each task (with 'all': PATH_task.mp4)")
    p.add_argument("--camera", choices=["chase", "head"], default="chase", help="the video's camera")
    add_fault_option(p, "its start counted from the task's start")
    p.add_argument(
        "--log",
        metavar="PATH",
        default=None,
        help="write every signal at 100 Hz, the robot's frames and model to this MCAP (with 'all': PATH_task.mcap)",
    )
    add_foxglove_options(p, "in real time")
    add_world_option(p)
    add_controller_option(p)
    p.set_defaults(func=_cmd_tasks, command="tasks")
    p = add("sweep", "run tasks over many seeds: success rate and worst figures per task", tsub)
    p.add_argument("name", nargs="?", default="all", choices=["all", *TASK_NAMES], help="which task")
    p.add_argument("--seeds", default="0-9", help="which seeds, e.g. 0-9 or 0,2,5-7")
    p.add_argument("--operator", choices=["scripted", "none"], default="scripted", help="who acts")
    p.add_argument(
        "--timeout", type=float_in(0.0, DAY_S, open_lo=True), default=60.0, help="simulated seconds per task"
    )
    add_jobs_option(p, 1024, "one per CPU")
    p.add_argument("--json", action="store_true", help="print one JSON object keyed by task")
    p.add_argument("--quiet", action="store_true", help="no line per finished run")
    add_world_option(p)
    add_controller_option(p)
    p.set_defaults(func=_cmd_tasks_sweep, command="tasks")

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

    p = add("ros2", "the robot over ROS 2 (Zenoh, rmw_zenoh's wire format; the ros2 extra): sim, onboard, router")
    rsub = p.add_subparsers(dest="ros2_command", required=True)

    def ros2_link(p: argparse.ArgumentParser) -> None:
        p.add_argument("--router", default="tcp/localhost:7447", help="the Zenoh router to join (rmw_zenoh's default)")
        p.add_argument("--domain", type=int_in(0, 232), default=0, help="ROS_DOMAIN_ID")
        p.add_argument(
            "--distro",
            choices=["jazzy", "kilted"],
            default="jazzy",
            help="the ROS 2 distribution the other nodes run (their type hashes differ)",
        )
        p.add_argument("--json", action="store_true", help="print one JSON object at the end")
        p.add_argument("--quiet", action="store_true", help="no lines on stderr as things happen")

    p = add("sim", "the simulated robot as the real one on ROS 2 (its sensors, eyes, frames; takes its commands)", rsub)
    p.add_argument("--scene", choices=scenes, default="rig", help="which scene")
    p.add_argument(
        "--duration", type=float_in(0.0, DAY_S, open_lo=True), default=600.0, help="simulated seconds, after authority"
    )
    p.add_argument("--seed", type=SEED, default=0, help="seed of the sensor noise")
    p.add_argument(
        "--wait",
        type=float_in(0.0, DAY_S),
        default=None,
        help="seconds to wait for the onboard side to take control authority (default: for ever; 0: start at once)",
    )
    p.add_argument(
        "--images", type=float_in(0.0, 100.0), default=5.0, metavar="HZ", help="both eyes' images this often; 0: none"
    )
    p.add_argument("--log", default=None, help="write the run (the true state too) to this MCAP file")
    ros2_link(p)
    add_world_option(p)
    p.set_defaults(func=_cmd_ros2_sim, command="ros2")
    p = add("onboard", "the onboard stack flying a robot that offers the ROS 2 topics (ros2 sim or the real one)", rsub)
    p.add_argument("--scene", choices=scenes, default="rig", help="the robot's configuration (with its rod on the rig)")
    p.add_argument(
        "--sequence",
        choices=["validation", "validation-fast", "hold"],
        default="validation-fast",
        help="what it flies: the validation experiment's arm motions (full or fast), or home",
    )
    p.add_argument(
        "--duration",
        type=float_in(0.0, DAY_S, open_lo=True),
        default=None,
        help="seconds of the robot's clock (default: the sequence's settle and motions; hold: 60)",
    )
    p.add_argument(
        "--connect-timeout",
        type=float_in(0.0, 3600.0, open_lo=True),
        default=30.0,
        help="seconds to wait for the robot",
    )
    p.add_argument(
        "--link-timeout",
        type=float_in(0.0, DAY_S, open_lo=True),
        default=10.0,
        help="seconds without the robot (holding) before the run ends",
    )
    ros2_link(p)
    add_controller_option(p)
    p.set_defaults(func=_cmd_ros2_onboard, command="ros2")
    p = add("router", "a Zenoh router on this machine (as rmw_zenohd), until Ctrl-C", rsub)
    p.add_argument("--listen", default="tcp/127.0.0.1:7447", help="the endpoint it listens on")
    p.add_argument("--duration", type=float_in(0.0, DAY_S, open_lo=True), default=None, help="stop after this long")
    p.set_defaults(func=_cmd_ros2_router, command="ros2")

    p = add("view", "open MuJoCo's interactive viewer on a scene (needs a display)")
    p.add_argument("--scene", choices=scenes, default="rig", help="which scene")
    p.add_argument("--generator", choices=["counterweight", "springs"], default=None, help="force generator")
    add_world_option(p)
    p.set_defaults(func=_cmd_view)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if getattr(args, "engine", None) or getattr(args, "address", None):
            from samavatar.parallel import configure

            configure(args.engine, args.address)
        return int(args.func(args))
    except BrokenPipeError:  # the reader went away (e.g. `| head`): not an error of ours
        sys.stderr.close()
        return 0
    except (ValueError, OSError, RuntimeError) as exc:  # RuntimeError: runs of a sweep that did not come back
        print(f"samavatar {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
