"""A simple hold controller: altitude and yaw held, roll and pitch left to the autopilot at zero.

Thrust: T = m g - F_t + m (-b dz - k (z - z_ref)), sent as a fraction of the maximum in
vertical-thrust mode; horizontal angle mode with zero roll and pitch; yaw rate
-k_psi (psi - psi_ref). Arms, head and hands keep their references. This is the altitude
and yaw part of the paper's eq. (DJI_control) with the DJI controller alone on attitude.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from samavatar.interfaces import AutopilotCommand, Command, RobotState
from samavatar.params import G


@dataclass(frozen=True)
class HoldGains:
    k_z: float = 4.0  # [1/s^2]
    b_z: float = 3.5  # [1/s]
    k_yaw: float = 1.5  # [1/s]
    # horizontal position hold (untethered only): tilt = -(k_xy e + b_xy de) / g
    k_xy: float = 1.0  # [1/s^2]
    b_xy: float = 1.6  # [1/s]
    max_tilt_rad: float = 0.15


class HoldController:
    """Holds z_ref and psi_ref. ``mass_kg``, ``tether_force_n``, ``max_thrust_n`` are the controller's
    own copy of the model (they may differ from the simulator's)."""

    def __init__(
        self,
        mass_kg: float,
        tether_force_n: float,
        max_thrust_n: float,
        z_ref_m: float,
        psi_ref_rad: float = 0.0,
        gains: HoldGains = HoldGains(),
        g: float = G,
        hold_xy_W: tuple[float, float] | None = None,
    ) -> None:
        if not (mass_kg > 0 and max_thrust_n > 0 and math.isfinite(z_ref_m)):
            raise ValueError("mass_kg and max_thrust_n must be > 0 and z_ref_m finite")
        self.mass_kg = mass_kg
        self.tether_force_n = tether_force_n
        self.max_thrust_n = max_thrust_n
        self.z_ref_m = z_ref_m
        self.psi_ref_rad = psi_ref_rad
        self.gains = gains
        self.g = g
        self.hold_xy_W = hold_xy_W

    def thrust_n(self, state: RobotState) -> float:
        m, k = self.mass_kg, self.gains
        z, dz = float(state.p_W[2]), float(state.v_W[2])
        return m * self.g - self.tether_force_n + m * (-k.b_z * dz - k.k_z * (z - self.z_ref_m))

    def yaw_rate(self, state: RobotState) -> float:
        err = math.remainder(float(state.euler_rad[2]) - self.psi_ref_rad, 2.0 * math.pi)
        return -self.gains.k_yaw * err

    def tilt_refs(self, state: RobotState) -> tuple[float, float]:
        """(roll, pitch) references: zero, or a position hold when ``hold_xy_W`` is set."""
        if self.hold_xy_W is None:
            return 0.0, 0.0
        k = self.gains
        ax = -k.k_xy * (float(state.p_W[0]) - self.hold_xy_W[0]) - k.b_xy * float(state.v_W[0])
        ay = -k.k_xy * (float(state.p_W[1]) - self.hold_xy_W[1]) - k.b_xy * float(state.v_W[1])
        psi = float(state.euler_rad[2])
        c, s = math.cos(psi), math.sin(psi)
        ax_b, ay_b = c * ax + s * ay, -s * ax + c * ay  # desired acceleration in the heading frame
        lim = k.max_tilt_rad
        pitch = min(max(ax_b / self.g, -lim), lim)  # nose down (positive pitch) accelerates forward
        roll = min(max(-ay_b / self.g, -lim), lim)
        return roll, pitch

    def __call__(self, state: RobotState) -> Command:
        frac = self.thrust_n(state) / self.max_thrust_n
        roll, pitch = self.tilt_refs(state)
        return Command(
            AutopilotCommand(
                thrust_fraction=min(max(frac, 0.0), 1.0),
                roll=roll,
                pitch=pitch,
                yaw_rate=self.yaw_rate(state),
                horizontal_mode="angle",
            )
        )
