"""The `samavatar` command line: one module a group of commands (``sim``: the model, the simulator
and its worlds; ``experiments``: validate, calibrate, faults; ``teleop``: the station, replay, the
tasks; ``ros2``), their shared options in ``options``."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

from samavatar import __version__
from samavatar.cli import experiments, ros2, sim, teleop
from samavatar.cli.options import Help


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="samavatar",
        description="Suspended Aerial Manipulation Avatar: model, simulator, controllers.",
        formatter_class=Help,
    )
    parser.add_argument("--version", action="version", version=f"samavatar {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    def add(name: str, help_: str, parent: Any = None) -> argparse.ArgumentParser:
        where = sub if parent is None else parent
        p: argparse.ArgumentParser = where.add_parser(name, help=help_, description=help_, formatter_class=Help)
        return p

    for group in (sim, experiments, teleop, ros2):
        group.register(add)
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
