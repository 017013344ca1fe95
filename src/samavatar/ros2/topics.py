"""The real robot's ROS 2 interface, as its drivers offer it: the topics and services, their types
and QoS (:data:`TOPICS`, the README's table), the joint and motor names, the link's timeouts, and
the conversions of DJI's Joy setpoint (FLU, as its ROS wrapper takes it). Both sides of the bridge
(:mod:`samavatar.ros2.bridge`, :mod:`samavatar.ros2.onboard`) speak through this module only."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from samavatar.interfaces import AutopilotCommand
from samavatar.record.scene import joint_names
from samavatar.ros2 import rmw_zenoh as rz

# DJI Onboard-SDK flag bits (dji_control.hpp): the modes the paper flies
VERTICAL_THRUST, HORIZONTAL_ANGLE, HORIZONTAL_ANGULAR_RATE = 0x20, 0x00, 0xC0
YAW_RATE, HORIZONTAL_BODY, STABLE_ENABLE = 0x08, 0x02, 0x01
FLAG_ANGLE = VERTICAL_THRUST | HORIZONTAL_ANGLE | YAW_RATE | HORIZONTAL_BODY | STABLE_ENABLE  # 0x2B = 43
FLAG_RATE = VERTICAL_THRUST | HORIZONTAL_ANGULAR_RATE | YAW_RATE | HORIZONTAL_BODY | STABLE_ENABLE  # 0xEB = 235

SETPOINT = "/dji_sdk/flight_control_setpoint_generic"
OBTAIN_AUTHORITY = "/dji_sdk/obtain_ctrl_authority"
RELEASE_AUTHORITY = "/dji_sdk/release_ctrl_authority"
AUTHORITY = "/dji_sdk/control_authority"
ARM_TRAJECTORY = ("/left_arm_controller/joint_trajectory", "/right_arm_controller/joint_trajectory")
HEAD_TRAJECTORY = "/head_controller/joint_trajectory"
HAND_TRAJECTORY = ("/left_hand_controller/joint_trajectory", "/right_hand_controller/joint_trajectory")
CLOCK = "/clock"
MOCAP_POSE, MOCAP_TWIST = "/mocap/pose", "/mocap/twist"
IMU = "/dji_sdk/imu"
JOINT_STATES = "/joint_states"
ACTUATOR_STATES = "/actuators/joint_states"
TETHER_LOAD = "/tether/load"

JOINT_NAMES = joint_names()  # the URDF's, in q_lb order
ARM_MOTORS = tuple(tuple(f"{side}_arm_motor_{i}" for i in range(1, 7)) for side in ("left", "right"))
NECK_JOINTS = JOINT_NAMES[10:12]  # the VSA cubes drive the neck joints directly
HAND_JOINTS = ("left_hand_synergy_joint", "right_hand_synergy_joint")
ACTUATOR_NAMES = (*ARM_MOTORS[0], *ARM_MOTORS[1], "neck_motor_1", "neck_motor_2", *HAND_JOINTS)

FIRST_ANSWER_WAIT_S = 2.0  # the simulator waits this long (wall) for the first setpoint after the grant
START_GRACE_S = 30.0  # the robot's first step after it gives the controls may come this late (wall): its
# log opens and its render process starts first
SETPOINT_TIMEOUT_S = 0.25  # the autopilot's own failsafe after this long without a fresh setpoint
COMMAND_WAIT_S = 0.007  # the simulator waits at most this long (wall) for the answer to the state it sent
# (of a 10 ms period: its own step and publishing take ~1.5 ms on this 2-core machine)
CLOCK_TIMEOUT_S = 0.25  # no /clock for this long (wall): the robot or the link is gone, the stack holds (a
# loaded 2-core machine stalls the simulator's loop for tens of ms now and then; the autopilot's own
# failsafe takes over after the same time without a setpoint)
FAILSAFE_TEXT = "level, zero yaw rate, the last collective thrust (DJI: brake and hover when the SDK goes quiet)"


@dataclass(frozen=True)
class Topic:
    name: str
    type: str
    direction: str  # robot -> onboard, onboard -> robot, robot -> tools
    qos: str
    frame: str
    what: str


SENSOR = "reliable, volatile, keep last 10"
TOPICS: tuple[Topic, ...] = (
    Topic(CLOCK, "rosgraph_msgs/msg/Clock", "robot -> onboard", SENSOR, "", "the robot's time (after its sensors)"),
    Topic(
        MOCAP_POSE,
        "geometry_msgs/msg/PoseStamped",
        "robot -> onboard",
        SENSOR,
        "world",
        "motion capture, stamped when captured",
    ),
    Topic(MOCAP_TWIST, "geometry_msgs/msg/TwistStamped", "robot -> onboard", SENSOR, "world", "its velocity [m/s]"),
    Topic(
        IMU,
        "sensor_msgs/msg/Imu",
        "robot -> onboard",
        SENSOR,
        "base_link",
        "gyro [rad/s] (FLU), the autopilot's attitude",
    ),
    Topic(
        JOINT_STATES, "sensor_msgs/msg/JointState", "robot -> onboard", SENSOR, "", "the 12 joint encoders [rad, rad/s]"
    ),
    Topic(
        ACTUATOR_STATES,
        "sensor_msgs/msg/JointState",
        "robot -> onboard",
        SENSOR,
        "",
        "14 motor positions [rad], 2 hand closures [0-1]",
    ),
    Topic(
        TETHER_LOAD,
        "geometry_msgs/msg/WrenchStamped",
        "robot -> onboard",
        SENSOR,
        "tether_attach",
        "the load cell [N], force z",
    ),
    Topic(
        SETPOINT,
        "sensor_msgs/msg/Joy",
        "onboard -> robot",
        SENSOR,
        "base_link (FLU)",
        "axes [roll rad, pitch rad, thrust %, yaw rate rad/s, flag]",
    ),
    Topic(
        ARM_TRAJECTORY[0],
        "trajectory_msgs/msg/JointTrajectory",
        "onboard -> robot",
        SENSOR,
        "",
        "left arm motor references [rad]",
    ),
    Topic(
        ARM_TRAJECTORY[1],
        "trajectory_msgs/msg/JointTrajectory",
        "onboard -> robot",
        SENSOR,
        "",
        "right arm motor references [rad]",
    ),
    Topic(
        HEAD_TRAJECTORY,
        "trajectory_msgs/msg/JointTrajectory",
        "onboard -> robot",
        SENSOR,
        "",
        "neck joint references [rad]",
    ),
    Topic(
        HAND_TRAJECTORY[0],
        "trajectory_msgs/msg/JointTrajectory",
        "onboard -> robot",
        SENSOR,
        "",
        "left hand closure [0-1]",
    ),
    Topic(
        HAND_TRAJECTORY[1],
        "trajectory_msgs/msg/JointTrajectory",
        "onboard -> robot",
        SENSOR,
        "",
        "right hand closure [0-1]",
    ),
    Topic(OBTAIN_AUTHORITY, "std_srvs/srv/Trigger", "onboard -> robot", "service", "", "take the flight controls"),
    Topic(
        RELEASE_AUTHORITY,
        "std_srvs/srv/Trigger",
        "onboard -> robot",
        "service",
        "",
        "give them back (the autopilot's failsafe)",
    ),
    Topic("/tf", "tf2_msgs/msg/TFMessage", "robot -> tools", SENSOR, "world", "world -> base_link and every joint"),
    Topic(
        "/tf_static", "tf2_msgs/msg/TFMessage", "robot -> tools", "transient local, keep last 1", "", "the fixed frames"
    ),
    Topic(
        "/robot_description", "std_msgs/msg/String", "robot -> tools", "transient local, keep last 1", "", "the URDF"
    ),
    Topic(
        "/zed/zed_node/left/color/rect/image/compressed",
        "sensor_msgs/msg/CompressedImage",
        "robot -> tools",
        "best effort, keep last 5",
        "left_camera_optical_frame",
        "the left eye, JPEG (and right)",
    ),
    Topic(
        "/zed/zed_node/left/color/rect/camera_info",
        "sensor_msgs/msg/CameraInfo",
        "robot -> tools",
        SENSOR,
        "left_camera_optical_frame",
        "its pinhole model (and right)",
    ),
    Topic("/rosout", "rcl_interfaces/msg/Log", "robot -> tools", SENSOR, "", "mode changes, failsafes"),
)


def joy_axes(ap: AutopilotCommand) -> list[float]:
    """The DJI generic setpoint's axes for an autopilot command (FLU; the rotors stop at 0 %)."""
    flag = FLAG_RATE if ap.horizontal_mode == "rate" else FLAG_ANGLE
    thrust = 0.0 if ap.motors_off else 100.0 * ap.thrust_fraction
    return [float(ap.roll), float(ap.pitch), float(thrust), float(ap.yaw_rate), float(flag)]


def autopilot_from_joy(axes: Any) -> AutopilotCommand:
    """The autopilot command a generic setpoint asks for; ValueError names what is wrong."""
    a = np.asarray(axes, dtype=float)
    if a.shape != (5,):
        raise ValueError(f"axes: 5 values [roll, pitch, thrust %, yaw rate, flag], got {a.size}")
    if not np.all(np.isfinite(a)):
        raise ValueError("axes: not finite")
    flag = int(a[4])
    if a[4] != flag or flag not in (FLAG_ANGLE, FLAG_RATE):
        raise ValueError(f"flag: {FLAG_ANGLE} (angle) or {FLAG_RATE} (angular rate), got {a[4]:g}")
    if not 0.0 <= a[2] <= 100.0:
        raise ValueError(f"thrust: 0-100 %, got {a[2]:g}")
    return AutopilotCommand(
        thrust_fraction=float(a[2]) / 100.0,
        roll=float(a[0]),
        pitch=float(a[1]),
        yaw_rate=float(a[3]),
        horizontal_mode="rate" if flag == FLAG_RATE else "angle",
        motors_off=bool(a[2] <= 0.0),
    )


def trajectory_positions(msg: Any, names: tuple[str, ...]) -> np.ndarray:
    """The first point's positions of a JointTrajectory, in ``names``' order; ValueError if not."""
    got = list(msg.joint_names)
    if sorted(got) != sorted(names):
        raise ValueError(f"joint_names: {', '.join(names)}, got {', '.join(got) or 'none'}")
    if not msg.points:
        raise ValueError("points: none")
    pos = np.asarray(msg.points[0].positions, dtype=float)
    if pos.shape != (len(got),) or not np.all(np.isfinite(pos)):
        raise ValueError(f"positions: {len(got)} finite values, got {pos.size}")
    return np.array([pos[got.index(n)] for n in names])


def trigger_request(node: rz.Node) -> Any:
    return node.msg("std_srvs/srv/Trigger_Request", structure_needs_at_least_one_member=0)


def _ns(stamp: Any) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)
