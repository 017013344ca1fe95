"""A simple hold controller: altitude and yaw held, roll and pitch left to the autopilot.

It is the baseline outer loop (:class:`~samavatar.control.base.BaseController` in ``dji``
mode: the paper's altitude and yaw laws, angle mode) with fixed references, plus, for a
robot with no tether to centre it, an optional horizontal position hold that turns the
position error into small tilt references.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from samavatar.control.base import BaseController, BaseReferences, ControllerModel
from samavatar.interfaces import Command, RobotState
from samavatar.params import DEFAULT_CONTROL, BaseControlParams


@dataclass(frozen=True)
class PositionHoldGains:
    """Horizontal position hold (untethered only): tilt = -(k_xy e + b_xy de) / g."""

    k_xy: float = 1.0  # [1/s^2]
    b_xy: float = 1.6  # [1/s]
    max_tilt_rad: float = 0.15


class HoldController:
    """Holds ``z_ref_m`` and ``psi_ref_rad`` with the controller's own model of the robot."""

    def __init__(
        self,
        model: ControllerModel,
        z_ref_m: float,
        psi_ref_rad: float = 0.0,
        hold_xy_W: tuple[float, float] | None = None,
        params: BaseControlParams = DEFAULT_CONTROL.base,
        gains: PositionHoldGains = PositionHoldGains(),
    ) -> None:
        if not math.isfinite(z_ref_m):
            raise ValueError(f"z_ref_m must be finite, got {z_ref_m}")
        self.base = BaseController(model, "dji", params)
        self.z_ref_m = z_ref_m
        self.psi_ref_rad = psi_ref_rad
        self.hold_xy_W = hold_xy_W
        self.gains = gains
        self._ref: BaseReferences | None = None

    @property
    def tether_force_n(self) -> float:
        return self.base.model.tether_force_n

    @tether_force_n.setter
    def tether_force_n(self, value: float) -> None:
        """Tell the controller the compensating force changed (e.g. a new adjuster ratio)."""
        self.base.model = replace(self.base.model, tether_force_n=float(value))

    def tilt_refs(self, state: RobotState) -> tuple[float, float]:
        """(roll, pitch) references: zero, or a position hold when ``hold_xy_W`` is set."""
        if self.hold_xy_W is None:
            return 0.0, 0.0
        k, g = self.gains, self.base.model.robot.g
        ax = -k.k_xy * (float(state.p_W[0]) - self.hold_xy_W[0]) - k.b_xy * float(state.v_W[0])
        ay = -k.k_xy * (float(state.p_W[1]) - self.hold_xy_W[1]) - k.b_xy * float(state.v_W[1])
        psi = float(state.euler_rad[2])
        c, s = math.cos(psi), math.sin(psi)
        ax_b, ay_b = c * ax + s * ay, -s * ax + c * ay  # desired acceleration in the heading frame
        lim = k.max_tilt_rad
        pitch = min(max(ax_b / g, -lim), lim)  # nose down (positive pitch) accelerates forward
        roll = min(max(-ay_b / g, -lim), lim)
        return roll, pitch

    def __call__(self, state: RobotState) -> Command:
        roll, pitch = self.tilt_refs(state)
        ref = self._ref
        if ref is None or (ref.z_m, ref.psi_rad, ref.roll_rad, ref.pitch_rad) != (
            self.z_ref_m,
            self.psi_ref_rad,
            roll,
            pitch,
        ):  # the references are made again only when they change (most ticks they do not)
            ref = self._ref = BaseReferences(self.z_ref_m, self.psi_ref_rad, roll, pitch)
        return Command(self.base(state, ref))
