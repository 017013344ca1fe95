"""The whole-body attitude gains (samavatar.control.design) against the maths they come from."""

from __future__ import annotations

import math

import numpy as np
import pytest

from samavatar.control.base import BaseController, ControllerModel
from samavatar.control.design import delay_margin_s, linearised_axis, lqr_pd
from samavatar.mass import MassModel
from samavatar.params import DEFAULT_CONTROL, DEFAULT_ROBOT, POSES, ParameterError

P = DEFAULT_CONTROL.base
F_T = ControllerModel.nominal().tether_force_n
L_ATTACH = DEFAULT_ROBOT.tether_attach_height_m
TAU = DEFAULT_ROBOT.airframe.rotor_time_constant_s


@pytest.mark.parametrize("axis", [0, 1])
def test_the_linearised_stiffness_is_the_ropes_pull_over_the_inertia(axis: int) -> None:
    # the rope pulls F_t at l above O'; tilted by a small angle, its attachment moves l a sideways
    # and the rope to the pulley L above leans back by l a / L: a restoring torque F_t l (1 + l/L) a
    A, B = linearised_axis(DEFAULT_ROBOT, F_T, P.tether_length_m, axis)
    inertia = MassModel(DEFAULT_ROBOT).evaluate(np.array(POSES["home"])).inertia_O_B[axis, axis]
    k = F_T * L_ATTACH * (1.0 + L_ATTACH / P.tether_length_m)
    assert -A[1, 0] == pytest.approx(k / inertia, rel=0.02)  # the CoM's 1.6 cm couple the rest
    assert B[1] == pytest.approx(1.0 / inertia, rel=0.02)
    assert abs(A[1, 1]) < 1e-6 and A[0, 1] == 1.0  # at rest nothing damps it


def test_lqr_gains_satisfy_kalmans_return_difference_inequality() -> None:
    # single-input LQR: |1 + K (jw - A)^-1 B| >= 1 at every frequency, and A - B K is stable
    A, B = linearised_axis(DEFAULT_ROBOT, F_T, P.tether_length_m, 1)
    K2, B2 = lqr_pd(A, B, math.radians(1.0), math.radians(10.0), 3.0)
    K = np.array([K2, B2]) / B[1]
    assert np.all(np.linalg.eigvals(A - np.outer(B, K)).real < 0.0)
    for w in np.logspace(-2, 3, 400):
        loop = K @ np.linalg.solve(1j * w * np.eye(2) - A, B)
        assert abs(1.0 + loop) >= 1.0 - 1e-9, w


def _pade_poly(delay: float, n: int = 6) -> tuple[np.ndarray, np.ndarray]:
    c = [
        math.factorial(2 * n - k)
        * math.factorial(n)
        / (math.factorial(2 * n) * math.factorial(k) * math.factorial(n - k))
        for k in range(n + 1)
    ]
    num = np.array([c[k] * (-delay) ** k for k in range(n, -1, -1)])
    den = np.array([c[k] * delay**k for k in range(n, -1, -1)])
    return num, den


def _stable_with_delay(A: np.ndarray, K2: float, B2: float, delay: float) -> bool:
    # 1 + (B2 s + K2) e^{-s d} / ((tau s + 1)(s^2 + k)) = 0, the delay as a Pade approximant
    num, den = _pade_poly(delay)
    plant = np.polymul([TAU, 1.0], [1.0, -A[1, 1], -A[1, 0]])
    poly = np.polyadd(np.polymul(plant, den), np.polymul([B2, K2], num))
    return bool(np.all(np.roots(poly).real < 0.0))


def test_the_delay_margin_is_where_the_delayed_loop_loses_stability() -> None:
    A, _ = linearised_axis(DEFAULT_ROBOT, F_T, P.tether_length_m, 1)
    for K2, B2 in ((30.0, 11.0), (36.0, 9.0), (10.0, 6.0)):
        dm = delay_margin_s(A, K2, B2, TAU)
        assert _stable_with_delay(A, K2, B2, 0.95 * dm), (K2, B2, dm)
        assert not _stable_with_delay(A, K2, B2, 1.05 * dm), (K2, B2, dm)


def test_whole_body_flies_the_designed_gains_with_the_margin_it_asks_for() -> None:
    wb = BaseController(ControllerModel.nominal(), "whole-body")
    assert wb.designs is not None
    need = P.lqr_delay_margin_factor * DEFAULT_CONTROL.estimation.command_delay_s
    for axis, d in enumerate(wb.designs):
        assert (wb._K2[axis], wb._B2[axis]) == (d.K2, d.B2)
        assert d.delay_margin_s == pytest.approx(need, rel=0.01)  # the largest budget that keeps it
        A, B = linearised_axis(DEFAULT_ROBOT, F_T, P.tether_length_m, axis)
        # a budget 10 % larger would leave less than the margin asked for
        assert (
            delay_margin_s(A, *lqr_pd(A, B, P.lqr_tilt_max_rad, P.lqr_rate_max_rad_s, 1.1 * d.moment_budget_nm), TAU)
            < need
        )
        assert 10.0 < d.K2 < 100.0 and 5.0 < d.B2 < 30.0  # the same range as the paper's law (36, 9)
    # the paper's law keeps the paper's gains; "paper" asks whole-body for them too
    assert BaseController(ControllerModel.nominal(), "proposed").designs is None
    from dataclasses import replace

    paper = BaseController(ControllerModel.nominal(), "whole-body", replace(P, whole_body_gains="paper"))
    assert paper.designs is None and tuple(paper._K2) == P.K2
    with pytest.raises(ParameterError, match="whole_body_gains"):
        replace(P, whole_body_gains="hand")
