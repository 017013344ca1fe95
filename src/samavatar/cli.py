"""The `samavatar` command line."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from samavatar import __version__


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


def build_parser() -> argparse.ArgumentParser:
    from samavatar.params import POSES

    parser = argparse.ArgumentParser(
        prog="samavatar", description="Suspended Aerial Manipulation Avatar: model, simulator, controllers."
    )
    parser.add_argument("--version", action="version", version=f"samavatar {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("model", help="print the robot at a glance (masses, CoM, inertia, hover thrust)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.add_argument(
        "--pose", choices=sorted(POSES), default="home", help="joint configuration (default: home)"
    )
    p.add_argument("--no-rod", action="store_true", help="the robot without the test rig's rod")
    p.add_argument("--untethered", action="store_true", help="no tether: the drone lifts everything")
    p.set_defaults(func=_cmd_model)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except BrokenPipeError:  # the reader went away (e.g. `| head`): not an error of ours
        sys.stderr.close()
        return 0
    except (ValueError, OSError) as exc:
        print(f"samavatar {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
