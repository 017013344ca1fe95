"""DH chains against poses worked out by hand and Jacobians against finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from samavatar.geometry import (
    cross_rows,
    euler_from_rotation,
    quat_from_rotation,
    rot_x,
    rot_y,
    rot_z,
    rotation_from_axis_angle,
    rotation_from_euler,
    rotation_from_quat,
    skew,
)
from samavatar.kinematics import (
    ARM_DH,
    HEAD_DH,
    DHChain,
    frames_B,
    hand_poses_B,
    mirror_arm_q,
    mount_transform,
)
from samavatar.params import DEFAULT_ROBOT, POSES

from .conftest import random_q_lb, random_rotation

L2, L3, L5 = 0.110, 0.140, 0.220


def test_arm_straight_pose_by_hand() -> None:
    # q = 0: every link along z0, palm 0.47 m out; x5 = -y0, y5 = x0, z5 = z0
    T = ARM_DH.forward(np.zeros(5))
    expected = np.array([[0, 1, 0, 0], [-1, 0, 0, 0], [0, 0, 1, 0.47], [0, 0, 0, 1]], dtype=float)
    np.testing.assert_allclose(T, expected, atol=1e-12)


def test_arm_shoulder_joints_by_hand() -> None:
    # q2 = pi/2 swings the straight arm about x0 onto -y0; q1 = pi/2 then turns it onto +x0
    np.testing.assert_allclose(ARM_DH.forward([0, np.pi / 2, 0, 0, 0])[:3, 3], [0, -0.47, 0], atol=1e-12)
    np.testing.assert_allclose(ARM_DH.forward([np.pi / 2, np.pi / 2, 0, 0, 0])[:3, 3], [0.47, 0, 0], atol=1e-12)


@pytest.mark.parametrize("q", [(0.3, -0.2, 0.5), (1.2, -1.0, 0.1), (0.0, -1.5, 1.5)])
def test_arm_planar_elbow_by_hand(q: tuple[float, float, float]) -> None:
    # With q1 = q5 = 0 the elbow is a planar 3R chain in the y0-z0 plane
    a, b, c = q
    y = -(L2 * np.sin(a) + L3 * np.sin(a + b) + L5 * np.sin(a + b + c))
    z = L2 * np.cos(a) + L3 * np.cos(a + b) + L5 * np.cos(a + b + c)
    np.testing.assert_allclose(ARM_DH.forward([0, a, b, c, 0])[:3, 3], [0, y, z], atol=1e-12)


def test_wrist_only_turns_the_hand() -> None:
    T0 = ARM_DH.forward([0.1, 0.4, -0.3, 0.6, 0.0])
    T1 = ARM_DH.forward([0.1, 0.4, -0.3, 0.6, 1.0])
    np.testing.assert_allclose(T0[:3, 3], T1[:3, 3], atol=1e-12)
    np.testing.assert_allclose(T0[:3, 2], T1[:3, 2], atol=1e-12)  # about the hand axis z5


def test_head_by_hand() -> None:
    T = HEAD_DH.forward([0.0, 0.0])
    c, s = np.cos(0.52), np.sin(0.52)
    np.testing.assert_allclose(T[:3, 3], [0, 0.094 * c, 0.056 + 0.094 * s], atol=1e-12)
    np.testing.assert_allclose(T[:3, 0], [0, c, s], atol=1e-12)
    # in the body frame the head link points forward and 0.52 rad down
    T_B = mount_transform(DEFAULT_ROBOT.head_mount) @ T
    direction = T_B[:3, 0]
    assert direction[0] > 0.8 and direction[2] == pytest.approx(-s)


def test_head_joint_axes_in_body() -> None:
    f = frames_B(np.zeros(12))
    np.testing.assert_allclose(f.head[0][:3, 2], [0, 0, -1])  # yaw axis: along body z (down)
    np.testing.assert_allclose(f.head[1][:3, 2], [0, 1, 0], atol=1e-12)  # pitch axis: body y


def _fd_jacobian(chain: DHChain, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    J = np.zeros((6, chain.dof))
    T = chain.forward(q)
    for i in range(chain.dof):
        dq = np.zeros(chain.dof)
        dq[i] = h
        Tp, Tm = chain.forward(q + dq), chain.forward(q - dq)
        J[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T[:3, :3].T  # = S(w)
        J[3:, i] = [dR[2, 1], dR[0, 2], dR[1, 0]]
    return J


@pytest.mark.parametrize("chain", [ARM_DH, HEAD_DH], ids=["arm", "head"])
def test_jacobian_matches_finite_differences(chain: DHChain, rng: np.random.Generator) -> None:
    for _ in range(25):
        q = rng.uniform(-np.pi, np.pi, chain.dof)
        np.testing.assert_allclose(chain.jacobian(q), _fd_jacobian(chain, q), atol=1e-7)


def test_point_jacobian_matches_finite_differences(rng: np.random.Generator) -> None:
    q = rng.uniform(-1, 1, 5)
    point = np.array([-0.05, 0.01, 0.02])
    for frame in range(6):
        J = ARM_DH.position_jacobian_at(q, frame, point)
        h = 1e-6
        for i in range(5):
            dq = np.zeros(5)
            dq[i] = h
            Tp, Tm = ARM_DH.frames(q + dq)[frame], ARM_DH.frames(q - dq)[frame]
            fd = (Tp[:3, :3] @ point + Tp[:3, 3] - Tm[:3, :3] @ point - Tm[:3, 3]) / (2 * h)
            np.testing.assert_allclose(J[:, i], fd, atol=1e-8)


def test_last_point_jacobian_is_the_geometric_one(rng: np.random.Generator) -> None:
    q = rng.uniform(-1, 1, 5)
    np.testing.assert_allclose(ARM_DH.position_jacobian_at(q, 5, [0, 0, 0]), ARM_DH.jacobian(q)[:3])


def test_frames_are_rigid_transforms(rng: np.random.Generator) -> None:
    for T in ARM_DH.frames(rng.uniform(-1, 1, 5)):
        R = T[:3, :3]
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)


def test_hands_hang_below_and_in_front_at_home() -> None:
    left, right = hand_poses_B(POSES["home"])
    assert left[2, 3] < -0.4 and left[0, 3] > 0.1 and left[1, 3] > 0.0
    np.testing.assert_allclose(right[:3, 3], left[:3, 3] * [1, -1, 1], atol=1e-12)


def test_mirror_pose_is_mirror_image(rng: np.random.Generator) -> None:
    M = np.diag([1.0, -1.0, 1.0])
    for _ in range(10):
        q_left = random_q_lb(rng)[:5]
        q = np.concatenate([q_left, mirror_arm_q(q_left), [0, 0]])
        f = frames_B(q)
        for TL, TR in zip(f.left_arm, f.right_arm, strict=True):
            np.testing.assert_allclose(TR[:3, 3], M @ TL[:3, 3], atol=1e-12)


@pytest.mark.parametrize("bad", [np.zeros(4), np.zeros((5, 1)), [0, 0, 0, 0, np.nan]])
def test_bad_joint_vector_is_rejected(bad: object) -> None:
    with pytest.raises(ValueError, match="arm joint vector q"):
        ARM_DH.forward(bad)  # type: ignore[arg-type]


def test_bad_q_lb_is_rejected() -> None:
    with pytest.raises(ValueError, match=r"q_lb must have shape \(12,\)"):
        frames_B(np.zeros(10))


def test_rotation_helpers_round_trip(rng: np.random.Generator) -> None:
    for _ in range(20):
        R = random_rotation(rng)
        np.testing.assert_allclose(rotation_from_quat(quat_from_rotation(R)), R, atol=1e-12)
        phi, theta, psi = euler_from_rotation(R)
        np.testing.assert_allclose(rotation_from_euler(phi, theta, psi), R, atol=1e-12)
    v, w = rng.normal(size=3), rng.normal(size=3)
    np.testing.assert_allclose(skew(v) @ w, np.cross(v, w))
    with pytest.raises(ValueError, match="non-zero"):
        rotation_from_quat([0, 0, 0, 0])


def test_axis_angle_rotation_matches_the_elementary_ones(rng: np.random.Generator) -> None:
    for a in rng.uniform(-np.pi, np.pi, 5):
        for e, R in (((1, 0, 0), rot_x(a)), ((0, 2, 0), rot_y(a)), ((0, 0, 0.5), rot_z(a))):
            np.testing.assert_allclose(rotation_from_axis_angle(e, a), R, atol=1e-12)
    u = rng.normal(size=3)
    np.testing.assert_allclose(rotation_from_axis_angle(u, 0.7) @ u, u, atol=1e-12)  # the axis stays put
    with pytest.raises(ValueError, match="axis"):
        rotation_from_axis_angle([0, 0, 0], 1.0)


def test_cross_rows_is_numpys_cross_for_vectors_rows_and_broadcasts(rng: np.random.Generator) -> None:
    a, b = rng.normal(size=3), rng.normal(size=3)
    np.testing.assert_array_equal(cross_rows(a, b), np.cross(a, b))  # two vectors: the Python-float path
    A, B = rng.normal(size=(4, 3)), rng.normal(size=(2, 4, 3))
    np.testing.assert_array_equal(cross_rows(A, B), np.cross(A, B))
    np.testing.assert_array_equal(cross_rows(a, B), np.cross(a, B))
    ints, f32 = np.array([1, 2, 3]), np.array([0.1, -2.0, 0.5], dtype=np.float32)
    for x, y in ((ints, np.array([4, 5, 6])), (f32, f32[::-1].copy())):  # not float64: the array path
        out = cross_rows(x, y)
        assert out.dtype == np.float64 and out.shape == (3,)
        np.testing.assert_allclose(out, np.cross(x, y), rtol=1e-6)
