"""The options and argument types every `samavatar` command shares: each checks its value and names
what is allowed."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

AddParser = Callable[..., argparse.ArgumentParser]
"""``add(name, help, parent=None)``: a (sub)command's parser (the root's subcommands without a parent)."""


def world_arg(text: str) -> Any:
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
        type=world_arg,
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


class Help(argparse.ArgumentDefaultsHelpFormatter):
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


def default_gl_backend() -> None:
    """Off-screen rendering without a display: OSMesa, unless MUJOCO_GL says otherwise (before mujoco loads)."""
    import os

    os.environ.setdefault("MUJOCO_GL", "osmesa" if not os.environ.get("DISPLAY") else "glfw")
