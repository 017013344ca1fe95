"""Arm control ([paper] Sec. V-A-2): weighted-pseudo-inverse CLIK, then the tendon map.

    dq_ad = J_w^+ K (x_d - x_e),   J_w^+ = W^-1 J^T (J W^-1 J^T + lambda^2 I)^-1
    q_ad(t_k+1) = q_ad(t_k) + dq_ad(t_k) dt,   q_md = F^+ q_ad

x is the palm position in the arm's base frame (the paper's task). ``task="pose"`` adds the
orientation error, as in the authors' code, but as a second task in what the position task
leaves free (a 5-DoF arm cannot reach every pose; the position comes first).
lambda = 0 gives the paper's formula exactly; it grows (damped least squares) only when the
smallest singular value of J falls under ``sigma_damp``, so that the solution stays bounded
at and near singularities.

W = diag(w1, 1, 1, 1, 1) changes with the configuration: w1 = ``w1_far`` away from the
straight-arm singularity and rises to ``w1_singular`` as the smallest singular value of
the position Jacobian falls below ``sigma_blend``. Near the straight (hanging) arm only the
shoulder twist q1 can move the palm sideways, through a lever that vanishes; without the
weight the solution spins q1; with it the elbow takes the motion.

Joint limits hold: a joint at a limit whose velocity would push it further is taken out of
the solve (its column removed) and the others solve the task; then joint speeds are
capped and the integrated q is clipped to the limits.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from samavatar.cbuild import BuildError
from samavatar.control import native as native_mod
from samavatar.geometry import Array, as_vector, cross_rows
from samavatar.kinematics import DHChain
from samavatar.params import DEFAULT_CONTROL, DEFAULT_ROBOT, ClikParams, RobotParams
from samavatar.tendons import tendon_pinv

ArmTask = Literal["position", "pose"]
DQ_EPS = 1e-12  # [rad/s] joint speeds this small neither push into a limit nor away from it


def orientation_error(R: Array, R_d: Array) -> Array:
    """(3,) rotation vector-like error taking R to R_d (in the base frame), 0.5 sum r_i x r_di."""
    out: Array = 0.5 * cross_rows(R.T, R_d.T).sum(axis=0)
    return out


def weighted_pinv(J: Array, W_inv_diag: Array, damping: float = 0.0) -> Array:
    """J_w^+ = W^-1 J^T (J W^-1 J^T + damping^2 I)^-1 for a diagonal W, computed by SVD.

    With W^-1/2 J^T's SVD the same matrix is W^-1/2 V diag(s / (s^2 + damping^2)) U^T, which
    also covers a task with more rows than the arm has joints (the 6-D pose of a 5-DoF arm),
    where J W^-1 J^T is singular: directions with s ~ 0 are dropped.
    """
    if (J.shape[0] <= J.shape[1] and damping > 0.0) or J.shape[0] < J.shape[1]:
        JW = J * W_inv_diag  # J W^-1: the closed form when the task is no larger than the arm
        A = JW @ J.T + (damping**2) * np.eye(J.shape[0])
        try:
            closed = np.asarray(np.linalg.solve(A, JW).T, dtype=np.float64)
            if np.all(np.isfinite(closed)):
                return closed
        except np.linalg.LinAlgError:
            pass
    w_half = np.sqrt(W_inv_diag)
    U, sv, Vt = np.linalg.svd(J * w_half, full_matrices=False)
    keep = sv > 1e-9
    gain = np.zeros_like(sv)
    gain[keep] = sv[keep] / (sv[keep] ** 2 + damping**2)
    pinv: Array = (w_half[:, None] * Vt.T) @ (gain[:, None] * U.T)
    return pinv


class ArmClik:
    """CLIK of one arm. Holds the joint reference q_ad it integrates."""

    def __init__(
        self,
        robot: RobotParams = DEFAULT_ROBOT,
        params: ClikParams = DEFAULT_CONTROL.clik,
        dt_s: float = 0.01,
        task: ArmTask = "position",
        native: bool | None = None,
    ) -> None:
        if task not in ("position", "pose"):
            raise ValueError(f"arm task must be 'position' or 'pose', got {task!r}")
        if not dt_s > 0.0:
            raise ValueError(f"dt_s must be > 0, got {dt_s}")
        self.chain = DHChain.from_params(robot.arm.chain)
        self.p = params
        self.dt = dt_s
        self.task: ArmTask = task
        self.q_min = np.array(robot.arm.chain.q_min_rad)
        self.q_max = np.array(robot.arm.chain.q_max_rad)
        self.F_pinv = tendon_pinv(robot.arm.tendons.ratio)
        self.q = np.zeros(5)
        self.last_sigma_min = 0.0
        self.last_w1 = params.w1_far
        self.last_damping = 0.0
        # the same velocity in C (samavatar.control.native); None: where it builds
        self._native = _native_clik(self) if native is not False else None
        if native and self._native is None:
            raise BuildError("the native CLIK is not available here")

    @property
    def native(self) -> bool:
        """Whether ``velocity`` runs in C (the numpy reference otherwise)."""
        return self._native is not None

    def reset(self, q: ArrayLike) -> None:
        # np.clip's result at a third of its cost (every tick of joint-target driving resets)
        self.q = np.minimum(np.maximum(as_vector("q_arm", q, 5), self.q_min), self.q_max)

    def weight_w1(self, sigma_min: float) -> float:
        """w1 as a function of the position Jacobian's smallest singular value."""
        p = self.p
        if sigma_min >= p.sigma_blend:
            return p.w1_far
        s = max(sigma_min, 0.0) / p.sigma_blend
        return p.w1_singular + (p.w1_far - p.w1_singular) * s

    def damping(self, sigma_min: float) -> float:
        p = self.p
        if sigma_min >= p.sigma_damp:
            return 0.0
        return p.damping_max * float(np.sqrt(1.0 - (sigma_min / p.sigma_damp) ** 2))

    def velocity(self, x_d: ArrayLike, R_d: ArrayLike | None = None) -> Array:
        """dq_ad for the current q toward x_d (and R_d for the pose task), limits respected."""
        xd = as_vector("x_d", x_d, 3)
        pose = self.task == "pose"
        if pose and R_d is None:
            raise ValueError("the pose task needs R_d")
        nat = self._native
        if nat is not None and nat.velocity(self.q, xd, R_d, pose):
            d = nat.diag
            self.last_sigma_min, self.last_w1, self.last_damping = float(d[0]), float(d[1]), float(d[2])
            return nat.dq.copy()
        return self.velocity_reference(xd, R_d)

    def velocity_reference(self, x_d: ArrayLike, R_d: ArrayLike | None = None) -> Array:
        """``velocity`` in numpy: the readable reference the C code follows."""
        xd = as_vector("x_d", x_d, 3)
        frames = self.chain.frames(self.q)
        T = frames[-1]
        J_full = self.chain.jacobian_from_frames(frames)
        e_pos = self.p.k_position * (xd - T[:3, 3])
        sigma = float(np.linalg.svd(J_full[:3], compute_uv=False)[-1])
        if self.task == "pose":
            if R_d is None:
                raise ValueError("the pose task needs R_d")
            e = np.concatenate([e_pos, self.p.k_orientation * orientation_error(T[:3, :3], np.asarray(R_d))])
            J = J_full
        else:
            e, J = e_pos, J_full[:3]
        w1 = self.weight_w1(sigma)
        lam = self.damping(sigma)
        self.last_sigma_min, self.last_w1, self.last_damping = sigma, w1, lam
        w_inv = np.ones(5)
        w_inv[0] = 1.0 / w1
        active = np.ones(5, dtype=bool)
        dq = np.zeros(5)
        for _ in range(5):  # take joints off that would leave their range, then solve again
            dq = np.zeros(5)
            if self.task == "pose":
                dq[active] = self._prioritised(J[:, active], w_inv[active], lam, e)
            else:
                dq[active] = weighted_pinv(J[:, active], w_inv[active], lam) @ e
            # a speed within rounding of zero (the wrist roll's, for the position) pushes nowhere:
            # its sign is the solver's rounding, and taking the joint off on it would not be
            m, eps = self.p.limit_margin_rad, DQ_EPS
            blocked = active & (((self.q <= self.q_min + m) & (dq < -eps)) | ((self.q >= self.q_max - m) & (dq > eps)))
            if not blocked.any():
                break
            active &= ~blocked
            if not active.any():
                return np.zeros(5)
        top = float(np.abs(dq).max())
        if top > self.p.max_joint_speed_rad_s:
            dq *= self.p.max_joint_speed_rad_s / top  # keep the direction
        return dq

    def _prioritised(self, J: Array, w_inv: Array, lam: float, e: Array) -> Array:
        """Position first, orientation in what the position leaves free (task priority).

        dq = J_p^+ e_p + N (J_o N)^+ (e_o - J_o J_p^+ e_p), N = I - J_p^+ J_p. A 5-DoF arm cannot
        hold every palm pose; this way the palm goes where it is sent and the two joints the
        position does not need (wrist pitch and roll, mostly) turn the hand as near the
        orientation target as they can. A 6-D least-squares solve instead trades position
        for orientation: a fixed orientation target then locks the shoulder twist and the
        palm cannot move sideways.
        """
        Jp, Jo = J[:3], J[3:]
        Jp_pinv = weighted_pinv(Jp, w_inv, lam)
        dq1 = Jp_pinv @ e[:3]
        N = -(Jp_pinv @ Jp)
        N.flat[:: J.shape[1] + 1] += 1.0  # I - J_p^+ J_p
        JoN = Jo @ N
        dq2 = N @ weighted_pinv(JoN, np.ones(J.shape[1]), self.p.damping_max) @ (e[3:] - Jo @ dq1)
        out: Array = dq1 + dq2
        return out

    def step(self, x_d: ArrayLike, R_d: ArrayLike | None = None) -> Array:
        """One control period: integrate dq_ad and return the new q_ad (5,)."""
        dq = self.velocity(x_d, R_d)
        self.q = np.minimum(np.maximum(self.q + dq * self.dt, self.q_min), self.q_max)  # np.clip, cheaper
        out: Array = self.q.copy()
        return out

    def motors(self, q_ad: ArrayLike | None = None) -> Array:
        """q_md = F^+ q_ad (6,)."""
        q = self.q if q_ad is None else as_vector("q_ad", q_ad, 5)
        out: Array = self.F_pinv @ q
        return out

    def pose(self, q: ArrayLike | None = None) -> Array:
        """The palm's pose (4, 4) in the arm base frame at q (default: the current reference);
        ``chain.forward`` in C where the CLIK runs there."""
        q = self.q if q is None else as_vector("q", q, 5)
        if self._native is not None:
            return self._native.pose(q)
        return self.chain.forward(q)

    def palm(self, q: ArrayLike | None = None) -> Array:
        """Palm position in the arm base frame at q (default: the current reference)."""
        return np.array(self.pose(q)[:3, 3])


def _native_clik(arm: ArmClik) -> native_mod.NativeClik | None:
    """The C twin of ``arm``'s velocity, or None where the library does not build (said once)."""
    if arm.chain.dof != 5 or not native_mod.available():
        return None
    c, p = arm.chain, arm.p
    gains = [
        p.k_position,
        p.k_orientation,
        p.sigma_blend,
        p.w1_far,
        p.w1_singular,
        p.sigma_damp,
        p.damping_max,
        p.limit_margin_rad,
        p.max_joint_speed_rad_s,
    ]
    consts = np.concatenate(
        [c._theta0, c._K0.ravel(), c._Kc.ravel(), c._Ks.ravel(), arm.q_min, arm.q_max, np.array(gains, dtype=float)]
    )
    return native_mod.NativeClik(consts)
