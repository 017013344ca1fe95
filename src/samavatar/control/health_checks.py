"""The health monitor's checks of the joints and motors, the rotors' ESC telemetry and the tether,
each naming the faults it sees (:class:`samavatar.control.health.HealthMonitor` runs them)."""

from __future__ import annotations

import math

import numpy as np

from samavatar.control.health_state import PARTS, Health, HealthState, _raw, number, vector
from samavatar.geometry import Array
from samavatar.interfaces import RobotState


class HealthChecks(HealthState):
    """The checks of the joints, the rotors and the tether on a :class:`HealthState`."""

    def _check_joints(
        self, state: RobotState, h: Health, now: dict[str, float], t_s: float, motor_refs: Array | None
    ) -> None:
        p = self.p
        q = _raw(getattr(state, "q_lb", None), 12)  # per joint: one bad reading spoils only its part
        dq = vector(getattr(state, "dq_lb", None), 12)
        qm = vector(getattr(state, "q_motors_rad", None), 14)
        refs = vector(motor_refs, 12)
        nat = self._native
        if (
            nat is not None
            and q is not None
            and qm is not None
            and refs is not None
            and self._last_qlb is not None
            and self._last_motor_side is not None
            and self._last_motors is not None
        ):  # the usual case, in C (onboard.c's sam_joints_check; the code below is its reference)
            any_bad = nat.check(self, q, qm, refs)
            o = nat.out
            self._joint_parts(h, now, t_s, q, dq, qm, o[0:12] != 0.0, o[12:24], any_bad)
            self._stalls(h, now, t_s, (o[24:36] != 0.0).tolist())
            return
        # what the motors say the joints are (no load): F q_m for the arms, the neck motors directly
        motor_side = None
        if qm is not None:
            motor_side = np.concatenate([self.F @ qm[0:6], self.F @ qm[6:12], qm[12:14]])
        bad = np.zeros(12, dtype=bool)
        if q is None:
            bad[:] = True
        else:
            bad |= ~np.isfinite(q) | (q < self.q_lo) | (q > self.q_hi)  # (check() ignores the NaN warnings)
            if self._last_qlb is not None and motor_side is not None and self._last_motor_side is not None:
                same = q == self._last_qlb
                self._enc_runs = np.where(same, self._enc_runs + 1, 0)
                self._enc_motion = np.where(same, self._enc_motion + np.abs(motor_side - self._last_motor_side), 0.0)
                bad |= (self._enc_runs >= p.encoder_stuck_ticks) & (self._enc_motion > p.encoder_stuck_motion_rad)
            self._last_qlb = q.copy()
        self._last_motor_side = motor_side.copy() if motor_side is not None else None
        self._joint_parts(h, now, t_s, q, dq, qm, bad, motor_side, bool(bad.any()) or qm is None)
        # stalled arm motors: far from the reference and not moving
        if qm is not None and refs is not None:
            moved = np.abs(qm[:12] - self._last_motors) if self._last_motors is not None else np.full(12, np.inf)
            stalled = (np.abs(refs - qm[:12]) > p.motor_stall_error_rad) & (moved < 1e-5)
            self._stalls(h, now, t_s, stalled.tolist())
        if qm is not None:
            self._last_motors = qm[:12].copy()

    def _joint_parts(
        self,
        h: Health,
        now: dict[str, float],
        t_s: float,
        q: Array | None,
        dq: Array | None,
        qm: Array | None,
        bad: Array,
        motor_side: Array | None,
        any_bad: bool,
    ) -> None:
        """The safe joints of each part (left arm, right arm, head), and a fault for a bad one."""
        safe = h.state
        if not any_bad and q is not None and qm is not None:  # the usual case: copy and go on
            safe.q_lb[:] = q
            if dq is not None:
                safe.dq_lb[:] = dq
            safe.q_motors_rad[:] = qm
            return
        parts = (slice(0, 5), slice(5, 10), slice(10, 12))
        motor_parts = (slice(0, 6), slice(6, 12), slice(12, 14))
        for k, name in enumerate(PARTS):
            sl = parts[k]
            part_bad = bool(bad[sl].any()) or qm is None
            if part_bad:
                what = f"the {name} arm" if k < 2 else "the head"
                self._raise(
                    t_s,
                    f"encoder_{name}",
                    f"a joint or motor reading of {what} is non-finite, outside its limits or stuck",
                    now,
                )
                if k < 2:
                    h.arms_ok[k] = False
                else:
                    h.head_ok = False
                if motor_side is not None:  # the motors' own encoders stand in for the joints
                    safe.q_lb[sl] = np.clip(motor_side[sl], self.q_lo[sl], self.q_hi[sl])
            elif q is not None:
                safe.q_lb[sl] = q[sl]
                if dq is not None:
                    safe.dq_lb[sl] = dq[sl]
            if qm is not None:
                safe.q_motors_rad[motor_parts[k]] = qm[motor_parts[k]]

    def _stalls(self, h: Health, now: dict[str, float], t_s: float, flags: list[bool]) -> None:
        """An arm whose motor stays far from its reference without moving, some ticks in a row."""
        for side, name in enumerate(("left", "right")):
            stuck = any(flags[6 * side : 6 * side + 6])
            if self._stall[side](stuck):
                h.arms_ok[side] = False
                self._raise(t_s, f"motor_stalled_{name}", "an arm motor does not follow its reference", now)

    def _check_rotors(self, state: RobotState, h: Health, now: dict[str, float], t_s: float) -> None:
        p = self.p
        n = self.robot.airframe.n_rotors
        speed = vector(getattr(state, "rotor_speed_frac", None), n)
        cmd = vector(getattr(state, "rotor_cmd_frac", None), n)
        if speed is None or cmd is None:
            return
        # a rotor follows its throttle with the motor's lag: compare its speed with what the lagged
        # throttle gives, or a spin-up reads as a weak rotor (out of an e-stop: a step to hover and
        # one 50 Hz command later a correction keep the speed under 0.8 of sqrt(throttle) for more
        # than the check's 6 ticks: the e-stop test's flaky rotor_degraded_0 / _5)
        # per rotor in plain floats (six of them: faster than numpy's per-call cost here)
        sp = speed.tolist()
        cm = [min(max(c, 0.0), 1.0) for c in cmd.tolist()]
        tau = self.robot.airframe.rotor_time_constant_s
        if self._rotor_cmd_lag is None or self._rotor_t is None:
            self._rotor_cmd_lag = list(cm)
        elif t_s > self._rotor_t:
            a = 1.0 - math.exp(-min(t_s - self._rotor_t, 1.0) / tau)
            self._rotor_cmd_lag = [lag + a * (c - lag) for lag, c in zip(self._rotor_cmd_lag, cm, strict=True)]
        self._rotor_t = t_s
        expected = [math.sqrt(lag) for lag in self._rotor_cmd_lag]  # thrust ~ speed^2
        floor = math.sqrt(p.rotor_min_median)
        loaded = [e > floor for e in expected]
        ratio = [s / max(e, 1e-9) if ld else 1.0 for s, e, ld in zip(sp, expected, loaded, strict=True)]
        out = [ld and r < p.rotor_out_ratio for ld, r in zip(loaded, ratio, strict=True)]
        weak = [ld and r < 0.8 and not o for ld, r, o in zip(loaded, ratio, out, strict=True)]
        stuck = [s > p.rotor_stuck_speed and s > e + p.rotor_stuck_margin for s, e in zip(sp, expected, strict=True)]
        if self._rotor_out(any(out)):
            for k in (k for k in range(n) if out[k]):
                self._raise(t_s, f"rotor_out_{k}", f"rotor {k} at {sp[k]:.2f} of full speed, throttle {cm[k]:.2f}", now)
            h.rotors_out = sum(out)
        if self._rotor_weak(any(weak)):
            for k in (k for k in range(n) if weak[k]):
                self._raise(t_s, f"rotor_degraded_{k}", f"rotor {k} gives {ratio[k]:.2f} of its throttle", now)
        if self._rotor_stuck(any(stuck)):
            for k in (k for k in range(n) if stuck[k]):
                self._raise(t_s, f"rotor_stuck_{k}", f"rotor {k} at full speed, throttle {cm[k]:.2f}", now)
            h.rotors_stuck = sum(stuck)

    def _check_tether(self, state: RobotState, h: Health, now: dict[str, float], t_s: float) -> None:
        p = self.p
        f_t = self.tether_force_n
        if f_t <= 0.0:
            h.tether, h.tether_n = "none", 0.0
            return
        x = number(getattr(state, "tether_tension_n", None))
        if x is None or x < -1.0:
            self._raise(t_s, "tether_invalid", "load-cell reading non-finite or negative", now)
            h.tether, h.tether_n = "invalid", f_t
            return
        h.tether_n = x
        h.state.tether_tension_n = x
        slack = self._slack(x < p.tether_slack_fraction * f_t)
        if slack:
            if self._slack_since is None:
                self._slack_since = t_s
            if t_s - self._slack_since >= p.tether_cut_after_s or "tether_cut" in self._latched:
                self._raise(t_s, "tether_cut", f"no rope force for {t_s - self._slack_since:.1f} s", now)
                self._latched.add("tether_cut")
                h.tether = "cut"
            else:
                self._raise(t_s, "tether_slack", f"rope force {x:.0f} N, nominal {f_t:.0f} N", now)
                h.tether = "slack"
        else:
            self._slack_since = None
            if "tether_cut" in self._latched:
                h.tether = "cut"
            elif self._overload(x > f_t + p.tether_overload_n):
                self._raise(t_s, "tether_overload", f"rope force {x:.0f} N, nominal {f_t:.0f} N", now)
                h.tether = "overload"
