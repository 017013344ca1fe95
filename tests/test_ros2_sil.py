"""The robot over ROS 2: the bridge's conversions and checks, and software in the loop.

`samavatar ros2 onboard` (the onboard stack in its own process) flies `samavatar ros2 sim` (the
simulator in another) through a `samavatar ros2 router` on loopback, as three programs a user
starts; the flight's figures equal the in-process run's, killing the onboard side hands the
simulated robot to its autopilot's failsafe, and killing the simulator puts the stack in hold."""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from samavatar.interfaces import AutopilotCommand, Command
from samavatar.ros2 import bridge as br
from samavatar.ros2 import onboard
from samavatar.ros2 import rmw_zenoh as rz
from samavatar.ros2 import topics as tp

ROOT = Path(__file__).resolve().parents[1]


def _free_endpoint() -> str:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{s.getsockname()[1]}"


@pytest.fixture
def router() -> Iterator[str]:
    import zenoh

    endpoint = _free_endpoint()
    r = zenoh.open(rz.session_config("router", listen=endpoint))
    try:
        yield endpoint
    finally:
        r.close()


# ---------------------------------------------------------------------- conversions


def test_the_setpoint_is_the_dji_wrappers_generic_joy() -> None:
    """Angle mode flies flag 0x2B (VERTICAL_THRUST | HORIZONTAL_ANGLE | YAW_RATE | HORIZONTAL_BODY |
    STABLE), rate mode 0xEB; thrust in percent; FLU angles in rad pass unchanged (DJI's wrapper
    turns them to FRD); 0 % stops the rotors."""
    assert (tp.FLAG_ANGLE, tp.FLAG_RATE) == (0x2B, 0xEB)
    ap = AutopilotCommand(thrust_fraction=0.292, roll=0.01, pitch=-0.02, yaw_rate=0.05)
    axes = tp.joy_axes(ap)
    assert axes == pytest.approx([0.01, -0.02, 29.2, 0.05, 43.0])
    back = tp.autopilot_from_joy(np.asarray(axes, dtype=np.float32))
    assert back.horizontal_mode == "angle" and not back.motors_off
    assert back.thrust_fraction == pytest.approx(0.292, abs=1e-6) and back.pitch == pytest.approx(-0.02, abs=1e-7)
    rate = tp.autopilot_from_joy(tp.joy_axes(AutopilotCommand(0.3, 0.1, 0.2, 0.0, "rate")))
    assert rate.horizontal_mode == "rate" and rate.roll == pytest.approx(0.1)
    off = tp.autopilot_from_joy(tp.joy_axes(AutopilotCommand(0.4, motors_off=True)))
    assert off.motors_off and off.thrust_fraction == 0.0
    for axes_bad, why in (
        ([0.0, 0.0, 30.0, 0.0], "5 values"),
        ([0.0, 0.0, 30.0, 0.0, 42.0], "flag"),
        ([0.0, 0.0, 30.0, 0.0, 43.5], "flag"),
        ([0.0, float("nan"), 30.0, 0.0, 43.0], "not finite"),
        ([0.0, 0.0, 130.0, 0.0, 43.0], "thrust"),
    ):
        with pytest.raises(ValueError, match=why):
            tp.autopilot_from_joy(axes_bad)


def test_a_trajectory_is_read_by_joint_name() -> None:
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    T = ts.types

    def traj(names: list[str], pos: list[float]) -> object:
        point = T["trajectory_msgs/msg/JointTrajectoryPoint"](
            positions=np.array(pos),
            velocities=np.zeros(0),
            accelerations=np.zeros(0),
            effort=np.zeros(0),
            time_from_start=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
        )
        header = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id="")
        return T["trajectory_msgs/msg/JointTrajectory"](header=header, joint_names=names, points=[point])

    assert list(tp.trajectory_positions(traj(["head_q2", "head_q1"], [0.2, 0.1]), tp.NECK_JOINTS)) == [0.1, 0.2]
    with pytest.raises(ValueError, match="joint_names"):
        tp.trajectory_positions(traj(["head_q1"], [0.1]), tp.NECK_JOINTS)
    with pytest.raises(ValueError, match="positions"):
        tp.trajectory_positions(traj(["head_q1", "head_q2"], [0.1, float("inf")]), tp.NECK_JOINTS)


def test_the_readmes_topic_table_is_the_bridges() -> None:
    """One table of topics, types, QoS and frames in the README, and it is the one the code uses."""
    readme = (ROOT / "README.md").read_text()
    section = readme.split("## The robot over ROS 2", 1)[1].split("\n## ", 1)[0]
    rows = {m.group(1): m.group(2) for m in re.finditer(r"^\| `(/[^`]+)` \| `([^`]+)` \|", section, flags=re.M)}
    assert {t.name: t.type for t in tp.TOPICS} == rows


# ---------------------------------------------------------------------- the bridge in one process


def test_the_sim_bridge_flies_fresh_setpoints_only_and_refuses_bad_messages(router: str) -> None:
    """In one process: the simulator's bridge and a node that plays the onboard side. Without
    authority, or with a setpoint older than 0.25 s, the autopilot flies its failsafe; a bad
    setpoint or trajectory is refused by topic and reason and changes nothing."""
    from samavatar.sim.simulator import Simulator

    sim = Simulator("rig", seed=0)
    bridge = br.SimBridge(sim, router=router, quiet=True, command_wait_s=0.05)
    onboard = rz.Node("onboard", connect=router)
    try:
        joy = onboard.publisher(tp.SETPOINT, "sensor_msgs/msg/Joy")
        head = onboard.publisher(tp.HEAD_TRAJECTORY, "trajectory_msgs/msg/JointTrajectory")
        obtain = onboard.client(tp.OBTAIN_AUTHORITY, "std_srvs/srv/Trigger")
        time.sleep(0.5)  # discovery through the router

        def send(axes: list[float], t_s: float) -> None:
            m = onboard.msg
            header = m("std_msgs/msg/Header", stamp=onboard.stamp(t_s), frame_id="base_link")
            joy.publish(
                m("sensor_msgs/msg/Joy", header=header, axes=np.array(axes, np.float32), buttons=np.zeros(0, np.int32))
            )

        state = sim.state()
        send([0.0, 0.0, 35.0, 0.0, 43.0], state.t_s)
        time.sleep(0.2)
        cmd = bridge.controller(state)
        assert cmd.autopilot.thrust_fraction == 0.0 and cmd.autopilot.roll == 0.0  # no authority: failsafe
        assert bridge.failsafes == 0 and bridge._in_failsafe  # from the start

        reply = obtain.call(tp.trigger_request(onboard))
        assert reply.success and bridge.authority
        send([0.01, -0.02, 35.0, 0.0, 43.0], state.t_s)
        time.sleep(0.1)
        cmd = bridge.controller(state)
        assert cmd.autopilot.thrust_fraction == pytest.approx(0.35) and cmd.autopilot.pitch == pytest.approx(-0.02)
        assert bridge.latency_ms and bridge.latency_ms[-1] > 0.0

        send([0.01, -0.02, 35.0, 0.0, 43.0], state.t_s)
        send([0.3, 0.0, 35.0, 0.0, 42.0], state.t_s)  # then one with a flag the paper does not fly
        m = onboard.msg
        bad = m(
            "trajectory_msgs/msg/JointTrajectory",
            header=m("std_msgs/msg/Header", stamp=onboard.stamp(0.0), frame_id=""),
            joint_names=["head_q1"],
            points=[],
        )
        head.publish(bad)
        time.sleep(0.1)
        cmd = bridge.controller(state)
        assert cmd.autopilot.roll == pytest.approx(0.01)  # the last good setpoint, still fresh
        assert cmd.head_rad is None
        assert any(k.startswith(f"{tp.SETPOINT}: flag") for k in bridge.rejected), bridge.rejected
        assert any(k.startswith(f"{tp.HEAD_TRAJECTORY}: joint_names") for k in bridge.rejected), bridge.rejected

        state = sim.step(cmd)  # the next period: no answer to it comes
        time.sleep(tp.SETPOINT_TIMEOUT_S + 0.05)  # the onboard side goes quiet
        cmd = bridge.controller(state)
        assert bridge.failsafes == 1 and cmd.autopilot.roll == 0.0 and cmd.autopilot.pitch == 0.0
        assert cmd.autopilot.thrust_fraction == pytest.approx(0.35)  # the last collective thrust
        assert isinstance(cmd, Command)
    finally:
        onboard.close()
        bridge.close()
        sim.close()


def test_the_onboard_robot_sees_what_the_sensors_said_and_notices_the_rc_taking_over(router: str) -> None:
    """`Ros2Robot` (the onboard side) against the simulator's bridge, both in this process: the
    state it builds from the topics is the simulator's sensor state (to float32/ns rounding and
    the stamps), it takes authority, and when the robot's pilot takes the controls back it
    knows and sends no setpoint any more."""
    import threading

    from samavatar.sim.simulator import Simulator

    sim = Simulator("rig", seed=0)
    bridge = br.SimBridge(sim, router=router, quiet=True, command_wait_s=0.0)
    robot = onboard.Ros2Robot("rig", router=router)
    stop = threading.Event()
    last: list[object] = []

    def loop() -> None:
        st = sim.state()
        while not stop.is_set():
            cmd = bridge.controller(st)
            last.append(st)
            st = sim.step(cmd)
            time.sleep(0.01)

    thread = threading.Thread(target=loop, daemon=True)
    thread.start()
    try:
        robot.connect(timeout_s=10.0)
        assert robot.authority and bridge.authority
        state = robot.wait()
        stop.set()  # the robot pauses: its last sensors are in
        thread.join(2.0)
        time.sleep(0.2)
        seen, truth = robot.state(), last[-1]
        assert seen.t_s == pytest.approx(truth.t_s)  # type: ignore[attr-defined]
        assert np.allclose(seen.p_W, truth.p_W) and np.allclose(seen.quat_WB, truth.quat_WB)  # type: ignore[attr-defined]
        assert np.allclose(seen.v_W, truth.v_W) and np.allclose(seen.w_B, truth.w_B)  # type: ignore[attr-defined]
        assert np.allclose(seen.q_lb, truth.q_lb) and np.allclose(seen.dq_lb, truth.dq_lb)  # type: ignore[attr-defined]
        assert seen.tether_tension_n == pytest.approx(truth.tether_tension_n)  # type: ignore[attr-defined]
        assert np.allclose(seen.q_motors_rad, truth.q_motors_rad)  # type: ignore[attr-defined]
        assert np.allclose(seen.hand_closure, truth.hand_closure)  # type: ignore[attr-defined]
        assert np.allclose(seen.ahrs_euler_rad, truth.ahrs_euler_rad, atol=1e-9)  # type: ignore[attr-defined]
        assert seen.mocap_age_s == pytest.approx(truth.mocap_age_s, abs=1e-6)  # type: ignore[attr-defined]
        assert robot.wait() is not None and not robot.connected  # no /clock for 0.25 s: gone
        stop.clear()
        thread = threading.Thread(target=loop, daemon=True)
        thread.start()
        assert state.t_s >= 0.0 and robot.controller_model().tether_force_n > 0.0
        robot.send(Command(autopilot=AutopilotCommand(0.3)))
        time.sleep(0.1)
        assert bridge.setpoints >= 1
        # a pose in another frame (a tracker set up in its own "map") is refused and counted
        liar = rz.Node("liar", connect=router)
        try:
            pub = liar.publisher(tp.MOCAP_POSE, "geometry_msgs/msg/PoseStamped")
            time.sleep(0.3)
            m = liar.msg
            pose = m(
                "geometry_msgs/msg/PoseStamped",
                header=m("std_msgs/msg/Header", stamp=liar.stamp(0.0), frame_id="map"),
                pose=m(
                    "geometry_msgs/msg/Pose",
                    position=m("geometry_msgs/msg/Point", x=5.0, y=0.0, z=0.0),
                    orientation=m("geometry_msgs/msg/Quaternion", x=0.0, y=0.0, z=0.0, w=1.0),
                ),
            )
            pub.publish(pose)
            time.sleep(0.3)
        finally:
            liar.close()
        assert robot.rejected == {"pose: frame 'map', not 'world'": 1}
        assert robot.state().p_W[0] < 1.0  # the robot's own pose, not the liar's 5 m
        time.sleep(0.5)  # past the guard on a refusal sent before the grant
        bridge.take_back()
        t_end = time.monotonic() + 2.0
        while not robot.authority_lost and time.monotonic() < t_end:
            time.sleep(0.01)
        assert robot.authority_lost and not robot.authority
        n = bridge.setpoints
        robot.send(Command(autopilot=AutopilotCommand(0.3)))
        time.sleep(0.2)
        assert bridge.setpoints == n
    finally:
        stop.set()
        thread.join(2.0)
        robot.close()
        bridge.close()
        sim.close()


# ---------------------------------------------------------------------- software in the loop


class Proc:
    """A `samavatar` program in the background, its stderr in a file."""

    def __init__(self, args: list[str], cwd: Path, name: str) -> None:
        self.err_path = cwd / f"{name}.err"
        self.out_path = cwd / f"{name}.out"
        env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "osmesa")}
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "samavatar", *args],
            cwd=cwd,
            stdout=self.out_path.open("w"),
            stderr=self.err_path.open("w"),
            env=env,
        )

    def err(self) -> str:
        return self.err_path.read_text()

    def wait_for(self, pattern: str, count: int = 1, timeout_s: float = 60.0) -> None:
        t_end = time.monotonic() + timeout_s
        while time.monotonic() < t_end:
            if len(re.findall(pattern, self.err())) >= count:
                return
            if self.proc.poll() is not None:
                break
            time.sleep(0.05)
        raise AssertionError(f"no {pattern!r} (x{count}) within {timeout_s} s:\n{self.err()}")

    def json(self, timeout_s: float = 120.0) -> dict[str, object]:
        self.proc.wait(timeout_s)
        assert self.proc.returncode == 0, self.err()
        return dict(json.loads(self.out_path.read_text()))

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGKILL)
            self.proc.wait(10)


def test_onboard_flies_the_sim_over_ros2_like_in_process_and_each_side_survives_the_other(tmp_path: Path) -> None:
    from samavatar.experiments.validation import Sequence, rms_metrics, run_controller, settle_s
    from samavatar.record.log import read_log
    from samavatar.sim.realism import load_world

    endpoint = _free_endpoint()
    procs: list[Proc] = []
    try:
        router = Proc(["ros2", "router", "--listen", endpoint], tmp_path, "router")
        procs.append(router)
        router.wait_for("listening")
        link = ["--router", endpoint]
        sim = Proc(["ros2", "sim", *link, "--duration", "60", "--images", "0", "--log", "sim.mcap"], tmp_path, "sim")
        procs.append(sim)
        sim.wait_for("waiting for the onboard side")
        # 1. the fast validation sequence, flown from another process; it gives the controls back
        a = Proc(["ros2", "onboard", *link, "--json"], tmp_path, "onboard_a")
        procs.append(a)
        flight = a.json()
        assert flight["mode"] == "flying" and flight["link_losses"] == 0, a.err()
        n = round((settle_s(0.25) + Sequence(0.25).duration_s) / 0.01)  # the fast flight's 100 Hz periods
        assert n - 75 <= int(str(flight["ticks"])) <= n, flight  # a late tick answers the newest period
        sim.wait_for(r"autopilot failsafe \(no control authority\)")
        # 2. an onboard side killed mid-flight: the simulated autopilot's own failsafe
        b = Proc(["ros2", "onboard", *link, "--sequence", "hold", "--duration", "30"], tmp_path, "onboard_b")
        procs.append(b)
        sim.wait_for("flying the onboard setpoint", count=2)
        time.sleep(1.0)
        b.kill()
        sim.wait_for(r"autopilot failsafe \(no setpoint for 0.25 s\)", timeout_s=5.0)
        # 3. the simulator killed under a flying stack: the stack holds (stale motion capture)
        hold = ["--sequence", "hold", "--duration", "30", "--link-timeout", "1", "--json"]
        c = Proc(["ros2", "onboard", *link, *hold], tmp_path, "onboard_c")
        procs.append(c)
        sim.wait_for("flying the onboard setpoint", count=3)
        time.sleep(0.5)
        sim.kill()
        held = c.json(timeout_s=30.0)
        assert held["mode"] == "hold", held
        assert any(str(e).endswith("flying -> hold: link lost") for e in held["events"]), held  # type: ignore[attr-defined]
        assert held["link_losses"] == 1 and held["connected"] is False, held
        assert "no /clock for 0.25 s: the robot is gone" in c.err() and "giving up" in c.err()
    finally:
        for p in reversed(procs):
            p.kill()
    # the flight's figures (from the simulator's log of the true state) against the in-process run
    seq = Sequence(0.25)
    settle = settle_s(seq.time_scale)
    log = read_log(tmp_path / "sim.mcap").window(settle + 0.005, settle + seq.duration_s)  # rows after each step
    world = load_world("paper-rig")
    ref_log, _, ref = run_controller("proposed", seq, seed=0, world=world)
    sil, inproc = rms_metrics(log, ref), rms_metrics(ref_log, ref)
    assert log.t_s.size == ref_log.t_s.size
    # the run-to-run family: seeds 1-7 in process beside seed 0 (py 6.9-12.4 mm, theta 0.73-1.62 deg
    # over seeds 0-9); three seeds were too few to bound a flight that is another one (CI saw py
    # 5.1 mm over the link against seeds 0-2 at 5.6-9.8 mm, at a 1 ms step and a 4 s settle)
    others = [rms_metrics(*run_controller("proposed", seq, seed=s, world=world)[::2]) for s in range(1, 8)]
    # A loaded machine delivers a sample late now and then: the stack holds on a stale pose (or on
    # the rope's jolt after a late period) for a tick and flies on. Each stale-pose episode takes
    # the yaw reference again where the robot is (stack.py: "blind a while"), so psi about the
    # first reference is then another figure (seen: 1.65 deg against 0.76 with 2 busy cores).
    faults = [str(e) for e in flight["events"] if "-> hold: fault:" in str(e)]  # type: ignore[attr-defined]
    timing = ("mocap_stale", "tether_overload")
    assert all(e.endswith(timing) for e in faults), faults
    keys = ("theta_deg", "phi_deg", "px_m", "py_m", "pz_m") + (() if faults else ("psi_deg",))
    for k in keys:
        # the same seed over the link: 0.04 % apart on an idle machine; a loaded one answers a period
        # late now and then, which makes it another flight: then one of the seeds' family, inside
        # their range widened by half of it on each side (the paper's baseline flown instead lands
        # outside on p_z: 83.0 mm against a band of 83.3-84.2)
        family = [m[k] for m in [inproc, *others]]
        lo, hi = min(family), max(family)
        near_seed = abs(sil[k] - inproc[k]) <= 0.10 * inproc[k]
        in_family = lo - (hi - lo) / 2 <= sil[k] <= hi + (hi - lo) / 2
        assert near_seed or in_family, (k, sil[k], inproc[k], (lo, hi), faults)


@pytest.mark.parametrize("scene", ["rig", "crane", "free"])
def test_the_onboard_side_flies_the_model_the_simulator_gives_its_own_stack(scene: str) -> None:
    """A robot seen over ROS 2 is flown with its design figures: the same model the in-process
    stack is given by the simulator (never the plant's true figures)."""
    from samavatar.robot import SimRobot, design_model
    from samavatar.sim.realism import load_world
    from samavatar.sim.simulator import Simulator

    sim = Simulator(scene, spec=load_world("paper-rig"))  # a plant unlike its design
    try:
        assert design_model(scene) == SimRobot(sim).controller_model()  # type: ignore[arg-type]
    finally:
        sim.close()
