"""The outer loop against its equations, and against the rigid-body model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from samavatar.control.base import BaseController, BaseReferences, ControllerModel
from samavatar.dynamics import E3, RigidBody, forward_dynamics
from samavatar.geometry import quat_from_rotation, rotation_from_euler
from samavatar.interfaces import RobotState
from samavatar.mass import mass_properties
from samavatar.params import DEFAULT_CONTROL, DEFAULT_ROBOT, POSES, G, ParameterError

from .conftest import random_q_lb


def _state(q_lb: np.ndarray, euler=(0.0, 0.0, 0.0), w=(0.0, 0.0, 0.0), z=1.5, vz=0.0) -> RobotState:  # type: ignore[no-untyped-def]
    R = rotation_from_euler(*euler)
    return RobotState(
        0.0,
        np.array([0, 0, z]),
        np.array([0, 0, vz]),
        quat_from_rotation(R),
        np.array(euler),
        np.array(w, dtype=float),
        np.asarray(q_lb, dtype=float),
        np.zeros(12),
        np.zeros(14),
        np.zeros(2),
        147.0,
    )


@pytest.fixture
def ctrl() -> BaseController:
    return BaseController(ControllerModel.nominal(), "proposed")


def test_thrust_law(ctrl: BaseController) -> None:
    m, p = DEFAULT_ROBOT.total_mass_kg, DEFAULT_CONTROL.base
    st = _state(POSES["home"], z=1.52, vz=0.1)
    expected = m * G - 15 * G + m * (-p.b1 * 0.1 - p.k1 * 0.02)
    assert ctrl.thrust_n(st, BaseReferences(z_m=1.5)) == pytest.approx(expected)
    cmd = ctrl(st, BaseReferences(z_m=1.5))
    assert cmd.thrust_fraction == pytest.approx(expected / DEFAULT_ROBOT.airframe.max_thrust_n)


def test_feedforward_cancels_the_gravity_torque(ctrl: BaseController, rng: np.random.Generator) -> None:
    # at the reference attitude and at rest, the moment the autopilot will produce,
    # b_Phi (dPhi_d - dPhi), is exactly S(c) m g R^T e3: it cancels gravity's torque about O'
    b = np.array(DEFAULT_CONTROL.base.rate_gain_nms_rad)
    for _ in range(10):
        q = random_q_lb(rng)
        euler = (rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(-3, 3))
        st = _state(q, euler)
        cmd = ctrl(st, BaseReferences(z_m=1.5, roll_rad=euler[0], pitch_rad=euler[1]))
        M = b * (np.array([cmd.roll, cmd.pitch]) - 0.0)
        body = RigidBody.from_robot(q)
        gravity = -np.cross(body.com_B, st.R_WB.T @ (body.mass_kg * G * E3))
        np.testing.assert_allclose(M, -gravity[:2], atol=1e-9)


def test_pd_part_is_i_times_the_desired_dynamics(ctrl: BaseController) -> None:
    q = np.zeros(12)
    q[0:5] = q[5:10] = [0.0, 0.0, 0.0, 0.0, 0.0]  # straight arms: c on the x-z plane, c_x ~ small
    st = _state(q, euler=(0.05, -0.03, 0.0), w=(0.1, -0.2, 0.0))
    cmd = ctrl(st, BaseReferences(z_m=1.5))
    p = DEFAULT_CONTROL.base
    c = mass_properties(q).com_B
    I = mass_properties(q).inertia_O_B
    ff = np.cross(c, DEFAULT_ROBOT.total_mass_kg * G * st.R_WB.T @ E3)
    pd = np.array([-p.B2[0] * 0.1 - p.K2[0] * 0.05, -p.B2[1] * -0.2 - p.K2[1] * -0.03, 0.0])
    M_d = ff + I @ pd
    b = np.array(p.rate_gain_nms_rad)
    np.testing.assert_allclose([cmd.roll, cmd.pitch], M_d[:2] / b + [0.1, -0.2], atol=1e-9)
    assert cmd.horizontal_mode == "rate"


def test_dji_mode_is_angle_mode_at_zero() -> None:
    c = BaseController(ControllerModel.nominal(), "dji")
    cmd = c(_state(POSES["home"], euler=(0.1, 0.1, 0.0)), BaseReferences(z_m=1.5))
    assert cmd.horizontal_mode == "angle" and cmd.roll == 0.0 and cmd.pitch == 0.0


def test_yaw_rate_wraps_and_comes_first(ctrl: BaseController) -> None:
    st = _state(POSES["home"], euler=(0.0, 0.0, math.pi - 0.1))
    rate = ctrl.yaw_rate(st, BaseReferences(z_m=1.5, psi_rad=-math.pi + 0.1))
    assert rate == pytest.approx(-DEFAULT_CONTROL.base.k_yaw * -0.2)  # the short way round


def test_bad_mode_is_rejected() -> None:
    with pytest.raises(ParameterError, match="mode"):
        BaseController(ControllerModel.nominal(), "pid")  # type: ignore[arg-type]


def _simulate_rigid_body(mode: str, seconds: float = 6.0) -> float:
    """The rigid-body model of dynamics.py under the outer loop and an ideal rate loop."""
    q = np.array(POSES["home"])
    q[0:5] = q[5:10] = [0.0, 1.3, -0.4, 1.0, 0.0]  # arms forward: c well ahead of O'
    body = RigidBody.from_robot(q)
    ctrl = BaseController(ControllerModel.nominal(), mode)  # type: ignore[arg-type]
    ap = DEFAULT_ROBOT
    b = np.array((*DEFAULT_CONTROL.base.rate_gain_nms_rad, 8.0))
    k_angle = 4.0
    theta, w, dt = 0.0, 0.0, 0.002
    for _ in range(int(seconds / dt)):
        st = _state(q, euler=(0.0, theta, 0.0), w=(0.0, w, 0.0))
        cmd = ctrl(st, BaseReferences(z_m=1.5))
        rate_d = cmd.pitch if cmd.horizontal_mode == "rate" else k_angle * (cmd.pitch - theta)
        M = b[1] * (rate_d - w)
        R = rotation_from_euler(0.0, theta, 0.0)
        # translation held (the rig): only the rotation about y is integrated
        _, w_dot = forward_dynamics(
            body, R, np.array([0.0, w, 0.0]), (body.mass_kg - 15) * G, np.array([0.0, M, 0.0]), 15 * G * E3
        )
        w += w_dot[1] * dt
        theta += w * dt
    del ap
    return theta


def test_proposed_levels_the_rigid_body_where_dji_tilts() -> None:
    # the maths of the paper: a PD alone leaves the CoM torque as a steady tilt; the
    # feedforward removes it
    theta_dji = _simulate_rigid_body("dji")
    theta_prop = _simulate_rigid_body("proposed")
    assert abs(theta_dji) > math.radians(0.5)
    assert abs(theta_prop) < 0.02 * abs(theta_dji)


def test_whole_body_at_the_rigs_wall_cancels_what_it_knew_before_and_the_hands_torque() -> None:
    # Against the rig's wall the observer's torque holds the wall's reaction to the robot's own
    # moment: cancelling that would wind up like an integrator against a stop. There, and for
    # whole_body_wall_release_s after, the observer is followed only between its slow torque from
    # before the contact and that plus the hands' share now (read from the arms' joints, which the
    # wall does not reach) and the ring's reaction to the hands' sideways push.
    from dataclasses import replace

    from samavatar.control.estimation import WrenchEstimate

    p = DEFAULT_CONTROL.base
    wb = BaseController(ControllerModel.nominal(), "whole-body")
    q = np.array(POSES["home"])

    def cancel(
        t: float, x: float, tilt: float, torque: float, slow: float, hands: float = 0.0, push: float = 0.0
    ) -> float:
        s = replace(_state(q, euler=(0.0, tilt, 0.0)), t_s=t, p_W=np.array([x, 0.0, 1.5]))
        wb.estimate = WrenchEstimate(
            t_s=t,
            torque_B=np.array([0.0, torque, 0.0]),
            slow_torque_B=np.array([0.0, slow, 0.0]),
            hands_torque_B=np.array([0.0, hands, 0.0]),
            hands_force_W=np.array([push, 0.0, 0.0]),
            valid=True,
        )
        wb.attitude_rates(s, BaseReferences(1.5))
        return float(wb.last_cancelled_B[1])

    assert cancel(0.0, 0.0, 0.0, 2.0, 1.5) == 2.0 and not wb.at_rig_wall  # free: all of it
    edge = DEFAULT_ROBOT.rig.radius_m - p.whole_body_wall_margin_m
    # at the wall by its x alone, then by the tilt that swings the rod's ring point out to it
    for x, tilt in ((edge + 0.001, 0.0), (0.0, math.asin((edge + 0.001) / p.rig_ring_height_m))):
        wb._hold_until = -math.inf
        cancel(1.0, 0.0, 0.0, 2.0, 1.5)
        assert cancel(1.01, x, tilt, 15.0, 1.6) == 1.5 and wb.at_rig_wall, (x, tilt)  # the wall's: not followed
        assert cancel(1.02, x, tilt, 15.0, 1.7, hands=0.8) == pytest.approx(2.3)  # a hand's torque is
        assert cancel(1.02, x, tilt, 1.9, 1.7, hands=0.8) == pytest.approx(1.9)  # inside the band: followed
        if tilt == 0.0:  # a hand pushed back 10 N: the ring holds the rod 0.6 m up, +6 N m of pitch
            ring = 10.0 * p.rig_ring_height_m
            assert cancel(1.02, x, tilt, 15.0, 1.7, push=-10.0) == pytest.approx(1.5 + ring)
            assert cancel(1.02, x, tilt, 5.0, 1.7, push=-10.0) == pytest.approx(5.0)
        half = 1.02 + 0.5 * p.whole_body_wall_release_s
        assert cancel(half, 0.0, 0.0, 9.0, 2.0) == 1.5 and not wb.at_rig_wall  # just off it: still held
        assert cancel(1.03 + p.whole_body_wall_release_s, 0.0, 0.0, 9.0, 2.0) == 9.0  # released: followed again
    # off the rig (no rod: the crane, free flight) nothing is held
    free_robot = replace(DEFAULT_ROBOT, rod=None)
    wbf = BaseController(ControllerModel.nominal(free_robot, 100.0), "whole-body")
    s = replace(_state(q), p_W=np.array([0.5, 0.0, 1.5]))
    wbf.estimate = WrenchEstimate(torque_B=np.array([0.0, 7.0, 0.0]), valid=True)
    wbf.attitude_rates(s, BaseReferences(1.5))
    assert not wbf.at_rig_wall and wbf.last_cancelled_B[1] == 7.0
