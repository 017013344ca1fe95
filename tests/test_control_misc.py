"""Head IK, hand command, planner limits, supervisor modes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from samavatar.control.hand import HandCommand
from samavatar.control.head import HeadIK, view_direction_B
from samavatar.control.planner import OperatorIntent, Planner
from samavatar.control.supervisor import Supervisor
from samavatar.kinematics import HEAD_DH, mount_transform
from samavatar.params import DEFAULT_CONTROL, DEFAULT_ROBOT


@pytest.mark.parametrize(("yaw", "pitch"), [(0.0, 0.0), (0.4, 0.3), (-0.8, 0.9), (0.2, -0.3)])
def test_head_ik_points_the_camera_where_asked(yaw: float, pitch: float) -> None:
    q = HeadIK().joints(yaw, pitch)
    T = mount_transform(DEFAULT_ROBOT.head_mount) @ HEAD_DH.forward(q)
    np.testing.assert_allclose(T[:3, 0], view_direction_B(yaw, pitch), atol=1e-12)  # the camera looks along x2
    assert HeadIK().view(q) == pytest.approx((yaw, pitch))


def test_head_ik_keeps_the_limits() -> None:
    q = HeadIK().joints(3.0, -3.0)
    assert q[0] == pytest.approx(-1.57) and q[1] == pytest.approx(-1.57)


def test_hand_command_rate_limit_and_range() -> None:
    h = HandCommand(max_rate_1_s=1.0)
    for _ in range(50):
        h.step([2.0, 0.5], 0.01)
    np.testing.assert_allclose(h.closure, [0.5, 0.5])  # 0.5 s at 1/s, the first clamped to [0, 1]
    h.step([math.nan, 0.0], 0.01)
    assert h.closure[0] == pytest.approx(0.5) and h.closure[1] == pytest.approx(0.49)
    h.step(None, 0.01)  # None keeps the grasp
    assert h.closure[1] == pytest.approx(0.49)


def test_planner_limits_rates_and_altitude_band() -> None:
    p = Planner()
    p.reset(1.5, 0.0, np.zeros((2, 3)))
    for i in range(300):
        ref = p.update(OperatorIntent(i * 0.01, climb_rate_m_s=5.0, yaw_rate_rad_s=9.0), 0.01)
    lim = DEFAULT_CONTROL.planner
    assert ref.z_m == pytest.approx(1.5 + lim.altitude_band_m)
    assert ref.yaw_rate_rad_s == lim.max_yaw_rate_rad_s
    assert ref.psi_rad == pytest.approx(math.remainder(3.0 * lim.max_yaw_rate_rad_s, 2 * math.pi))


def test_planner_keeps_hand_targets_in_reach_and_moves_them_slowly() -> None:
    p = Planner()
    shoulders = np.array([DEFAULT_ROBOT.left_arm_mount.p_B, DEFAULT_ROBOT.right_arm_mount.p_B])
    p.reset(1.5, 0.0, shoulders + [0.0, 0.0, -0.3])
    far = shoulders + [0.0, 0.0, -5.0]
    ref = p.update(OperatorIntent(0.0, hand_targets_B=far), 0.01)
    step = np.linalg.norm(ref.hand_targets_B - (shoulders + [0.0, 0.0, -0.3]), axis=1)
    assert np.all(step <= DEFAULT_CONTROL.planner.max_hand_speed_m_s * 0.01 + 1e-12)
    for i in range(400):
        ref = p.update(OperatorIntent(i * 0.01, hand_targets_B=far), 0.01)
    reach = np.linalg.norm(ref.hand_targets_B - shoulders, axis=1)
    np.testing.assert_allclose(reach, DEFAULT_ROBOT.arm.reach_m - DEFAULT_CONTROL.planner.hand_reach_margin_m)
    bad = p.update(OperatorIntent(5.0, hand_targets_B=np.full((2, 3), np.nan)), 0.01)
    np.testing.assert_allclose(bad.hand_targets_B, ref.hand_targets_B)  # non-finite targets are ignored


def test_supervisor_modes_and_watchdog() -> None:
    s = Supervisor()
    assert s.update(0.0) == "idle"
    s.arm(0.0)
    assert s.update(0.1) == "flying"
    s.intent_received(0.2)
    timeout = s.p.watchdog_timeout_s
    assert s.update(0.19 + timeout) == "flying"
    assert s.update(0.21 + timeout) == "hold"  # the watchdog's timeout after the last intent
    s.intent_received(0.8)
    assert s.update(0.81) == "flying"
    s.link_lost(0.9)
    assert s.update(0.9) == "hold"
    s.estop(1.0)
    s.intent_received(1.1)
    assert s.update(1.1) == "estop"  # latched
    assert s.reset(1.2)
    assert s.update(1.2) == "hold" and not s.armed  # out of the e-stop, but not flying
    s.intent_received(1.25)
    assert s.update(1.3) == "hold"  # fresh input alone does not fly a disarmed robot
    assert s.arm(1.4)
    s.intent_received(1.35)  # from before the arm: stale
    assert s.update(1.45) == "hold"
    s.intent_received(1.5)
    assert s.update(1.5) == "flying"
    assert not s.reset(1.6) and not s.arm(1.6)  # neither does anything while flying
    assert any("no operator intent" in e for _, e in s.events)
    assert any("e-stop reset" in e and "disarmed" in e for _, e in s.events)
    assert [e for _, e in s.events if e.startswith("hold: armed")]  # every change of state carries its cause


def test_reset_holds_where_the_robot_is_now() -> None:
    from samavatar.control.base import ControllerModel
    from samavatar.control.planner import OperatorIntent
    from samavatar.control.stack import OnboardStack
    from samavatar.interfaces import RobotState, zeros_state
    from samavatar.params import POSES

    def state(t: float, z: float, psi: float) -> RobotState:
        s = zeros_state(t)
        s.p_W[2] = z
        s.quat_WB = np.array([np.cos(psi / 2), 0.0, 0.0, np.sin(psi / 2)])
        s.euler_rad[2] = psi
        s.q_lb = np.array(POSES["home"])
        s.tether_tension_n = 147.0
        return s

    stack = OnboardStack(ControllerModel.nominal(DEFAULT_ROBOT, 147.0))
    stack.start(state(0.0, 1.50, 0.0))
    stack.tick(state(0.01, 1.50, 0.0), OperatorIntent(0.01, climb_rate_m_s=0.1, yaw_rate_rad_s=0.5))
    stack.supervisor.estop(0.5)
    cmd = stack.tick(state(0.51, 1.45, 0.3), None)
    assert cmd.autopilot.thrust_fraction == 0.0
    blind = state(1.9, 1.42, 0.25)
    blind.mocap_valid = False
    assert not stack.reset_estop(blind) and stack.supervisor.mode == "estop"  # no pose to hold at: stays stopped
    assert stack.reset_estop(state(2.0, 1.42, 0.25))  # it fell 8 cm and turned while stopped
    assert stack.supervisor.mode == "hold"
    assert stack.planner.ref.z_m == pytest.approx(1.42) and stack.planner.ref.psi_rad == pytest.approx(0.25)
    stack.tick(state(2.01, 1.42, 0.25), OperatorIntent(2.01, climb_rate_m_s=0.1))  # old sticks, fresh message
    assert stack.supervisor.mode == "hold"
    assert stack.planner.ref.z_m == pytest.approx(1.42)  # hold: the climb stick is ignored
    assert not stack.reset_estop(state(2.1, 1.42, 0.25))  # not in e-stop any more
