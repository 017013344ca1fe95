"""The rigid-body model against Newton-Euler on point masses, free fall and the equilibrium."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from samavatar.compensation import nominal_tether_force
from samavatar.dynamics import (
    E3,
    RigidBody,
    applied_wrench,
    bias,
    forward_dynamics,
    hover_equilibrium,
    mass_matrix,
    torque_about_origin_B,
)
from samavatar.geometry import rotation_from_euler, skew
from samavatar.params import DEFAULT_ROBOT, POSES, G, ParameterError

from .conftest import random_q_lb, random_rotation


def _cloud_body(rng: np.random.Generator, n: int = 8) -> tuple[RigidBody, np.ndarray, np.ndarray]:
    r = rng.normal(scale=0.3, size=(n, 3))
    m = rng.uniform(0.5, 3.0, n)
    mass = m.sum()
    c = (m[:, None] * r).sum(0) / mass
    I = sum(mi * (ri @ ri * np.eye(3) - np.outer(ri, ri)) for mi, ri in zip(m, r, strict=True))
    return RigidBody(mass, c, I, np.array([0.0, 0.0, 0.8]), G), r, m


def test_mass_matrix_at_level_is_the_papers(rng: np.random.Generator) -> None:
    body = RigidBody.from_robot(random_q_lb(rng))
    m, c, I = body.mass_kg, body.com_B, body.inertia_O_B
    paper = np.block([[m * np.eye(3), -m * skew(c)], [m * skew(c), I]])
    np.testing.assert_allclose(mass_matrix(body), paper)
    w = rng.normal(size=3)
    np.testing.assert_allclose(
        bias(body, w), np.concatenate([-m * skew(w).T @ skew(w) @ c, skew(w) @ I @ w]), atol=1e-12
    )


def test_mass_matrix_is_symmetric_positive_definite(rng: np.random.Generator) -> None:
    for _ in range(20):
        body = RigidBody.from_robot(random_q_lb(rng))
        M = mass_matrix(body, random_rotation(rng))
        np.testing.assert_allclose(M, M.T, atol=1e-12)
        assert np.linalg.eigvalsh(M).min() > 0.0


def test_newton_euler_on_point_masses(rng: np.random.Generator) -> None:
    # Each point k: a_k = p'' + R (w' x r_k + w x (w x r_k)). Internal forces cancel, so the
    # net force is sum m_k a_k (world) and the net torque about O' is sum r_k x R^T m_k a_k.
    for _ in range(10):
        body, r, m = _cloud_body(rng)
        R, w = random_rotation(rng), rng.normal(size=3)
        p_dd, w_d = rng.normal(size=3), rng.normal(size=3)
        a = np.array([p_dd + R @ (np.cross(w_d, rk) + np.cross(w, np.cross(w, rk))) for rk in r])
        F = (m[:, None] * a).sum(0)
        tau = sum(np.cross(rk, R.T @ (mk * ak)) for rk, mk, ak in zip(r, m, a, strict=True))
        lhs = mass_matrix(body, R) @ np.concatenate([p_dd, w_d]) + bias(body, w, R)
        np.testing.assert_allclose(lhs, np.concatenate([F, tau]), atol=1e-10)


def test_free_fall_does_not_spin(rng: np.random.Generator) -> None:
    # gravity acts at the CoM: with nothing else, O' falls at g and the body does not rotate
    body = RigidBody.from_robot(random_q_lb(rng))
    p_dd, w_d = forward_dynamics(body, random_rotation(rng), np.zeros(3), 0.0, np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(p_dd, -G * E3, atol=1e-12)
    np.testing.assert_allclose(w_d, np.zeros(3), atol=1e-12)


def test_hover_equilibrium_has_zero_acceleration(rng: np.random.Generator) -> None:
    for q in (np.array(POSES["home"]), random_q_lb(rng)):
        body = RigidBody.from_robot(q)
        f_t = nominal_tether_force(DEFAULT_ROBOT.compensation)
        T, M = hover_equilibrium(body, f_t)
        p_dd, w_d = forward_dynamics(body, np.eye(3), np.zeros(3), T, M, f_t * E3)
        np.testing.assert_allclose(p_dd, np.zeros(3), atol=1e-12)
        np.testing.assert_allclose(w_d, np.zeros(3), atol=1e-12)


def test_hover_moment_pushes_back_against_a_forward_com() -> None:
    # the simulator's hover (tests/test_sim_tether.py) checks the thrust; here the moment's sign
    body = RigidBody.from_robot(POSES["home"])
    com_fwd = replace(body, com_B=body.com_B + np.array([0.02, 0.0, 0.0]))
    _, M = hover_equilibrium(com_fwd, 15.0 * G)
    assert M[1] < 0.0 and abs(M[0]) < 1e-9  # nose-up moment from the rotors, no roll


def test_tether_above_the_com_rights_a_tilt() -> None:
    # Tilted nose-down by 10 deg with a vertical tether at l above O': the tether torque
    # S(l e3) R^T F_t pitches the body back up (positive rate about y is nose-down in FLU)
    body = RigidBody.from_robot(np.zeros(12))
    R = rotation_from_euler(0.0, np.radians(10.0), 0.0)
    _, tau = applied_wrench(body, R, 0.0, np.zeros(3), 15 * G * E3)
    tau_gravity = -np.cross(body.com_B, R.T @ (body.mass_kg * G * E3))
    assert (tau - tau_gravity)[1] < 0.0


def test_external_force_at_the_hand() -> None:
    R = rotation_from_euler(0.1, -0.2, 0.3)
    hand_B = np.array([0.25, 0.18, -0.55])
    f_W = np.array([0.0, 0.0, 20.0])
    tau = torque_about_origin_B(f_W, hand_B, R)
    np.testing.assert_allclose(tau, np.cross(hand_B, R.T @ f_W))
    # a push straight through O' makes no torque
    np.testing.assert_allclose(torque_about_origin_B(R @ hand_B, hand_B, R), np.zeros(3), atol=1e-12)


def test_rigid_body_rejects_bad_inertia() -> None:
    with pytest.raises(ParameterError, match="symmetric positive definite"):
        RigidBody(10.0, np.zeros(3), -np.eye(3), np.zeros(3), G)
    with pytest.raises(ParameterError, match="mass_kg"):
        RigidBody(0.0, np.zeros(3), np.eye(3), np.zeros(3), G)
