"""Aerial-base outer loop ([paper] Sec. V-A-1), on top of the DJI attitude controller.

Altitude (both modes), eq. (F_M a):

    T_sd = m g - F_t + m (-b1 dz - k1 (z - z_d))

Attitude, ``proposed`` mode, eq. (F_M b) turned into rate commands by eq. (DJI_control b):

    M_d       = S(c) m g e3 + I_O' (-B2 dPhi - K2 (Phi - Phi_d))
    dPhi_d    = M_d / b_Phi + dPhi                      (roll and pitch, per axis)

so that the autopilot's rate loop M = b_Phi (dPhi_d - dPhi) produces M_d. c = c(q_lb) and
I_O' = I_O'(q_lb) come from the controller's own mass model at the measured joints.
With ``exact_gravity_direction`` the feedforward uses S(c) m g R^T e3, the gravity torque
at the current attitude; the paper's e3 is its small-angle form.

``dji`` mode is the paper's baseline: the built-in controller in angle mode with zero
roll and pitch reference, the same altitude and yaw control.

``whole-body`` mode is the paper's law (with gains from :mod:`samavatar.control.design`: LQR on
the linearised tethered model) plus what the onboard
:class:`~samavatar.control.estimation.WrenchObserver` finds the model does not explain: its
roll and pitch torque r (the CoM error's torque, turbulence, contact, the rate loop's own
errors) is subtracted from M_d; with ``whole_body_cancels_lift`` T_sd cancels its estimate of all that holds the body up
besides the rotors (the load cell plus the vertical residual: a compensation mismatch, a rig
stop, an object's weight) in place of the model's F_t, at most ``whole_body_max_force_n`` away
from it (a bound: a hand pressed down on a surface cannot wind the thrust down without end).
Without a valid estimate it is ``proposed``. On the rig, while the rod is at the rig's wall, the
observer's torque holds the wall's reaction to the robot's own moment (cancelling that winds up
like an integrator against a stop), so there the observer is followed only between its slow
torque from before the contact and that plus what the model accounts for: the hands' torque,
read from the arms' joints, and the ring's reaction to their sideways push.

Yaw is handled first and on its own (the paper's priority): a yaw-rate command
-k_yaw wrap(psi - psi_d) + dpsi_ff.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Literal

import numpy as np

from samavatar.control.design import AttitudeDesign, design_attitude
from samavatar.control.estimation import WrenchEstimate
from samavatar.control.native import mass_model as native_mass_model
from samavatar.geometry import Array, cross_rows
from samavatar.interfaces import AutopilotCommand, RobotState
from samavatar.params import DEFAULT_CONTROL, DEFAULT_ROBOT, BaseControlParams, ParameterError, RobotParams

BaseMode = Literal["proposed", "dji", "whole-body"]
BASE_MODES: tuple[BaseMode, ...] = ("dji", "proposed", "whole-body")


@dataclass(frozen=True)
class BaseReferences:
    z_m: float
    psi_rad: float = 0.0
    roll_rad: float = 0.0
    pitch_rad: float = 0.0
    yaw_rate_ff_rad_s: float = 0.0


@dataclass(frozen=True)
class ControllerModel:
    """The controller's own figures of the robot; they may differ from the simulator's."""

    robot: RobotParams
    tether_force_n: float
    max_thrust_n: float
    mass_scale: float = 1.0  # model error: the controller believes m (and I) is this times the truth
    com_scale: float = 1.0  # model error: its c(q) is this times the true one
    com_offset_B: tuple[float, float, float] = (0.0, 0.0, 0.0)  # model error on c [m]

    @classmethod
    def nominal(cls, robot: RobotParams = DEFAULT_ROBOT, tether_force_n: float | None = None) -> ControllerModel:
        from samavatar.compensation import nominal_tether_force

        f_t = nominal_tether_force(robot.compensation, robot.g) if tether_force_n is None else tether_force_n
        return cls(robot, f_t, robot.airframe.max_thrust_n)

    def with_error(
        self,
        mass_scale: float = 1.0,
        com_scale: float = 1.0,
        com_offset_B: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> ControllerModel:
        return replace(self, mass_scale=mass_scale, com_scale=com_scale, com_offset_B=com_offset_B)


class BaseController:
    """Outer loop: state + references -> the autopilot command (thrust, roll/pitch, yaw rate)."""

    def __init__(
        self,
        model: ControllerModel,
        mode: BaseMode = "proposed",
        params: BaseControlParams = DEFAULT_CONTROL.base,
        command_delay_s: float = DEFAULT_CONTROL.estimation.command_delay_s,
        native: bool | None = None,
    ) -> None:
        if mode not in BASE_MODES:
            raise ParameterError(f"base controller mode must be one of {', '.join(BASE_MODES)}, got {mode!r}")
        if not model.mass_scale > 0.0:
            raise ParameterError(f"mass_scale must be > 0, got {model.mass_scale}")
        self.model = model
        self.mode: BaseMode = mode
        self.p = params
        self.mass_model = native_mass_model(model.robot, native)  # in C where it builds (None)
        self.mass_kg = self.mass_model.mass_kg * model.mass_scale
        self._com_offset = np.array(model.com_offset_B, dtype=float)
        self._b = np.array(params.rate_gain_nms_rad)
        self._K2 = np.array(params.K2)
        self._B2 = np.array(params.B2)
        self.designs: tuple[AttitudeDesign, AttitudeDesign] | None = None
        if mode == "whole-body" and params.whole_body_gains == "lqr":
            roll, pitch = (
                design_attitude(
                    model.robot,
                    float(model.tether_force_n),
                    params.tether_length_m,
                    axis,
                    params.lqr_tilt_max_rad,
                    params.lqr_rate_max_rad_s,
                    model.robot.airframe.rotor_time_constant_s,
                    command_delay_s,
                    params.lqr_delay_margin_factor,
                )
                for axis in (0, 1)
            )
            self.designs = (roll, pitch)
            self._K2 = np.array([d.K2 for d in self.designs])
            self._B2 = np.array([d.B2 for d in self.designs])
        self.last_feedforward_B = np.zeros(3)
        self.last_com_B = np.zeros(3)
        self.saturated = False  # the last command was clipped to the autopilot's limits
        # the tether force the altitude law cancels; None: the model's F_t. The stack sets it
        # from the load cell when the rope is slack, cut or pulls rigidly.
        self.tether_force_n: float | None = None
        # a known moment to cancel on top of the law (roll, pitch) [N m]: a stuck rotor's
        self.moment_ff_B = np.zeros(2)
        # the observer's estimate of this tick (whole-body mode uses it; the stack sets it)
        self.estimate: WrenchEstimate | None = None
        self.last_inertia_B = np.zeros((3, 3))
        # whole-body on the rig: the torque cancelled while the rod is at the wall, and until when
        self._rig = model.robot.rig if model.robot.rod is not None else None
        self._held_torque = np.zeros(2)
        self._hold_until = -math.inf
        self.at_rig_wall = False
        self.last_cancelled_B = np.zeros(2)
        self._native = _native_attitude(self)  # the attitude law in C, beside the mass model's

    # -------------------------------------------------------------- altitude / yaw

    def thrust_n(self, state: RobotState, ref: BaseReferences) -> float:
        m, p = self.mass_kg, self.p
        z, dz = float(state.p_W[2]), float(state.v_W[2])
        f_t = self.model.tether_force_n if self.tether_force_n is None else self.tether_force_n
        if (
            self.mode == "whole-body"
            and p.whole_body_cancels_lift
            and self.estimate is not None
            and self.estimate.valid
        ):
            lim = p.whole_body_max_force_n
            f_t += min(max(self.estimate.lift_n - f_t, -lim), lim)
        return m * self.model.robot.g - f_t + m * (-p.b1 * dz - p.k1 * (z - ref.z_m))

    def yaw_rate(self, state: RobotState, ref: BaseReferences) -> float:
        err = math.remainder(float(state.euler_rad[2]) - ref.psi_rad, 2.0 * math.pi)
        return -self.p.k_yaw * err + ref.yaw_rate_ff_rad_s

    # -------------------------------------------------------------------- attitude

    def com_and_inertia(self, q_lb: Array) -> tuple[Array, Array]:
        mp = self.mass_model.evaluate(q_lb)
        return mp.com_B * self.model.com_scale + self._com_offset, mp.inertia_O_B * self.model.mass_scale

    def attitude_rates(self, state: RobotState, ref: BaseReferences) -> tuple[float, float]:
        """(roll rate, pitch rate) commands of eq. (DJI_control b)."""
        nat = self._native
        if nat is None:
            return self.attitude_rates_reference(state, ref)
        cancel = (0.0, 0.0)
        if self.mode == "whole-body" and self.estimate is not None and self.estimate.valid:
            cancel = tuple(self._cancelled_torque(state).tolist())
        x = nat.inp
        x[0:12] = state.q_lb
        x[12:21] = state.R_WB.reshape(9)
        x[21:23] = state.euler_rad[:2]
        x[23:26] = state.w_B
        x[26], x[27] = ref.roll_rad, ref.pitch_rad
        x[42:44] = self.moment_ff_B
        x[44:46] = cancel
        F = nat.run()
        F.flags.writeable = False
        self.mass_model.remember_frames(state.q_lb, F)  # the hand-force estimate of this tick shares them
        o = nat.out
        self.last_feedforward_B = o[3:6].copy()
        self.last_com_B = o[6:9].copy()
        self.last_inertia_B = o[9:18].reshape(3, 3).copy()
        if o[2] != 0.0:
            self.saturated = True
        return float(o[0]), float(o[1])

    def attitude_rates_reference(self, state: RobotState, ref: BaseReferences) -> tuple[float, float]:
        """``attitude_rates`` in numpy: the readable reference of onboard.c's sam_attitude."""
        c, I = self.com_and_inertia(state.q_lb)
        R = state.R_WB
        e3_B = R.T[:, 2] if self.p.exact_gravity_direction else np.array([0.0, 0.0, 1.0])
        ff = cross_rows(c, self.mass_kg * self.model.robot.g * e3_B)  # S(c) m g e3
        phi, theta = float(state.euler_rad[0]), float(state.euler_rad[1])
        w = state.w_B
        err = np.array([phi - ref.roll_rad, theta - ref.pitch_rad, 0.0])
        pd = np.zeros(3)
        pd[:2] = -self._B2 * w[:2] - self._K2 * err[:2]
        M_d = ff + I @ pd
        M_d[:2] += self.moment_ff_B
        if self.mode == "whole-body" and self.estimate is not None and self.estimate.valid:
            M_d[:2] -= self._cancelled_torque(state)
        rates = M_d[:2] / self._b + w[:2]
        lim = self.p.max_tilt_rate_cmd_rad_s
        self.last_feedforward_B = ff
        self.last_com_B = c
        self.last_inertia_B = I
        if abs(float(rates[0])) > lim or abs(float(rates[1])) > lim:
            self.saturated = True
        return (min(max(float(rates[0]), -lim), lim), min(max(float(rates[1]), -lim), lim))

    def rod_at_rig_wall(self, state: RobotState) -> bool:
        """Whether the rod's point in the rig's upper ring is at the ring's wall (mocap frame)."""
        if self._rig is None:
            return False
        R, p, h = state.R_WB, state.p_W, self.p.rig_ring_height_m
        x, y = float(p[0]) + h * float(R[0, 2]), float(p[1]) + h * float(R[1, 2])
        return math.hypot(x, y) >= self._rig.radius_m - self.p.whole_body_wall_margin_m

    def _cancelled_torque(self, state: RobotState) -> Array:
        """The observer's roll and pitch torque; while (and shortly after) the rod is at the rig's
        wall, only as far as the model accounts for it: between its slow part from before the
        contact and that plus the hands' torque now (read from the arms' joints, which the wall
        does not reach) and the torque of the ring holding the rod against the hands' sideways
        push (quasi-static: the wall takes it all). The wall's reaction to the robot's own
        moment lies outside that band and is not followed."""
        est = self.estimate
        assert est is not None
        t = float(state.t_s)
        self.at_rig_wall = self.rod_at_rig_wall(state)
        if self.at_rig_wall:
            self._hold_until = t + self.p.whole_body_wall_release_s
        if t >= self._hold_until:
            self._held_torque = est.slow_torque_B[:2].copy()
            out = est.torque_B[:2].copy()
        else:  # believed between that and the model's account: the hands' torque and the ring's reaction
            wall_W = -est.hands_force_W * np.array([1.0, 1.0, 0.0])
            ring = cross_rows(np.array([0.0, 0.0, self.p.rig_ring_height_m]), state.R_WB.T @ wall_W)
            model = self._held_torque + est.hands_torque_B[:2] + ring[:2]
            out = np.clip(est.torque_B[:2], np.minimum(self._held_torque, model), np.maximum(self._held_torque, model))
        self.last_cancelled_B = out
        return out

    def __call__(self, state: RobotState, ref: BaseReferences) -> AutopilotCommand:
        yaw_rate = self.yaw_rate(state, ref)  # yaw first
        raw = self.thrust_n(state, ref) / self.model.max_thrust_n
        frac = min(max(raw, 0.0), 1.0)
        self.saturated = not 0.0 <= raw <= 1.0  # the command hit a limit of the autopilot's interface
        if self.mode == "dji":
            return AutopilotCommand(frac, ref.roll_rad, ref.pitch_rad, yaw_rate, "angle")
        roll_rate, pitch_rate = self.attitude_rates(state, ref)
        return AutopilotCommand(frac, roll_rate, pitch_rate, yaw_rate, "rate")


def _native_attitude(base: BaseController) -> Any:
    """The attitude law in C on the mass model's C twin (None where the mass model runs numpy)."""
    from samavatar.control import native

    nm = base.mass_model.backend
    if not isinstance(nm, native.NativeMass):
        return None
    nat = native.NativeAttitude(nm)
    x, m, p = nat.inp, base.model, base.p
    x[28] = m.com_scale
    x[29:32] = base._com_offset
    x[32] = m.mass_scale
    x[33] = base.mass_kg
    x[34] = m.robot.g
    x[35] = 1.0 if p.exact_gravity_direction else 0.0
    x[36:38] = base._K2
    x[38:40] = base._B2
    x[40:42] = base._b
    x[46] = p.max_tilt_rate_cmd_rad_s
    return nat
