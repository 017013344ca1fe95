"""`samavatar teleop`, `replay` and `tasks`: the operator station, recorded sessions, and the five tasks."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from samavatar.cli.options import (
    DAY_S,
    SEED,
    TASK_NAMES,
    AddParser,
    add_controller_option,
    add_fault_option,
    add_foxglove_options,
    add_jobs_option,
    add_world_option,
    default_gl_backend,
    float_in,
    int_in,
    parse_seeds,
)

if TYPE_CHECKING:
    from samavatar.control.base import BaseMode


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


def _cmd_teleop(args: argparse.Namespace) -> int:
    import asyncio

    default_gl_backend()
    from samavatar.teleop.server import TeleopServer
    from samavatar.teleop.session import VideoConfig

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
        default_gl_backend()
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


def register(add: AddParser) -> None:
    """This group's commands on the `samavatar` parser."""

    scenes = ["rig", "crane", "free"]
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
