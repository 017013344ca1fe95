"""The robot over ROS 2: the simulator offered as the real robot's topics (``samavatar ros2 sim``)
and the onboard stack flying any robot that offers them (``samavatar ros2 onboard``).

The interfaces are the real robot's drivers' (see :data:`TOPICS`, the README's table): DJI's
Onboard-SDK-ROS for the flight setpoint and its control authority, motion capture as a pose and
a twist (vrpn_client_ros' pair), the qb devices' ``*_controller/joint_trajectory``, the ZED
wrapper's eyes. Units and frames are ROS's (REP 103): the world ENU, the body FLU, angles in
rad, and the DJI setpoint in the FLU convention its ROS wrapper takes (the wrapper turns it to
FRD itself). Conversions happen here and nowhere else.

Safety on both sides. The simulated autopilot flies the onboard setpoint only while the onboard
side holds control authority and its setpoints are fresh; otherwise it falls back to its own
failsafe (:data:`FAILSAFE_TEXT`). The onboard side ticks on the robot's ``/clock`` (a node on
simulated time); when the clock stops for :data:`CLOCK_TIMEOUT_S` (the robot or the link is
gone) the supervisor holds (``link lost``), nothing is sent, and it waits for the robot; when
the robot takes the controls back (``/dji_sdk/control_authority`` false) it holds and sends no
setpoint any more.
Every message is checked before use (names, lengths, the setpoint's flag); a bad one is counted
by topic and reason and never reaches the robot.
"""

from __future__ import annotations

import contextlib
import math
import sys
import threading
import time
from collections import Counter
from dataclasses import dataclass
from typing import Any

import numpy as np

from samavatar.control.base import ControllerModel
from samavatar.geometry import euler_from_rotation, quat_from_euler, rotation_from_quat
from samavatar.interfaces import AutopilotCommand, Command, RobotState
from samavatar.record.scene import joint_names
from samavatar.robot import Robot, design_model
from samavatar.ros2 import rmw_zenoh as rz
from samavatar.ros2.live import Ros2LiveSink
from samavatar.sim.mjcf import SceneName
from samavatar.sim.simulator import Simulator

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


class SimBridge(Ros2LiveSink):
    """The simulator as the real robot on ROS 2 (node ``samavatar_sim``): its sensors, the
    frames, eyes and events of :class:`~samavatar.ros2.live.Ros2LiveSink`, and the commands.

    :meth:`controller` is the loop's controller (:func:`samavatar.record.log.run`): it publishes
    the sensors and ``/clock``, waits up to :data:`COMMAND_WAIT_S` for the setpoint that answers
    them, and returns the command the robot then flies."""

    SENSORS_FROM_ROWS = False
    CLOCK_IN_WRITE = False

    def __init__(
        self,
        sim: Simulator,
        *,
        router: str = rz.ROUTER_ENDPOINT,
        domain_id: int = 0,
        setpoint_timeout_s: float = SETPOINT_TIMEOUT_S,
        command_wait_s: float = COMMAND_WAIT_S,
        quiet: bool = False,
        distro: str = "jazzy",
    ) -> None:
        super().__init__(sim.robot, router=router, domain_id=domain_id, node="samavatar_sim", distro=distro)
        self.sim = sim
        self.setpoint_timeout_s = setpoint_timeout_s
        self.command_wait_s = command_wait_s
        self.quiet = quiet
        self.rejected: Counter[str] = Counter()
        self.latency_ms: list[float] = []  # setpoint published (its source time) -> flown
        self.failsafe_s = 0.0
        self.failsafes = 0
        self.authority = False
        self.authority_changes = threading.Event()
        self._lock = threading.Lock()
        self._answer = threading.Event()
        self._joy: tuple[AutopilotCommand, int, float, int] | None = None  # command, its stamp [ns], wall, source ns
        self._joy_flown_source = -1
        self._last_thrust = 0.0
        self._in_failsafe = True
        self._pending = Command()
        self._stamp_ns = -1
        self.setpoints = 0  # good setpoints received
        self._authority_said_t = -math.inf
        self._authority_said = False
        n = self.node
        n.subscription(SETPOINT, "sensor_msgs/msg/Joy", self._on_joy)
        for side in (0, 1):
            n.subscription(ARM_TRAJECTORY[side], "trajectory_msgs/msg/JointTrajectory", self._arm_cb(side))
            n.subscription(HAND_TRAJECTORY[side], "trajectory_msgs/msg/JointTrajectory", self._hand_cb(side))
        n.subscription(HEAD_TRAJECTORY, "trajectory_msgs/msg/JointTrajectory", self._on_head)
        n.service(OBTAIN_AUTHORITY, "std_srvs/srv/Trigger", lambda req: self._authority(True))
        n.service(RELEASE_AUTHORITY, "std_srvs/srv/Trigger", lambda req: self._authority(False))

    # ------------------------------------------------------------------ commands in

    def _reject(self, topic: str, why: str) -> None:
        with self._lock:
            key = f"{topic}: {why}"
            self.rejected[key] += 1
            first = self.rejected[key] == 1
        if first and not self.quiet:
            sys.stderr.write(f"ros2 sim: refused a message on {key}\n")

    def _on_joy(self, msg: Any, source_ns: int) -> None:
        try:
            ap = autopilot_from_joy(msg.axes)
        except ValueError as exc:
            self._reject(SETPOINT, str(exc))
            return
        stamp = _ns(msg.header.stamp)
        with self._lock:
            self.setpoints += 1
            self._joy = (ap, stamp, time.monotonic(), source_ns)
            if stamp == self._stamp_ns:
                self._answer.set()

    def _arm_cb(self, side: int) -> Any:
        def cb(msg: Any, _: int) -> None:
            try:
                q = trajectory_positions(msg, ARM_MOTORS[side])
            except ValueError as exc:
                self._reject(ARM_TRAJECTORY[side], str(exc))
                return
            with self._lock:
                if side == 0:
                    self._pending.left_arm_motors_rad = q
                else:
                    self._pending.right_arm_motors_rad = q

        return cb

    def _hand_cb(self, side: int) -> Any:
        def cb(msg: Any, _: int) -> None:
            try:
                (c,) = trajectory_positions(msg, (HAND_JOINTS[side],))
            except ValueError as exc:
                self._reject(HAND_TRAJECTORY[side], str(exc))
                return
            if not 0.0 <= c <= 1.0:
                self._reject(HAND_TRAJECTORY[side], f"closure: 0-1, got {c:g}")
                return
            with self._lock:
                hands = self._pending.hand_closure
                if hands is None:
                    hands = self.sim.hand_target.copy()
                hands[side] = c
                self._pending.hand_closure = hands

        return cb

    def _on_head(self, msg: Any, _: int) -> None:
        try:
            q = trajectory_positions(msg, NECK_JOINTS)
        except ValueError as exc:
            self._reject(HEAD_TRAJECTORY, str(exc))
            return
        with self._lock:
            self._pending.head_rad = q

    def _authority(self, take: bool) -> Any:
        with self._lock:
            changed = self.authority != take
            self.authority = take
        if changed:
            self.authority_changes.set()
            what = "obtained by the onboard side" if take else "released: the autopilot's failsafe"
            self._say(f"control authority {what}")
        msg = "control authority " + ("obtained" if take else "released")
        return self.node.msg("std_srvs/srv/Trigger_Response", success=True, message=msg)

    def take_back(self, why: str = "the RC's flight-mode switch") -> None:
        """The pilot takes the flight controls back (on the real robot: the RC's mode switch;
        the RC always has priority): the autopilot's failsafe flies, the onboard side is told."""
        with self._lock:
            had = self.authority
            self.authority = False
        if had:
            self._authority_said_t = -math.inf  # say so at once
            self._say(f"control authority taken back ({why})", "warning")

    def _say(self, text: str, level: str = "info") -> None:
        if not self.quiet:
            sys.stderr.write(f"ros2 sim: t={self.sim.time:.2f} s: {text}\n")
        with contextlib.suppress(Exception):  # a closed link must not stop the robot
            self.event(self.sim.time, text, level)

    # ------------------------------------------------------------------ sensors out

    def publish_state(self, st: RobotState) -> None:
        """The robot's sensors at ``st.t_s``, then ``/clock`` (the onboard side ticks on it)."""
        m, t = self._m, st.t_s
        V3, Q = m("geometry_msgs/msg/Vector3"), self._quat
        if st.mocap_valid:  # a tracking system that lost the body sends nothing
            stamp = t - max(st.mocap_age_s, 0.0)
            p = st.p_W
            pose = m("geometry_msgs/msg/PoseStamped")(
                header=self._header(stamp, "world"),
                pose=m("geometry_msgs/msg/Pose")(
                    position=m("geometry_msgs/msg/Point")(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                    orientation=Q(tuple(float(x) for x in st.quat_WB)),
                ),
            )
            self._put(MOCAP_POSE, "geometry_msgs/msg/PoseStamped", pose, t)
            v = st.v_W
            twist = m("geometry_msgs/msg/TwistStamped")(
                header=self._header(stamp, "world"),
                twist=m("geometry_msgs/msg/Twist")(
                    linear=V3(x=float(v[0]), y=float(v[1]), z=float(v[2])), angular=V3(x=0.0, y=0.0, z=0.0)
                ),
            )
            self._put(MOCAP_TWIST, "geometry_msgs/msg/TwistStamped", twist, t)
        e = st.ahrs_euler_rad if st.ahrs_euler_rad is not None else st.euler_rad
        w = st.w_B
        unknown = np.zeros(9)
        unknown[0] = -1.0  # REP 145: -1 in the first element: not measured
        imu = m("sensor_msgs/msg/Imu")(
            header=self._header(t, "base_link"),
            orientation=Q(quat_from_euler(float(e[0]), float(e[1]), float(e[2]))),
            orientation_covariance=np.zeros(9),
            angular_velocity=V3(x=float(w[0]), y=float(w[1]), z=float(w[2])),
            angular_velocity_covariance=np.zeros(9),
            linear_acceleration=V3(x=0.0, y=0.0, z=0.0),
            linear_acceleration_covariance=unknown,
        )
        self._put(IMU, "sensor_msgs/msg/Imu", imu, t)
        JS = m("sensor_msgs/msg/JointState")
        js = JS(
            header=self._header(t, ""),
            name=list(JOINT_NAMES),
            position=np.asarray(st.q_lb, dtype=float),
            velocity=np.asarray(st.dq_lb, dtype=float),
            effort=np.zeros(0),
        )
        self._put(JOINT_STATES, "sensor_msgs/msg/JointState", js, t)
        act = JS(
            header=self._header(t, ""),
            name=list(ACTUATOR_NAMES),
            position=np.concatenate([st.q_motors_rad, st.hand_closure]).astype(float),
            velocity=np.zeros(0),
            effort=np.zeros(0),
        )
        self._put(ACTUATOR_STATES, "sensor_msgs/msg/JointState", act, t)
        load = m("geometry_msgs/msg/WrenchStamped")(
            header=self._header(t, "tether_attach"),
            wrench=m("geometry_msgs/msg/Wrench")(
                force=V3(x=0.0, y=0.0, z=float(st.tether_tension_n)), torque=V3(x=0.0, y=0.0, z=0.0)
            ),
        )
        self._put(TETHER_LOAD, "geometry_msgs/msg/WrenchStamped", load, t)
        if t - self._authority_said_t >= 0.1 or self.authority != self._authority_said:
            self._authority_said_t, self._authority_said = t, self.authority
            self._put(AUTHORITY, "std_msgs/msg/Bool", m("std_msgs/msg/Bool")(data=self.authority), t)
        self._put(CLOCK, "rosgraph_msgs/msg/Clock", m("rosgraph_msgs/msg/Clock")(clock=self.node.stamp(t)), t)

    # ------------------------------------------------------------------ the loop

    def wait_for_authority(self, state: RobotState, timeout_s: float | None = None) -> bool:
        """Publish ``state`` (the robot at rest, its clock stopped) every 0.1 s until the onboard
        side takes the controls; False after ``timeout_s``."""
        t_end = math.inf if timeout_s is None else time.monotonic() + timeout_s
        while not self.authority:
            if time.monotonic() > t_end:
                return False
            self.publish_state(state)
            self.authority_changes.wait(0.1)
            self.authority_changes.clear()
        return True

    def controller(self, state: RobotState) -> Command:
        """Publish the sensors, wait briefly for their answer, return what the robot flies now."""
        stamp = round(state.t_s * 1e9)
        with self._lock:
            self._stamp_ns = stamp
            answered = self._joy is not None and self._joy[1] == stamp
            if not answered:
                self._answer.clear()
        self.publish_state(state)
        if not answered and self.authority:
            # the first answer after the grant comes once the onboard side has started its stack:
            # the robot waits for it at rest, as it waited for the grant
            self._answer.wait(self.command_wait_s if self._joy_flown_source >= 0 else FIRST_ANSWER_WAIT_S)
        now = time.monotonic()
        with self._lock:
            cmd, self._pending = self._pending, Command()
            joy, authority = self._joy, self.authority
        # fresh: the answer to this very state, or a setpoint at most setpoint_timeout_s old
        fresh = joy is not None and authority and (joy[1] == stamp or now - joy[2] <= self.setpoint_timeout_s)
        if fresh:
            assert joy is not None
            cmd.autopilot = joy[0]
            self._last_thrust = joy[0].thrust_fraction if not joy[0].motors_off else 0.0
            if joy[3] != self._joy_flown_source:
                self._joy_flown_source = joy[3]
                self.latency_ms.append((time.time_ns() - joy[3]) / 1e6)
            if self._in_failsafe:
                self._in_failsafe = False
                self._say("flying the onboard setpoint")
        else:
            cmd.autopilot = AutopilotCommand(thrust_fraction=self._last_thrust)
            self.failsafe_s += self.sim.control_dt
            if not self._in_failsafe:
                self._in_failsafe = True
                self.failsafes += 1
                why = "no control authority" if not authority else f"no setpoint for {self.setpoint_timeout_s:g} s"
                self._say(f"autopilot failsafe ({why}): {FAILSAFE_TEXT}", "warning")
        return cmd

    def summary(self) -> dict[str, Any]:
        lat = np.asarray(self.latency_ms)
        return {
            "latency_ms": {
                "n": int(lat.size),
                "p50": round(float(np.percentile(lat, 50)), 3) if lat.size else None,
                "p99": round(float(np.percentile(lat, 99)), 3) if lat.size else None,
            },
            "failsafes": self.failsafes,
            "failsafe_s": round(self.failsafe_s, 3),
            "rejected": dict(self.rejected),
        }


class Ros2Robot(Robot):
    """A robot seen through its ROS 2 topics (:data:`TOPICS`), as node ``samavatar_onboard``:
    :meth:`state` from the newest samples, :meth:`send` as the drivers' commands, and the
    robot's ``/clock`` for a clock (:attr:`connected` False while it has stopped)."""

    name = "the ROS 2 robot"

    def __init__(
        self,
        scene: SceneName = "rig",
        *,
        router: str = rz.ROUTER_ENDPOINT,
        domain_id: int = 0,
        control_dt: float = 0.01,
        clock_timeout_s: float = CLOCK_TIMEOUT_S,
        distro: str = "jazzy",
    ) -> None:
        self.scene = scene
        self.control_dt = control_dt
        self.clock_timeout_s = clock_timeout_s
        self.node = rz.Node("samavatar_onboard", connect=router, domain_id=domain_id, distro=distro)
        self.rejected: Counter[str] = Counter()
        self.connected = True  # False: no /clock for clock_timeout_s (the robot or the link is gone)
        self.link_losses = 0
        self._cv = threading.Condition()
        self._clock: float | None = None
        self._clock_wall = time.monotonic()  # when the last /clock came
        self._t = 0.0  # the time of the last tick
        self._t_granted = -math.inf  # the robot's time when it gave us the controls
        self._s: dict[str, Any] = {}
        n = self.node
        n.subscription(CLOCK, "rosgraph_msgs/msg/Clock", self._on_clock)
        n.subscription(MOCAP_POSE, "geometry_msgs/msg/PoseStamped", self._on("pose", "world"))
        n.subscription(MOCAP_TWIST, "geometry_msgs/msg/TwistStamped", self._on("twist", "world"))
        n.subscription(IMU, "sensor_msgs/msg/Imu", self._on("imu", "base_link"))
        n.subscription(JOINT_STATES, "sensor_msgs/msg/JointState", self._on_joints(JOINT_NAMES, "joints"))
        n.subscription(ACTUATOR_STATES, "sensor_msgs/msg/JointState", self._on_joints(ACTUATOR_NAMES, "actuators"))
        n.subscription(TETHER_LOAD, "geometry_msgs/msg/WrenchStamped", self._on("load", "tether_attach"))
        n.subscription(AUTHORITY, "std_msgs/msg/Bool", self._on_authority)
        self._joy = n.publisher(SETPOINT, "sensor_msgs/msg/Joy")
        self._arms = [n.publisher(t, "trajectory_msgs/msg/JointTrajectory") for t in ARM_TRAJECTORY]
        self._head = n.publisher(HEAD_TRAJECTORY, "trajectory_msgs/msg/JointTrajectory")
        self._hands = [n.publisher(t, "trajectory_msgs/msg/JointTrajectory") for t in HAND_TRAJECTORY]
        self._obtain = n.client(OBTAIN_AUTHORITY, "std_srvs/srv/Trigger")
        self._release = n.client(RELEASE_AUTHORITY, "std_srvs/srv/Trigger")
        self.authority = False
        self._head_sent = np.full(2, np.nan)  # nothing sent yet (NaN equals nothing)
        self._hands_sent = np.full(2, np.nan)
        self._refs_sent_t = -math.inf
        self._granted = math.inf
        self.authority_lost = False  # the robot took the controls back: no setpoint goes out any more

    # ------------------------------------------------------------------ samples in

    def _on_clock(self, msg: Any, _: int) -> None:
        t = _ns(msg.clock) / 1e9
        with self._cv:
            if self._clock is None or t >= self._clock:  # a clock that goes back is not this robot's
                self._clock = t
                self._clock_wall = time.monotonic()
            self._cv.notify_all()

    def _on_authority(self, msg: Any, _: int) -> None:
        if self.authority and not msg.data and time.monotonic() > self._granted + 0.5:
            self.authority = False
            self.authority_lost = True

    def _on(self, key: str, frame: str) -> Any:
        """A sample in ``frame`` (the table's): kept as the newest; in another frame, refused and
        counted (its numbers would mean something else). Values are the health monitor's to judge."""

        def cb(msg: Any, _: int) -> None:
            with self._cv:
                if msg.header.frame_id != frame:
                    self.rejected[f"{key}: frame {msg.header.frame_id!r}, not {frame!r}"] += 1
                    return
                self._s[key] = msg

        return cb

    def _on_joints(self, names: tuple[str, ...], key: str) -> Any:
        def cb(msg: Any, _: int) -> None:
            with self._cv:
                if tuple(msg.name) != names or len(msg.position) != len(names):
                    self.rejected[f"{key}: names or lengths"] += 1
                    return
                if key == "joints" and len(msg.velocity) != len(names):
                    self.rejected[f"{key}: velocities"] += 1
                    return
                self._s[key] = msg

        return cb

    def ready(self) -> bool:
        """Every sensor has been heard from (and the clock)."""
        with self._cv:
            return self._clock is not None and all(
                k in self._s for k in ("pose", "twist", "imu", "joints", "actuators", "load")
            )

    def connect(self, timeout_s: float = 30.0) -> None:
        """Wait for the robot's sensors, then take control authority; TimeoutError if either fails."""
        t_end = time.monotonic() + timeout_s
        self.wait_for_robot(timeout_s)
        self.take_controls(max(t_end - time.monotonic(), 0.0))

    def wait_for_robot(self, timeout_s: float = 30.0) -> None:
        """Until every sensor and the clock have been heard from; TimeoutError if not."""
        t_end = time.monotonic() + timeout_s
        while not self.ready():
            if time.monotonic() > t_end:
                raise TimeoutError(f"no robot on ROS 2 within {timeout_s:g} s (no /clock and sensors)")
            time.sleep(0.02)

    def take_controls(self, timeout_s: float = 30.0) -> None:
        """Take control authority (the robot's clock starts then); TimeoutError, or RuntimeError if refused."""
        t_end = time.monotonic() + timeout_s
        while True:
            try:
                reply = self._obtain.call(trigger_request(self.node), timeout_s=2.0)
            except TimeoutError:
                if time.monotonic() > t_end:
                    raise
                continue
            if reply.success:
                self._granted = time.monotonic()  # a "no" sent before the grant may still be on its way
                self.authority = True
                break
            raise RuntimeError(f"control authority refused: {reply.message}")
        with self._cv:
            assert self._clock is not None
            self._t = self._t_granted = self._clock
            self._clock_wall = time.monotonic()

    # ------------------------------------------------------------------ the Robot

    def now(self) -> float:
        return self._t

    def wait(self) -> RobotState:
        """Until the robot's clock reaches the next period (a node on simulated time: a robot
        that runs slow is followed, never run ahead of). When no ``/clock`` has come for
        ``clock_timeout_s`` (the robot or the link is gone), it returns the last state and
        :attr:`connected` is False until the clock moves again."""
        target = self._t + self.control_dt - 1e-9
        with self._cv:
            while True:
                if self._clock is not None and self._clock >= target:
                    self._t = self._clock
                    self.connected = True
                    break
                silent = time.monotonic() - self._clock_wall
                # the robot's first step after the grant may take a while (its logs open): grace
                timeout = START_GRACE_S if self._t <= self._t_granted else self.clock_timeout_s
                if silent >= timeout:
                    if self.connected:
                        self.connected = False
                        self.link_losses += 1
                    break
                self._cv.wait(timeout - silent)
        return self.state()

    def state(self) -> RobotState:
        with self._cv:
            s = dict(self._s)
        t = self._t
        pose, twist, imu = s["pose"], s["twist"], s["imu"]
        joints, act, load = s["joints"], s["actuators"], s["load"]
        p, o = pose.pose.position, pose.pose.orientation
        quat = np.array([o.w, o.x, o.y, o.z], dtype=float)
        v = twist.twist.linear
        w = imu.angular_velocity
        io = imu.orientation
        a = np.asarray(act.position, dtype=float)
        return RobotState(
            t_s=t,
            p_W=np.array([p.x, p.y, p.z], dtype=float),
            v_W=np.array([v.x, v.y, v.z], dtype=float),
            quat_WB=quat,
            euler_rad=euler_from_rotation(rotation_from_quat(quat)),
            w_B=np.array([w.x, w.y, w.z], dtype=float),
            q_lb=np.asarray(joints.position, dtype=float).copy(),
            dq_lb=np.asarray(joints.velocity, dtype=float).copy(),
            q_motors_rad=a[:14].copy(),
            hand_closure=a[14:16].copy(),
            tether_tension_n=float(load.wrench.force.z),
            mocap_valid=True,
            mocap_age_s=t - _ns(pose.header.stamp) / 1e9,
            ahrs_euler_rad=euler_from_rotation(rotation_from_quat(np.array([io.w, io.x, io.y, io.z], dtype=float))),
        )

    def _trajectory(self, names: tuple[str, ...], positions: Any, stamp: Any) -> Any:
        m = self.node.msg
        point = m(
            "trajectory_msgs/msg/JointTrajectoryPoint",
            positions=np.asarray(positions, dtype=float),
            velocities=np.zeros(0),
            accelerations=np.zeros(0),
            effort=np.zeros(0),
            time_from_start=m("builtin_interfaces/msg/Duration", sec=0, nanosec=0),
        )
        header = m("std_msgs/msg/Header", stamp=stamp, frame_id="")
        return m("trajectory_msgs/msg/JointTrajectory", header=header, joint_names=list(names), points=[point])

    def send(self, cmd: Command) -> None:
        """The servos' references, then the setpoint (stamped with the state it answers: the
        robot takes it as the answer to that state)."""
        m = self.node.msg
        stamp = self.node.stamp(self._t)
        for side, q in enumerate((cmd.left_arm_motors_rad, cmd.right_arm_motors_rad)):
            if q is not None:
                self._arms[side].publish(self._trajectory(ARM_MOTORS[side], q, stamp))
        # the neck and the hands hold their last reference: sent when it changes (and once a second)
        fresh = self._t - self._refs_sent_t >= 1.0
        if cmd.head_rad is not None and (fresh or not np.array_equal(cmd.head_rad, self._head_sent)):
            self._head.publish(self._trajectory(NECK_JOINTS, cmd.head_rad, stamp))
            self._head_sent = np.array(cmd.head_rad, dtype=float)
        if cmd.hand_closure is not None and (fresh or not np.array_equal(cmd.hand_closure, self._hands_sent)):
            for side in (0, 1):
                self._hands[side].publish(self._trajectory((HAND_JOINTS[side],), [cmd.hand_closure[side]], stamp))
            self._hands_sent = np.array(cmd.hand_closure, dtype=float)
        if fresh:
            self._refs_sent_t = self._t
        if self.authority:
            joy = m(
                "sensor_msgs/msg/Joy",
                header=m("std_msgs/msg/Header", stamp=stamp, frame_id="base_link"),
                axes=np.asarray(joy_axes(cmd.autopilot), dtype=np.float32),
                buttons=np.zeros(0, dtype=np.int32),
            )
            self._joy.publish(joy)

    def controller_model(self) -> ControllerModel:
        return design_model(self.scene)

    def close(self) -> None:
        if self.authority:
            with contextlib.suppress(TimeoutError):  # the robot is gone: its failsafe has the controls
                self._release.call(trigger_request(self.node), timeout_s=1.0)
            self.authority = False
        self.node.close()


# ---------------------------------------------------------------------- the two programs


def run_sim(
    scene: SceneName = "rig",
    *,
    world: Any = None,
    seed: int = 0,
    duration_s: float = 600.0,
    router: str = rz.ROUTER_ENDPOINT,
    domain_id: int = 0,
    wait_s: float | None = None,
    images_hz: float = 5.0,
    log_path: Any = None,
    quiet: bool = False,
    distro: str = "jazzy",
) -> dict[str, Any]:
    """``samavatar ros2 sim``: the simulated robot on ROS 2, in real time, for ``duration_s``
    simulated seconds after the onboard side first takes control authority (``wait_s``: give up
    waiting after this long, None: wait for ever; 0: start at once, in the autopilot's failsafe).
    Returns the bridge's figures (latency, failsafes, refused messages) and the run's pace."""
    from samavatar.record.loop import run

    sim = Simulator(scene, seed=seed, spec=world)
    bridge = SimBridge(sim, router=router, domain_id=domain_id, quiet=quiet, distro=distro)
    try:
        if not quiet:
            sys.stderr.write(
                f"ros2 sim: node samavatar_sim on router {router}, domain {domain_id}; scene {scene}, "
                f"world {world.label if world is not None else 'none'}\n"
            )

        def start() -> None:  # once the log and the eyes' renderer are up: the first tick follows the grant
            if wait_s == 0.0:
                return
            if not quiet:
                sys.stderr.write(f"ros2 sim: waiting for the onboard side to call {OBTAIN_AUTHORITY}\n")
            if not bridge.wait_for_authority(sim.state(), wait_s):
                raise TimeoutError(f"nobody took control authority within {wait_s:g} s")

        _, wall = run(
            sim,
            bridge.controller,
            duration_s,
            log_path=log_path,
            label="ros2 sim",
            images_hz=images_hz if images_hz > 0.0 else 0.0,
            live=bridge,
            start=start,
            meta={"seed": seed, "controller": "ros2", "world": world.label if world is not None else "none"},
        )
    finally:
        bridge.close()
    out = bridge.summary()
    out.update(sim_s=duration_s, wall_s=round(wall, 3), real_time_factor=round(duration_s / wall, 4))
    if log_path is not None:
        out["log"] = str(log_path)
    return out


def run_onboard(
    scene: SceneName = "rig",
    *,
    controller: Any = "proposed",
    sequence: str = "validation-fast",
    duration_s: float | None = None,
    router: str = rz.ROUTER_ENDPOINT,
    domain_id: int = 0,
    connect_timeout_s: float = 30.0,
    link_timeout_s: float = 10.0,
    quiet: bool = False,
    distro: str = "jazzy",
) -> dict[str, Any]:
    """``samavatar ros2 onboard``: the onboard stack flying whatever robot offers the topics.

    ``sequence``: ``validation`` / ``validation-fast`` (the validation experiment's arm motions
    after its settle at home, as ``samavatar validate`` flies them) or ``hold`` (home, for
    ``duration_s``), on the robot's clock. Every mode change is printed as it happens. A robot
    that goes silent puts the stack in hold; after ``link_timeout_s`` without it the run ends."""
    from samavatar.control.planner import OperatorIntent
    from samavatar.control.stack import OnboardStack
    from samavatar.experiments.validation import Sequence, settle_s

    if sequence not in ("validation", "validation-fast", "hold"):
        raise ValueError(f"sequence must be validation, validation-fast or hold, got {sequence!r}")
    seq = Sequence(1.0 if sequence == "validation" else 0.25)
    settle = settle_s(seq.time_scale)
    if duration_s is None:
        duration_s = settle + seq.duration_s if sequence != "hold" else 60.0
    robot = Ros2Robot(scene, router=router, domain_id=domain_id, distro=distro)
    ticks: list[float] = []
    try:
        robot.wait_for_robot(connect_timeout_s)
        stack = OnboardStack(robot.controller_model(), controller)  # ready before the robot's clock starts
        robot.take_controls(connect_timeout_s)
        state = robot.state()
        stack.start(state)
        t0 = state.t_s
        if not quiet:
            sys.stderr.write(f"ros2 onboard: control authority at t={t0:.2f} s; {sequence} for {duration_s:g} s\n")
        said = 0
        lost_said = False

        def say() -> None:
            nonlocal said
            for t, text in stack.supervisor.events[said:]:
                if not quiet:
                    sys.stderr.write(f"ros2 onboard: t={t:.2f} s: {text}\n")
            said = len(stack.supervisor.events)

        lost_wall: float | None = None
        while robot.now() < t0 + duration_s - 1e-9:
            if not robot.connected:  # the robot is gone: hold, send nothing, wait for it
                if lost_wall is None:
                    lost_wall = time.monotonic()
                    stack.supervisor.link_lost(state.t_s)
                    say()
                    if not quiet:
                        sys.stderr.write(
                            f"ros2 onboard: no /clock for {robot.clock_timeout_s:g} s: the robot is gone\n"
                        )
                elif time.monotonic() - lost_wall > link_timeout_s:
                    if not quiet:
                        sys.stderr.write(f"ros2 onboard: no robot for {link_timeout_s:g} s: giving up\n")
                    break
                state = robot.wait()
                continue
            if lost_wall is not None:
                lost_wall = None
                if not quiet:
                    sys.stderr.write(f"ros2 onboard: t={state.t_s:.2f} s: the robot is back\n")
            c0 = time.perf_counter()
            t = state.t_s - t0 - settle
            intent: OperatorIntent | None
            if robot.authority_lost:  # the robot's pilot has the controls: nothing flies the sequence on
                intent = None
            elif sequence == "hold":
                intent = OperatorIntent(state.t_s)
            else:
                intent = OperatorIntent(state.t_s, arm_joint_targets=seq.joints(max(t, 0.0)))
            cmd = stack.tick(state, intent)
            robot.send(cmd)
            ticks.append(time.perf_counter() - c0)
            say()
            state = robot.wait()
            if robot.authority_lost and not lost_said:
                lost_said = True
                stack.supervisor.link_lost(state.t_s)  # hold: nothing it commands is flown any more
                if not quiet:
                    sys.stderr.write(f"ros2 onboard: t={state.t_s:.2f} s: control authority taken back by the robot\n")
        mode = stack.supervisor.mode
        events = [f"t={t:.2f} s: {text}" for t, text in stack.supervisor.events]
    finally:
        robot.close()
    tick_ms = 1000.0 * np.asarray(ticks)
    return {
        "ticks": len(ticks),
        "link_losses": robot.link_losses,
        "connected": robot.connected,
        "mode": mode,
        "events": events,
        "tick_ms": {
            "p50": round(float(np.percentile(tick_ms, 50)), 3) if tick_ms.size else None,
            "p99": round(float(np.percentile(tick_ms, 99)), 3) if tick_ms.size else None,
        },
        "rejected": dict(robot.rejected),
        "authority_lost": robot.authority_lost,
    }


def run_router(listen: str = "tcp/127.0.0.1:7447", duration_s: float | None = None) -> None:
    """A Zenoh router (what ``ros2 run rmw_zenoh_cpp rmw_zenohd`` starts) until Ctrl-C."""
    import zenoh

    r = zenoh.open(rz.session_config("router", listen=listen))
    sys.stderr.write(f"ros2 router: zenoh router {r.info.zid()} listening on {listen} (Ctrl-C stops it)\n")
    try:
        t_end = math.inf if duration_s is None else time.monotonic() + duration_s
        while time.monotonic() < t_end:
            time.sleep(0.2)
    except KeyboardInterrupt:
        pass
    finally:
        r.close()
