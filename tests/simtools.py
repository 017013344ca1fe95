"""Helpers shared by the simulator tests."""

from __future__ import annotations

import numpy as np

from samavatar.cli import hold_controller_for
from samavatar.control.hold import HoldController
from samavatar.interfaces import Command
from samavatar.sim.loop import RunLog, run
from samavatar.sim.simulator import Simulator


def hold(sim: Simulator, *, hold_xy: bool = False) -> HoldController:
    c = hold_controller_for(sim)
    assert isinstance(c, HoldController)
    if not hold_xy:
        c.hold_xy_W = None
    return c


def run_for(sim: Simulator, controller: object, seconds: float, **kw: object) -> RunLog:
    log, _ = run(sim, controller, seconds, **kw)  # type: ignore[arg-type]
    return log


def settle(sim: Simulator, seconds: float = 2.0) -> HoldController:
    c = hold(sim)
    run_for(sim, c, seconds)
    return c


def with_arms(controller: HoldController, left: np.ndarray | None, right: np.ndarray | None,
              hands: np.ndarray | None = None) -> object:
    def f(state: object) -> Command:
        cmd = controller(state)  # type: ignore[arg-type]
        cmd.left_arm_motors_rad = left
        cmd.right_arm_motors_rad = right
        cmd.hand_closure = hands
        return cmd

    return f
