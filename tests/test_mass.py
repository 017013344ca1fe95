"""Whole-body mass properties: identities, symmetry, an independent point-mass check."""

from __future__ import annotations

import numpy as np
import pytest

from samavatar.kinematics import mirror_arm_q
from samavatar.mass import MassModel, com, inertia, mass_properties
from samavatar.params import DEFAULT_ROBOT, POSES

from .conftest import random_q_lb


def test_total_mass() -> None:
    assert MassModel().mass_kg == pytest.approx(DEFAULT_ROBOT.total_mass_kg)
    assert mass_properties(np.zeros(12), DEFAULT_ROBOT.without_rod()).mass_kg == pytest.approx(16.7)
    assert DEFAULT_ROBOT.total_mass_kg == pytest.approx(24.0, abs=0.5)


def test_contract_shapes() -> None:
    assert com(POSES["home"]).shape == (3,)
    assert inertia(POSES["home"]).shape == (3, 3)
    with pytest.raises(ValueError, match="q_lb"):
        com(np.zeros(11))


def test_inertia_is_symmetric_positive_definite(rng: np.random.Generator) -> None:
    for _ in range(50):
        q = random_q_lb(rng)
        mp = mass_properties(q)
        for I in (mp.inertia_O_B, mp.inertia_com_B):
            np.testing.assert_allclose(I, I.T, atol=1e-12)
            eig = np.linalg.eigvalsh(I)
            assert eig.min() > 0.0
            # a rigid body's principal moments obey the triangle inequality
            assert eig[0] + eig[1] >= eig[2] - 1e-12


def test_mirror_pose_keeps_com_on_the_symmetry_plane(rng: np.random.Generator) -> None:
    for _ in range(20):
        q_left = random_q_lb(rng)[:5]
        q_head_pitch = rng.uniform(-1.5, 1.5)
        q = np.concatenate([q_left, mirror_arm_q(q_left), [0.0, q_head_pitch]])
        c = com(q)
        assert abs(c[1]) < 1e-12
        I = inertia(q)
        assert abs(I[0, 1]) < 1e-12 and abs(I[1, 2]) < 1e-12  # x-z plane symmetry


def test_arms_forward_move_com_forward() -> None:
    q = np.zeros(12)
    c0 = com(q)
    for arm in (slice(0, 5), slice(5, 10)):
        q[arm] = [0.0, 1.2, 0.0, 0.3, 0.0]
    c1 = com(q)
    assert c1[0] - c0[0] > 0.01  # centimetres forward
    assert abs(c1[1] - c0[1]) < 1e-12
    assert c1[2] > c0[2]  # the raised arms lift the CoM too


def test_one_arm_sideways_moves_com_sideways() -> None:
    q = np.zeros(12)
    q[0:5] = [np.pi / 3, 1.2, 0.0, 0.0, 0.0]  # left arm twisted outward then raised
    assert abs(com(q)[1] - com(np.zeros(12))[1]) > 1e-3


def test_rod_raises_the_com() -> None:
    q = np.array(POSES["home"])
    assert com(q)[2] > mass_properties(q, DEFAULT_ROBOT.without_rod()).com_B[2] + 0.1


def _point_cloud(model: MassModel, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Six point masses per body with the body's mass, CoM and central inertia exactly."""
    R, p = model.body_poses_B(q)
    pts, ms = [], []
    for k in range(len(model.masses)):
        m = model.masses[k]
        Ic = model.central_inertias_local[k]
        # second moments S_ii = (tr I)/2 - I_ii; six masses m/6 at +-s e_i give S_ii = m s_i^2 / 3
        S = 0.5 * np.trace(Ic) - np.diag(Ic)
        s = np.sqrt(3.0 * S / m)
        for i in range(3):
            for sign in (1.0, -1.0):
                local = np.zeros(3)
                local[i] = sign * s[i]
                pts.append(p[k] + R[k] @ local)
                ms.append(m / 6.0)
    return np.array(pts), np.array(ms)


def test_against_an_independent_point_mass_sum(rng: np.random.Generator) -> None:
    model = MassModel()
    for _ in range(10):
        q = random_q_lb(rng)
        pts, ms = _point_cloud(model, q)
        c_ref = (ms[:, None] * pts).sum(0) / ms.sum()
        I_ref = sum(m * (p @ p * np.eye(3) - np.outer(p, p)) for m, p in zip(ms, pts, strict=True))
        mp = model.evaluate(q)
        np.testing.assert_allclose(mp.com_B, c_ref, atol=1e-12)
        np.testing.assert_allclose(mp.inertia_O_B, I_ref, atol=1e-10)


def test_wrist_roll_leaves_the_com_unchanged() -> None:
    # the hand's CoM lies on the wrist axis, so turning the wrist moves no mass
    q = np.array(POSES["home"])
    q2 = q.copy()
    q2[4] += 1.0
    np.testing.assert_allclose(com(q), com(q2), atol=1e-12)


def test_frames_are_shared_for_one_configuration_and_recomputed_for_another(rng: np.random.Generator) -> None:
    model, fresh = MassModel(), MassModel()
    q = random_q_lb(rng)
    F = model.frames(q)
    assert model.frames(q.copy()) is F and not F.flags.writeable  # one forward kinematics per tick
    q[3] += 0.2  # the caller's array changes in place: the next call must see it
    np.testing.assert_array_equal(model.frames(q), fresh.frames(q))
    assert model.frames(q) is not F
