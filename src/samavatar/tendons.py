"""The tendon map of one arm ([paper] eq. 2): q_a = F q_m.

Six motors drive five joints. Motor 1 turns the shoulder directly, motor 6 the wrist;
motors 2-5 pull the four elbow tendons, wound on pulleys of ratio r = r_m / r_j:

    F = [[1, 0,  0,  0, 0, 0],
         [0, r, -r,  0, 0, 0],
         [0, 0,  r, -r, 0, 0],
         [0, 0,  0,  0, r, 0],
         [0, 0,  0,  0, 0, 1]]

F has full row rank, so F F^+ = I_5 and motor commands for desired joints are
q_m = F^+ q_a (the minimum-norm solution, [paper] Sec. V-A-2). Its null space
(0, 1, 1, 1, 0, 0) turns motors 2-4 together without moving any joint: it only changes
the pretension of the tendons.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from samavatar.geometry import Array, as_vector
from samavatar.params import DEFAULT_ROBOT, ParameterError

DEFAULT_RATIO = DEFAULT_ROBOT.arm.tendons.ratio
"""r = r_m / r_j of the default arm (21 mm / 48 mm)."""

N_JOINTS = 5
N_MOTORS = 6


def _check_ratio(r: float) -> float:
    if isinstance(r, bool) or not isinstance(r, (int, float, np.floating)):
        raise ParameterError(f"tendon ratio r must be a real number, got {r!r}")
    if not math.isfinite(r) or r <= 0.0:
        raise ParameterError(f"tendon ratio r (r_m / r_j) must be finite and > 0, got {r!r}")
    return float(r)


def tendon_matrix(r: float = DEFAULT_RATIO) -> Array:
    """The (5, 6) configuration matrix F of eq. (2)."""
    r = _check_ratio(r)
    F = np.zeros((N_JOINTS, N_MOTORS))
    F[0, 0] = 1.0
    F[1, 1], F[1, 2] = r, -r
    F[2, 2], F[2, 3] = r, -r
    F[3, 4] = r
    F[4, 5] = 1.0
    return F


def tendon_pinv(r: float = DEFAULT_RATIO) -> Array:
    """(6, 5) F^+ = F^T (F F^T)^-1 (F has full row rank)."""
    F = tendon_matrix(r)
    pinv: Array = F.T @ np.linalg.inv(F @ F.T)
    return pinv


def tendon_null_space(r: float = DEFAULT_RATIO) -> Array:
    """(6,) unit vector spanning ker F: motor motion that moves no joint (pretension)."""
    _check_ratio(r)
    s = 1.0 / np.sqrt(3.0)
    return np.array([0.0, s, s, s, 0.0, 0.0])


def joints_from_motors(q_m: ArrayLike, r: float = DEFAULT_RATIO) -> Array:
    """q_a = F q_m: joint angles (5,) from motor angles (6,)."""
    return tendon_matrix(r) @ as_vector("q_m (motor angles)", q_m, N_MOTORS)


def motors_from_joints(q_a: ArrayLike, r: float = DEFAULT_RATIO) -> Array:
    """q_m = F^+ q_a: minimum-norm motor angles (6,) that give joint angles (5,)."""
    return tendon_pinv(r) @ as_vector("q_a (joint angles)", q_a, N_JOINTS)
