"""Whole-body mass properties of SAM-A as functions of the torso configuration q_lb.

[paper] Sec. IV-B:

    m        = m_fb + m_rod + sum m_i
    c(q_lb)  = (m_fb p_fb + m_rod p_rod + sum m_i p_i(q_lb)) / m          (in {B})
    I_O'(q_lb) = I_fb + I_rod + sum I_i(q_lb)                             (about O', in {B})

where each I_i is body i's inertia about O' (its own central inertia rotated into {B}
plus the parallel-axis term). q_lb is (12,): left arm (5), right arm (5), head (2).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike

from samavatar.geometry import Array, as_vector
from samavatar.kinematics import DHChain, mount_transform
from samavatar.params import DEFAULT_ROBOT, Inertial, RobotParams


class MassBackend(Protocol):
    """What computes a mass model's frames and properties elsewhere (the C one:
    :class:`samavatar.control.native.NativeMass`)."""

    n_frames: int

    def frames(self, q: Array) -> Array: ...

    def evaluate(self, F: Array) -> Array: ...


# Where a body is attached: ("body", 0) is fixed in {B}; ("left_arm", i), ("right_arm", i)
# and ("head", i) are DH frame i of that chain (0 = the chain's base frame).
_FIXED = "body"


@dataclass(frozen=True)
class MassProperties:
    mass_kg: float
    com_B: Array  # (3,) CoM c in {B}
    inertia_O_B: Array  # (3, 3) about O', axes of {B}
    inertia_com_B: Array  # (3, 3) about the CoM, axes of {B}


class MassModel:
    """Precomputed body list of one robot; ``evaluate(q_lb)`` gives its mass properties."""

    def __init__(self, robot: RobotParams = DEFAULT_ROBOT) -> None:
        self.robot = robot
        attached: list[tuple[str, int, Inertial]] = [(_FIXED, 0, robot.airframe.inertial)]
        if robot.rod is not None:
            attached.append((_FIXED, 0, robot.rod.inertial))
        for side in ("left_arm", "right_arm"):
            attached.append((side, 0, robot.arm.shoulder_unit))
            attached.extend((side, i + 1, b) for i, b in enumerate(robot.arm.chain.inertials))
        attached.append(("head", 0, robot.head.base))
        attached.extend(("head", i + 1, b) for i, b in enumerate(robot.head.chain.inertials))
        self.names = [b.name for _, _, b in attached]
        self._where = [(chain, idx) for chain, idx, _ in attached]
        self.masses = np.array([b.mass_kg for _, _, b in attached])
        self._com_local = np.array([b.com_m for _, _, b in attached])
        self.central_inertias_local = np.array([np.diag(b.inertia_kgm2) for _, _, b in attached])
        self.mass_kg = float(self.masses.sum())
        n_arm = robot.arm.chain.dof + 1
        offsets = {_FIXED: 0, "left_arm": 1, "right_arm": 1 + n_arm, "head": 1 + 2 * n_arm}
        self._frame_index = np.array([offsets[chain] + idx for chain, idx in self._where])
        # all 12 joints' DH constants side by side, so one vectorised pass builds every link transform
        arm, head = DHChain.from_params(robot.arm.chain), DHChain.from_params(robot.head.chain)
        chains = (arm, arm, head)
        self._theta0 = np.concatenate([c._theta0 for c in chains])
        self._K0 = np.concatenate([c._K0 for c in chains])
        self._Kc = np.concatenate([c._Kc for c in chains])
        self._Ks = np.concatenate([c._Ks for c in chains])
        mounts = (robot.left_arm_mount, robot.right_arm_mount, robot.head_mount)
        # (first frame slot, first joint, joint count, mount transform) per chain
        self._chains = []
        slot, joint = 1, 0
        for c, mnt in zip(chains, mounts, strict=True):
            self._chains.append((slot, joint, c.dof, mount_transform(mnt)))
            slot += c.dof + 1
            joint += c.dof
        self._n_frames = slot
        self._n_joints = joint
        # frames 0..n of each arm in {B} (the mount, then its DH frames): the hand-force estimator's
        self.arm_frame_slots = np.array([np.arange(s, s + n + 1) for s, _, n, _ in self._chains[:2]])
        self._memo: tuple[list[float], Array] | None = None  # (q_lb as a list, frames) of the last call
        # the same frames and properties in C where the onboard stack asks for them
        # (samavatar.control.native.mass_model, through use_native); numpy otherwise
        self._native: MassBackend | None = None

    @property
    def native(self) -> bool:
        """Whether ``frames`` and ``evaluate`` run in C (the numpy reference otherwise)."""
        return self._native is not None

    @property
    def backend(self) -> MassBackend | None:
        """What runs ``frames`` and ``evaluate`` outside numpy (None: numpy)."""
        return self._native

    def use_native(self, backend: MassBackend) -> bool:
        """Run ``frames`` and ``evaluate`` through ``backend``, built from :meth:`native_constants`;
        refused (False, numpy goes on) where its frames are not this model's."""
        if backend.n_frames != self._n_frames:
            return False
        self._native = backend
        return True

    def native_constants(self) -> tuple[Array, Array]:
        """(ints, doubles): this model's bodies and chains as the C mass model takes them."""
        chains = [v for s, j, n, _ in self._chains for v in (s, j, n)]
        ints = np.array([len(self.masses), self._n_joints, len(self._chains), *chains, *self._frame_index])
        doubles = np.concatenate(
            [
                np.concatenate([m.ravel() for *_, m in self._chains]),
                self._theta0,
                self._K0.ravel(),
                self._Kc.ravel(),
                self._Ks.ravel(),
                self.masses,
                self._com_local.ravel(),
                self.central_inertias_local.ravel(),
                [self.mass_kg],
            ]
        )
        return ints, doubles

    def frames(self, q_lb: ArrayLike) -> Array:
        """(1 + 6 + 6 + 3, 4, 4): identity, then each chain's frames 0..n in {B} (read-only)."""
        memo = self._memo  # (a NaN never equals the memo's: it goes on to the check below)
        if (
            memo is not None
            and isinstance(q_lb, np.ndarray)
            and q_lb.shape == (self._n_joints,)
            and q_lb.tolist() == memo[0]
        ):
            return memo[1]  # the base law and the hand-force estimate of one tick share them
        q = as_vector("q_lb", q_lb, self._n_joints)
        if self._native is not None:
            F: Array = self._native.frames(q)
            F.flags.writeable = False
            self._memo = (q.tolist(), F)
            return F
        return self._frames_reference(q)

    def remember_frames(self, q_lb: Array, F: Array) -> None:
        """Keep frames computed elsewhere at q_lb (the C attitude law's) as the next call's memo."""
        self._memo = (np.asarray(q_lb, dtype=float).tolist(), F)

    def _frames_reference(self, q: Array) -> Array:
        theta = self._theta0 + q
        A = self._K0 + np.cos(theta)[:, None, None] * self._Kc + np.sin(theta)[:, None, None] * self._Ks
        F = np.empty((self._n_frames, 4, 4))
        F[0] = np.eye(4)
        for slot, joint, n, mount in self._chains:
            F[slot] = mount
            for i in range(n):
                np.matmul(F[slot + i], A[joint + i], out=F[slot + i + 1])
        F.flags.writeable = False  # shared with the next caller of the same q_lb
        self._memo = (q.tolist(), F)
        return F

    def body_poses_B(self, q_lb: ArrayLike) -> tuple[Array, Array]:
        """(n_bodies, 3, 3) rotations and (n_bodies, 3) CoM positions of every body in {B}."""
        T = self.frames(q_lb)[self._frame_index]
        R = T[:, :3, :3]
        p = np.einsum("kij,kj->ki", R, self._com_local) + T[:, :3, 3]
        return R, p

    def evaluate(self, q_lb: ArrayLike) -> MassProperties:
        if self._native is not None:
            out = self._native.evaluate(self.frames(q_lb))
            return MassProperties(
                self.mass_kg, out[0:3].copy(), out[3:12].reshape(3, 3).copy(), out[12:21].reshape(3, 3).copy()
            )
        return self.evaluate_reference(q_lb)

    def evaluate_reference(self, q_lb: ArrayLike) -> MassProperties:
        """``evaluate`` in numpy: the readable reference the C code follows."""
        R, p = self.body_poses_B(q_lb)
        mp = self.masses[:, None] * p
        c = mp.sum(axis=0) / self.mass_kg
        # rotated central inertias + parallel axis about O': sum m (|p|^2 I - p p^T)
        I_O = (R @ self.central_inertias_local @ R.transpose(0, 2, 1)).sum(axis=0)
        I_O += float(np.sum(mp * p)) * np.eye(3) - mp.T @ p
        I_O = 0.5 * (I_O + I_O.T)
        I_c = I_O - self.mass_kg * (float(c @ c) * np.eye(3) - np.outer(c, c))
        return MassProperties(self.mass_kg, c, I_O, I_c)


_DEFAULT_MODEL = MassModel(DEFAULT_ROBOT)


def com(q_lb: ArrayLike) -> Array:
    """c(q_lb): (3,) whole-body CoM in {B} for the default (rig) robot."""
    return _DEFAULT_MODEL.evaluate(q_lb).com_B


def inertia(q_lb: ArrayLike) -> Array:
    """I_O'(q_lb): (3, 3) whole-body inertia about O' in {B} for the default (rig) robot."""
    return _DEFAULT_MODEL.evaluate(q_lb).inertia_O_B


def mass_properties(q_lb: ArrayLike, robot: RobotParams = DEFAULT_ROBOT) -> MassProperties:
    """Mass, CoM and inertia of any robot variant (e.g. ``robot.without_rod()``)."""
    model = _DEFAULT_MODEL if robot is DEFAULT_ROBOT else MassModel(robot)
    return model.evaluate(q_lb)
