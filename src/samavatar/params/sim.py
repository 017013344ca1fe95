"""The simulated robot's and world's figures that the paper does not give: the arms' and head's
compliance, the hand model, the DJI stand-in, the rig's geometry, the sensors and the physics
step, composed into :class:`SimParams`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

from samavatar.params.base import (
    ParameterError,
    Vec3,
    _non_negative,
    _positive,
    _vec3,
)
from samavatar.params.robot import (
    RigParams,
)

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
    # Each joint's share of the synergy motor's reflected inertia [kg m^2], the figure every
    # task was tuned with. MuJoCo (4.2 on) integrates a tendon's damping explicitly where the
    # tendon spans several kinematic branches, as the synergy does: the motor loop's damping is
    # then stable only while n kv dt / armature stays under 2 (n = 6 joints). At the props' 1 ms
    # step that is 1.2; at the rig's 2 ms it would be 2.4, a chatter at the step's Nyquist
    # frequency that shook the arms and made every flight chaotic. finger_armature raises the
    # armature where a step needs it to keep the 1 ms margin (the rig's 2 ms: 0.0002). A fixed
    # 0.0005 instead cost the reconnection task 7 of 30 seeds in the ideal world (29 -> 22;
    # 0.0002 everywhere: 24), a heavier finger taking the plug another way.
    joint_armature: float = 0.0001
    synergy_step_margin: float = 1.2  # n kv dt / armature at most this (the margin at 1 ms)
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

    def finger_armature(self, physics_dt_s: float) -> float:
        """Each finger joint's armature at a physics step: :attr:`joint_armature`, or more where
        the explicit synergy damping needs it (see ``synergy_step_margin``)."""
        n_joints = 6  # the synergy runs through the three finger groups' two joints each
        return max(self.joint_armature, n_joints * self.synergy_kv * physics_dt_s / self.synergy_step_margin)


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
