"""`samavatar model`, `sim`, `view`, `export` and `worlds`: the robot, its simulator and its worlds."""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING, Any

from samavatar.cli.options import (
    DAY_S,
    SEED,
    AddParser,
    add_fault_option,
    add_foxglove_options,
    add_world_option,
    default_gl_backend,
    float_in,
    int_in,
    world_arg,
)

if TYPE_CHECKING:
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
        default_gl_backend()  # the eyes' images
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


def register(add: AddParser) -> None:
    """This group's commands on the `samavatar` parser."""
    from samavatar.params import POSES

    scenes = ["rig", "crane", "free"]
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

    p = add("view", "open MuJoCo's interactive viewer on a scene (needs a display)")
    p.add_argument("--scene", choices=scenes, default="rig", help="which scene")
    p.add_argument("--generator", choices=["counterweight", "springs"], default=None, help="force generator")
    add_world_option(p)
    p.set_defaults(func=_cmd_view)
    p = add("export", "write the robot's description for other tools (URDF for RViz, Foxglove, ROS)")
    p.add_argument("--urdf", metavar="DIR", required=True, help="write DIR/sam_a.urdf (the directory is created)")
    p.add_argument("--no-rod", action="store_true", help="the robot without the test rig's rod")
    p.set_defaults(func=_cmd_export)

    p = add("worlds", "list the shipped worlds, or show one world's figures with their reasons")
    p.add_argument("name", nargs="?", type=world_arg, default=None, help="a world name or file")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_worlds)
