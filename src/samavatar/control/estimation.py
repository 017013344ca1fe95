"""Online estimation of what the controller's model does not explain ([paper] Sec. VII lists the
estimation of external forces as future work).

:class:`WrenchObserver` is a generalised-momentum observer (De Luca and Mattone, ICRA 2003; for
flying robots Tomic, Ott and Haddadin, IEEE T-RO 33(6), 2017) on the lumped rigid body of
:mod:`samavatar.dynamics`. With the momentum p = M(R, q) nu, nu = [v_W; w_B], the model says

    d/dt p = W(command, tether, gravity) - b(nu) + dM/dt nu + r_true

and the observer's residual

    r = K (p - p(0) - int (W - b + r) dt - sum dM nu)

follows r_true through a first-order lag of time constant 1/K per row: dr/dt = K (r_true - r).
It uses only what the robot has: motion capture (pose, its finite-difference velocity), the gyro,
the joint encoders (for c and I_O' in the controller's own mass model), the tether load cell and
the commands the onboard computer sent, passed through its own model of the command path (the
SDK's latency, the rate loop M = b_Phi (w_d - w) with the controller's b_Phi, the rotors' lag).
So r holds the CoM error's torque, turbulence, contact at the hands, and every error of that
model (a b_Phi that is wrong, an integrating A3 loop): what a controller that subtracts it cancels.

:class:`HandForceEstimator` reads the force at each palm from the arm's elastic joints: the
transmission torque tau = K (F q_m - q_a) (motor and joint encoders, the bands' design
stiffness) against the links' gravity, through the position Jacobian of the hand's contact
point (``hand_contact_z_m`` along the palm's z5, where a grasped object sits, or a fingertip),

    tau + G(q, R) + J_v^T f = 0   ->   f = -(J_v J_v^T)^-1 J_v (tau + G)

(least squares over five joints; quasi-static: the arms move slowly, their inertia and band
damping are left to the low-pass filter). Five joint torques against three force components
leave two residuals: the point is chosen among the grasp point and the three fingertips (curled
by the hand's measured closure) as the one whose Jacobian explains the torques best (contact
localisation, Manuelli and Tedrake, IROS 2016), once the force is large enough to tell them
apart. A force elsewhere on the hand still reads with an error: 12 N straight up at the palm's
centre, 5 cm from the grasp point, reads ~9.4 N.

The torque rows need the moment the autopilot makes, which the controller knows only in rate
mode; in angle mode (DJI's own attitude loop, or a hold) and while a sensor is bad the observer
stops and starts again when it can (``valid`` False in between).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from samavatar.geometry import Array, all_finite, cross_rows, skew
from samavatar.interfaces import AutopilotCommand
from samavatar.mass import MassModel
from samavatar.params import EstimationParams, RobotParams
from samavatar.tendons import tendon_matrix


@dataclass
class WrenchEstimate:
    """The observer's output at one tick (world force, body torque, both about O')."""

    t_s: float = 0.0
    force_W: Array = field(default_factory=lambda: np.zeros(3))  # [N] unexplained force on the body, world frame
    torque_B: Array = field(default_factory=lambda: np.zeros(3))  # [N m] unexplained torque about O', body frame
    force_sd_W: Array = field(default_factory=lambda: np.zeros(3))  # its fluctuation over ~1 s (1 sigma) [N]
    torque_sd_B: Array = field(default_factory=lambda: np.zeros(3))  # [N m]
    com_error_B: Array = field(default_factory=lambda: np.zeros(3))  # slow torque read as a CoM error [m] (x, y)
    # everything that holds the body up besides its rotors (the load cell, through the force
    # rows' lag, plus their vertical residual: a rig stop, a hand on a surface, an object's weight) [N]
    lift_n: float = 0.0
    # the torque's slow part (the com_time_constant_s low-pass, the hands' share taken out) and
    # the hands' share of this tick, from their own estimate [N m], body frame
    slow_torque_B: Array = field(default_factory=lambda: np.zeros(3))
    hands_torque_B: Array = field(default_factory=lambda: np.zeros(3))
    hands_force_W: Array = field(default_factory=lambda: np.zeros(3))  # [N] what touches the hands, world frame
    valid: bool = False  # running long enough (3 time constants) on good signals in rate mode


class WrenchObserver:
    """Momentum observer of the unexplained wrench; ``update`` once per control tick."""

    def __init__(
        self,
        params: EstimationParams,
        dt: float,
        max_thrust_n: float,
        rate_gain_nms_rad: tuple[float, float],
        rotor_time_constant_s: float,
        tether_attach_height_m: float,
        g: float,
        native: bool | None = None,
    ) -> None:
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be > 0, got {dt}")
        self.p = params
        self.dt = dt
        self.max_thrust_n = max_thrust_n
        self.b = np.array(rate_gain_nms_rad, dtype=float)
        self.alpha = 1.0 - math.exp(-dt / rotor_time_constant_s)  # the rotors' first-order lag per tick
        self.l_B = np.array([0.0, 0.0, tether_attach_height_m])
        self.g = g
        self.K = np.array([params.force_bandwidth_rad_s] * 3 + [params.torque_bandwidth_rad_s] * 3)
        self._delay = max(0, round(params.command_delay_s / dt))
        self._fluct = 1.0 - math.exp(-dt / params.fluctuation_window_s)
        self._slow = 1.0 - math.exp(-dt / params.com_time_constant_s)
        self.estimate = WrenchEstimate()
        self.resets = 0
        # the lumped model and residual in C (samavatar.control.native); None: numpy
        self._native = _native_observer(self, native)
        self.reset()

    @property
    def native(self) -> bool:
        return self._native is not None

    def reset(self) -> None:
        """Forget everything (a gap in the signals, a mode change): start again from zero."""
        self._queue: deque[tuple[float, float, float] | None] = deque([None] * self._delay)
        self._thrust: float | None = None  # the rotors' lagged collective [N]
        self._moment: Array | None = None  # their lagged roll/pitch moment [N m]
        self._p0: Array | None = None
        self._started = False  # the first tick's momentum taken (p0)
        if getattr(self, "_native", None) is not None:
            self._native.reset()
        self._acc = np.zeros(6)
        self._prev_M: Array | None = None
        self._r = np.zeros(6)
        self._mean = np.zeros(6)
        self._var = np.zeros(6)
        self._slow_torque = np.zeros(3)
        self._tether_lp: float | None = None
        self._running_s = 0.0
        self.estimate = WrenchEstimate(t_s=self.estimate.t_s)
        self.resets += 1

    def update(
        self,
        t_s: float,
        R_WB: Array,
        v_W: Array,
        w_B: Array,
        mass_kg: float,
        com_B: Array,
        inertia_B: Array,
        tether_n: float,
        sent: AutopilotCommand | None,
        signals_ok: bool,
        contact_torque_B: Array | None = None,
        contact_force_W: Array | None = None,
    ) -> WrenchEstimate:
        """One tick: the state (already validated), the controller's mass model at the measured
        joints, the load cell, and the command sent this tick (None or ``signals_ok`` False: the
        observer stops and starts again once both are good). ``contact_torque_B``: the hands'
        share of the torque, known from their own estimate: what is left of the slow torque
        is read as the CoM error; ``contact_force_W``, the hands' force, is passed on with it."""
        ok = (
            signals_ok
            and sent is not None
            and not sent.motors_off
            and sent.horizontal_mode == "rate"
            and math.isfinite(tether_n)
            and math.isfinite(sent.thrust_fraction)
        )
        if not ok:
            if self._started:
                self.reset()
            self.estimate.t_s = t_s
            return self.estimate
        assert sent is not None
        # the command the autopilot flies now: sent a delay ago (None before the line is full)
        self._queue.append((sent.thrust_fraction * self.max_thrust_n, sent.roll, sent.pitch))
        flown = self._queue.popleft()
        if flown is None:
            return self.estimate
        thrust_cmd, rx, ry = flown
        if self._native is not None:
            return self._update_native(
                t_s, R_WB, v_W, w_B, mass_kg, com_B, inertia_B, tether_n, flown, contact_torque_B, contact_force_W
            )
        moment_cmd = self.b * (np.array([rx, ry]) - w_B[:2])
        if self._thrust is None or self._moment is None:
            self._thrust, self._moment = thrust_cmd, moment_cmd.copy()
        else:
            self._thrust += self.alpha * (thrust_cmd - self._thrust)
            self._moment += self.alpha * (moment_cmd - self._moment)
        r = self._residual_reference(R_WB, v_W, w_B, mass_kg, com_B, inertia_B, tether_n)
        if r is None:
            return self.estimate
        return self._publish(t_s, r, mass_kg, tether_n, contact_torque_B, contact_force_W)

    def _update_native(
        self,
        t_s: float,
        R_WB: Array,
        v_W: Array,
        w_B: Array,
        mass_kg: float,
        com_B: Array,
        inertia_B: Array,
        tether_n: float,
        flown: tuple[float, float, float],
        contact_torque_B: Array | None,
        contact_force_W: Array | None,
    ) -> WrenchEstimate:
        """The rest of ``update`` in C (onboard.c's sam_observer_step; the numpy code below it,
        ``_residual_reference`` and ``_publish``, is its reference)."""
        nat = self._native
        x = nat.inp
        x[0:9] = R_WB.reshape(9)
        x[9:12] = v_W
        x[12:15] = w_B
        x[15] = mass_kg
        x[16:19] = com_B
        x[19:28] = inertia_B.reshape(9)
        x[28] = tether_n
        x[29:32] = flown
        if contact_torque_B is None:
            x[52] = 0.0
        else:
            x[49:52] = contact_torque_B
            x[52] = 1.0
        x[53:56] = 0.0 if contact_force_W is None else contact_force_W
        self._started = True
        code = nat.step()
        if code == 1:  # the first tick: its momentum is p0
            return self.estimate
        if code == 2:  # not finite: start again
            self.reset()
            return self.estimate
        return self._take_native(t_s)

    def _take_native(self, t_s: float) -> WrenchEstimate:
        """The estimate of the C step that just ran (its code 0)."""
        o = self._native.out.copy()  # this tick's estimate (C's _estimate): fresh arrays, views of this copy
        est = self.estimate
        est.t_s = t_s
        est.force_W, est.torque_B = o[0:3], o[3:6]
        est.force_sd_W, est.torque_sd_B = o[6:9], o[9:12]
        est.com_error_B = o[17:20]
        est.lift_n = float(o[20])
        est.slow_torque_B = o[12:15]
        est.hands_torque_B, est.hands_force_W = o[21:24], o[24:27]
        est.valid = bool(o[27] != 0.0)
        return est

    def _residual_reference(
        self, R_WB: Array, v_W: Array, w_B: Array, mass_kg: float, com_B: Array, inertia_B: Array, tether_n: float
    ) -> Array | None:
        """The residual in numpy (the readable reference of onboard.c's sam_observer_step);
        None on the first tick (its momentum is p0) and after a non-finite one (reset)."""
        assert self._thrust is not None and self._moment is not None
        # the lumped model of samavatar.dynamics (mass_matrix, bias, applied_wrench), written out
        # here without their per-call validation: this runs every tick on validated signals
        m, c, R = mass_kg, com_B, R_WB
        Sc = skew(c)
        M = np.empty((6, 6))
        M[:3, :3] = m * np.eye(3)
        M[:3, 3:] = -m * R @ Sc
        M[3:, :3] = m * Sc @ R.T
        M[3:, 3:] = inertia_B
        nu = np.concatenate([v_W, w_B])
        mom = M @ nu
        e3 = np.array([0.0, 0.0, 1.0])
        up_B = R[2, :]  # R^T e3: the world's up in {B}
        F = self._thrust * R[:, 2] + (tether_n - m * self.g) * e3
        tau = np.zeros(3)
        tau[:2] = self._moment  # yaw: DJI's own loop, unknown here: its row takes it up
        tau += cross_rows(self.l_B, tether_n * up_B) - cross_rows(c, m * self.g * up_B)
        Sw = skew(w_B)
        bias = np.concatenate([m * R @ Sw @ Sw @ c, Sw @ inertia_B @ w_B])
        W = np.concatenate([F, tau])
        self._started = True
        if self._p0 is None or self._prev_M is None:
            self._p0, self._prev_M = mom, M
            return None
        self._acc += (W - bias + self._r) * self.dt + (M - self._prev_M) @ nu
        self._prev_M = M
        r: Array = self.K * (mom - self._p0 - self._acc)
        if not all_finite(r):
            self.reset()
            return None
        self._r = r
        return r

    def _publish(
        self,
        t_s: float,
        r: Array,
        mass_kg: float,
        tether_n: float,
        contact_torque_B: Array | None,
        contact_force_W: Array | None,
    ) -> WrenchEstimate:
        self._running_s += self.dt
        a = self._fluct
        self._mean += a * (r - self._mean)
        self._var += a * ((r - self._mean) ** 2 - self._var)
        rest = r[3:] if contact_torque_B is None else r[3:] - contact_torque_B
        self._slow_torque += self._slow * (rest - self._slow_torque)
        if self._tether_lp is None:
            self._tether_lp = tether_n
        self._tether_lp += (1.0 - math.exp(-self.dt * float(self.K[2]))) * (tether_n - self._tether_lp)
        sd = np.sqrt(np.maximum(self._var, 0.0))
        return self._estimate(
            t_s, r, sd, self._slow_torque, self._tether_lp, self._running_s, mass_kg, contact_torque_B, contact_force_W
        )

    def _estimate(
        self,
        t_s: float,
        r: Array,
        sd: Array,
        slow_torque: Array,
        tether_lp: float,
        running_s: float,
        mass_kg: float,
        contact_torque_B: Array | None,
        contact_force_W: Array | None,
    ) -> WrenchEstimate:
        """The estimate of this tick from the residual (finite) and the filters' states."""
        mg = mass_kg * self.g
        settled = running_s >= 3.0 / float(self.K.min())
        ar = np.abs(r)
        bounded = float(ar[:3].max()) <= self.p.max_force_n and float(ar[3:5].max()) <= self.p.max_torque_nm
        est = self.estimate
        est.t_s = t_s
        est.force_W = r[:3].copy()
        est.torque_B = r[3:].copy()
        est.force_sd_W, est.torque_sd_B = sd[:3].copy(), sd[3:].copy()
        # a steady torque about x, y is what a CoM off the model by dc makes: up x dc m g
        est.com_error_B = np.array([float(slow_torque[1]) / mg, -float(slow_torque[0]) / mg, 0.0])
        est.lift_n = tether_lp + float(r[2])
        est.slow_torque_B = slow_torque.copy()
        est.hands_torque_B = np.zeros(3) if contact_torque_B is None else np.array(contact_torque_B, dtype=float)
        est.hands_force_W = np.zeros(3) if contact_force_W is None else np.array(contact_force_W, dtype=float)
        est.valid = settled and bounded
        return est


def _native_hands(est: HandForceEstimator, native: bool | None) -> Any:
    from samavatar.control import native as nm

    if not nm.wanted(native, "hand-force estimate"):
        return None
    p = est.p
    update = [p.hand_contact_z_m, p.hand_finger_base_x_m, p.hand_finger_spread_m, p.hand_phalanx_m]
    update += [p.hand_pad_radius_m, p.hand_curl_rad, float(p.hand_localise_contact), est.alpha]
    update += [p.hand_min_sigma_m, est.g]
    d = np.concatenate(
        [est.masses, est.com_local.ravel(), est._mass_beyond, est.K, est.F.ravel(), [p.hand_localise_min_n], update]
    )
    return nm.NativeHands(est.mass_model.arm_frame_slots, d)


def _native_observer(obs: WrenchObserver, native: bool | None) -> Any:
    from samavatar.control import native as nm

    if not nm.wanted(native, "observer"):
        return None
    nat = nm.NativeObserver()
    x = nat.inp
    x[32:35] = obs.l_B
    x[35] = obs.g
    x[36] = obs.dt
    x[37:43] = obs.K
    x[43:45] = obs.b
    x[45] = obs.alpha
    x[46] = obs._fluct
    x[47] = obs._slow
    x[48] = 1.0 - math.exp(-obs.dt * float(obs.K[2]))
    x[56], x[57] = obs.p.max_force_n, obs.p.max_torque_nm
    x[58] = 3.0 / float(obs.K.min())
    return nat


@dataclass
class HandForces:
    """Both palms' estimated contact forces (what the surface does to the hand)."""

    t_s: float = 0.0
    force_B: Array = field(default_factory=lambda: np.zeros((2, 3)))  # [N] left, right, body frame
    force_W: Array = field(default_factory=lambda: np.zeros((2, 3)))  # [N] world frame
    palm_B: Array = field(default_factory=lambda: np.zeros((2, 3)))  # where it is taken to act [m], body frame
    valid: Array = field(default_factory=lambda: np.zeros(2, dtype=bool))


class HandForceEstimator:
    """Contact force at each palm from the arms' joint torques (see the module's docstring).

    Both arms in one pass, in {B}, on the frames of a :class:`~samavatar.mass.MassModel` (the base
    law's, where the stack passes it: one forward kinematics per tick serves both)."""

    def __init__(
        self,
        robot: RobotParams,
        params: EstimationParams,
        dt: float,
        mass_model: MassModel | None = None,
        native: bool | None = None,
    ) -> None:
        self.p = params
        self.mass_model = mass_model if mass_model is not None else MassModel(robot)
        self.F = tendon_matrix(robot.arm.tendons.ratio)
        self.K = np.array(params.arm_joint_stiffness_nm_rad)
        links = robot.arm.chain.inertials  # link k + 1 rides on DH frame k + 1
        self.masses = np.array([b.mass_kg for b in links])
        self.com_local = np.array([b.com_m for b in links])
        self._mass_beyond = np.cumsum(self.masses[::-1])[::-1]  # sum of m_k for k >= j
        self.g = robot.g
        self.alpha = 1.0 - math.exp(-dt * params.hand_force_bandwidth_rad_s)
        self.estimate = HandForces()
        self._native = _native_hands(self, native)
        # the filter's state, shared by the C update and the reference: each arm's filtered force
        # (2 x 3), then whether it has one (2)
        self._fs = np.zeros(8) if self._native is None else self._native.up_st
        # what the last update found: contact_torque_B and contact_force_W of its estimate
        self.last_torque_B = np.zeros(3)
        self.last_force_W = np.zeros(3)

    @property
    def native(self) -> bool:
        return self._native is not None

    def contact_candidates(self, closure: Array) -> Array:
        """(2, 4, 3): where a contact may act, in each palm frame: the grasp point, then the
        fingertips (two finger groups at +x5, the thumb at -x5) curled by the hand's closure."""
        p = self.p
        out = np.zeros((2, 4, 3))
        out[:, 0, 2] = p.hand_contact_z_m
        x, y = p.hand_finger_base_x_m, p.hand_finger_spread_m
        bases = ((x, y), (x, -y), (-x, 0.0))
        L, r = p.hand_phalanx_m, p.hand_pad_radius_m
        for side in range(2):
            a = p.hand_curl_rad * min(max(float(closure[side]), 0.0), 1.0)
            s1, c1, s2, c2 = math.sin(a), math.cos(a), math.sin(2 * a), math.cos(2 * a)
            for k, (bx, by) in enumerate(bases):
                inward = -1.0 if bx > 0.0 else 1.0  # each finger curls toward the palm's centre line
                out[side, k + 1] = (bx + inward * (L * (s1 + s2) + r * s2), by, L * (c1 + c2) + r * c2)
        return out

    def static_forces(
        self, q_lb: Array, q_motors: Array, g_B: Array, closure: Array | None = None
    ) -> tuple[Array, Array, Array]:
        """Per arm (left, right): f in {B} (2, 3), the smallest singular value of J_v (2,), and
        where f is taken to act, in {B} (2, 3). Without ``closure`` (or with localisation off)
        the force is taken at the grasp point; with it, at the candidate that explains the joint
        torques best (once the grasp point's force reaches ``hand_localise_min_n``)."""
        if closure is None or not self.p.hand_localise_contact:
            local = np.zeros((2, 1, 3))
            local[:, 0, 2] = self.p.hand_contact_z_m
        else:
            local = self.contact_candidates(closure)
        nat = self._native
        if (
            nat is not None
            and self.mass_model.native
            and nat.static_forces(self.mass_model.frames(q_lb), q_lb, q_motors, g_B, local)
        ):
            o = nat.out
            return o[0:6].reshape(2, 3).copy(), o[6:8].copy(), o[8:14].reshape(2, 3).copy()
        return self.static_forces_reference(q_lb, q_motors, g_B, local)

    def static_forces_reference(
        self, q_lb: Array, q_motors: Array, g_B: Array, local: Array
    ) -> tuple[Array, Array, Array]:
        """``static_forces`` in numpy on the candidate points ``local`` (2, K, 3): the readable
        reference of onboard.c's sam_hands_static."""
        T = self.mass_model.frames(q_lb)[self.mass_model.arm_frame_slots]  # (2, 6, 4, 4)
        z, o = T[:, :-1, :3, 2], T[:, :-1, :3, 3]
        p_links = np.einsum("skij,kj->ski", T[:, 1:, :3, :3], self.com_local) + T[:, 1:, :3, 3]
        tau = self.K * (q_motors[:12].reshape(2, 6) @ self.F.T - q_lb[:10].reshape(2, 5))
        # gravity of the links beyond joint j about its axis: z_j . sum_k>=j (p_k - o_j) x m_k g,
        # that is z_j . ((S_j - M_j o_j) x g) with S_j, M_j the suffix sums of m_k p_k and m_k
        S = np.cumsum((self.masses[:, None] * p_links)[:, ::-1], axis=1)[:, ::-1]
        G = np.einsum("sij,sij->si", z, cross_rows(S - self._mass_beyond[:, None] * o, g_B))
        b = tau + G  # (2, 5): = -J_v^T f
        palm = T[:, -1]
        points = np.einsum("sij,skj->ski", palm[:, :3, :3], local) + palm[:, None, :3, 3]  # (2, K, 3)
        C = cross_rows(z[:, None], points[:, :, None, :] - o[:, None])  # (2, K, 5, 3): columns of J_v
        JJ = C.transpose(0, 1, 3, 2) @ C  # J_v J_v^T, (2, K, 3, 3)
        rhs = np.einsum("skji,sj->ski", C, b)  # J_v (tau + G)
        f = -np.linalg.solve(JJ + 1e-6 * np.eye(3), rhs[..., None])[..., 0]  # (2, K, 3)
        best = np.zeros(2, dtype=int)
        if local.shape[1] > 1:
            resid = np.einsum("skji,ski->skj", C, f) + b[:, None]  # J_v^T f + tau + G, (2, K, 5)
            cost = np.einsum("skj,skj->sk", resid, resid)
            strong = np.einsum("si,si->s", f[:, 0], f[:, 0]) >= self.p.hand_localise_min_n**2
            best = np.where(strong, np.argmin(cost, axis=1), 0)
        idx = np.arange(2)
        sigma = np.sqrt(np.maximum(np.linalg.eigvalsh(JJ[idx, best])[:, 0], 0.0))
        return f[idx, best], sigma, points[idx, best]

    def contact_force_W(self) -> Array:
        """Sum of the valid palm forces (world frame) [N]."""
        e = self.estimate
        out = np.zeros(3)
        for side in range(2):
            if e.valid[side]:
                out += e.force_W[side]
        return out

    def contact_torque_B(self) -> Array:
        """Torque about O' of the valid palm forces (body frame) [N m]."""
        e = self.estimate
        out = np.zeros(3)
        for side in range(2):
            if e.valid[side]:
                out += cross_rows(e.palm_B[side], e.force_B[side])
        return out

    def update(
        self,
        t_s: float,
        R_WB: Array,
        q_lb: Array,
        q_motors: Array,
        arms_ok: tuple[bool, bool],
        closure: Array | None = None,
    ) -> HandForces:
        """One reading; ``closure``: the hands' measured closure (the fingertips' places), None:
        every force taken at the grasp point. ``last_torque_B`` and ``last_force_W`` are then
        its contact_torque_B and contact_force_W."""
        est = self.estimate
        est.t_s = t_s
        if (
            self._native is not None
            and self.mass_model.native
            and self._update_native(R_WB, q_lb, q_motors, arms_ok, closure)
        ):
            return est
        g_B = R_WB.T @ np.array([0.0, 0.0, -self.g])

        def zeroed(x: Array) -> Array:  # an arm that is not ok is not read below
            return x if all_finite(x) else np.where(np.isfinite(x), x, 0.0)

        q, qm = zeroed(q_lb), zeroed(q_motors)
        cl = None if closure is None else zeroed(closure)
        f_B, sigma, palm = self.static_forces(q, qm, g_B, cl)
        st = self._fs
        for side in range(2):
            est.palm_B[side] = palm[side]
            if not arms_ok[side] or not all_finite(f_B[side]):
                st[6 + side] = 0.0
                est.valid[side] = False
                continue
            prev = st[3 * side : 3 * side + 3]
            f = f_B[side] if st[6 + side] == 0.0 else prev + self.alpha * (f_B[side] - prev)
            st[3 * side : 3 * side + 3] = f
            st[6 + side] = 1.0
            est.force_B[side] = f
            est.force_W[side] = R_WB @ f
            est.valid[side] = sigma[side] >= self.p.hand_min_sigma_m
        self.last_torque_B = self.contact_torque_B()
        self.last_force_W = self.contact_force_W()
        return est

    def _update_native(
        self, R_WB: Array, q_lb: Array, q_motors: Array, arms_ok: tuple[bool, bool], closure: Array | None
    ) -> bool:
        """``update`` in C (onboard.c's sam_hands_update; the numpy code after it is its
        reference) for finite readings of the usual shapes; False: the reference runs."""
        nat = self._native
        arrays = (R_WB, q_lb, q_motors) if closure is None else (R_WB, q_lb, q_motors, closure)
        if not all(type(a) is np.ndarray for a in arrays):
            return False
        if R_WB.shape != (3, 3) or q_lb.shape != (12,) or q_motors.ndim != 1 or q_motors.shape[0] < 12:
            return False
        nat.R[:] = R_WB.reshape(9)
        nat.q_lb[:] = q_lb
        nat.q_m[:] = q_motors[:12]
        if closure is not None:
            if closure.shape != (2,):
                return False
            nat.closure[:] = closure
        if not all_finite(nat.up_in[: 33 if closure is None else 35]):  # the reference reads those as 0
            return False
        if not nat.update(self.mass_model.frames(q_lb), closure is not None, arms_ok):
            return False
        self._take_native()
        return True

    def _take_native(self) -> None:
        """The estimate from the C update that just ran (its out and the filter's state)."""
        est, nat, st = self.estimate, self._native, self._fs
        o = nat.up_out
        read = st[6:8].tolist()
        if read == [1.0, 1.0]:  # both read this time (the usual case)
            est.force_B[:] = nat.force_B
            est.force_W[:] = nat.force_W
        else:
            for side in range(2):
                if read[side] != 0.0:  # read this time (the other keeps its last force)
                    est.force_B[side] = nat.force_B[side]
                    est.force_W[side] = nat.force_W[side]
        est.palm_B[:] = nat.palm_B
        est.valid[:] = nat.valid  # (0.0 or 1.0)
        self.last_torque_B = o[22:25].copy()
        self.last_force_W = o[25:28].copy()
