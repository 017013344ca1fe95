"""The onboard software's gains and limits (samavatar.control), composed into
:class:`ControlParams`; its model of the robot is its own copy of the figures above."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

from samavatar.params.base import (
    ParameterError,
    _positive,
    _vec3,
)
from samavatar.params.sim import (
    _tuple_len,
)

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
