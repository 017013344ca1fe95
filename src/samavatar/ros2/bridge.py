"""The robot over ROS 2: the simulator offered as the real robot's topics (``samavatar ros2 sim``,
here) and the onboard stack flying any robot that offers them (``samavatar ros2 onboard``,
:mod:`samavatar.ros2.onboard`).

The interfaces are the real robot's drivers' (:mod:`samavatar.ros2.topics`, the README's table): DJI's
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
from typing import Any

import numpy as np

from samavatar.geometry import quat_from_euler
from samavatar.interfaces import AutopilotCommand, Command, RobotState
from samavatar.ros2 import rmw_zenoh as rz
from samavatar.ros2.live import Ros2LiveSink
from samavatar.ros2.topics import (
    ACTUATOR_NAMES,
    ACTUATOR_STATES,
    ARM_MOTORS,
    ARM_TRAJECTORY,
    AUTHORITY,
    CLOCK,
    COMMAND_WAIT_S,
    FAILSAFE_TEXT,
    FIRST_ANSWER_WAIT_S,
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
    SETPOINT_TIMEOUT_S,
    TETHER_LOAD,
    _ns,
    autopilot_from_joy,
    trajectory_positions,
)
from samavatar.sim.mjcf import SceneName
from samavatar.sim.simulator import Simulator


class SimBridge(Ros2LiveSink):
    """The simulator as the real robot on ROS 2 (node ``samavatar_sim``): its sensors, the
    frames, eyes and events of :class:`~samavatar.ros2.live.Ros2LiveSink`, and the commands.

    :meth:`controller` is the loop's controller (:func:`samavatar.record.loop.run`): it publishes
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
