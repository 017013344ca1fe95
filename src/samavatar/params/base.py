"""The building blocks of every figure: the checks a value passes (a bad one raises
:class:`ParameterError` naming the field and what is allowed), inertia helpers, a rigid body's
inertial, a DH link, a mount, a gear motor and a kinematic chain."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

G = 9.80665
"""Standard gravity [m/s^2]."""

Vec3 = tuple[float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]


class ParameterError(ValueError):
    """A robot parameter is out of its allowed range; the message names the field."""


# --------------------------------------------------------------------------- checks


def _finite(where: str, value: float) -> float:
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        raise ParameterError(f"{where} must be a real number, got {value!r}")
    if not math.isfinite(value):
        raise ParameterError(f"{where} must be finite, got {value!r}")
    return float(value)


def _positive(where: str, value: float) -> float:
    v = _finite(where, value)
    if v <= 0.0:
        raise ParameterError(f"{where} must be > 0, got {value!r}")
    return v


def _non_negative(where: str, value: float) -> float:
    v = _finite(where, value)
    if v < 0.0:
        raise ParameterError(f"{where} must be >= 0, got {value!r}")
    return v


def _vec3(where: str, value: Vec3) -> None:
    if len(value) != 3:
        raise ParameterError(f"{where} must have 3 components, got {len(value)}")
    for i, v in enumerate(value):
        _finite(f"{where}[{i}]", v)


def _rotation(where: str, value: Mat3) -> None:
    if len(value) != 3 or any(len(row) != 3 for row in value):
        raise ParameterError(f"{where} must be a 3x3 rotation matrix")
    for i, row in enumerate(value):
        _vec3(f"{where}[{i}]", row)
    # orthonormal with determinant +1 (checked without numpy to keep params import-light)
    for i in range(3):
        for j in range(3):
            dot = sum(value[k][i] * value[k][j] for k in range(3))
            if abs(dot - (1.0 if i == j else 0.0)) > 1e-9:
                raise ParameterError(f"{where} must be orthonormal (columns {i}, {j})")
    (a, b, c), (d, e, f), (g, h, k) = value
    det = a * (e * k - f * h) - b * (d * k - f * g) + c * (d * h - e * g)
    if det < 0.0:
        raise ParameterError(f"{where} must be a proper rotation (det +1), got det {det:.3f}")


# ---------------------------------------------------------------- inertia helpers


def cylinder_inertia(mass_kg: float, length_m: float, radius_m: float) -> Vec3:
    """Principal moments of a solid cylinder about its CoM, axis along local z."""
    side = mass_kg * (3.0 * radius_m**2 + length_m**2) / 12.0
    return (side, side, 0.5 * mass_kg * radius_m**2)


def box_inertia(mass_kg: float, sx: float, sy: float, sz: float) -> Vec3:
    """Principal moments of a solid box of side lengths (sx, sy, sz) about its CoM."""
    return (
        mass_kg * (sy**2 + sz**2) / 12.0,
        mass_kg * (sx**2 + sz**2) / 12.0,
        mass_kg * (sx**2 + sy**2) / 12.0,
    )


def _axis_x(moments: Vec3) -> Vec3:
    """Re-express cylinder moments (axis along z) for a body whose long axis is x."""
    return (moments[2], moments[0], moments[1])


# ------------------------------------------------------------------- building blocks


@dataclass(frozen=True)
class Inertial:
    """Mass, centre of mass and principal moments of one rigid body.

    ``com_m`` is in the frame the body is attached to; ``inertia_kgm2`` are the
    moments about the CoM along that frame's axes (principal axes aligned with it).
    """

    name: str
    mass_kg: float
    com_m: Vec3
    inertia_kgm2: Vec3

    def __post_init__(self) -> None:
        _positive(f"{self.name}.mass_kg", self.mass_kg)
        _vec3(f"{self.name}.com_m", self.com_m)
        _vec3(f"{self.name}.inertia_kgm2", self.inertia_kgm2)
        ixx, iyy, izz = self.inertia_kgm2
        for axis, value in zip("xyz", self.inertia_kgm2, strict=True):
            _positive(f"{self.name}.inertia_kgm2.{axis}", value)
        tol = 1e-12
        if ixx + iyy < izz - tol or iyy + izz < ixx - tol or izz + ixx < iyy - tol:
            raise ParameterError(
                f"{self.name}.inertia_kgm2 {self.inertia_kgm2} violates the triangle "
                "inequality (no rigid body has these moments)"
            )


@dataclass(frozen=True)
class DHLink:
    """One row of a standard Denavit-Hartenberg table; theta = theta_offset + q."""

    a_m: float
    alpha_rad: float
    d_m: float
    theta_offset_rad: float

    def __post_init__(self) -> None:
        for f in fields(self):
            _finite(f"DHLink.{f.name}", getattr(self, f.name))


@dataclass(frozen=True)
class Mount:
    """Pose of a chain's base frame {0} in the body frame {B}: p_B and R_B0 (columns = axes of {0})."""

    name: str
    p_B: Vec3
    R_B0: Mat3

    def __post_init__(self) -> None:
        _vec3(f"{self.name}.p_B", self.p_B)
        _rotation(f"{self.name}.R_B0", self.R_B0)


@dataclass(frozen=True)
class GearMotor:
    """A DC motor with its gearbox; max output speed follows from the two."""

    name: str
    gear_ratio: float
    no_load_speed_rpm: float

    def __post_init__(self) -> None:
        _positive(f"{self.name}.gear_ratio", self.gear_ratio)
        _positive(f"{self.name}.no_load_speed_rpm", self.no_load_speed_rpm)

    @property
    def max_output_speed_rad_s(self) -> float:
        return self.no_load_speed_rpm * 2.0 * math.pi / 60.0 / self.gear_ratio


@dataclass(frozen=True)
class ChainParams:
    """A serial chain: DH rows, one inertial per link (attached to DH frame i), limits."""

    name: str
    links: tuple[DHLink, ...]
    inertials: tuple[Inertial, ...]
    q_min_rad: tuple[float, ...]
    q_max_rad: tuple[float, ...]

    def __post_init__(self) -> None:
        n = len(self.links)
        if n == 0:
            raise ParameterError(f"{self.name}.links must not be empty")
        for label, seq in (
            ("inertials", self.inertials),
            ("q_min_rad", self.q_min_rad),
            ("q_max_rad", self.q_max_rad),
        ):
            if len(seq) != n:
                raise ParameterError(f"{self.name}.{label} must have {n} entries, got {len(seq)}")
        for i, (lo, hi) in enumerate(zip(self.q_min_rad, self.q_max_rad, strict=True)):
            _finite(f"{self.name}.q_min_rad[{i}]", lo)
            _finite(f"{self.name}.q_max_rad[{i}]", hi)
            if lo > hi:
                raise ParameterError(f"{self.name}.q_min_rad[{i}] ({lo}) must be <= q_max_rad[{i}] ({hi})")

    @property
    def dof(self) -> int:
        return len(self.links)

    @property
    def moving_mass_kg(self) -> float:
        return sum(b.mass_kg for b in self.inertials)
