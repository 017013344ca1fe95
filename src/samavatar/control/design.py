"""Gain design for the ``whole-body`` attitude law: LQR on the linearised tethered model.

The model is the controller's own (:mod:`samavatar.dynamics`, the controller's mass model at the
home pose, its F_t): the body level at hover and at rest, the rope running from its attachment
l e3 above O' to the pulley ``tether_length_m`` above it, the law's feedforward S(c) m g R^T e3
cancelling gravity's torque at every attitude; the body's sideways motion is left out (the rig
gives it 4.7 cm of play; its pendulum mode, ~2 rad/s, is far below the attitude loop's). Central
differences of :func:`~samavatar.dynamics.forward_dynamics` about that point give, per axis,

    d/dt [phi, w] = A [phi, w] + B u        (u: the moment the law adds to its feedforward)

where the rope makes A's stiffness, F_t l (1 + l / L) over the inertia (its pull at l, tilted
back toward the pulley L above), and B is about the inverse of the inertia about O'. LQR with
Bryson's rule (Q = diag(1/phi_max^2, 1/w_max^2), R = 1/M_max^2) gives u = -k_phi phi - k_w w,
that is the law's I_O' (-B2 w - K2 phi) with K2 = B k_phi, B2 = B k_w. M_max, the moment one
may spend on an error of phi_max, is then the largest for which the loop with what LQR does not
see, the rotors' first-order lag and the SDK's command delay, keeps a delay margin of
``delay_margin_factor`` times that delay (found by bisection; the delay margin of each gain
crossover is its phase margin over its frequency).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from samavatar.dynamics import RigidBody, forward_dynamics
from samavatar.geometry import Array, rotation_from_euler
from samavatar.params import POSES, RobotParams


@dataclass(frozen=True)
class AttitudeDesign:
    """One axis's design: the linear model, the gains and the margin they leave."""

    stiffness_1_s2: float  # -A[1, 0]: the rope's restoring stiffness over the inertia
    input_gain: float  # B[1]: angular acceleration per N m
    K2: float
    B2: float
    moment_budget_nm: float  # the M_max that was chosen
    delay_margin_s: float  # with the rotors' lag: the extra delay that would destabilise the loop


def linearised_axis(
    robot: RobotParams, tether_force_n: float, tether_length_m: float, axis: int, h: float = 1e-6
) -> tuple[Array, Array]:
    """(A (2, 2), B (2,)) of one tilt axis (0 roll, 1 pitch) about level hover, at rest."""
    body = RigidBody.from_robot(np.array(POSES["home"]), robot)
    mg = body.mass_kg * body.g
    thrust = mg - tether_force_n
    pulley = body.tether_attach_B + np.array([0.0, 0.0, tether_length_m])

    def accel(angle: float, rate: float, u: float) -> float:
        e = [0.0, 0.0, 0.0]
        e[axis] = angle
        R = rotation_from_euler(e[0], e[1], 0.0)
        rope = pulley - R @ body.tether_attach_B
        tether = tether_force_n * rope / float(np.linalg.norm(rope))
        w = np.zeros(3)
        w[axis] = rate
        moment = np.cross(body.com_B, R.T @ np.array([0.0, 0.0, mg]))  # the law's feedforward
        moment[axis] += u
        _, w_dot = forward_dynamics(body, R, w, thrust, moment, tether)
        return float(w_dot[axis])

    a_phi = (accel(h, 0.0, 0.0) - accel(-h, 0.0, 0.0)) / (2 * h)
    a_w = (accel(0.0, h, 0.0) - accel(0.0, -h, 0.0)) / (2 * h)
    b = (accel(0.0, 0.0, h) - accel(0.0, 0.0, -h)) / (2 * h)
    return np.array([[0.0, 1.0], [a_phi, a_w]]), np.array([0.0, b])


def lqr_pd(A: Array, B: Array, phi_max_rad: float, rate_max_rad_s: float, moment_max_nm: float) -> tuple[float, float]:
    """(K2, B2) of the law from LQR with Bryson's weights."""
    from scipy.linalg import solve_continuous_are

    Q = np.diag([1.0 / phi_max_rad**2, 1.0 / rate_max_rad_s**2])
    R = np.array([[1.0 / moment_max_nm**2]])
    Bc = B.reshape(2, 1)
    P = solve_continuous_are(A, Bc, Q, R)
    k = (np.linalg.solve(R, Bc.T @ P))[0]
    return float(B[1] * k[0]), float(B[1] * k[1])


def delay_margin_s(A: Array, K2: float, B2: float, lag_s: float) -> float:
    """The smallest delay that destabilises u = -(B2 w + K2 phi) / B through the rotors' lag:
    min over the gain crossovers of phase margin / frequency (0 if unstable without delay)."""
    w = np.logspace(-1, 3, 4000)
    s = 1j * w
    k_stiff = -float(A[1, 0])
    L = (B2 * s + K2) / ((lag_s * s + 1.0) * (s**2 - float(A[1, 1]) * s + k_stiff))
    mag = np.abs(L)
    cross = np.nonzero(np.diff(np.sign(mag - 1.0)))[0]
    closed = np.roots(np.polyadd(np.polymul([lag_s, 1.0], [1.0, -float(A[1, 1]), k_stiff]), [B2, K2]))
    if np.any(closed.real >= 0.0):
        return 0.0
    margins = []
    for i in cross:
        pm = (math.pi + float(np.angle(L[i]))) % (2 * math.pi)
        margins.append(pm / float(w[i]))
    return min(margins) if margins else math.inf


@lru_cache(maxsize=32)
def design_attitude(
    robot: RobotParams,
    tether_force_n: float,
    tether_length_m: float,
    axis: int,
    phi_max_rad: float,
    rate_max_rad_s: float,
    rotor_lag_s: float,
    command_delay_s: float,
    delay_margin_factor: float,
) -> AttitudeDesign:
    """The largest moment budget whose LQR gains keep the delay margin (bisection on M_max)."""
    A, B = linearised_axis(robot, tether_force_n, tether_length_m, axis)
    need = delay_margin_factor * command_delay_s
    lo, hi = 0.01, 200.0
    if delay_margin_s(A, *lqr_pd(A, B, phi_max_rad, rate_max_rad_s, lo), rotor_lag_s) < need:
        raise ValueError(
            f"no LQR gains keep a delay margin of {need * 1000:.0f} ms with a {rotor_lag_s * 1000:.0f} ms rotor lag"
        )
    for _ in range(30):
        mid = math.sqrt(lo * hi)
        if delay_margin_s(A, *lqr_pd(A, B, phi_max_rad, rate_max_rad_s, mid), rotor_lag_s) >= need:
            lo = mid
        else:
            hi = mid
    K2, B2 = lqr_pd(A, B, phi_max_rad, rate_max_rad_s, lo)
    return AttitudeDesign(-float(A[1, 0]), float(B[1]), K2, B2, lo, delay_margin_s(A, K2, B2, rotor_lag_s))
