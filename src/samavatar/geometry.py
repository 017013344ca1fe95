"""Small rigid-body geometry helpers: skew matrices, homogeneous transforms, ZYX Euler angles.

Conventions (see the design notes): Euler angles Phi = (phi, theta, psi) = roll, pitch,
yaw in ZYX order, so R = Rz(psi) Ry(theta) Rx(phi); quaternions are (w, x, y, z).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]
Index = NDArray[np.intp]  # indices into a model's arrays (qpos addresses, actuator ids)


def all_finite(x: Array) -> bool:
    """Whether every entry of a float array is finite: for a small one, whether the sum of its
    entries as Python floats is (several times faster than ``np.isfinite(x).all()``); a sum that
    overflows gets the full check."""
    if x.size <= 64:
        return math.isfinite(sum(x.ravel().tolist())) or bool(np.isfinite(x).all())
    return bool(np.isfinite(x).all())


def as_vector(name: str, value: ArrayLike, n: int) -> Array:
    """``value`` as a finite float vector of length ``n``, or a ValueError naming ``name``."""
    v = np.asarray(value, dtype=np.float64)
    if v.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {v.shape}")
    if not all_finite(v):
        raise ValueError(f"{name} must be finite, got {v}")
    return v


def skew(v: ArrayLike) -> Array:
    """S(v) such that S(v) @ w == cross(v, w)."""
    x, y, z = np.asarray(v, dtype=np.float64)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


F8 = np.dtype(np.float64)  # float64 itself (``x.dtype is F8``: the hot paths' quick check)


def cross_rows(a: Array, b: Array) -> Array:
    """Cross product of (..., 3) arrays, broadcast row by row (np.cross costs ~15 us on small arrays)."""
    if a.shape == (3,) and b.shape == (3,) and a.dtype is F8 and b.dtype is F8:
        # two vectors (the usual case in a tick) in Python floats: the same products, a tenth of
        # the indexing's cost
        a0, a1, a2 = a.tolist()
        b0, b1, b2 = b.tolist()
        return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def transform(R: ArrayLike, p: ArrayLike) -> Array:
    """Homogeneous 4x4 transform from a rotation and a translation."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def rot_x(a: float) -> Array:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> Array:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> Array:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_from_euler(phi: float, theta: float, psi: float) -> Array:
    """R = Rz(psi) Ry(theta) Rx(phi) (roll phi, pitch theta, yaw psi)."""
    return rot_z(psi) @ rot_y(theta) @ rot_x(phi)


def euler_from_rotation(R: ArrayLike) -> Array:
    """(phi, theta, psi) of a rotation matrix, ZYX; theta in [-pi/2, pi/2]."""
    M = np.asarray(R, dtype=np.float64)
    (r00, _, _), (r10, _, _), (r20, r21, r22) = M.tolist()
    theta = math.asin(min(max(-r20, -1.0), 1.0))
    return np.array([math.atan2(r21, r22), theta, math.atan2(r10, r00)])


def quat_from_rotation(R: ArrayLike) -> Array:
    """Unit quaternion (w, x, y, z) with w >= 0 of a rotation matrix."""
    M = np.asarray(R, dtype=np.float64)
    tr = M[0, 0] + M[1, 1] + M[2, 2]
    if tr > 0.0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = np.array([0.25 * s, (M[2, 1] - M[1, 2]) / s, (M[0, 2] - M[2, 0]) / s, (M[1, 0] - M[0, 1]) / s])
    elif M[0, 0] > M[1, 1] and M[0, 0] > M[2, 2]:
        s = 2.0 * np.sqrt(1.0 + M[0, 0] - M[1, 1] - M[2, 2])
        q = np.array([(M[2, 1] - M[1, 2]) / s, 0.25 * s, (M[0, 1] + M[1, 0]) / s, (M[0, 2] + M[2, 0]) / s])
    elif M[1, 1] > M[2, 2]:
        s = 2.0 * np.sqrt(1.0 + M[1, 1] - M[0, 0] - M[2, 2])
        q = np.array([(M[0, 2] - M[2, 0]) / s, (M[0, 1] + M[1, 0]) / s, 0.25 * s, (M[1, 2] + M[2, 1]) / s])
    else:
        s = 2.0 * np.sqrt(1.0 + M[2, 2] - M[0, 0] - M[1, 1])
        q = np.array([(M[1, 0] - M[0, 1]) / s, (M[0, 2] + M[2, 0]) / s, (M[1, 2] + M[2, 1]) / s, 0.25 * s])
    q /= np.linalg.norm(q)
    return q if q[0] >= 0.0 else -q


def quat_from_euler(phi: float, theta: float, psi: float) -> tuple[float, float, float, float]:
    """Unit quaternion (w, x, y, z) of Rz(psi) Ry(theta) Rx(phi), in plain floats."""
    cf, sf = math.cos(0.5 * phi), math.sin(0.5 * phi)
    ct, st = math.cos(0.5 * theta), math.sin(0.5 * theta)
    cp, sp = math.cos(0.5 * psi), math.sin(0.5 * psi)
    return (
        cf * ct * cp + sf * st * sp,
        sf * ct * cp - cf * st * sp,
        cf * st * cp + sf * ct * sp,
        cf * ct * sp - sf * st * cp,
    )


def rotation_from_axis_angle(axis: ArrayLike, angle: float) -> Array:
    """Rotation by ``angle`` about ``axis`` (normalised first; right-handed)."""
    u = as_vector("axis", axis, 3)
    n = float(np.linalg.norm(u))
    if n < 1e-12:
        raise ValueError("axis must be non-zero")
    return rotation_from_quat(np.array([np.cos(angle / 2), *(np.sin(angle / 2) * u / n)]))


def rotation_from_quat(q: ArrayLike) -> Array:
    """Rotation matrix of a quaternion (w, x, y, z); the quaternion is normalised first."""
    w, x, y, z = as_vector("quaternion", q, 4).tolist()  # Python floats: ~3x faster than numpy scalars here
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if n < 1e-12:
        raise ValueError("quaternion must be non-zero")
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
