"""Standard-DH kinematic chains of the arms ([paper] Table II) and head (Table III).

A :class:`DHChain` maps joint angles q to the pose of its last frame in the chain's
base frame {0} (``forward``) and gives the 6 x n geometric Jacobian there
(``jacobian``: rows [linear velocity; angular velocity] of the last frame's origin).
Mount transforms (``params.Mount``) place each chain's base frame in the body frame {B}.

``ARM_DH`` and ``HEAD_DH`` are the chains of the default robot; ``frames_B`` gives every
link frame of the whole torso in {B} for a 12-joint configuration q_lb.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from samavatar.geometry import Array, as_vector, cross_rows
from samavatar.params import DEFAULT_ROBOT, ChainParams, DHLink, Mount, RobotParams


def dh_transform(link: DHLink, q: float) -> Array:
    """T_{i-1,i} = Rz(theta) Tz(d) Tx(a) Rx(alpha), theta = theta_offset + q."""
    theta = link.theta_offset_rad + float(q)
    ct, st = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(link.alpha_rad), math.sin(link.alpha_rad)
    return np.array(
        [
            [ct, -st * ca, st * sa, link.a_m * ct],
            [st, ct * ca, -ct * sa, link.a_m * st],
            [0.0, sa, ca, link.d_m],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


@dataclass(frozen=True)
class DHChain:
    """A serial chain of revolute joints described by standard DH rows."""

    name: str
    links: tuple[DHLink, ...]
    _theta0: Array = field(init=False, repr=False, compare=False)
    _K0: Array = field(init=False, repr=False, compare=False)
    _Kc: Array = field(init=False, repr=False, compare=False)
    _Ks: Array = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        # T(theta) = K0 + cos(theta) Kc + sin(theta) Ks per link, built once (the chain is frozen)
        n = len(self.links)
        K0, Kc, Ks = np.zeros((n, 4, 4)), np.zeros((n, 4, 4)), np.zeros((n, 4, 4))
        for i, lk in enumerate(self.links):
            ca, sa = math.cos(lk.alpha_rad), math.sin(lk.alpha_rad)
            Kc[i, 0, 0], Kc[i, 1, 1], Kc[i, 1, 2], Kc[i, 0, 3] = 1.0, ca, -sa, lk.a_m
            Ks[i, 1, 0], Ks[i, 0, 1], Ks[i, 0, 2], Ks[i, 1, 3] = 1.0, -ca, sa, lk.a_m
            K0[i, 2, 1], K0[i, 2, 2], K0[i, 2, 3], K0[i, 3, 3] = sa, ca, lk.d_m, 1.0
        object.__setattr__(self, "_theta0", np.array([lk.theta_offset_rad for lk in self.links]))
        object.__setattr__(self, "_K0", K0)
        object.__setattr__(self, "_Kc", Kc)
        object.__setattr__(self, "_Ks", Ks)

    @classmethod
    def from_params(cls, chain: ChainParams) -> DHChain:
        return cls(chain.name, chain.links)

    @property
    def dof(self) -> int:
        return len(self.links)

    def _q(self, q: ArrayLike) -> Array:
        return as_vector(f"{self.name} joint vector q", q, self.dof)

    def frames(self, q: ArrayLike) -> Array:
        """(n+1, 4, 4): T_00 = I, T_01, ..., T_0n, every frame in the base frame."""
        theta = self._theta0 + self._q(q)
        # every entry of a DH transform is a constant or a constant times cos/sin theta
        A = self._K0 + np.cos(theta)[:, None, None] * self._Kc + np.sin(theta)[:, None, None] * self._Ks
        out = np.empty((self.dof + 1, 4, 4))
        out[0] = np.eye(4)
        for i in range(self.dof):
            np.matmul(out[i], A[i], out=out[i + 1])
        return out

    def forward(self, q: ArrayLike) -> Array:
        """(4, 4) pose of the last frame in the base frame."""
        T: Array = self.frames(q)[-1]
        return T

    def jacobian(self, q: ArrayLike) -> Array:
        """(6, n) geometric Jacobian of the last frame, in the base frame.

        Column i: [z_{i} x (p_n - p_{i}); z_{i}] with z_i, p_i of frame i (joint i+1's axis).
        """
        return self.jacobian_from_frames(self.frames(q))

    def jacobian_from_frames(self, T: Array) -> Array:
        """The geometric Jacobian from ``frames(q)`` already computed (saves a second pass)."""
        z = T[:-1, :3, 2]
        J = np.empty((6, self.dof))
        J[:3] = cross_rows(z, T[-1, :3, 3] - T[:-1, :3, 3]).T
        J[3:] = z.T
        return J

    def position_jacobian_at(self, q: ArrayLike, frame: int, point: ArrayLike) -> Array:
        """(3, n) Jacobian of a point fixed in link ``frame`` (given in that frame's coords).

        Joints after ``frame`` do not move the point, so their columns are zero.
        """
        T = self.frames(q)
        if not 0 <= frame <= self.dof:
            raise ValueError(f"frame must be in [0, {self.dof}], got {frame}")
        p = T[frame, :3, :3] @ as_vector("point", point, 3) + T[frame, :3, 3]
        J = np.zeros((3, self.dof))
        if frame:
            J[:, :frame] = cross_rows(T[:frame, :3, 2], p - T[:frame, :3, 3]).T
        return J


def mount_transform(mount: Mount) -> Array:
    """(4, 4) T_B0 of a chain's base frame in the body frame."""
    T = np.eye(4)
    T[:3, :3] = np.asarray(mount.R_B0, dtype=np.float64)
    T[:3, 3] = mount.p_B
    return T


ARM_DH = DHChain.from_params(DEFAULT_ROBOT.arm.chain)
"""The arm chain of Table II (both arms use it, each through its own mount)."""

HEAD_DH = DHChain.from_params(DEFAULT_ROBOT.head.chain)
"""The head chain of Table III."""


def split_q_lb(q_lb: ArrayLike, robot: RobotParams = DEFAULT_ROBOT) -> tuple[Array, Array, Array]:
    """q_lb (12,) -> (left arm (5,), right arm (5,), head (2,))."""
    q = as_vector("q_lb", q_lb, robot.n_joints)
    n = robot.arm.chain.dof
    return q[:n], q[n : 2 * n], q[2 * n :]


MIRROR_SIGNS = np.array([-1.0, 1.0, 1.0, 1.0, -1.0])  # mirror_arm_q as a product (exact: a sign flip)


def mirror_arm_q(q_arm: ArrayLike) -> Array:
    """The joint vector that puts the other arm in the mirror pose about the body x-z plane.

    Both arms share one DH chain and mount rotation; reflecting across the plane normal
    to the elbow axes keeps the elbow angles and negates the two twists q1 and q5
    (``q * MIRROR_SIGNS`` for a vector already checked).
    """
    q: Array = as_vector("q_arm", q_arm, 5) * MIRROR_SIGNS
    return q


@dataclass(frozen=True)
class TorsoFrames:
    """Every link frame of the torso in {B} for one q_lb."""

    left_arm: Array  # (6, 4, 4): arm base frame, then frames 1..5
    right_arm: Array
    head: Array  # (3, 4, 4)


def frames_B(q_lb: ArrayLike, robot: RobotParams = DEFAULT_ROBOT) -> TorsoFrames:
    q_left, q_right, q_head = split_q_lb(q_lb, robot)
    if robot is DEFAULT_ROBOT:
        arm, head = ARM_DH, HEAD_DH
    else:
        arm, head = DHChain.from_params(robot.arm.chain), DHChain.from_params(robot.head.chain)
    return TorsoFrames(
        left_arm=mount_transform(robot.left_arm_mount) @ arm.frames(q_left),
        right_arm=mount_transform(robot.right_arm_mount) @ arm.frames(q_right),
        head=mount_transform(robot.head_mount) @ head.frames(q_head),
    )


def hand_poses_B(q_lb: ArrayLike, robot: RobotParams = DEFAULT_ROBOT) -> tuple[Array, Array]:
    """(4, 4) poses of the left and right palm (arm frame 5) in the body frame."""
    f = frames_B(q_lb, robot)
    return f.left_arm[-1], f.right_arm[-1]
