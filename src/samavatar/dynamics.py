"""Rigid-body model of SAM-A about the body origin O' ([paper] Sec. IV-B, eqs. full_dynamics,
ext_forces, zero_equilibrium).

With slow arms the robot is one rigid body of mass m, CoM c(q_lb) and inertia I_O'(q_lb)
about O'. Unknowns: p_ddot (acceleration of O' in the world frame) and w_dot (angular
acceleration in {B}). Newton on the CoM p + R c and Euler about O' give

    [ m I3           -m R S(c) ] [p_ddot]   [ m R S(w) S(w) c ]   [F_W  ]
    [ m S(c) R^T      I_O'     ] [w_dot ] + [ S(w) I_O' w     ] = [tau_B]

which at R = I is exactly the paper's eq. (full_dynamics): its mass matrix
[[m I, -m S(c)], [m S(c), I_O']] and bias [-m S(w)^T S(w) c; S(w) I_O' w]
(S(w)^T S(w) = -S(w) S(w)). The applied wrench is the paper's eq. (ext_forces):

    F_W   = T_s R e3 + F_t - m g e3 + F_ext
    tau_B = M + S(l e3) R^T F_t - S(c) R^T m g e3 + tau_ext

with the tether force F_t (world frame) acting at l e3 above O', gravity at the CoM.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from samavatar.geometry import Array, as_vector, skew
from samavatar.mass import mass_properties
from samavatar.params import DEFAULT_ROBOT, ParameterError, RobotParams

E3 = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class RigidBody:
    """The lumped robot: mass, CoM and inertia about O' in {B}, tether attachment, gravity."""

    mass_kg: float
    com_B: Array
    inertia_O_B: Array
    tether_attach_B: Array
    g: float

    def __post_init__(self) -> None:
        if not np.isfinite(self.mass_kg) or self.mass_kg <= 0.0:
            raise ParameterError(f"RigidBody.mass_kg must be > 0, got {self.mass_kg}")
        as_vector("RigidBody.com_B", self.com_B, 3)
        as_vector("RigidBody.tether_attach_B", self.tether_attach_B, 3)
        inertia = np.asarray(self.inertia_O_B, dtype=np.float64)
        if inertia.shape != (3, 3) or not np.all(np.isfinite(inertia)):
            raise ParameterError("RigidBody.inertia_O_B must be a finite (3, 3) matrix")
        if not np.allclose(inertia, inertia.T, atol=1e-9) or np.linalg.eigvalsh(inertia).min() <= 0.0:
            raise ParameterError("RigidBody.inertia_O_B must be symmetric positive definite")

    @classmethod
    def from_robot(cls, q_lb: ArrayLike, robot: RobotParams = DEFAULT_ROBOT) -> RigidBody:
        mp = mass_properties(q_lb, robot)
        return cls(mp.mass_kg, mp.com_B, mp.inertia_O_B, robot.tether_attach_height_m * E3, robot.g)


def _rotation(R: ArrayLike | None) -> Array:
    if R is None:
        return np.eye(3)
    M = np.asarray(R, dtype=np.float64)
    if M.shape != (3, 3):
        raise ValueError(f"R must have shape (3, 3), got {M.shape}")
    return M


def mass_matrix(body: RigidBody, R: ArrayLike | None = None) -> Array:
    """(6, 6) mass matrix; with R = None (identity) it is the paper's [[mI, -mS(c)], [mS(c), I_O']]."""
    Rm = _rotation(R)
    m, Sc = body.mass_kg, skew(body.com_B)
    M = np.empty((6, 6))
    M[:3, :3] = m * np.eye(3)
    M[:3, 3:] = -m * Rm @ Sc
    M[3:, :3] = m * Sc @ Rm.T
    M[3:, 3:] = body.inertia_O_B
    return M


def bias(body: RigidBody, w_B: ArrayLike, R: ArrayLike | None = None) -> Array:
    """(6,) velocity terms [m R S(w) S(w) c; S(w) I_O' w]."""
    Rm = _rotation(R)
    w = as_vector("w_B", w_B, 3)
    Sw = skew(w)
    return np.concatenate([body.mass_kg * Rm @ Sw @ Sw @ body.com_B, Sw @ body.inertia_O_B @ w])


def applied_wrench(
    body: RigidBody,
    R: ArrayLike,
    thrust_n: float,
    moment_B: ArrayLike,
    tether_W: ArrayLike,
    force_ext_W: ArrayLike = (0.0, 0.0, 0.0),
    torque_ext_B: ArrayLike = (0.0, 0.0, 0.0),
) -> tuple[Array, Array]:
    """(F_W, tau_B) of eq. (ext_forces): thrust, tether at l e3, gravity at c, external wrench."""
    Rm = _rotation(R)
    Ft = as_vector("tether_W", tether_W, 3)
    mg = body.mass_kg * body.g
    F = thrust_n * Rm @ E3 + Ft - mg * E3 + as_vector("force_ext_W", force_ext_W, 3)
    tau = (
        as_vector("moment_B", moment_B, 3)
        + np.cross(body.tether_attach_B, Rm.T @ Ft)
        - np.cross(body.com_B, Rm.T @ (mg * E3))
        + as_vector("torque_ext_B", torque_ext_B, 3)
    )
    return F, tau


def torque_about_origin_B(force_W: ArrayLike, point_B: ArrayLike, R: ArrayLike) -> Array:
    """tau_ext in {B} of a world-frame force applied at a point given in {B} (e.g. a hand)."""
    Rm = _rotation(R)
    return np.cross(as_vector("point_B", point_B, 3), Rm.T @ as_vector("force_W", force_W, 3))


def forward_dynamics(
    body: RigidBody,
    R: ArrayLike,
    w_B: ArrayLike,
    thrust_n: float,
    moment_B: ArrayLike,
    tether_W: ArrayLike,
    force_ext_W: ArrayLike = (0.0, 0.0, 0.0),
    torque_ext_B: ArrayLike = (0.0, 0.0, 0.0),
) -> tuple[Array, Array]:
    """(p_ddot_W, w_dot_B) from the state and the applied wrench."""
    F, tau = applied_wrench(body, R, thrust_n, moment_B, tether_W, force_ext_W, torque_ext_B)
    rhs = np.concatenate([F, tau]) - bias(body, w_B, R)
    acc = np.asarray(np.linalg.solve(mass_matrix(body, R), rhs), dtype=np.float64)
    return acc[:3], acc[3:]


def hover_equilibrium(body: RigidBody, tether_force_n: float) -> tuple[float, Array]:
    """(T_s_bar, M_bar) of eq. (zero_equilibrium): level, at rest, tether vertical.

    T_s_bar = m g - F_t and M_bar = S(c) m g e3 (the rotors cancel gravity's torque about O').
    """
    mg = body.mass_kg * body.g
    return mg - float(tether_force_n), np.cross(body.com_B, mg * E3)
