"""`samavatar ros2 sim`, `onboard` and `router`: the robot over ROS 2 (the ros2 extra)."""

from __future__ import annotations

import argparse
import json
from typing import Any

from samavatar.cli.options import (
    DAY_S,
    SEED,
    AddParser,
    add_controller_option,
    add_world_option,
    default_gl_backend,
    float_in,
    int_in,
)


def _ros2_bridge(side: str = "bridge") -> Any:
    """The ROS 2 module of one side (``bridge``: the simulator's; ``onboard``: the stack's)."""
    import importlib

    try:
        return importlib.import_module(f"samavatar.ros2.{side}")
    except ImportError as exc:
        raise SystemExit(f"samavatar ros2 needs the ros2 extra: pip install -e '.[ros2]' ({exc})") from None


def _ros2_link(args: argparse.Namespace) -> dict[str, Any]:
    """The options every `samavatar ros2` program joins the ROS 2 graph with."""
    return {"router": args.router, "domain_id": args.domain, "quiet": args.quiet, "distro": args.distro}


def _cmd_ros2_sim(args: argparse.Namespace) -> int:
    if args.images > 0.0:
        default_gl_backend()  # the eyes' images
    run = _ros2_bridge().run_sim
    summary = run(
        args.scene, world=args.world, seed=args.seed, duration_s=args.duration, wait_s=args.wait,
        images_hz=args.images, log_path=args.log, **_ros2_link(args),
    )  # fmt: skip
    print(json.dumps(summary) if args.json else _ros2_text(summary))
    return 0


def _cmd_ros2_onboard(args: argparse.Namespace) -> int:
    run = _ros2_bridge("onboard").run_onboard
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


def register(add: AddParser) -> None:
    """This group's commands on the `samavatar` parser."""

    scenes = ["rig", "crane", "free"]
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
