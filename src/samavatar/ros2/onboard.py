"""The onboard stack flying any robot that offers the real robot's ROS 2 topics (``samavatar ros2
onboard``): :class:`Ros2Robot` is such a robot seen from the onboard side, on the robot's
``/clock``; when the clock stops for :data:`~samavatar.ros2.topics.CLOCK_TIMEOUT_S` the supervisor
holds and nothing is sent, and when the robot takes the controls back it holds and sends no
setpoint any more. Every message is checked before use."""

from __future__ import annotations

import contextlib
import math
import sys
import threading
import time
from collections import Counter
from typing import Any

import numpy as np

from samavatar.control.base import ControllerModel
from samavatar.geometry import euler_from_rotation, rotation_from_quat
from samavatar.interfaces import Command, RobotState
from samavatar.robot import Robot, design_model
from samavatar.ros2 import rmw_zenoh as rz
from samavatar.ros2.topics import (
    ACTUATOR_NAMES,
    ACTUATOR_STATES,
    ARM_MOTORS,
    ARM_TRAJECTORY,
    AUTHORITY,
    CLOCK,
    CLOCK_TIMEOUT_S,
    HAND_JOINTS,
    HAND_TRAJECTORY,
    HEAD_TRAJECTORY,
    IMU,
    JOINT_NAMES,
    JOINT_STATES,
    MOCAP_POSE,
    MOCAP_TWIST,
    NECK_JOINTS,
    OBTAIN_AUTHORITY,
    RELEASE_AUTHORITY,
    SETPOINT,
    START_GRACE_S,
    TETHER_LOAD,
    _ns,
    joy_axes,
    trigger_request,
)
from samavatar.sim.mjcf import SceneName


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
