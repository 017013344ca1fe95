"""Every number of the SAM-A robot, in one place.

SI units throughout (kg, m, s, N, rad). Each figure is either the paper's
("A Suspended Aerial Manipulation Avatar for Physical Interaction in Unstructured
Environments", cited below as [paper]), a figure from the authors' published onboard
code (cited as [onboard]), or a value chosen here because neither gives one; a chosen
value carries its reason on the line next to it.

Frames: body frame {B} at the geometric centre O' of the rotor plane, x forward,
y left, z up (FLU). Each kinematic chain (arm, head) has a base frame {0} given by a
mount transform in {B}; link i of a chain is rigidly attached to standard-DH frame {i}.

All dataclasses are frozen and validate themselves: a bad value raises
:class:`ParameterError` naming the field and what is allowed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Literal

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


# ----------------------------------------------------------------------- the robot

_HALF_PI = math.pi / 2.0

# Arm link masses: [paper] 2.85 kg per arm = ~2.0 kg of actuation units at the shoulder
# + 0.85 kg for the rest, of which 0.35 kg is the hand. The 0.50 kg of links is split
# here by what each link carries (brackets, tendon pulleys, the wrist motor on link 4).
_ARM_LINK_MASSES = (0.08, 0.12, 0.14, 0.16, 0.35)

ARM_LINKS = (  # [paper] Table II (standard DH), identical for both arms
    DHLink(0.0, -_HALF_PI, 0.0, -_HALF_PI),
    DHLink(0.110, 0.0, 0.0, -_HALF_PI),
    DHLink(0.140, 0.0, 0.0, 0.0),
    DHLink(0.0, _HALF_PI, 0.0, _HALF_PI),
    DHLink(0.0, 0.0, 0.220, 0.0),
)

ARM_INERTIALS = (
    # shoulder bracket turning with q1, centred on the joint axis
    Inertial("arm.link1", _ARM_LINK_MASSES[0], (0.0, 0.0, 0.0), box_inertia(0.08, 0.06, 0.06, 0.06)),
    # upper elbow segment, 0.11 m along -x2 back to joint 2: hollow printed frame ~ cylinder r 3 cm
    Inertial("arm.link2", _ARM_LINK_MASSES[1], (-0.055, 0.0, 0.0), _axis_x(cylinder_inertia(0.12, 0.110, 0.03))),
    # lower elbow segment, 0.14 m along -x3
    Inertial("arm.link3", _ARM_LINK_MASSES[2], (-0.070, 0.0, 0.0), _axis_x(cylinder_inertia(0.14, 0.140, 0.03))),
    # forearm to the wrist (0.16 m along z4) carrying the DCX16S wrist motor near its far end
    Inertial("arm.link4", _ARM_LINK_MASSES[3], (0.0, 0.0, 0.10), cylinder_inertia(0.16, 0.16, 0.025)),
    # SoftHand: CoM at the palm, which is the end-effector point (frame 5 origin)
    Inertial("arm.hand", _ARM_LINK_MASSES[4], (0.0, 0.0, 0.0), box_inertia(0.35, 0.09, 0.04, 0.18)),
)


@dataclass(frozen=True)
class TendonParams:
    """Pulley radii of the tendon transmission; r = r_m / r_j ([paper] eq. for r)."""

    r_m_m: float = 0.021  # [onboard] motor pulley radius
    r_j_m: float = 0.048  # [onboard] joint pulley radius

    def __post_init__(self) -> None:
        _positive("tendons.r_m_m", self.r_m_m)
        _positive("tendons.r_j_m", self.r_j_m)

    @property
    def ratio(self) -> float:
        return self.r_m_m / self.r_j_m


@dataclass(frozen=True)
class ArmParams:
    chain: ChainParams = field(
        default_factory=lambda: ChainParams(
            "arm",
            ARM_LINKS,
            ARM_INERTIALS,
            # [onboard] joint limits; q2, q4 only close forward, q3 only back
            q_min_rad=(-1.0471975, 0.0, -1.5707963, 0.0, -math.pi),
            q_max_rad=(1.0471975, 1.5707963, 0.0, 1.5707963, math.pi),
        )
    )
    # The 2.0 kg actuation unit ([paper]) is bolted under the airframe above the shoulder
    # joint: a box 0.12 x 0.10 x 0.10 m centred 6 cm above the joint (-z of the arm base).
    shoulder_unit: Inertial = field(
        default_factory=lambda: Inertial(
            "arm.shoulder_unit", 2.0, (0.0, 0.0, -0.06), box_inertia(2.0, 0.10, 0.12, 0.10)
        )
    )
    tendons: TendonParams = field(default_factory=TendonParams)
    # [paper] motors per arm; no-load speeds are typical of those maxon windings at
    # their nominal voltage (the paper gives the types, not the speeds).
    motors: tuple[GearMotor, ...] = (
        GearMotor("shoulder DCX22S 12V + GPX22 83:1", 83.0, 8000.0),
        GearMotor("elbow 1 DCX22S 24V + 204.8:1", 204.8, 8000.0),
        GearMotor("elbow 2 DCX22S 24V + 204.8:1", 204.8, 8000.0),
        GearMotor("elbow 3 DCX22S 24V + 204.8:1", 204.8, 8000.0),
        GearMotor("elbow 4 DCX22S 24V + 204.8:1", 204.8, 8000.0),
        GearMotor("wrist DCX16S 12V + GPX10 111:1", 111.0, 10000.0),
    )
    max_ee_force_n: float = 30.0  # [paper] end-effector force without the base
    max_ee_torque_nm: float = 6.0  # [paper] end-effector torque without the base
    max_joint_speed_rad_s: float = 10.0  # [onboard] IK joint-velocity cap

    def __post_init__(self) -> None:
        if self.chain.dof != 5:
            raise ParameterError(f"arm.chain must have 5 joints, got {self.chain.dof}")
        if len(self.motors) != 6:
            raise ParameterError(f"arm.motors must list 6 motors, got {len(self.motors)}")
        _positive("arm.max_ee_force_n", self.max_ee_force_n)
        _positive("arm.max_ee_torque_nm", self.max_ee_torque_nm)
        _positive("arm.max_joint_speed_rad_s", self.max_joint_speed_rad_s)

    @property
    def mass_kg(self) -> float:
        return self.shoulder_unit.mass_kg + self.chain.moving_mass_kg

    @property
    def reach_m(self) -> float:
        """Straight-arm distance from the shoulder to the palm (0.47 m for Table II)."""
        return sum(abs(link.a_m) + abs(link.d_m) for link in self.chain.links)


@dataclass(frozen=True)
class HandParams:
    dof: int = 19  # [paper] PISA/IIT SoftHand, one motor through a synergy
    max_holding_force_n: float = 20.0  # [paper]
    max_holding_torque_nm: float = 2.0  # [paper]
    closure_time_s: float = 1.0  # chosen: SoftHands close fully in about a second

    def __post_init__(self) -> None:
        if self.dof < 1:
            raise ParameterError(f"hand.dof must be >= 1, got {self.dof}")
        _positive("hand.max_holding_force_n", self.max_holding_force_n)
        _positive("hand.max_holding_torque_nm", self.max_holding_torque_nm)
        _positive("hand.closure_time_s", self.closure_time_s)


@dataclass(frozen=True)
class CameraParams:
    baseline_m: float = 0.063  # ZED Mini stereo baseline
    width_px: int = 1280  # [onboard] HD720 per eye
    height_px: int = 720
    fps: float = 30.0  # [onboard]
    vertical_fov_rad: float = math.radians(54.0)  # ZED Mini at HD720 is ~54 deg vertical

    def __post_init__(self) -> None:
        _positive("camera.baseline_m", self.baseline_m)
        if self.width_px < 1 or self.height_px < 1:
            raise ParameterError("camera.width_px and camera.height_px must be >= 1")
        _positive("camera.fps", self.fps)
        fov = _positive("camera.vertical_fov_rad", self.vertical_fov_rad)
        if fov >= math.pi:
            raise ParameterError(f"camera.vertical_fov_rad must be < pi, got {fov}")


@dataclass(frozen=True)
class HeadParams:
    # [paper] ~1.5 kg for the head: the yaw VSA-cube and four-bar mount stay on the
    # base (0.6 kg), the pitch VSA-cube turns with q1 (0.4 kg), the camera and shell
    # with q2 (0.5 kg). The split is chosen.
    chain: ChainParams = field(
        default_factory=lambda: ChainParams(
            "head",
            (  # [paper] Table III
                DHLink(0.0, _HALF_PI, 0.056, _HALF_PI),
                DHLink(0.094, 0.0, 0.0, 0.52),
            ),
            (
                Inertial("head.pitch_unit", 0.4, (0.0, 0.0, 0.0), box_inertia(0.4, 0.066, 0.066, 0.066)),
                Inertial("head.camera", 0.5, (-0.02, 0.0, 0.0), box_inertia(0.5, 0.08, 0.20, 0.08)),
            ),
            q_min_rad=(-1.57, -1.57),  # [onboard] +-1.57 rad on both neck joints
            q_max_rad=(1.57, 1.57),
        )
    )
    base: Inertial = field(
        default_factory=lambda: Inertial("head.base", 0.6, (0.0, 0.0, 0.03), box_inertia(0.6, 0.08, 0.08, 0.10))
    )
    camera: CameraParams = field(default_factory=CameraParams)

    def __post_init__(self) -> None:
        if self.chain.dof != 2:
            raise ParameterError(f"head.chain must have 2 joints, got {self.chain.dof}")

    @property
    def mass_kg(self) -> float:
        return self.base.mass_kg + self.chain.moving_mass_kg


@dataclass(frozen=True)
class AirframeParams:
    """DJI Matrice 600 Pro with its batteries."""

    mass_kg: float = 9.5  # [paper]
    # CoM 4 cm below the rotor plane: the six TB47S batteries hang under the centre plate.
    com_B: Vec3 = (0.0, 0.0, -0.04)
    # About the airframe CoM. Estimate: six 0.35 kg motor+prop sets at the arm radius
    # (Izz 0.67, Ixx = Iyy 0.34) plus a 7.4 kg centre box 0.4 x 0.4 x 0.25 m
    # (Ixx = Iyy 0.14, Izz 0.20): Ixx = Iyy ~ 0.47, Izz ~ 0.87 kg m^2.
    inertia_kgm2: Vec3 = (0.47, 0.47, 0.87)
    n_rotors: int = 6
    rotor_radius_m: float = 0.5665  # M600 diagonal wheelbase 1133 mm / 2
    # [paper] 9 kg of thrust is 27 % of the maximum: 9 g / 0.27 / 6 = 54.5 N per rotor
    # (5.6 kgf), in line with the M600's 6010 motors on 21-inch props.
    rotor_max_thrust_n: float = 54.5
    # Reaction torque per newton of thrust. For a propeller Q/T = (C_P/C_T) D / (2 pi);
    # C_P/C_T ~ 0.4 and D = 0.53 m give ~0.035 m.
    rotor_torque_coeff_m: float = 0.035
    rotor_time_constant_s: float = 0.05  # first-order motor lag of 21-inch props
    max_takeoff_kg: float = 15.5  # [paper] recommended
    footprint_m: Vec3 = (1.668, 1.518, 0.727)  # [paper] unfolded, with propellers

    def __post_init__(self) -> None:
        _positive("airframe.mass_kg", self.mass_kg)
        _vec3("airframe.com_B", self.com_B)
        Inertial("airframe", self.mass_kg, self.com_B, self.inertia_kgm2)  # validates moments
        if self.n_rotors < 3:
            raise ParameterError(f"airframe.n_rotors must be >= 3, got {self.n_rotors}")
        _positive("airframe.rotor_radius_m", self.rotor_radius_m)
        _positive("airframe.rotor_max_thrust_n", self.rotor_max_thrust_n)
        _non_negative("airframe.rotor_torque_coeff_m", self.rotor_torque_coeff_m)
        _positive("airframe.rotor_time_constant_s", self.rotor_time_constant_s)
        _positive("airframe.max_takeoff_kg", self.max_takeoff_kg)

    @property
    def max_thrust_n(self) -> float:
        return self.n_rotors * self.rotor_max_thrust_n

    @property
    def inertial(self) -> Inertial:
        return Inertial("airframe", self.mass_kg, self.com_B, self.inertia_kgm2)


@dataclass(frozen=True)
class RodParams:
    """The test rig's rod, solidly attached to the airframe and rising through the rig rings."""

    mass_kg: float = 7.0  # [paper] m_rod ~ 7 kg
    # The rod must clear the propellers (~0.2 m above O') and pass through the rig's rings
    # with its two stop discs 17 cm apart: 0.80 m from O' to the tip.
    length_m: float = 0.80
    # Heavier at the bottom (mounting plate, clamps): CoM 0.30 m above O'.
    com_height_m: float = 0.30
    radius_m: float = 0.02
    # The tether is tied to the rod's tip: l = length ([paper] l in eq. ext_forces).
    tether_attach_height_m: float = 0.80

    def __post_init__(self) -> None:
        _positive("rod.mass_kg", self.mass_kg)
        _positive("rod.length_m", self.length_m)
        _finite("rod.com_height_m", self.com_height_m)
        _positive("rod.radius_m", self.radius_m)
        _positive("rod.tether_attach_height_m", self.tether_attach_height_m)
        if not 0.0 <= self.com_height_m <= self.length_m:
            raise ParameterError(
                f"rod.com_height_m must lie on the rod, in [0, {self.length_m}], got {self.com_height_m}"
            )

    @property
    def inertial(self) -> Inertial:
        return Inertial(
            "rod",
            self.mass_kg,
            (0.0, 0.0, self.com_height_m),
            cylinder_inertia(self.mass_kg, self.length_m, self.radius_m),
        )


CompensationKind = Literal["counterweight", "springs"]


@dataclass(frozen=True)
class CompensationParams:
    """Force generator and force adjuster ([paper] Sec. III-A, compensation system)."""

    kind: CompensationKind = "counterweight"
    counterweight_kg: float = 15.0  # [paper]
    spring_force_n: float = 15.0 * G / 2.0  # chosen: the two springs match the counterweight
    n_springs: int = 2  # [paper] F_c = 2 F_s
    r_c_m: float = 0.05  # adjuster radius on the generator side (chosen)
    r_t_m: float = 0.05  # adjuster radius on the tether side: 1:1 ([paper])

    def __post_init__(self) -> None:
        if self.kind not in ("counterweight", "springs"):
            raise ParameterError(f"compensation.kind must be 'counterweight' or 'springs', got {self.kind!r}")
        _positive("compensation.counterweight_kg", self.counterweight_kg)
        _positive("compensation.spring_force_n", self.spring_force_n)
        if self.n_springs < 1:
            raise ParameterError(f"compensation.n_springs must be >= 1, got {self.n_springs}")
        _positive("compensation.r_c_m", self.r_c_m)
        _positive("compensation.r_t_m", self.r_t_m)

    @property
    def adjuster_ratio(self) -> float:
        """r_c / r_t: the factor from generator force F_c to tether force F_t."""
        return self.r_c_m / self.r_t_m


@dataclass(frozen=True)
class RigParams:
    """The indoor test rig of [paper] Sec. VI-A."""

    radius_m: float = 0.047  # [paper] translation cylinder radius
    height_m: float = 0.17  # [paper] translation cylinder height
    max_tilt_rad: float = math.radians(30.0)  # [paper] roll and pitch within +-30 deg

    def __post_init__(self) -> None:
        _positive("rig.radius_m", self.radius_m)
        _positive("rig.height_m", self.height_m)
        tilt = _positive("rig.max_tilt_rad", self.max_tilt_rad)
        if tilt >= _HALF_PI:
            raise ParameterError(f"rig.max_tilt_rad must be < pi/2, got {tilt}")


def _mount_rotation_arm() -> Mat3:
    # Arm base frame: z0 down the hanging arm (-z_B), x0 = -y_B so that the elbow
    # joints (axes along x0) swing the arm forward for positive q2, y0 = -x_B.
    return ((0.0, -1.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 0.0, -1.0))  # rows of R_B0


def _mount_rotation_head() -> Mat3:
    # Head base frame: z0 down (-z_B, the neck hangs like the arms), x0 = y_B so that
    # joint 2 pitches about the body y axis, y0 = x_B. Link 2 then points forward and
    # 0.52 rad (30 deg) down at q = 0: the camera looks at the hands' workspace.
    # Signs that follow: positive q2 pitches the head down (like body pitch in FLU);
    # positive q1 turns it about -z_B, i.e. to the right (head yaw in {B} = -q1).
    return ((0.0, 1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, -1.0))


@dataclass(frozen=True)
class RobotParams:
    """The whole SAM-A: airframe, two arms, head, and (on the rig) the rod and compensation."""

    airframe: AirframeParams = field(default_factory=AirframeParams)
    arm: ArmParams = field(default_factory=ArmParams)
    hand: HandParams = field(default_factory=HandParams)
    head: HeadParams = field(default_factory=HeadParams)
    # Shoulders 22 cm under the rotor plane (below the battery bay and landing-gear
    # plate), 18 cm either side (human shoulder half-width), centred fore-aft under the
    # hub so that the 2 x 2.0 kg actuation units do not shift the CoM. Mirror images
    # about the body x-z plane.
    left_arm_mount: Mount = field(
        default_factory=lambda: Mount("left_arm_mount", (0.0, 0.18, -0.22), _mount_rotation_arm())
    )
    right_arm_mount: Mount = field(
        default_factory=lambda: Mount("right_arm_mount", (0.0, -0.18, -0.22), _mount_rotation_arm())
    )
    # Neck base between the shoulders, 8 cm forward and 20 cm down, on the landing
    # gear's four-bar linkage ([paper] Sec. III-A, head design).
    head_mount: Mount = field(default_factory=lambda: Mount("head_mount", (0.08, 0.0, -0.20), _mount_rotation_head()))
    rod: RodParams | None = field(default_factory=RodParams)
    compensation: CompensationParams = field(default_factory=CompensationParams)
    rig: RigParams = field(default_factory=RigParams)
    g: float = G

    def __post_init__(self) -> None:
        _positive("robot.g", self.g)

    @property
    def n_joints(self) -> int:
        """Length of q_lb: left arm, right arm, head."""
        return 2 * self.arm.chain.dof + self.head.chain.dof

    @property
    def torso_mass_kg(self) -> float:
        """Both arms (with hands) and the head: sum of m_i in [paper] Sec. IV-B."""
        return 2.0 * self.arm.mass_kg + self.head.mass_kg

    @property
    def mass_without_rod_kg(self) -> float:
        return self.airframe.mass_kg + self.torso_mass_kg

    @property
    def total_mass_kg(self) -> float:
        """m = m_fb + m_rod + sum m_i ([paper] Sec. IV-B)."""
        rod = self.rod.mass_kg if self.rod is not None else 0.0
        return self.mass_without_rod_kg + rod

    @property
    def tether_attach_height_m(self) -> float:
        """l: distance from O' up to the tether's attachment point."""
        if self.rod is not None:
            return self.rod.tether_attach_height_m
        return 0.0  # without the rig rod the tether is tied at O' (a crane hook on the hub)

    def without_rod(self) -> RobotParams:
        return replace(self, rod=None)


DEFAULT_ROBOT = RobotParams()
"""The robot as flown on the test rig: with the rod, 15 kg counterweight at 1:1."""

# Named joint configurations q_lb = (left arm 5, right arm 5, head 2).
# "home": hands in front of the body at working height, elbows off the straight-arm
# singularity (q2 + q3 + q4 = 0.9 rad), neck joints at zero (the camera looks 0.52 rad
# down; the operator's neutral view, PlannerParams.neutral_view_pitch_rad, looks further
# down at the hands). The right arm mirrors the left: (-q1, q2, q3, q4, -q5).
HOME_ARM_Q = (0.0, 0.6, -0.6, 0.9, 0.0)
POSES: dict[str, tuple[float, ...]] = {
    "zero": (0.0,) * 12,
    "home": HOME_ARM_Q + HOME_ARM_Q + (0.0, 0.0),
}


# ============================================================================ simulation
# Figures of the simulated robot and world that the paper does not give. The simulator
# (samavatar.sim) builds its MuJoCo model from these and from the robot above.


def _tuple_len(where: str, value: tuple[float, ...], n: int, *, positive: bool = False) -> None:
    if len(value) != n:
        raise ParameterError(f"{where} must have {n} entries, got {len(value)}")
    for i, v in enumerate(value):
        (_positive if positive else _non_negative)(f"{where}[{i}]", v)


@dataclass(frozen=True)
class ArmCompliance:
    """Elastic bands and tendons of an arm, seen at the joints, and its motor servos."""

    # Joint stiffness K of the series-elastic transmission: tau_j = K (F q_m - q_a)_j.
    # Chosen so that gravity sags no joint by more than ~0.8 deg (the worst case is
    # q2 holding the arm horizontal: ~1.9 N m / 150 N m/rad) while a 30 N push at the
    # palm deflects the elbow by a few degrees - the compliance the paper relies on.
    joint_stiffness_nm_rad: tuple[float, ...] = (300.0, 150.0, 150.0, 150.0, 20.0)
    # Band damping per joint: about 0.3 of critical for the link inertia each joint moves.
    band_damping_per_joint: tuple[float, ...] = (2.0, 1.6, 1.2, 0.8, 0.05)
    elbow_stiffness_nm_rad: float = 150.0  # default class value (overridden per joint)
    band_damping: float = 1.0
    joint_damping: float = 0.05  # bearing friction of the printed joints
    armature: float = 0.002  # link-side inertia of pulleys and toothed profiles
    # Tendons, bands and servos transmit at most these joint torques [N m]: sized so that the
    # paper's end-effector limits, 30 N of force and 6 N m of torque ([paper] Sec. III-A), are
    # held anywhere in the workspace without a joint giving way: 30 N on the 0.47 m of the
    # straight arm is 14 N m at q2 (+ ~2 N m of the arm's own weight), 0.36 m from q3, 0.22 m
    # from q4 (+ the 6 N m), 6 N m about the wrist q5; each with ~20 % margin.
    max_joint_torques_nm: tuple[float, ...] = (16.0, 20.0, 16.0, 14.0, 8.0)
    mechanical_margin_rad: float = 0.1  # hard stops this far outside the software limits
    servo_time_constant_s: float = 0.02  # motor position loop of the driver boards
    motor_bus_rate_hz: float = 200.0  # [onboard] motor references at 200 Hz

    def __post_init__(self) -> None:
        _tuple_len("arm_compliance.joint_stiffness_nm_rad", self.joint_stiffness_nm_rad, 5, positive=True)
        _tuple_len("arm_compliance.band_damping_per_joint", self.band_damping_per_joint, 5)
        _tuple_len("arm_compliance.max_joint_torques_nm", self.max_joint_torques_nm, 5, positive=True)
        for name in (
            "elbow_stiffness_nm_rad",
            "servo_time_constant_s",
            "motor_bus_rate_hz",
        ):
            _positive(f"arm_compliance.{name}", getattr(self, name))
        for name in ("band_damping", "joint_damping", "armature", "mechanical_margin_rad"):
            _non_negative(f"arm_compliance.{name}", getattr(self, name))


@dataclass(frozen=True)
class HeadActuation:
    """The two VSA-cubes of the neck, as a fixed-stiffness elastic actuator each."""

    stiffness_nm_rad: float = 8.0  # mid-range stiffness of a VSA-cube
    damping: float = 0.2
    max_torque_nm: float = 2.5
    joint_damping: float = 0.02
    armature: float = 0.001
    servo_time_constant_s: float = 0.03
    max_speed_rad_s: float = 3.0  # a VSA-cube turns at about 3 rad/s unloaded

    def __post_init__(self) -> None:
        for f in fields(self):
            _positive(f"head_actuation.{f.name}", getattr(self, f.name))


@dataclass(frozen=True)
class HandModel:
    """A SoftHand reduced to three two-phalanx finger groups (thumb, index-middle, ring-little).

    One synergy tendon runs through all six joints; each joint has a light opening spring,
    so a finger that touches the object stops while the others close on (adaptive synergy).
    """

    palm_half_size_m: Vec3 = (0.045, 0.04, 0.03)
    finger_base_x_m: float = 0.045  # thumb at -x5, finger groups at +x5: a 5 cm brick fits open
    finger_spread_m: float = 0.022  # y5 offset of the two finger groups
    phalanx_length_m: float = 0.045
    phalanx_radius_m: float = 0.011
    phalanx_mass_kg: float = 0.001  # light: the 0.35 kg of the hand is lumped in the palm
    joint_range_rad: float = 1.6
    joint_stiffness: float = 0.05  # opening spring [N m/rad]
    joint_damping: float = 0.004
    # Each joint's share of the synergy motor's reflected inertia [kg m^2]. MuJoCo (4.2 on)
    # integrates a tendon's damping explicitly where the tendon spans several kinematic branches,
    # as the synergy does (its implicit derivative would couple the fingers): the motor loop's
    # damping then stays stable only while n kv dt / armature is well under 2 (n = 6 joints, the
    # rig's 2 ms step: 0.48 here; 0.0001, as before, gave 2.4, a chatter at the step's Nyquist
    # frequency that shook the arms and made every trajectory chaotic).
    joint_armature: float = 0.0005
    friction: float = 2.0  # silicone-covered pads: rubber on dry wood or plastic reaches 1-2
    synergy_length_closed: float = 8.4  # tendon length (sum of the six joint angles) at closure 1
    synergy_kp: float = 2.0  # motor position loop on the tendon [N m per rad of tendon]
    synergy_kv: float = 0.02
    # Tendon torque limit [N m], with the pads' friction below: sized to the paper's SoftHand
    # (holding force ~20 N, holding torque 2 N m): a 5 cm brick slips under a ~22 N pull loaded
    # at 10 N/s and turns in the hand under ~2.0 N m; a connector-sized cylinder holds ~40 N
    # and ~1 N m (tests/test_sim_arm_hand.py). Above ~0.45 the three fingers squeeze the
    # 25 mm cylinder out of the hand.
    synergy_max_force: float = 0.37
    grasp_point_z_m: float = 0.05  # where a grasped object sits, along z5

    def __post_init__(self) -> None:
        _vec3("hand_model.palm_half_size_m", self.palm_half_size_m)
        for f in fields(self):
            if f.name != "palm_half_size_m":
                _positive(f"hand_model.{f.name}", getattr(self, f.name))


@dataclass(frozen=True)
class AutopilotParams:
    """The DJI A3 stand-in: its inner loop and limits. The outer loop keeps its own copy."""

    # The A3's attitude loop; 250 Hz is 12x faster than the 50 ms rotor lag it drives.
    inner_rate_hz: float = 250.0
    # Rate loop M = b_Phi (dPhi_d - dPhi): ~9 rad/s rate bandwidth on the 2.2 kg m^2 rig robot.
    rate_gain_nms_rad: Vec3 = (20.0, 20.0, 8.0)
    # Angle mode: dPhi_d = k (Phi_d - Phi), with the rate loop a PD giving wn ~ 6 rad/s, zeta ~ 0.75.
    angle_gain_1_s: float = 4.0
    max_tilt_cmd_rad: float = math.radians(35.0)  # DJI onboard SDK horizontal angle limit
    max_rate_cmd_rad_s: float = 5.0  # DJI onboard SDK horizontal angular rate limit
    max_yaw_rate_cmd_rad_s: float = math.radians(150.0)  # DJI onboard SDK yaw rate limit
    max_thrust_fraction: float = 1.0  # vertical thrust command in [0, 1] of the maximum
    # Structures a real A3 might have (samavatar.sim.realism sets them per world):
    integral_gain_1_s: float = 0.0  # rate loop M = b (e + ki int e); 0: P only, as the paper assumes
    integral_limit_nm: float = 10.0  # anti-windup: the integral's moment stays within this
    moment_time_constant_s: float = 0.0  # first-order lag of the commanded moment; 0: none
    max_angle_rate_rad_s: float = 5.0  # angle mode's rate demand is limited to this

    def __post_init__(self) -> None:
        _positive("autopilot.inner_rate_hz", self.inner_rate_hz)
        for name in ("integral_gain_1_s", "moment_time_constant_s"):
            _non_negative(f"autopilot.{name}", getattr(self, name))
        _positive("autopilot.integral_limit_nm", self.integral_limit_nm)
        _positive("autopilot.max_angle_rate_rad_s", self.max_angle_rate_rad_s)
        _vec3("autopilot.rate_gain_nms_rad", self.rate_gain_nms_rad)
        for i, v in enumerate(self.rate_gain_nms_rad):
            _positive(f"autopilot.rate_gain_nms_rad[{i}]", v)
        for name in ("angle_gain_1_s", "max_tilt_cmd_rad", "max_rate_cmd_rad_s", "max_yaw_rate_cmd_rad_s"):
            _positive(f"autopilot.{name}", getattr(self, name))
        frac = _positive("autopilot.max_thrust_fraction", self.max_thrust_fraction)
        if frac > 1.0:
            raise ParameterError(f"autopilot.max_thrust_fraction must be in (0, 1], got {frac}")


@dataclass(frozen=True)
class RigGeometry:
    """Contact geometry of the test rig. Rings are fixed; the rod and its stops ride on the robot."""

    upper_ring_rod_height_m: float = 0.60  # rod height that sits in the upper ring at the nominal pose
    lower_ring_rod_height_m: float = 0.25
    # Lower ring clearance: with the rod pressed across both rings (4.7 cm at the upper one)
    # the tilt stops at atan((0.047 + 0.155) / 0.35) = 30 deg [paper].
    lower_ring_clearance_m: float = 0.155
    ring_tube_m: float = 0.01
    ring_segments: int = 32
    # Vertical stops: two discs on the rod [paper] that touch the upper ring 8.5 cm above and
    # below the nominal height: 17 cm of travel [paper]. A disc rests flat on the ring wherever
    # the rod is in its 4.7 cm of play (a ball would sit in the ring like in a cup: its contact
    # height falls ~1.6 cm per cm of sideways offset, and every sideways swing would jolt the
    # counterweight). Radius: the ring's tube at the far side of the play, plus a centimetre.
    stop_radius_m: float = 0.14
    stop_thickness_m: float = 0.01
    # Sliding friction of the rod and its stops on the ring tubes: dry aluminium on steel,
    # ~0.3. (Both sides of the contact carry it: MuJoCo takes the larger of the two geoms'.)
    contact_friction: float = 0.3
    # The stops are padded (rubber rings on the rod): a contact time constant of 50 ms (MuJoCo
    # solref, critically damped) instead of the rigid default 20 ms; they give ~6 mm under the
    # robot's full lift. (Measured: against a 0.4 m/s open-loop climb the pad barely lowers the
    # peak; what keeps |a_c| low in the validation is the disc shape and the 0.3 friction.)
    stop_pad_timeconst_s: float = 0.05

    def __post_init__(self) -> None:
        for name in (
            "upper_ring_rod_height_m",
            "lower_ring_rod_height_m",
            "lower_ring_clearance_m",
            "ring_tube_m",
            "stop_radius_m",
            "stop_thickness_m",
            "contact_friction",
            "stop_pad_timeconst_s",
        ):
            _positive(f"rig_geometry.{name}", getattr(self, name))
        if self.ring_segments < 8:
            raise ParameterError(f"rig_geometry.ring_segments must be >= 8, got {self.ring_segments}")

    def stop_offset_m(self, rig: RigParams, rod_radius_m: float) -> float:
        """Rod-axis distance from the ring plane to a stop disc's centre at contact, plus half the travel."""
        tube_centre = rig.radius_m + rod_radius_m + self.ring_tube_m
        need = tube_centre + rig.radius_m + self.ring_tube_m
        if self.stop_radius_m <= need:
            raise ParameterError(
                f"rig_geometry.stop_radius_m must exceed {need:.3f} m (the ring's tube across the rod's "
                f"play) to stop on the upper ring, got {self.stop_radius_m}"
            )
        return rig.height_m / 2.0 + self.ring_tube_m + self.stop_thickness_m / 2.0


@dataclass(frozen=True)
class WorldLayout:
    body_height_m: float = 1.5  # nominal height of O' above the floor
    pulley_height_m: float = 3.6  # ceiling pulley (the suspension point)
    adjuster_offset_m: float = 0.8  # second pulley / force adjuster beside the first
    generator_drop_m: float = 1.2  # counterweight hangs this far below the adjuster
    generator_travel_m: float = 0.8  # guide length either way
    guide_damping: float = 2.0  # friction of the counterweight guide [N s/m]
    guide_friction_n: float = 0.0  # Coulomb friction of the guide and pulleys [N] (a world's imperfection)
    spring_cart_kg: float = 0.2  # "negligible" cart mass of the spring generator
    # Dyneema rope with its pulleys: stiff but not rigid (time constant, damping ratio)
    tether_solref: tuple[float, float] = (0.004, 1.0)

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name == "guide_friction_n":
                _non_negative(f"world.{f.name}", self.guide_friction_n)
            elif f.name != "tether_solref":
                _positive(f"world.{f.name}", getattr(self, f.name))
        if self.pulley_height_m <= self.body_height_m + 1.0:
            raise ParameterError("world.pulley_height_m must be at least 1 m above world.body_height_m")


@dataclass(frozen=True)
class SensorParams:
    mocap_rate_hz: float = 120.0  # Optitrack
    mocap_latency_s: float = 0.005
    mocap_position_noise_m: float = 0.0003
    mocap_attitude_noise_rad: float = math.radians(0.02)  # a 1 m marker spread at 0.3 mm: ~0.02 deg
    gyro_noise_rad_s: float = 0.003
    # the autopilot's own IMU and attitude estimate (A3): white noise on what its loop sees
    ahrs_gyro_noise_rad_s: float = 0.003
    ahrs_attitude_noise_rad: float = math.radians(0.03)
    joint_encoder_noise_rad: float = 0.0
    tether_load_cell_noise_n: float = 0.2

    def __post_init__(self) -> None:
        _positive("sensors.mocap_rate_hz", self.mocap_rate_hz)
        for f in fields(self):
            _non_negative(f"sensors.{f.name}", getattr(self, f.name))


@dataclass(frozen=True)
class SimParams:
    physics_dt_s: float = 0.001
    control_rate_hz: float = 100.0
    arm: ArmCompliance = field(default_factory=ArmCompliance)
    head: HeadActuation = field(default_factory=HeadActuation)
    hand: HandModel = field(default_factory=HandModel)
    autopilot: AutopilotParams = field(default_factory=AutopilotParams)
    rig: RigGeometry = field(default_factory=RigGeometry)
    world: WorldLayout = field(default_factory=WorldLayout)
    sensors: SensorParams = field(default_factory=SensorParams)

    def __post_init__(self) -> None:
        dt = _positive("sim.physics_dt_s", self.physics_dt_s)
        rate = _positive("sim.control_rate_hz", self.control_rate_hz)
        ratio = 1.0 / (rate * dt)  # one control period is a whole number of physics steps
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ParameterError(
                f"sim.control_rate_hz ({rate} Hz) must make its period a whole multiple of the physics step ({dt} s)"
            )
        # the on-board clocks tick at the first step at or after each of their times
        # (samavatar.sim.core.StepClock): a period of at least one step
        for name, hz in (
            ("autopilot.inner_rate_hz", self.autopilot.inner_rate_hz),
            ("arm_compliance.motor_bus_rate_hz", self.arm.motor_bus_rate_hz),
        ):
            if 1.0 / hz < dt * (1.0 - 1e-9):
                raise ParameterError(f"{name} ({hz} Hz) must be at most the physics rate ({1.0 / dt:g} Hz)")

    def steps_per(self, rate_hz: float) -> int:
        return round(1.0 / (rate_hz * self.physics_dt_s))


DEFAULT_SIM = SimParams()


# =============================================================================== control
# Gains and limits of the onboard software (samavatar.control). Its model of the robot
# (mass, CoM, inertia, b_Phi) is its own copy: start from the figures above, perturb them
# for model-error studies.


@dataclass(frozen=True)
class BaseControlParams:
    """Outer loop of [paper] eq. (DJI_control)."""

    k1: float = 4.0  # altitude stiffness [1/s^2]
    b1: float = 3.5  # altitude damping [1/s] (zeta ~ 0.9)
    # Attitude: K2, B2 of dw + B2 dPhi + K2 (Phi - Phi_d) = 0, per axis roll, pitch (yaw is
    # a separate rate loop). wn = 6 rad/s, zeta = 0.75: with I_O' ~ 2.2 kg m^2 this is the
    # stiffness (I K2 ~ 80 N m/rad) and damping (I B2 ~ 20 N m s/rad) of the DJI angle loop,
    # so the two controllers differ only by the model terms, as in the paper's comparison.
    K2: tuple[float, float] = (36.0, 36.0)
    B2: tuple[float, float] = (9.0, 9.0)
    k_yaw: float = 1.5  # yaw rate per rad of heading error [1/s]
    # The controller's copy of the autopilot's rate gain b_Phi (roll, pitch) [N m s/rad].
    rate_gain_nms_rad: tuple[float, float] = (20.0, 20.0)
    max_tilt_rate_cmd_rad_s: float = 2.0
    # Use R^T e3 for the gravity direction in the feedforward (exact); False is the paper's e3.
    exact_gravity_direction: bool = True
    # whole-body mode: the altitude law cancels the observer's lift (load cell + vertical residual)
    # in place of the model's F_t. Off by default: in paper-rig it takes the robot off the rig's
    # upper stop (p_z RMS 8.5 -> 1.6 cm), but the free body then swings +-9 cm in x against the
    # rig's wall and +-5 deg in pitch (one full flight; on the stop, torque alone: 0.32 deg).
    whole_body_cancels_lift: bool = False
    # at most this far from the model's F_t [N]: a counterweight 2 kg off its nominal mass is
    # trimmed, a hand pressed down on a surface cannot wind the thrust down further than that
    whole_body_max_force_n: float = 20.0
    # whole-body mode on the rig: while the rod is at the rig's wall, the observer's torque is
    # the wall's reaction to the robot's own moment (a rigid constraint takes up whatever the
    # controller adds, so cancelling it winds up like an integrator against a stop: +-20 N m,
    # +-5 deg limit cycles across the rig in one scripted task). The cancelled torque is held
    # at its value from before the contact, until ``whole_body_wall_release_s`` after it. The
    # rod's point in the upper ring is taken at the controller's copy of its height above O'
    # (RigGeometry.upper_ring_rod_height_m, 0.60 m; the rod slides +-8.5 cm through the ring,
    # a few millimetres of radial error at a few degrees of tilt); it is at the wall within
    # ``whole_body_wall_margin_m`` of the rig's radius, in the mocap frame (the rig's axis is its z).
    rig_ring_height_m: float = 0.60
    whole_body_wall_margin_m: float = 0.004
    whole_body_wall_release_s: float = 0.4
    # whole-body mode's K2, B2: "lqr" designs them (samavatar.control.design: LQR on the
    # linearised tethered model, Bryson's weights for a tilt of ``lqr_tilt_max_rad`` and a rate
    # of ``lqr_rate_max_rad_s``, the largest moment budget that keeps a delay margin of
    # ``lqr_delay_margin_factor`` times the SDK's delay with the rotors' lag); "paper": K2, B2 above.
    # On the rig (F_t 147 N on a 1.3 m rope from 0.8 m above O') it gives K2 ~31, B2 ~11.
    whole_body_gains: str = "lqr"
    lqr_tilt_max_rad: float = math.radians(1.0)
    lqr_rate_max_rad_s: float = math.radians(10.0)
    lqr_delay_margin_factor: float = 2.0
    # the controller's copy of the rope from the robot to the ceiling pulley (WorldParams:
    # pulley 3.6 m, O' 1.5 m, attachment 0.8 m above O')
    tether_length_m: float = 1.3

    def __post_init__(self) -> None:
        for name in (
            "k1",
            "b1",
            "k_yaw",
            "max_tilt_rate_cmd_rad_s",
            "whole_body_max_force_n",
            "rig_ring_height_m",
            "whole_body_wall_margin_m",
            "whole_body_wall_release_s",
            "lqr_tilt_max_rad",
            "lqr_rate_max_rad_s",
            "lqr_delay_margin_factor",
            "tether_length_m",
        ):
            _positive(f"base_control.{name}", getattr(self, name))
        if self.whole_body_gains not in ("lqr", "paper"):
            got = self.whole_body_gains
            raise ParameterError(f"base_control.whole_body_gains must be 'lqr' or 'paper', got {got!r}")
        for name in ("K2", "B2", "rate_gain_nms_rad"):
            _tuple_len(f"base_control.{name}", getattr(self, name), 2, positive=True)


@dataclass(frozen=True)
class ClikParams:
    """Weighted-pseudo-inverse CLIK of the arms ([paper] Sec. V-A-2)."""

    k_position: float = 4.5  # [onboard] K on the position error [1/s]
    k_orientation: float = 5.5  # [onboard] K on the orientation error (pose task) [1/s]
    # W = diag(w1, 1, 1, 1, 1) in J_w^+ = W^-1 J^T (J W^-1 J^T)^-1: a larger w1 moves the
    # shoulder twist q1 less. Away from the straight arm w1 = 1; as the smallest singular
    # value of J falls below sigma_blend, w1 rises to w1_singular. Reason: near the straight
    # (hanging) arm only q1 can move the palm sideways, with a lever that tends to zero, so
    # an unweighted solution spins q1 fast; the weight hands that motion to the elbow.
    w1_far: float = 1.0
    w1_singular: float = 25.0
    sigma_blend: float = 0.04  # [m] smallest singular value of the position Jacobian (home: 0.068)
    # Damped least squares under sigma_damp ([onboard]: up to 0.1 under 0.1)
    sigma_damp: float = 0.02
    damping_max: float = 0.05
    max_joint_speed_rad_s: float = 2.0  # below the elbow motors' ~1.8 rad/s joint speed x margin
    limit_margin_rad: float = 0.02

    def __post_init__(self) -> None:
        for f in fields(self):
            _positive(f"clik.{f.name}", getattr(self, f.name))
        if self.w1_singular < self.w1_far:
            raise ParameterError("clik.w1_singular must be >= clik.w1_far")


@dataclass(frozen=True)
class PlannerParams:
    """Limits on what operator intent becomes as references."""

    max_climb_rate_m_s: float = 0.10
    max_yaw_rate_rad_s: float = 0.5
    max_hand_speed_m_s: float = 0.25
    max_head_rate_rad_s: float = 2.0
    max_closure_rate_1_s: float = 1.0
    hand_reach_margin_m: float = 0.02  # targets stay this far inside the arm's reach
    # altitude band of the reference around the starting height: the rig's +-8.5 cm of travel,
    # plus room for the operator to trim a compensation mismatch (the altitude law has no
    # integrator: 1 kg too much counterweight floats the robot m_c g / (m k1) ~ 10 cm up, and
    # only a reference that far down brings it back to the rig's middle)
    altitude_band_m: float = 0.12
    # The camera's view pitch below the horizon at the operator's neutral head pose: the
    # head's built-in 0.52 rad (Table III) plus 0.63 rad of neck pitch. With the built-in
    # tilt alone the palms at home sit ~48 deg below the optical axis, outside a ZED Mini's
    # 54 deg vertical field (HD720: 85 x 54 deg, Stereolabs); at 1.0 rad they sit at the
    # bottom edge with the tables cut off; at 1.15 rad both hands sit mid-height at the
    # sides of both eyes and the whole task table shows below them
    # (tests/test_camera_view.py finds them in a segmentation render).
    neutral_view_pitch_rad: float = 1.15

    def __post_init__(self) -> None:
        for f in fields(self):
            _positive(f"planner.{f.name}", getattr(self, f.name))


@dataclass(frozen=True)
class SupervisorParams:
    # No fresh operator intent for this long: hold. The page sends at 50 Hz, so this is 20
    # messages in a row lost; it also bounds how long a dead link flies its last command.
    watchdog_timeout_s: float = 0.4
    control_rate_hz: float = 100.0

    def __post_init__(self) -> None:
        _positive("supervisor.watchdog_timeout_s", self.watchdog_timeout_s)
        _positive("supervisor.control_rate_hz", self.control_rate_hz)


@dataclass(frozen=True)
class HealthParams:
    """What the onboard health monitor calls a fault (samavatar.control.health).

    Each bound is a physical limit of the robot on its rig or a multiple of a sensor's own
    spread, so a healthy robot never trips it and a fault does within a few ticks.
    """

    # Motion capture: the Optitrack sample is delivered 5 ms late at 120 Hz; older than this
    # (four periods missed) it is stale.
    mocap_max_age_s: float = 0.04
    # The rig confines O' to a 17 cm x 9.4 cm cylinder; the robot cannot move faster than this,
    # so a sample further from the last good one than speed x time (+ a 5 mm noise floor) jumped.
    mocap_max_speed_m_s: float = 1.0
    mocap_jump_floor_m: float = 0.005
    mocap_max_turn_rad_s: float = 3.0  # body rates above ~170 deg/s do not happen on the rig
    # Where the pose may be at all: the lab's volume around the rig (|x|, |y| < 5 m, z in 0..5 m).
    workspace_min_W: tuple[float, float, float] = (-5.0, -5.0, 0.0)
    workspace_max_W: tuple[float, float, float] = (5.0, 5.0, 5.0)
    # Gyro: the A3's IMU range is +-300 deg/s; identical 3-axis readings this many ticks in a
    # row (its 0.003 rad/s noise never repeats) mean a stuck sensor.
    gyro_max_rad_s: float = 5.2
    gyro_stuck_ticks: int = 3
    # Joint encoders: within the joint limits plus this margin; a reading that has not
    # changed for this many ticks while the motor side moved by more than stuck_motion is
    # stuck: 3 counts of a 14-bit magnetic encoder (qbmove cubes), so that a reading that
    # rightly repeats at a crawl is not taken for a stuck one.
    encoder_margin_rad: float = 0.3
    encoder_stuck_ticks: int = 5
    encoder_stuck_motion_rad: float = 3 * 2.0 * math.pi / 16384
    # Arm motors: a motor further than this from its reference, and not moving toward it,
    # for this many ticks is stalled (the servo lag in normal motion stays under ~0.016 rad;
    # a servo at its speed cap lags more, but moves).
    motor_stall_error_rad: float = 0.03
    motor_stall_ticks: int = 5
    # SoftHand: the measured closure this far from the commanded one and not moving for this
    # many ticks: a finger is caught.
    hand_stuck_error: float = 0.05
    hand_stuck_ticks: int = 5
    # ESC telemetry (rotor speed as a fraction of its maximum, against the throttle the
    # autopilot asks of it; thrust ~ speed^2): a loaded rotor under out_ratio of the speed
    # its throttle asks is out (under 0.8: degraded); one over stuck_speed and faster than
    # its throttle asks by stuck_margin is stuck at full (a 50 ms rotor lag after a throttle
    # cut from 0.5 to 0.27 of full thrust leaves a healthy rotor 0.19 ahead, at 0.71).
    rotor_out_ratio: float = 0.35
    rotor_stuck_speed: float = 0.9
    rotor_stuck_margin: float = 0.25
    rotor_min_median: float = 0.2  # below this the rotors idle and nothing can be said
    rotor_ticks: int = 3
    # Tether load cell vs the compensation's nominal force F_t. In normal work the
    # counterweight accelerates under 0.7 m/s^2 [paper], i.e. +-10.5 N on 15 kg; beyond
    # slack_fraction x F_t below it the rope is slack; beyond overload_n above it the
    # counterweight is at a stop and the rope pulls rigidly.
    tether_slack_fraction: float = 0.5
    tether_overload_n: float = 40.0
    tether_ticks: int = 3
    tether_cut_after_s: float = 1.0  # slack for this long: treated as cut
    # A rigid rope: over this window the altitude reference moved one way by more than rigid_ref
    # (half of it in each half), the robot by less than rigid_motion, and the rope force the
    # other way by more than rigid_force. With the counterweight's inertia the free robot's
    # altitude loop is slow (k1 m / (m + m_c) ~ 1.7 /s^2), but after 1 s of a 4 cm/s ramp it
    # has moved ~1 cm; a 4 cm reference move changes the thrust by m k1 0.04 ~ 2.7 N, which a
    # rigid rope takes (the load cell's noise is 0.2 N) and a free counterweight does not.
    # A tare (the load cell's mean taken as F_t) may move F_t by at most this fraction of the
    # nominal force: a counterweight 2-3 kg off its 15 kg is a mismatch to trim; more is a fault.
    tare_max_change_fraction: float = 0.25
    tether_rigid_window_s: float = 1.0
    tether_rigid_ref_m: float = 0.03
    tether_rigid_motion_m: float = 0.004
    tether_rigid_force_n: float = 1.0
    # ... and over the last 0.25 s it moved by less than 1.5 mm (6 mm/s; the motion capture's
    # noise is ~0.3 mm): a counterweight held by its guide's stiction breaks away once the rope
    # force has changed by twice the friction (paper-rig's 2 N guide: ~1 s into a sink), and
    # the robot is moving when the window's first test would still call it rigid.
    tether_rigid_recent_s: float = 0.25
    tether_rigid_recent_m: float = 0.0015
    # AHRS (the autopilot's attitude, DJI telemetry) vs motion capture, roll and pitch: the two
    # agree within ~0.1 deg; more than this apart, the AHRS is biased.
    ahrs_max_offset_rad: float = math.radians(1.5)
    ahrs_ticks: int = 3
    # Consecutive exceptions inside a tick before holding is given up for an e-stop.
    max_tick_errors: int = 5

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name.startswith("workspace_"):
                _vec3(f"health.{f.name}", v)
            elif isinstance(v, int):
                if v < 1:
                    raise ParameterError(f"health.{f.name} must be >= 1, got {v}")
            else:
                _positive(f"health.{f.name}", v)
        if any(lo >= hi for lo, hi in zip(self.workspace_min_W, self.workspace_max_W, strict=True)):
            raise ParameterError("health.workspace_min_W must be below health.workspace_max_W on every axis")


@dataclass(frozen=True)
class EstimationParams:
    """The momentum observer of the unexplained wrench (samavatar.control.estimation)."""

    # Torque rows: a first-order lag of 1/8 s. Slower than the rotors' 50 ms lag and the SDK's
    # ~25 ms path by a factor of 3-5 (the loop that subtracts the estimate keeps its phase
    # margin), and fast against room turbulence (~1 s correlation: 1/(1 + 8) of its variance is
    # left). The gyro's 0.003 rad/s noise on I_O' ~ 2.2 kg m^2 makes ~0.05 N m of noise here.
    torque_bandwidth_rad_s: float = 8.0
    # Force rows: the momentum m v comes from motion-capture differences (~1 cm/s of noise
    # at 120 Hz on 24 kg): 2 rad/s keeps the force estimate's noise near 0.5 N.
    force_bandwidth_rad_s: float = 2.0
    # The SDK's path to the A3: ~20 ms of serial link and scheduling, plus half a 50 Hz period.
    command_delay_s: float = 0.025
    fluctuation_window_s: float = 1.0  # the estimate's reported spread is taken over this long
    com_time_constant_s: float = 5.0  # the torque that stays this long is read as a CoM error
    # Larger than these the estimate is not believed (no flag of validity): 40 N m is the arm's
    # rated 30 N pushed at the hand's ~0.5 m from O' with the rig's ring holding the rod 0.6 m
    # above it (33 N m; at 20 N m a 15 N push on the rig's wall flickered the flag and the push
    # experiment's whole-body tilt doubled), or a CoM 17 cm off on 24 kg; 100 N the whole
    # compensation gone.
    max_torque_nm: float = 40.0
    max_force_n: float = 100.0
    # Hand forces from the arms' elastic joints: the controller's copy of the bands' design
    # stiffness (tau_j = K (F q_m - q_a)); the simulator's ArmCompliance is the plant's.
    arm_joint_stiffness_nm_rad: tuple[float, ...] = (300.0, 150.0, 150.0, 150.0, 20.0)
    # 0.1 s time constant: the encoders are noiseless to a count, the joints' own ~0.3-of-
    # critical band damping (ringing at a few Hz after a touch) is what it filters
    hand_force_bandwidth_rad_s: float = 10.0
    # the palm's position Jacobian this close to singular (m): a force along the straight arm
    # moves no joint, so no estimate is given (home: 0.068)
    hand_min_sigma_m: float = 0.02
    # where the force is taken to act, along the palm frame's z5 [m]: the middle of the fingers,
    # where a grasped object sits (HandModel.grasp_point_z_m)
    hand_contact_z_m: float = 0.05
    # Contact localisation (Manuelli and Tedrake, IROS 2016: the contact point whose Jacobian
    # explains the joint torques best): five joints against a three-component force leave two
    # residuals, which tell a push on the fingertips from one on the grasp point. Candidates:
    # the grasp point and the three fingertips (the controller's copy of the SoftHand's CAD:
    # finger bases at x5 = +-4.5 cm, the two finger groups 2.2 cm either side in y5, two 4.5 cm
    # phalanges with 1.1 cm pads, each joint curled 1.4 rad at closure 1: the synergy's 8.4 rad
    # over six joints). Below ``hand_localise_min_n`` the residuals are the model's own error
    # and the grasp point stands. An open hand pressed flat on a plate reads 10.5 % high on the
    # grasp point (its contact centroid measured 5 cm off it, at the fingertips).
    hand_localise_contact: bool = True
    hand_finger_base_x_m: float = 0.045
    hand_finger_spread_m: float = 0.022
    hand_phalanx_m: float = 0.045
    hand_pad_radius_m: float = 0.011
    hand_curl_rad: float = 1.4
    hand_localise_min_n: float = 2.0
    # how often the hand forces are read [Hz]: 30 x their 10 rad/s bandwidth, the SDK's own
    # command rate, above the page's 30 Hz telemetry; every control tick (100 Hz) costs 12 % of
    # a validation flight's CPU for no change a person or the observer could see
    hand_force_rate_hz: float = 50.0

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name == "hand_localise_contact":
                continue
            if f.name == "arm_joint_stiffness_nm_rad":
                _tuple_len(f"estimation.{f.name}", self.arm_joint_stiffness_nm_rad, 5, positive=True)
            else:
                _positive(f"estimation.{f.name}", getattr(self, f.name))


@dataclass(frozen=True)
class ControlParams:
    base: BaseControlParams = field(default_factory=BaseControlParams)
    clik: ClikParams = field(default_factory=ClikParams)
    planner: PlannerParams = field(default_factory=PlannerParams)
    supervisor: SupervisorParams = field(default_factory=SupervisorParams)
    health: HealthParams = field(default_factory=HealthParams)
    estimation: EstimationParams = field(default_factory=EstimationParams)


DEFAULT_CONTROL = ControlParams()
