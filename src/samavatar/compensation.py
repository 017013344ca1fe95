"""The compensation system: force generator and force adjuster ([paper] Sec. III-A).

    counterweight:              F_c = m_c g + m_c a_c     (a_c: the weight's upward acceleration)
    two constant-force springs: F_c = 2 F_s
    force adjuster:             F_t = F_c r_c / r_t

The adjuster is a lever in rope form: by the balance of power F_t v_t = F_c v_c, the
generator side moves r_c / r_t times as fast as the tether end. When the robot's
attachment point accelerates upward by a_z, the counterweight accelerates downward by
(r_c / r_t) a_z, so the counterweight's inertia appears at the robot as an added mass
m_c (r_c / r_t)^2 (see :func:`counterweight_tether_force`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from samavatar.geometry import Array, as_vector
from samavatar.params import CompensationParams, G, ParameterError


def _check(name: str, value: float, *, positive: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
        raise ParameterError(f"{name} must be a real number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ParameterError(f"{name} must be finite, got {value!r}")
    if positive and v <= 0.0:
        raise ParameterError(f"{name} must be > 0, got {value!r}")
    return v


def counterweight_force(m_c_kg: float, a_c_m_s2: float = 0.0, g: float = G) -> float:
    """F_c = m_c (g + a_c), the rope tension above a counterweight accelerating up at a_c."""
    m = _check("counterweight mass m_c_kg", m_c_kg)
    a = _check("counterweight acceleration a_c_m_s2", a_c_m_s2, positive=False)
    return m * (_check("g", g) + a)


def spring_force(f_s_n: float, n_springs: int = 2) -> float:
    """F_c = n F_s of constant-force springs in parallel (the paper uses two)."""
    if isinstance(n_springs, bool) or not isinstance(n_springs, int) or n_springs < 1:
        raise ParameterError(f"n_springs must be an integer >= 1, got {n_springs!r}")
    return n_springs * _check("spring force f_s_n", f_s_n)


def adjuster_force(f_c_n: float, r_c_m: float, r_t_m: float) -> float:
    """F_t = F_c r_c / r_t of the conical force adjuster."""
    f = _check("generator force f_c_n", f_c_n, positive=False)
    return f * _check("adjuster radius r_c_m", r_c_m) / _check("adjuster radius r_t_m", r_t_m)


def counterweight_tether_force(m_c_kg: float, ratio: float, a_attach_z_m_s2: float = 0.0, g: float = G) -> float:
    """Tether tension at the robot when its attachment point accelerates up by a_z.

    The counterweight then accelerates at a_c = -ratio * a_z, so
    F_t = ratio * m_c (g - ratio * a_z), with ratio = r_c / r_t.
    """
    k = _check("adjuster ratio r_c / r_t", ratio)
    a_z = _check("attachment acceleration a_attach_z_m_s2", a_attach_z_m_s2, positive=False)
    return k * counterweight_force(m_c_kg, -k * a_z, g)


def tether_force(params: CompensationParams, a_c_m_s2: float = 0.0, g: float = G) -> float:
    """F_t from the configured generator (counterweight or springs) and adjuster."""
    if params.kind == "counterweight":
        f_c = counterweight_force(params.counterweight_kg, a_c_m_s2, g)
    else:
        f_c = spring_force(params.spring_force_n, params.n_springs)
    return adjuster_force(f_c, params.r_c_m, params.r_t_m)


def nominal_tether_force(params: CompensationParams, g: float = G) -> float:
    """F_t with the generator at rest: the known compensating force of the control law."""
    return tether_force(params, 0.0, g)


def tether_force_vector(attach_W: ArrayLike, suspension_W: ArrayLike, magnitude_n: float) -> Array:
    """(3,) force on the robot: ``magnitude_n`` along the rope from attachment to suspension."""
    a = as_vector("attach_W", attach_W, 3)
    s = as_vector("suspension_W", suspension_W, 3)
    f = _check("tether force magnitude_n", magnitude_n, positive=False)
    if f < 0.0:
        raise ParameterError(f"tether force magnitude_n must be >= 0 (a rope only pulls), got {f}")
    d = s - a
    n = float(np.linalg.norm(d))
    if n < 1e-9:
        raise ValueError("attach_W and suspension_W coincide: the tether direction is undefined")
    return f * d / n
