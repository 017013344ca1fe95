"""Counterweight, constant-force springs and force adjuster."""

from __future__ import annotations

import numpy as np
import pytest

from samavatar.compensation import (
    adjuster_force,
    counterweight_force,
    counterweight_tether_force,
    nominal_tether_force,
    spring_force,
    tether_force,
    tether_force_vector,
)
from samavatar.params import CompensationParams, G, ParameterError


def test_counterweight_at_rest_and_accelerating() -> None:
    assert counterweight_force(15.0) == pytest.approx(15.0 * G)
    assert counterweight_force(15.0, 0.7) == pytest.approx(15.0 * (G + 0.7))
    # the paper's |a_c| < 0.7 m/s^2 keeps F_t within 7 % of m_c g
    assert abs(counterweight_force(15.0, -0.7) / (15 * G) - 1) < 0.075


def test_springs_and_adjuster() -> None:
    assert spring_force(70.0) == pytest.approx(140.0)
    assert spring_force(70.0, 3) == pytest.approx(210.0)
    assert adjuster_force(100.0, 0.05, 0.05) == pytest.approx(100.0)
    assert adjuster_force(100.0, 0.10, 0.05) == pytest.approx(200.0)  # 2:1 doubles


def test_configured_generators() -> None:
    cw = CompensationParams()
    assert nominal_tether_force(cw) == pytest.approx(15 * G)
    springs = CompensationParams(kind="springs", spring_force_n=60.0)
    assert tether_force(springs) == pytest.approx(120.0)
    assert tether_force(springs, a_c_m_s2=3.0) == pytest.approx(120.0)  # springs have no inertia
    doubled = CompensationParams(r_c_m=0.10, r_t_m=0.05)
    assert nominal_tether_force(doubled) == pytest.approx(2 * 15 * G)


@pytest.mark.parametrize("ratio", [0.5, 1.0, 2.0])
def test_counterweight_inertia_through_the_adjuster(ratio: float) -> None:
    # The rope makes the counterweight's height x_c = -ratio * z (attachment height z).
    # Drive z(t) = A sin(w t), get x_c'' by finite differences, and the tension from
    # Newton on the counterweight: T_c = m (g + x_c''), F_t = ratio * T_c.
    m_c, A, w, h = 15.0, 0.05, 3.0, 1e-4
    for t in np.linspace(0.0, 2.0, 7):
        z = [A * np.sin(w * (t + k * h)) for k in (-1, 0, 1)]
        x_c = [-ratio * zi for zi in z]
        a_c = (x_c[2] - 2 * x_c[1] + x_c[0]) / h**2
        a_z = (z[2] - 2 * z[1] + z[0]) / h**2
        expected = ratio * m_c * (G + a_c)
        assert counterweight_tether_force(m_c, ratio, a_z) == pytest.approx(expected, rel=1e-6)


def test_tether_force_vector() -> None:
    f = tether_force_vector([0, 0, 1.0], [0.3, 0.0, 5.0], 100.0)
    assert np.linalg.norm(f) == pytest.approx(100.0)
    assert f[2] > 0 and f[0] > 0
    np.testing.assert_allclose(tether_force_vector([0, 0, 0], [0, 0, 2], 50.0), [0, 0, 50.0])
    with pytest.raises(ParameterError, match="a rope only pulls"):
        tether_force_vector([0, 0, 0], [0, 0, 1], -1.0)
    with pytest.raises(ValueError, match="coincide"):
        tether_force_vector([0, 0, 1], [0, 0, 1], 1.0)


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda: counterweight_force(-1.0), "counterweight mass m_c_kg"),
        (lambda: counterweight_force(15.0, float("nan")), "a_c_m_s2"),
        (lambda: spring_force(0.0), "spring force f_s_n"),
        (lambda: spring_force(10.0, 0), "n_springs"),
        (lambda: adjuster_force(10.0, 0.0, 1.0), "r_c_m"),
        (lambda: adjuster_force(10.0, 1.0, 0.0), "r_t_m"),
        (lambda: counterweight_tether_force(15.0, 0.0), "adjuster ratio"),
    ],
)
def test_bad_inputs_name_the_field(call: object, field: str) -> None:
    with pytest.raises(ParameterError, match=field):
        call()  # type: ignore[operator]
