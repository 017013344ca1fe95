"""The scripted operator on the in-process link: protocol messages, simulated time."""

from __future__ import annotations

import math

import numpy as np
import pytest

from samavatar.geometry import rotation_from_quat
from samavatar.teleop.local import LocalOperator
from samavatar.teleop.side import RobotSide


def test_moves_the_real_palm_where_it_wants_through_the_protocol() -> None:
    robot = RobotSide("rig")
    op = LocalOperator(robot)
    op.wait(0.3)
    start = op.palm_B("right")
    goal = start + np.array([-0.04, 0.0, 0.05])
    assert op.move_palm_to("right", goal, tol_m=0.004)
    op.wait(0.5)
    assert np.linalg.norm(op.palm_B("right") - goal) < 0.01  # the real hand, not just the reference
    assert op.seq > 20 and robot.stack.supervisor.mode == "flying"
    assert robot.sim.warnings() == {}


def test_turns_and_moves_the_palm_together_with_the_pose_task() -> None:
    from samavatar.kinematics import ARM_DH, mount_transform
    from samavatar.params import DEFAULT_ROBOT

    robot = RobotSide("rig", arm_task="pose")
    op = LocalOperator(robot)
    op.wait(0.3)
    # a pose the arm can reach: hand steeply down, in front of and below the shoulder
    T = mount_transform(DEFAULT_ROBOT.left_arm_mount) @ ARM_DH.forward(np.array([0.0, 0.94, -1.2, 0.53, 0.0]))
    assert T[2, 2] < -0.95  # the goal's hand axis is within 18 deg of straight down
    assert op.move_palm_to("left", T[:3, 3], tol_m=0.005, R_goal_B=T[:3, :3])
    z5 = op.palm_orientation_B("left")[:, 2]
    assert z5 @ T[:3, 2] > math.cos(math.radians(3.0))  # the hand axis got there too


def test_a_quarter_turn_of_the_wrist_keeps_the_palm_in_place() -> None:
    robot = RobotSide("rig", arm_task="pose")
    op = LocalOperator(robot)
    op.wait(0.3)
    p0, R0 = op.palm_B("right"), op.palm_orientation_B("right")
    quarter = rotation_from_quat(np.array([math.cos(math.pi / 4), *(math.sin(math.pi / 4) * R0[:, 2])]))
    op.orient_palm("right", quarter @ R0)
    R1 = op.palm_orientation_B("right")
    assert R1[:, 0] @ R0[:, 1] > 0.99  # x5 turned onto y5: the thumb now faces across
    assert np.linalg.norm(op.palm_B("right") - p0) < 0.01


def test_closes_a_hand_and_climbs() -> None:
    robot = RobotSide("rig")
    op = LocalOperator(robot)
    z0, room = robot.stack.planner.ref.z_m, op.climb_room()
    assert room == pytest.approx(robot.stack.params.planner.altitude_band_m)  # starts in the band's middle
    op.hand("left", 1.0, seconds=1.5)
    op.climb(0.04)
    assert op.climb_room() == pytest.approx(room - 0.04, abs=0.003)
    assert robot.state.hand_closure[0] > 0.95
    assert abs(robot.stack.planner.ref.z_m - z0 - 0.04) < 0.005
    op.wait(2.0)  # the altitude loop (k1 = 4 /s^2) takes a couple of seconds to get there
    assert abs(robot.state.p_W[2] - (z0 + 0.04)) < 0.008


def test_an_out_of_reach_target_does_not_wind_the_controller_up() -> None:
    """Dragging toward a point the arm cannot reach stops a few centimetres ahead of the hand
    (a person stops pushing when the hand no longer follows); the next move starts from there."""
    from samavatar.teleop.local import MAX_LEAD_M
    from samavatar.teleop.mapping import R_BX

    robot = RobotSide("rig", arm_task="pose")
    op = LocalOperator(robot)
    op.wait(0.3)
    p0, c0 = op.palm_B("right"), op.ctrl["right"].p.copy()
    assert not op.move_palm_to("right", p0 + np.array([0.5, 0.0, 0.0]), timeout_s=3.0)
    dragged = R_BX @ (op.ctrl["right"].p - c0) * robot.mapper.scale
    moved = op.palm_B("right") - p0
    assert 0.0 < moved[0] < 0.1  # it went forward as far as it could
    assert np.linalg.norm(dragged - moved) < MAX_LEAD_M + 0.01  # the controller stayed with the hand
    assert max(abs(a) for a in robot.sim.truth().euler_rad[:2]) < math.radians(5.0)
    back = op.palm_B("right") - np.array([0.08, 0.0, 0.0])
    assert op.move_palm_to("right", back, tol_m=0.005)  # and it answers at once coming back


def test_the_tare_takes_the_robot_off_the_stop_a_mismatched_counterweight_pins_it_to() -> None:
    """paper-rig's counterweight is heavier than the robot needs: the P altitude law leaves the
    robot dF / (m k1) ~ 20 cm above its reference, on the rig's upper stop (8.5 cm). The tare
    (the load cell's mean as the model's F_t) brings it back near its reference."""
    from samavatar.sim.realism import load_world

    world = load_world("paper-rig")
    robot = RobotSide("rig", world=world, arm_task="pose")
    op = LocalOperator(robot)
    z_ref = robot.stack.planner.ref.z_m
    op.wait(3.0)
    assert robot.state.p_W[2] - z_ref > 0.07  # on the stop
    change = op.tare_compensation(2.0)
    comp = robot.sim.cad.compensation
    expected = world.imperfections.counterweight_error_kg * robot.sim.cad.g * comp.adjuster_ratio
    # within the guide's Coulomb friction (the counterweight sits still while it is read)
    assert abs(change - expected) < world.imperfections.guide_friction_n + 0.5
    assert robot.stack.health.tether_force_n == pytest.approx(robot.stack.model.tether_force_n)
    op.wait(4.0)
    assert abs(robot.state.p_W[2] - z_ref) < 0.04  # off the stop, near its reference
    assert any("tether_tared" in e for _, e in robot.stack.events)
    assert robot.sim.warnings() == {}


@pytest.mark.parametrize("bad", [math.nan, math.inf, -1.0, 1e4])
def test_a_tare_far_from_the_nominal_force_is_refused_and_changes_nothing(bad: float) -> None:
    robot = RobotSide("rig")
    before = robot.stack.model.tether_force_n
    with pytest.raises(ValueError, match="tare force"):
        robot.stack.tare_tether(bad)
    assert robot.stack.model.tether_force_n == before
    assert robot.stack.health.tether_force_n == before


@pytest.mark.parametrize("anchored", [True, False])
def test_an_anchored_target_stays_put_in_the_room_while_the_body_moves(anchored: bool) -> None:
    """A target seen from the body is a place in the room: while the body sinks on the climb
    stick, an anchored target holds the hand there (within the drag's lag of ~v / 2 /s); a
    target fixed to the body sinks with it."""
    robot = RobotSide("rig")
    op = LocalOperator(robot)
    op.wait(0.3)
    st = robot.state
    goal_B = op.palm_B("right") + np.array([0.0, 0.0, 0.05])
    goal_W = st.p_W + st.R_WB @ goal_B
    op.ctrl["left"].stick[1] = -0.6  # sinking while the hand moves
    op.move_palm_to("right", goal_B, speed_m_s=0.05, tol_m=0.001, anchored=anchored, timeout_s=3.0)
    sunk = st.p_W[2] - robot.state.p_W[2]
    assert sunk > 0.03
    miss = float(np.linalg.norm(robot.sim.data.site_xpos[robot.sim.ids.palm_sites[1]] - goal_W))
    if anchored:
        assert miss < 0.015
    else:
        assert miss > 0.6 * sunk


@pytest.mark.parametrize("hold", [True, False])
def test_a_held_hand_stays_over_its_place_while_the_body_is_pushed_and_sinks_with_it(hold: bool) -> None:
    """``hold`` keeps the grip on after the move: the operator keeps the hand over the place it
    reached in the room while a steady push shoves the body sideways, and lets it sink with the
    robot; a hand let go stays on the body and moves with it."""
    robot = RobotSide("rig")
    op = LocalOperator(robot)
    op.wait(0.3)
    goal_B = op.grasp_point_B("right") + np.array([0.03, 0.0, 0.03])
    assert op.move_palm_to("right", goal_B, point="grasp", tol_m=0.002, hold=hold)
    assert ("right" in op.holds) == hold
    hand_W = robot.sim.data.site_xpos[robot.sim.ids.grasp_sites[1]].copy()
    body_W = robot.sim.data.xpos[robot.sim.model.body("base").id].copy()
    robot.sim.push((6.0, 0.0, 0.0), 10.0)  # shoves the body along x
    op.wait(2.0)
    op.climb(-0.04)  # and sinks
    hand = robot.sim.data.site_xpos[robot.sim.ids.grasp_sites[1]] - hand_W
    body = robot.sim.data.xpos[robot.sim.model.body("base").id] - body_W
    assert body[0] > 0.02 and body[2] < -0.03
    assert abs(hand[2] - body[2]) < 0.01  # the hand sank with the body either way
    shove, swing = float(np.linalg.norm(body[:2])), float(np.linalg.norm(hand[:2]))
    if hold:
        assert swing < 0.25 * shove  # the operator took out most of it
    else:
        assert swing > 0.8 * shove
    op.release("right")
    assert "right" not in op.holds and op.ctrl["right"].grip == 0.0


def test_a_climb_waits_until_the_robot_has_arrived() -> None:
    """The altitude loop lags its reference by seconds: climb() returns once the measured height
    has stopped moving, not when the reference got there."""
    robot = RobotSide("rig")
    op = LocalOperator(robot)
    z0 = float(robot.state.p_W[2])
    op.climb(-0.05)
    z = float(robot.state.p_W[2])
    assert abs((z - z0) + 0.05) < 0.008
    op.wait(1.0)
    assert abs(float(robot.state.p_W[2]) - z) < 0.004  # it had settled: it stays
