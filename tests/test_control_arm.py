"""The weighted-pseudo-inverse CLIK: convergence, boundedness, the weight, the limits."""

from __future__ import annotations

import numpy as np
import pytest

from samavatar.control.arm import ArmClik, orientation_error, weighted_pinv
from samavatar.geometry import rotation_from_euler
from samavatar.kinematics import ARM_DH
from samavatar.params import DEFAULT_CONTROL, DEFAULT_ROBOT, POSES
from samavatar.tendons import joints_from_motors

LO, HI = np.array(DEFAULT_ROBOT.arm.chain.q_min_rad), np.array(DEFAULT_ROBOT.arm.chain.q_max_rad)


def test_weighted_pinv_is_a_right_inverse_minimising_the_weighted_norm(rng: np.random.Generator) -> None:
    for _ in range(10):
        J = rng.normal(size=(3, 5))
        w = rng.uniform(0.2, 5.0, 5)
        P = weighted_pinv(J, 1.0 / w)
        np.testing.assert_allclose(J @ P, np.eye(3), atol=1e-10)
        e = rng.normal(size=3)
        dq = P @ e
        # any other solution dq + n (J n = 0) has a larger weighted norm
        null = np.linalg.svd(J)[2][3:].T
        for _ in range(5):
            other = dq + null @ rng.normal(size=2)
            assert other @ (w * other) >= dq @ (w * dq) - 1e-12


def test_converges_to_a_reachable_target(rng: np.random.Generator) -> None:
    for _ in range(5):
        q_goal = rng.uniform(LO + 0.2, HI - 0.2)
        target = ARM_DH.forward(q_goal)[:3, 3]
        clik = ArmClik()
        clik.reset(POSES["home"][:5])
        for _ in range(600):
            clik.step(target)
        assert np.linalg.norm(clik.palm() - target) < 1e-3


def test_pose_task_tracks_orientation_too() -> None:
    q_goal = np.array([0.3, 0.8, -0.5, 0.9, 0.4])
    T = ARM_DH.forward(q_goal)
    clik = ArmClik(task="pose")
    clik.reset(POSES["home"][:5])
    for _ in range(800):
        clik.step(T[:3, 3], T[:3, :3])
    T_end = ARM_DH.forward(clik.q)
    assert np.linalg.norm(T_end[:3, 3] - T[:3, 3]) < 2e-3
    assert np.linalg.norm(orientation_error(T_end[:3, :3], T[:3, :3])) < 0.02


def test_stays_bounded_at_an_unreachable_target() -> None:
    clik = ArmClik()
    clik.reset(POSES["home"][:5])
    target = np.array([0.0, -2.0, 2.0])  # far out of reach
    for _ in range(500):
        dq = clik.velocity(target)
        assert np.all(np.isfinite(dq)) and np.abs(dq).max() <= DEFAULT_CONTROL.clik.max_joint_speed_rad_s + 1e-12
        clik.step(target)
        assert np.all(clik.q >= LO - 1e-12) and np.all(clik.q <= HI + 1e-12)
    # it ends as close as the arm can get: stretched toward the target
    assert np.linalg.norm(clik.palm()) > 0.45


def test_stays_bounded_near_the_straight_arm_singularity() -> None:
    clik = ArmClik()
    clik.reset([0.0, 0.01, -0.01, 0.01, 0.0])  # almost straight: q1 cannot move the palm sideways
    palm = clik.palm()
    target = palm + np.array([0.05, 0.0, 0.0])  # sideways, along x0: only q1 could do it
    assert clik.weight_w1(0.0) == DEFAULT_CONTROL.clik.w1_singular
    clik.velocity(target)
    assert clik.last_damping > 0.0  # damped least squares is on at the singularity
    for _ in range(300):
        dq = clik.velocity(target)
        assert np.abs(dq).max() <= DEFAULT_CONTROL.clik.max_joint_speed_rad_s + 1e-12
        clik.step(target)
    assert np.all(np.isfinite(clik.q))
    assert np.linalg.norm(clik.palm() - target) < 0.05  # it gets there by bending, then twisting


def test_weight_changes_where_documented() -> None:
    p = DEFAULT_CONTROL.clik
    clik = ArmClik()
    assert clik.weight_w1(p.sigma_blend * 2) == p.w1_far  # far from the singularity
    assert clik.weight_w1(p.sigma_blend) == p.w1_far
    assert clik.weight_w1(0.0) == p.w1_singular
    mid = clik.weight_w1(p.sigma_blend / 2)
    assert p.w1_far < mid < p.w1_singular
    # at home the arm is well away from it, hanging straight it is at it
    clik.reset(POSES["home"][:5])
    clik.velocity(clik.palm())
    assert clik.last_w1 == p.w1_far
    clik.reset(np.zeros(5))
    clik.velocity(clik.palm())
    assert clik.last_w1 == pytest.approx(p.w1_singular, rel=0.05)
    assert clik.damping(p.sigma_damp) == 0.0 and clik.damping(0.0) == p.damping_max


def test_joint_limits_hold_and_the_others_take_over() -> None:
    clik = ArmClik()
    clik.reset([0.0, 0.02, -0.3, 0.6, 0.0])
    target = ARM_DH.forward([0.0, -0.5, -0.3, 0.6, 0.0])[:3, 3]  # needs q2 < 0, beyond its limit
    for _ in range(400):
        clik.step(target)
        assert clik.q[1] >= LO[1] - 1e-12
    assert clik.q[1] == pytest.approx(LO[1], abs=0.03)


def test_motor_references_reproduce_the_joints(rng: np.random.Generator) -> None:
    clik = ArmClik()
    q = rng.uniform(LO, HI)
    np.testing.assert_allclose(joints_from_motors(clik.motors(q)), q, atol=1e-12)


def test_orientation_error_is_zero_only_at_the_target() -> None:
    R = rotation_from_euler(0.1, 0.2, 0.3)
    assert np.linalg.norm(orientation_error(R, R)) < 1e-12
    assert np.linalg.norm(orientation_error(R, rotation_from_euler(0.1, 0.25, 0.3))) > 0.01


def test_stack_pose_task_follows_an_orientation_target() -> None:
    from samavatar.control.base import ControllerModel
    from samavatar.control.planner import OperatorIntent
    from samavatar.control.stack import OnboardStack
    from samavatar.geometry import rotation_from_quat
    from samavatar.interfaces import zeros_state
    from samavatar.tendons import joints_from_motors

    state = zeros_state()
    state.q_lb = np.array(POSES["home"])
    state.p_W[2] = 1.5
    model = ControllerModel.nominal()
    state.tether_tension_n = model.tether_force_n  # the load cell reads the compensation's force
    stack = OnboardStack(model, "proposed", arm_task="pose")
    stack.start(state)
    palms = stack.planner.ref.hand_targets_B.copy()
    R0 = stack.palm_orientation_B(0)
    axis = R0[:, 2]  # turn the left palm 0.5 rad about its own axis: the wrist can do exactly that
    a = 0.5
    q = np.array([np.cos(a / 2), *(np.sin(a / 2) * axis)])
    R_goal = rotation_from_quat(q) @ R0
    orientations = np.array([R_goal, stack.palm_orientation_B(1)])
    q5_start = stack.arms[0].q[4]
    rng = np.random.default_rng(0)
    for i in range(300):
        state.t_s = i * 0.01
        state.w_B = rng.normal(0.0, 0.003, 3)  # a real gyro's noise (an exact repeat means a stuck one)
        cmd = stack.tick(state, OperatorIntent(state.t_s, hand_targets_B=palms, hand_orientations_B=orientations))
        # ideal servos and stiff joints: the motors at their references, the joints at F q_m
        state.q_motors_rad[:12] = np.concatenate([cmd.left_arm_motors_rad, cmd.right_arm_motors_rad])
        state.q_lb[:10] = np.concatenate(
            [joints_from_motors(cmd.left_arm_motors_rad), joints_from_motors(cmd.right_arm_motors_rad)]
        )
    R_end = stack.palm_orientation_B(0)
    assert np.linalg.norm(orientation_error(R_end, R_goal)) < 0.02
    assert abs(abs(stack.arms[0].q[4] - q5_start) - a) < 0.05
    np.testing.assert_allclose(stack._palm_B(0), palms[0], atol=2e-3)  # the palm stayed where it was
