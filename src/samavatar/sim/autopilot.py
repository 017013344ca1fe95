"""Stand-in for DJI's closed A3 autopilot: the command interface, inner loop and mixer.

It accepts what the onboard SDK accepts in the modes the paper uses (vertical thrust as a
fraction of the maximum; horizontal angles or horizontal angular rates; yaw rate), runs
the model-independent PD attitude controller the paper assumes at its own inner-loop
rate, and turns the wrench into six rotor thrusts through the hexacopter mixer:

    rate mode   M = b_Phi (dPhi_d - dPhi)                    ([paper] Sec. V-A-1)
    angle mode  dPhi_d = k (Phi_d - Phi), then the rate loop (a PD on the angle)
    yaw         always a rate command

A world may give the loop the structures a real A3 might have (``AutopilotParams``): an
integrator (M = b (e + ki int e), anti-windup at ``integral_limit_nm``), a first-order lag
of the commanded moment, and a limit on the angle loop's rate demand.

dPhi is the body rate from the gyro (at small angles the Euler rates). Out-of-range or
non-finite commands are clamped (non-finite: replaced by the last valid value) and
counted in :attr:`DJIAutopilot.rejections`; they never reach the rotors.
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np

from samavatar.geometry import Array
from samavatar.interfaces import AutopilotCommand
from samavatar.params import AutopilotParams, RobotParams


def mixer_matrix(robot: RobotParams, layout: list[tuple[float, float]]) -> Array:
    """(4, n) map from rotor thrusts to [T, Mx, My, Mz] in the body frame."""
    af = robot.airframe
    A = np.zeros((4, len(layout)))
    for k, (azimuth, spin) in enumerate(layout):
        x, y = af.rotor_radius_m * math.cos(azimuth), af.rotor_radius_m * math.sin(azimuth)
        A[:, k] = [1.0, y, -x, -af.rotor_torque_coeff_m * spin]
    return A


class DJIAutopilot:
    def __init__(self, params: AutopilotParams, robot: RobotParams, layout: list[tuple[float, float]]) -> None:
        self.params = params
        self.max_thrust_n = robot.airframe.max_thrust_n
        self.rotor_max_n = robot.airframe.rotor_max_thrust_n
        self.A = mixer_matrix(robot, layout)
        self.A_pinv = np.linalg.pinv(self.A)
        self._b = tuple(float(x) for x in params.rate_gain_nms_rad)
        self._w = np.zeros(4)
        self.command = AutopilotCommand()
        self.rejections: Counter[str] = Counter()
        self.saturated = False
        self.saturation_count = 0
        self._thrust_n = 0.0
        self._last_valid = AutopilotCommand()
        self._dt = 1.0 / params.inner_rate_hz
        self._integral = np.zeros(3)  # int e dt per axis [rad]
        self._moment = np.zeros(3)  # lagged moment (when the loop has a bandwidth)
        tau = params.moment_time_constant_s
        self._moment_alpha = 1.0 - math.exp(-self._dt / tau) if tau > 0.0 else 1.0

    def reset(self) -> None:
        self._integral[:] = 0.0
        self._moment[:] = 0.0
        self.command = AutopilotCommand()
        self._last_valid = AutopilotCommand()
        self.rejections.clear()
        self.saturated = False
        self.saturation_count = 0

    # ----------------------------------------------------------------- commands

    def _clamp(self, name: str, value: float, lo: float, hi: float, last: float) -> float:
        if type(value) is float and lo <= value <= hi:  # the usual case, first (NaN fails the test)
            return value
        if not isinstance(value, (int, float, np.floating)) or not math.isfinite(float(value)):
            self.rejections[f"{name}: not finite"] += 1
            return last
        v = float(value)
        if v < lo or v > hi:
            self.rejections[f"{name}: out of [{lo:.3g}, {hi:.3g}]"] += 1
            return min(max(v, lo), hi)
        return v

    def set_command(self, cmd: AutopilotCommand) -> AutopilotCommand:
        """Validate and store a command; returns what will actually be flown."""
        p, last = self.params, self._last_valid
        mode = cmd.horizontal_mode
        if mode not in ("angle", "rate"):
            self.rejections[f"horizontal_mode: {mode!r} is not 'angle' or 'rate'"] += 1
            mode = last.horizontal_mode
        limit = p.max_tilt_cmd_rad if mode == "angle" else p.max_rate_cmd_rad_s
        # roll/pitch carried over from a different mode mean different things: reset to 0
        last_roll = last.roll if mode == last.horizontal_mode else 0.0
        last_pitch = last.pitch if mode == last.horizontal_mode else 0.0
        flown = AutopilotCommand(
            thrust_fraction=self._clamp(
                "thrust_fraction", cmd.thrust_fraction, 0.0, p.max_thrust_fraction, last.thrust_fraction
            ),
            roll=self._clamp("roll", cmd.roll, -limit, limit, last_roll),
            pitch=self._clamp("pitch", cmd.pitch, -limit, limit, last_pitch),
            yaw_rate=self._clamp(
                "yaw_rate", cmd.yaw_rate, -p.max_yaw_rate_cmd_rad_s, p.max_yaw_rate_cmd_rad_s, last.yaw_rate
            ),
            horizontal_mode=mode,
            motors_off=cmd.motors_off is True,
        )
        self.command = flown
        self._last_valid = flown
        return flown

    # --------------------------------------------------------------- inner loop

    def update(self, R_WB: Array, w_B: Array) -> Array:
        """One inner-loop tick: attitude from the AHRS, rates from the gyro -> rotor thrusts (n,)."""
        c, p = self.command, self.params
        if c.motors_off:
            self._thrust_n = 0.0
            self.saturated = False
            self._integral[:] = 0.0
            self._moment[:] = 0.0
            return np.zeros(self.A.shape[1])
        wx, wy, wz = float(w_B[0]), float(w_B[1]), float(w_B[2])
        if c.horizontal_mode == "angle":
            # roll and pitch of R = Rz Ry Rx (scalar maths: this runs at the inner-loop rate)
            phi = math.atan2(float(R_WB[2, 1]), float(R_WB[2, 2]))
            theta = math.asin(max(-1.0, min(1.0, -float(R_WB[2, 0]))))
            lim = p.max_angle_rate_rad_s
            rate_d_x = min(max(p.angle_gain_1_s * (c.roll - phi), -lim), lim)
            rate_d_y = min(max(p.angle_gain_1_s * (c.pitch - theta), -lim), lim)
        else:
            rate_d_x, rate_d_y = c.roll, c.pitch
        b = self._b
        ex, ey, ez = rate_d_x - wx, rate_d_y - wy, c.yaw_rate - wz
        ki = p.integral_gain_1_s
        if ki > 0.0:
            integ = self._integral
            for i, (e, bi) in enumerate(((ex, b[0]), (ey, b[1]), (ez, b[2]))):
                lim_i = p.integral_limit_nm / (bi * ki)
                integ[i] = min(max(integ[i] + e * self._dt, -lim_i), lim_i)
            ex, ey, ez = ex + ki * integ[0], ey + ki * integ[1], ez + ki * integ[2]
        mx, my, mz = b[0] * ex, b[1] * ey, b[2] * ez
        if self._moment_alpha < 1.0:
            m, a = self._moment, self._moment_alpha
            m[0] += a * (mx - m[0])
            m[1] += a * (my - m[1])
            m[2] += a * (mz - m[2])
            mx, my, mz = float(m[0]), float(m[1]), float(m[2])
        self._w[0] = c.thrust_fraction * self.max_thrust_n
        self._w[1] = mx
        self._w[2] = my
        self._w[3] = mz
        return self.mix_wrench(self._w)

    def mix(self, thrust_n: float, moment_B: Array) -> Array:
        """Rotor thrusts for (T, M), saturated at [0, max]; yaw gives way first."""
        return self.mix_wrench(np.array([thrust_n, moment_B[0], moment_B[1], moment_B[2]], dtype=float))

    def mix_wrench(self, w: Array) -> Array:
        f = self.A_pinv @ w
        lo, hi = float(f.min()), float(f.max())
        if lo >= 0.0 and hi <= self.rotor_max_n:
            self._thrust_n = float(w[0])
            self.saturated = False
            return f
        # drop yaw authority until roll, pitch and thrust fit (bisection on the yaw moment)
        yaw = float(w[3])
        w = w.copy()
        a, b = 0.0, 1.0
        for _ in range(12):
            mid = 0.5 * (a + b)
            w[3] = yaw * mid
            g = self.A_pinv @ w
            if g.min() >= 0.0 and g.max() <= self.rotor_max_n:
                a = mid
            else:
                b = mid
        w[3] = yaw * a
        f = np.clip(self.A_pinv @ w, 0.0, self.rotor_max_n)
        self.saturated = True
        self.saturation_count += 1
        return f
