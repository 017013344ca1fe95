"""The tendon map F of eq. (2) and its pseudo-inverse."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from samavatar.params import ParameterError
from samavatar.tendons import (
    DEFAULT_RATIO,
    joints_from_motors,
    motors_from_joints,
    tendon_matrix,
    tendon_null_space,
    tendon_pinv,
)

ratios = st.floats(min_value=0.05, max_value=5.0)
angles = arrays(np.float64, 5, elements=st.floats(min_value=-3.2, max_value=3.2))


def test_default_ratio() -> None:
    assert pytest.approx(0.4375) == DEFAULT_RATIO


def test_matrix_is_eq_2() -> None:
    r = 0.5
    expected = np.array(
        [
            [1, 0, 0, 0, 0, 0],
            [0, r, -r, 0, 0, 0],
            [0, 0, r, -r, 0, 0],
            [0, 0, 0, 0, r, 0],
            [0, 0, 0, 0, 0, 1],
        ]
    )
    np.testing.assert_array_equal(tendon_matrix(r), expected)


@given(ratios)
def test_F_times_pinv_is_identity(r: float) -> None:
    np.testing.assert_allclose(tendon_matrix(r) @ tendon_pinv(r), np.eye(5), atol=1e-12)


@given(ratios)
def test_pinv_is_the_moore_penrose_inverse(r: float) -> None:
    F, P = tendon_matrix(r), tendon_pinv(r)
    np.testing.assert_allclose(P, np.linalg.pinv(F), atol=1e-12)
    proj = P @ F  # orthogonal projector onto the row space
    np.testing.assert_allclose(proj @ proj, proj, atol=1e-12)
    np.testing.assert_allclose(proj, proj.T, atol=1e-12)


@given(angles, ratios)
def test_joints_from_motors_inverts_motors_from_joints(q: np.ndarray, r: float) -> None:
    np.testing.assert_allclose(joints_from_motors(motors_from_joints(q, r), r), q, atol=1e-12)


@given(arrays(np.float64, 6, elements=st.floats(min_value=-10, max_value=10)), ratios)
def test_pinv_gives_the_minimum_norm_motor_solution(q_m: np.ndarray, r: float) -> None:
    q_a = joints_from_motors(q_m, r)
    best = motors_from_joints(q_a, r)
    assert np.linalg.norm(best) <= np.linalg.norm(q_m) + 1e-9
    # the minimum-norm solution has no component along the pretension direction
    assert abs(best @ tendon_null_space(r)) < 1e-9


def test_null_space_moves_no_joint() -> None:
    n = tendon_null_space()
    np.testing.assert_allclose(tendon_matrix() @ n, np.zeros(5), atol=1e-15)
    assert np.linalg.matrix_rank(tendon_matrix()) == 5


def test_elbow_differential() -> None:
    # pulling motor 3 alone opens elbow joint 2 and closes elbow joint 3 by the same r
    q_a = joints_from_motors([0, 0, 1.0, 0, 0, 0])
    np.testing.assert_allclose(q_a, [0, -DEFAULT_RATIO, DEFAULT_RATIO, 0, 0])


@pytest.mark.parametrize("r", [0.0, -0.4, float("nan"), float("inf")])
def test_bad_ratio_is_rejected(r: float) -> None:
    with pytest.raises(ParameterError, match="tendon ratio r"):
        tendon_matrix(r)
    with pytest.raises(ParameterError, match="tendon ratio r"):
        motors_from_joints(np.zeros(5), r)


def test_bad_shapes_are_rejected() -> None:
    with pytest.raises(ValueError, match=r"q_m \(motor angles\) must have shape \(6,\)"):
        joints_from_motors(np.zeros(5))
    with pytest.raises(ValueError, match=r"q_a \(joint angles\) must have shape \(5,\)"):
        motors_from_joints(np.zeros(6))
