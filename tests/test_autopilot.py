"""The DJI stand-in: command limits, the rate law, angle mode, the mixer."""

from __future__ import annotations

import math

import numpy as np
import pytest

from samavatar.description import rotor_layout
from samavatar.geometry import rotation_from_euler
from samavatar.interfaces import AutopilotCommand
from samavatar.params import DEFAULT_ROBOT, DEFAULT_SIM
from samavatar.sim.autopilot import DJIAutopilot, mixer_matrix


@pytest.fixture
def ap() -> DJIAutopilot:
    return DJIAutopilot(DEFAULT_SIM.autopilot, DEFAULT_ROBOT, rotor_layout())


def test_mixer_reproduces_feasible_wrenches(ap: DJIAutopilot, rng: np.random.Generator) -> None:
    A = mixer_matrix(DEFAULT_ROBOT, rotor_layout())
    for _ in range(20):
        T = rng.uniform(100, 250)
        M = rng.uniform(-5, 5, 3) * [1.0, 1.0, 0.2]
        f = ap.mix(T, M)
        assert not ap.saturated
        np.testing.assert_allclose(A @ f, [T, *M], atol=1e-9)


def test_rate_mode_is_the_papers_law(ap: DJIAutopilot) -> None:
    # M = b_Phi (dPhi_d - dPhi)
    ap.set_command(AutopilotCommand(0.5, roll=0.2, pitch=-0.1, yaw_rate=0.1, horizontal_mode="rate"))
    w = np.array([0.05, 0.02, -0.05])
    f = ap.update(np.eye(3), w)
    b = np.array(DEFAULT_SIM.autopilot.rate_gain_nms_rad)
    A = mixer_matrix(DEFAULT_ROBOT, rotor_layout())
    assert not ap.saturated
    np.testing.assert_allclose(A[1:] @ f, b * (np.array([0.2, -0.1, 0.1]) - w), atol=1e-9)
    assert A[0] @ f == pytest.approx(0.5 * DEFAULT_ROBOT.airframe.max_thrust_n)


def test_angle_mode_is_a_pd_on_the_angle(ap: DJIAutopilot) -> None:
    k = DEFAULT_SIM.autopilot.angle_gain_1_s
    b = np.array(DEFAULT_SIM.autopilot.rate_gain_nms_rad)
    ap.set_command(AutopilotCommand(0.3, roll=0.1, pitch=0.0, yaw_rate=0.0, horizontal_mode="angle"))
    R = rotation_from_euler(0.02, -0.03, 0.5)
    w = np.array([0.1, 0.0, 0.0])
    f = ap.update(R, w)
    M = mixer_matrix(DEFAULT_ROBOT, rotor_layout())[1:] @ f
    assert M[0] == pytest.approx(b[0] * (k * (0.1 - 0.02) - 0.1))
    assert M[1] == pytest.approx(b[1] * (k * (0.0 + 0.03) - 0.0))


def test_out_of_range_commands_are_clamped_and_reported(ap: DJIAutopilot) -> None:
    flown = ap.set_command(AutopilotCommand(1.7, roll=2.0, pitch=-2.0, yaw_rate=9.0, horizontal_mode="angle"))
    p = DEFAULT_SIM.autopilot
    assert flown.thrust_fraction == 1.0
    assert flown.roll == pytest.approx(p.max_tilt_cmd_rad) and flown.pitch == pytest.approx(-p.max_tilt_cmd_rad)
    assert flown.yaw_rate == pytest.approx(p.max_yaw_rate_cmd_rad_s)
    assert sum(ap.rejections.values()) == 4


def test_non_finite_commands_keep_the_last_good_value(ap: DJIAutopilot) -> None:
    ap.set_command(AutopilotCommand(0.4, roll=0.1))
    flown = ap.set_command(AutopilotCommand(math.nan, roll=math.inf, horizontal_mode="angle"))
    assert flown.thrust_fraction == 0.4 and flown.roll == 0.1
    assert ap.rejections["thrust_fraction: not finite"] == 1
    bad = ap.set_command(AutopilotCommand(0.4, horizontal_mode="sideways"))  # type: ignore[arg-type]
    assert bad.horizontal_mode == "angle"


def test_saturation_gives_up_yaw_first(ap: DJIAutopilot) -> None:
    f = ap.mix(300.0, np.array([0.0, 0.0, 30.0]))
    A = mixer_matrix(DEFAULT_ROBOT, rotor_layout())
    assert ap.saturated
    assert f.max() <= DEFAULT_ROBOT.airframe.rotor_max_thrust_n + 1e-9 and f.min() >= 0.0
    w = A @ f
    assert w[0] == pytest.approx(300.0, rel=1e-6)  # thrust kept
    assert 0.0 <= w[3] < 30.0  # yaw reduced
