"""The robot as built: the paper's and the authors' code's figures of the arms, hands, head,
airframe, test rig rod and compensation, composed into :class:`RobotParams` and its named poses."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal

from samavatar.params.base import (
    ChainParams,
    DHLink,
    G,
    GearMotor,
    Inertial,
    Mat3,
    Mount,
    ParameterError,
    Vec3,
    _axis_x,
    _finite,
    _non_negative,
    _positive,
    _vec3,
    box_inertia,
    cylinder_inertia,
)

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
