"""Every sensor sample validated before use, and a health monitor that names each fault it sees.

:meth:`HealthMonitor.check` runs first in every onboard tick. It takes the raw
:class:`~samavatar.interfaces.RobotState` (whatever a driver or the network delivered:
any field may be missing, of the wrong shape, non-finite, out of range, stale or stuck)
and returns a :class:`Health`:

- ``state``: a copy that is safe to compute with (every field finite and of its shape;
  a bad field replaced by its last good value or by what another sensor says),
- which subsystems may be trusted this tick (pose, gyro, each arm, each hand, each rotor,
  the tether),
- ``active``: the faults seen now, by stable code, with when each was first seen.

Codes (the operator page words them):

=====================  ====================================================================
mocap_dropped          the motion-capture system says it lost the body
mocap_invalid          pose non-finite, not a unit quaternion, or outside the lab
mocap_stale            the newest pose is older than ``mocap_max_age_s`` (the stream froze)
mocap_jump             the pose moved further than the robot can move in the time
gyro_invalid           non-finite or beyond the IMU's range
gyro_stuck             identical readings tick after tick
encoder_<part>         a joint or motor reading of the left/right arm or the head is bad
                       (non-finite, outside its limits, or stuck while its motor moves)
motor_stalled_<arm>    an arm motor does not follow its reference
hand_stuck_<hand>      a SoftHand does not close or open as commanded (a finger caught)
rotor_out_<k>          ESC telemetry: rotor k spins far slower than its throttle asks
rotor_degraded_<k>     ESC telemetry: rotor k gives clearly less than its throttle asks
rotor_stuck_<k>        ESC telemetry: rotor k at full speed with a throttle below it
tether_slack           the load cell reads far under the compensation force
tether_cut             slack for longer than ``tether_cut_after_s``
tether_overload        far over it: the counterweight is at a stop, the rope pulls rigidly
tether_rigid           the robot does not follow its altitude reference and the rope force
                       moves with the thrust instead: the counterweight is jammed or at a stop
tether_invalid         the load cell reading is non-finite
ahrs_bias              the autopilot's roll/pitch disagree with motion capture
=====================  ====================================================================

numpy, and C for the usual tick where it builds (:meth:`HealthMonitor.check`); no I/O.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

import numpy as np

from samavatar.cbuild import field_slices
from samavatar.control.health_checks import HealthChecks
from samavatar.control.health_state import Health, _euler_zyx, _state_from, number, vector
from samavatar.control.native import SAFE_AT
from samavatar.geometry import F8, Array
from samavatar.interfaces import RobotState
from samavatar.params import DEFAULT_CONTROL, HealthParams, RobotParams


class HealthMonitor(HealthChecks):
    def __init__(
        self,
        robot: RobotParams,
        tether_force_n: float,
        params: HealthParams = DEFAULT_CONTROL.health,
        native: bool | None = False,
    ) -> None:
        """``native``: the joints' numbers and the usual tick in C (samavatar.control.native):
        True, or None where it builds (the onboard stack's choice); False, the default: numpy."""
        super().__init__(robot, tether_force_n, params)
        self._native, self._c = _natives(self, native)
        self._c_owns = False  # the state between ticks is C's (self._c.st), not the attributes'

    @property
    def native(self) -> bool:
        return self._native is not None

    # ------------------------------------------------------------------ checks

    def check(
        self,
        state: RobotState,
        motor_refs: Array | None = None,
        closure_cmd: Array | None = None,
    ) -> Health:
        """Validate one state. ``motor_refs`` (12,) and ``closure_cmd`` (2,) are what the stack
        commanded last tick (to tell a stalled motor or a caught finger from a slow one).

        With the native part, the usual tick (every reading there and valid, no fault active,
        none to raise) runs in C (onboard.c's sam_health_check), on the state it keeps between
        ticks; any other tick takes that state back and runs :meth:`_check`, the reference."""
        if self._c is not None and not self.active and not self._latched:
            h = self._c_tick(state, motor_refs, closure_cmd)
            if h is not None:
                return h
        if self._c_owns:
            self._pull()
        with np.errstate(all="ignore"):  # absurd values (1e300) overflow on their way to being refused
            return self._check(state, motor_refs, closure_cmd)

    # ------------------------------------------------------------ the C tick

    def _c_tick(self, state: RobotState, motor_refs: Array | None, closure_cmd: Array | None) -> Health | None:
        """The tick in C, or None where the reference must run it (nothing changed then)."""
        if not self._c_pack(state, motor_refs, closure_cmd) or not self._c.run():
            return None
        return self._c_health()

    def _c_pack(self, state: RobotState, motor_refs: Array | None, closure_cmd: Array | None) -> bool:
        """The C tick's inputs from this tick's readings, and its state handed to C; False where
        the reference must run the tick (nothing changed then). The stack's own C tick
        (sam_stack_tick) runs it after this, as ``_c_tick`` does."""
        c = self._c
        if c is None or self.active or self._latched:
            return False
        v = c.views
        t = getattr(state, "t_s", None)
        age = getattr(state, "mocap_age_s", None)
        tension = getattr(state, "tether_tension_n", None)
        if not (isinstance(t, float) and isinstance(age, float) and isinstance(tension, float)):
            return False  # (np.float64 is a float; bools and ints take the reference)
        if getattr(state, "mocap_valid", False) is not True:
            return False
        inp = c.inp
        for name, view, shape in c.arrays:
            x = getattr(state, name, None) if name else motor_refs
            if type(x) is not np.ndarray or x.dtype is not F8 or x.shape != shape:
                return False  # missing, or not a float64 array of its shape
            view[:] = x
        have = [_put(closure_cmd, v["cmd_c"], (2,)), _put(getattr(state, "ahrs_euler_rad", None), v["ahrs"], (3,))]
        rotors = [
            _put(getattr(state, "rotor_speed_frac", None), v["speed"], c.rotor_shape),
            _put(getattr(state, "rotor_cmd_frac", None), v["rcmd"], c.rotor_shape),
        ]
        if None in have or None in rotors:
            return False
        inp[c.have_cmd], inp[c.have_ahrs] = have
        inp[c.have_rotors] = 1.0 if rotors == [1.0, 1.0] else 0.0  # both, or skipped as the reference skips
        z_ref = self.z_ref
        if z_ref is None:
            inp[c.have_z_ref] = 0.0
        elif isinstance(z_ref, float):
            inp[c.z_ref] = z_ref
            inp[c.have_z_ref] = 1.0
        else:
            return False
        inp[c.t] = t
        inp[c.age] = age
        inp[c.tension] = tension
        inp[c.f_t] = self.tether_force_n
        # the readings are the C tick's: the state between ticks goes to C (if it is not there)
        return self._c_owns or self._push()

    def _c_taken(self) -> tuple[Array, float, float, float]:
        """What the C tick that just ran found, kept: its output, t, the pose's age, F_t."""
        c = self._c
        inp = c.inp
        return c.out.copy(), float(inp[c.t]), float(inp[c.age]), float(inp[c.f_t])

    def _c_health(self, taken: tuple[Array, float, float, float] | None = None) -> Health:
        """The Health of the C tick that just ran (on the inputs ``_c_pack`` put in), or of the
        one ``taken`` kept."""
        c = self._c
        o, t, age, f_t = self._c_taken() if taken is None else taken
        safe = _state_from(o, t, float(o[c.o_tension]), mocap_age_s=age)
        # every field given (the defaults' factories cost more than the rest of this)
        ok = "ok" if f_t > 0.0 else "none"
        return Health(safe, True, True, [True, True], True, [True, True], 0, 0, ok, float(o[c.o_tether_n]), np.zeros(2))

    def _push(self) -> bool:
        """Hand the state between ticks to C; False where C cannot keep it (a state only the
        reference keeps: a caught hand, a slack rope, a pose lost last tick, a long window)."""
        c = self._c
        if (
            self._hand_stuck_at[0] is not None
            or self._hand_stuck_at[1] is not None
            or self._slack_since is not None
            or not self._mocap_was_ok
            or len(self._z_hist) >= c.zh.shape[0]
        ):
            return False
        st, at = c.st, c.at_st
        g = self._good
        st[at["have_good"]] = 0.0 if g is None else 1.0
        st[at["good_t"]] = self._good_t
        if g is not None:
            good = st[at["good"]]
            for name, sl in SAFE_AT.items():
                good[sl] = getattr(g, name)
            st[at["good_tension"]] = g.tether_tension_n
        st[at["have_last_w"]] = 0.0 if self._last_w is None else 1.0
        if self._last_w is not None:
            st[at["last_w"]] = self._last_w
        st[at["gyro_run"]] = self._gyro_stuck.count
        have_joints = 1.0
        nat = self._native
        for name, view in zip(nat.NAMES, nat.views, strict=True):
            cur = getattr(self, name)
            if cur is None:
                have_joints = 0.0
            elif cur is not view:
                view[:] = cur
                setattr(self, name, view)
        st[at["have_joints"]] = have_joints
        st[at["stall_run"]] = [r.count for r in self._stall]
        st[at["have_last_closure"]] = 0.0 if self._last_closure is None else 1.0
        if self._last_closure is not None:
            st[at["last_closure"]] = self._last_closure
        st[at["hand_run"]] = [r.count for r in self._hand_stuck]
        lag = self._rotor_cmd_lag
        have_lag = lag is not None and self._rotor_t is not None
        st[at["have_lag"]] = 1.0 if have_lag else 0.0
        if have_lag:
            st[at["lag"]][: len(lag)] = lag  # type: ignore[arg-type]
            st[at["rotor_t"]] = self._rotor_t
        for key, attr in _RUNS:
            st[at[key]] = getattr(self, attr).count
        st[at["ahrs_offset"]] = self._ahrs_offset
        n = len(self._z_hist)
        if n:
            c.zh[:n] = list(self._z_hist)
        st[at["zh_head"]] = 0.0
        st[at["zh_n"]] = n
        self._c_owns = True
        return True

    def _pull(self) -> None:
        """Take the state between ticks back from C (before the reference runs a tick)."""
        c = self._c
        st, at = c.st, c.at_st
        self._good_t = float(st[at["good_t"]][0])
        if st[at["have_good"]][0]:
            self._good = _state_from(st[at["good"]].copy(), self._good_t, float(st[at["good_tension"]][0]))
        self._last_w = st[at["last_w"]].copy() if st[at["have_last_w"]][0] else None
        self._gyro_stuck.count = int(st[at["gyro_run"]][0])
        for r, x in zip(self._stall, st[at["stall_run"]].tolist(), strict=True):
            r.count = int(x)
        self._last_closure = st[at["last_closure"]].copy() if st[at["have_last_closure"]][0] else None
        for r, x in zip(self._hand_stuck, st[at["hand_run"]].tolist(), strict=True):
            r.count = int(x)
        if st[at["have_lag"]][0]:
            self._rotor_cmd_lag = st[at["lag"]][: self.robot.airframe.n_rotors].tolist()
            self._rotor_t = float(st[at["rotor_t"]][0])
        for key, attr in _RUNS:
            getattr(self, attr).count = int(st[at[key]][0])
        self._ahrs_offset[:] = st[at["ahrs_offset"]]
        head, n = int(st[at["zh_head"]][0]), int(st[at["zh_n"]][0])
        rows = c.zh[(head + np.arange(n)) % c.zh.shape[0]]
        self._z_hist = deque(tuple(r) for r in rows.tolist())
        self._c_owns = False

    def _check(self, state: RobotState, motor_refs: Array | None, closure_cmd: Array | None) -> Health:
        p = self.p
        now: dict[str, float] = {}
        t = number(getattr(state, "t_s", None))
        t_s = t if t is not None else (self._good.t_s if self._good is not None else 0.0)
        good = self._good
        safe = RobotState(
            t_s=t_s,
            p_W=good.p_W.copy() if good else np.zeros(3),
            v_W=np.zeros(3),
            quat_WB=good.quat_WB.copy() if good else np.array([1.0, 0.0, 0.0, 0.0]),
            euler_rad=good.euler_rad.copy() if good else np.zeros(3),
            w_B=np.zeros(3),
            q_lb=good.q_lb.copy() if good else np.zeros(12),
            dq_lb=np.zeros(12),
            q_motors_rad=good.q_motors_rad.copy() if good else np.zeros(14),
            hand_closure=good.hand_closure.copy() if good else np.zeros(2),
            tether_tension_n=self.tether_force_n,
            mocap_valid=False,
            mocap_age_s=0.0,
        )
        h = Health(safe)

        # ---- motion capture
        pos = vector(getattr(state, "p_W", None), 3)
        quat = vector(getattr(state, "quat_WB", None), 4)
        vel = vector(getattr(state, "v_W", None), 3)
        valid_flag = getattr(state, "mocap_valid", False)
        age = number(getattr(state, "mocap_age_s", 0.0))
        mocap_ok = True
        qn = math.sqrt(float(quat.dot(quat))) if quat is not None else 0.0  # |quat|, once
        if valid_flag is not True:
            self._raise(t_s, "mocap_dropped", "the motion-capture system lost the body", now)
            mocap_ok = False
        elif (
            t is None
            or pos is None
            or quat is None
            or abs(qn - 1.0) > 0.05
            or not (self.ws_lo[0] <= pos[0] <= self.ws_hi[0])
            or not (self.ws_lo[1] <= pos[1] <= self.ws_hi[1])
            or not (self.ws_lo[2] <= pos[2] <= self.ws_hi[2])
        ):
            self._raise(t_s, "mocap_invalid", "pose non-finite, not a rotation, or outside the lab", now)
            mocap_ok = False
        elif age is None or age < 0.0 or age > p.mocap_max_age_s:
            # the stream stopped (a frozen tracker, a dropped network): its newest pose ages
            self._raise(t_s, "mocap_stale", f"newest pose {age} s old (at most {p.mocap_max_age_s} s)", now)
            mocap_ok = False
        elif good is not None:
            dt = max(t_s - self._good_t, 0.0)
            d = pos - good.p_W
            step = math.sqrt(float(d @ d))
            turn = 2.0 * math.acos(min(1.0, abs(float(quat.dot(good.quat_WB))) / qn))
            if step > p.mocap_jump_floor_m + p.mocap_max_speed_m_s * dt or turn > 0.05 + p.mocap_max_turn_rad_s * dt:
                self._raise(t_s, "mocap_jump", f"moved {step * 100:.1f} cm / {math.degrees(turn):.1f} deg", now)
                mocap_ok = False
        if mocap_ok and pos is not None and quat is not None:
            q = quat / qn
            safe.p_W, safe.quat_WB = pos.copy(), q
            safe.euler_rad = _euler_zyx(q)
            safe.v_W = vel if vel is not None else np.zeros(3)
            safe.mocap_valid = True
            safe.mocap_age_s = float(age or 0.0)
        h.mocap_ok = mocap_ok
        h.mocap_recovered = mocap_ok and not self._mocap_was_ok
        self._mocap_was_ok = mocap_ok

        # ---- gyro
        w = vector(getattr(state, "w_B", None), 3)
        if w is None or max(abs(float(w[0])), abs(float(w[1])), abs(float(w[2]))) > p.gyro_max_rad_s:
            self._raise(t_s, "gyro_invalid", "gyro sample non-finite or beyond the IMU's range", now)
            h.gyro_ok = False
            self._gyro_stuck(False)
        else:
            lw = self._last_w
            same = lw is not None and w[0] == lw[0] and w[1] == lw[1] and w[2] == lw[2]
            self._last_w = w.copy()
            if self._gyro_stuck(same):
                self._raise(t_s, "gyro_stuck", f"{self._gyro_stuck.count} identical gyro samples", now)
                h.gyro_ok = False
            else:
                safe.w_B = w

        # ---- joints and motors
        self._check_joints(state, h, now, t_s, motor_refs)

        # ---- hands
        closure = vector(getattr(state, "hand_closure", None), 2)
        cmd_c = vector(closure_cmd, 2)
        for side, name in enumerate(("left", "right")):
            if closure is None or not -0.05 <= closure[side] <= 1.05:
                h.hands_ok[side] = False
                self._raise(t_s, f"hand_stuck_{name}", "closure reading non-finite or outside [0, 1]", now)
                continue
            moving = self._last_closure is not None and abs(closure[side] - self._last_closure[side]) > 1e-6
            off = cmd_c is not None and abs(cmd_c[side] - closure[side]) > p.hand_stuck_error
            code = f"hand_stuck_{name}"
            stuck_at = self._hand_stuck_at[side]
            if stuck_at is not None and abs(closure[side] - stuck_at) < 1e-3:
                # stays caught until the hand moves again (the stack no longer pushes it, so the
                # command no longer differs from where it is)
                h.hands_ok[side] = False
                now[code] = self.active.get(code, t_s)
            elif self._hand_stuck[side](off and not moving) and cmd_c is not None:
                h.hands_ok[side] = False
                self._hand_stuck_at[side] = float(closure[side])
                what = f"closure stays at {closure[side]:.2f}, commanded {cmd_c[side]:.2f}"
                self._raise(t_s, code, what, now)
            else:
                self._hand_stuck_at[side] = None
        if closure is not None:
            safe.hand_closure = np.minimum(np.maximum(closure, 0.0), 1.0)  # np.clip, at a third of its cost
            self._last_closure = closure.copy()

        # ---- rotors (ESC telemetry)
        self._check_rotors(state, h, now, t_s)

        # ---- tether load cell
        self._check_tether(state, h, now, t_s)

        # ---- a rigid rope (the counterweight jammed or at an end stop): over the last window the
        # altitude reference moved one way, the robot did not move, and the rope force moved the
        # other way with the thrust the altitude law took off or put on. Resting on a table or on
        # the rig's own stop also keeps the robot still, but there the rope force stays (the
        # counterweight is free): that is contact, not a fault. A steady offset alone (droop
        # under a steady load, or an F_t model error) is not a fault either, and in steady state
        # it cannot be told from a jam.
        f_t = self.tether_force_n
        if self.z_ref is not None and mocap_ok and f_t > 0.0 and h.tether in ("ok", "overload"):
            z = float(safe.p_W[2])
            self._z_hist.append((t_s, self.z_ref, z, h.tether_n))
            while self._z_hist and self._z_hist[0][0] < t_s - p.tether_rigid_window_s:
                self._z_hist.popleft()
            t0, ref0, z0, f0 = self._z_hist[0]
            d_ref, d_f = self.z_ref - ref0, h.tether_n - f0
            # ... and it is still not moving now: the counterweight's guide sticks (Coulomb
            # friction holds it until the rope force has changed by up to twice the friction), so
            # a free rope can look rigid for a window and then break away; a jam stays put.
            # (the height at the start of that recent span is looked up only when the rest holds)
            since = t_s - p.tether_rigid_recent_s
            rigid = (
                t_s - t0 >= 0.9 * p.tether_rigid_window_s
                and abs(d_ref) > p.tether_rigid_ref_m
                and abs(z - z0) < p.tether_rigid_motion_m
                and abs(z - next(zz for tt, _, zz, _ in self._z_hist if tt >= since)) < p.tether_rigid_recent_m
                and d_f * d_ref < 0.0
                and abs(d_f) > p.tether_rigid_force_n
            )
            if rigid:  # the reference went one way all along, half of it in each half of the window
                # (a free robot lags a fresh ramp a while; a turn makes it pause: neither is a jam)
                refs = np.array([r for _, r, _, _ in self._z_hist])
                half = refs[len(refs) // 2] - ref0
                rigid = bool(np.all(np.diff(refs) * np.sign(d_ref) >= -1e-9)) and (
                    abs(half) > 0.35 * abs(d_ref) and abs(d_ref - half) > 0.35 * abs(d_ref)
                )
            if rigid:
                what = (
                    f"reference moved {100 * abs(d_ref):.1f} cm, robot {1000 * abs(z - z0):.0f} mm, rope {d_f:+.1f} N"
                )
                self._raise(t_s, "tether_rigid", what, now)
                self._rigid_until = t_s + 2.0  # stays named a while: the stack stops pushing, so it clears
            elif t_s < self._rigid_until and "tether_rigid" in self.active:
                now["tether_rigid"] = self.active["tether_rigid"]
        else:
            self._z_hist.clear()

        # ---- AHRS against motion capture
        ahrs = vector(getattr(state, "ahrs_euler_rad", None), 3)
        if ahrs is not None and mocap_ok:
            off = ahrs[:2] - safe.euler_rad[:2]
            off = (off + math.pi) % (2.0 * math.pi) - math.pi
            if self._ahrs(max(abs(float(off[0])), abs(float(off[1]))) > p.ahrs_max_offset_rad):
                self._ahrs_offset += 0.2 * (off - self._ahrs_offset)
                self._raise(t_s, "ahrs_bias", f"AHRS off by {np.degrees(off).round(1).tolist()} deg", now)
            else:
                self._ahrs_offset[:] = 0.0 if self._ahrs.count == 0 else self._ahrs_offset
        elif "ahrs_bias" in self.active:
            now["ahrs_bias"] = self.active["ahrs_bias"]  # cannot tell without a pose: keep the last offset
        h.ahrs_offset_rad = self._ahrs_offset.copy() if ("ahrs_bias" in now) else np.zeros(2)

        for code in self._latched:
            if code not in now:
                now[code] = self.active.get(code, t_s)
        for code in self.active:
            if code not in now:
                self.events.append((t_s, f"{code} cleared"))
        self.active = now
        h.active = dict(now)
        if mocap_ok:
            self._good = RobotState(
                t_s,
                safe.p_W.copy(),
                safe.v_W.copy(),
                safe.quat_WB.copy(),
                safe.euler_rad.copy(),
                safe.w_B.copy(),
                safe.q_lb.copy(),
                safe.dq_lb.copy(),
                safe.q_motors_rad.copy(),
                safe.hand_closure.copy(),
                safe.tether_tension_n,
            )
            self._good_t = t_s
        elif self._good is not None:  # keep the joints and hands current even when blind
            self._good.q_lb = safe.q_lb.copy()
            self._good.q_motors_rad = safe.q_motors_rad.copy()
            self._good.hand_closure = safe.hand_closure.copy()
        return h


# the runs C keeps: its state's field, the monitor's _Run
_RUNS = (
    ("out_run", "_rotor_out"),
    ("stuck_run", "_rotor_stuck"),
    ("weak_run", "_rotor_weak"),
    ("slack_run", "_slack"),
    ("overload_run", "_overload"),
    ("ahrs_run", "_ahrs"),
)


def _put(x: object, view: Array, shape: tuple[int, ...]) -> float | None:
    """``x`` into the C tick's input ``view``: 1.0; 0.0 where it is None (not there); None where
    it is anything but a float64 array of ``shape`` (the reference judges it)."""
    if x is None:
        return 0.0
    if type(x) is np.ndarray and x.dtype is F8 and x.shape == shape:
        view[: shape[0]] = x
        return 1.0
    return None


def _natives(monitor: HealthMonitor, native: bool | None) -> tuple[Any, Any]:
    """The joints' numbers and the usual tick in C (None, None: numpy). They share the joints'
    state: NativeJoints' is a view of NativeHealth's."""
    from samavatar.control import native as nm

    if not nm.wanted(native, "joint check"):
        return None, None
    p = monitor.p
    joints = np.concatenate(
        [
            monitor.q_lo,
            monitor.q_hi,
            monitor.F.ravel(),
            [p.encoder_stuck_ticks, p.encoder_stuck_motion_rad, p.motor_stall_error_rad],
        ]
    )
    air = monitor.robot.airframe
    if air.n_rotors > nm.MAX_ROTORS:  # the C tick has room for MAX_ROTORS: the joints alone
        return nm.NativeJoints(joints), None
    at, n = field_slices(nm.HEALTH_CONSTS)
    consts = np.zeros(n)
    for name, value in (
        ("mocap_max_age", p.mocap_max_age_s),
        ("max_speed", p.mocap_max_speed_m_s),
        ("jump_floor", p.mocap_jump_floor_m),
        ("max_turn", p.mocap_max_turn_rad_s),
        ("ws_lo", monitor.ws_lo),
        ("ws_hi", monitor.ws_hi),
        ("gyro_max", p.gyro_max_rad_s),
        ("gyro_ticks", p.gyro_stuck_ticks),
        ("hand_error", p.hand_stuck_error),
        ("hand_ticks", p.hand_stuck_ticks),
        ("stall_ticks", p.motor_stall_ticks),
        ("rotor_out_ratio", p.rotor_out_ratio),
        ("rotor_stuck_speed", p.rotor_stuck_speed),
        ("rotor_stuck_margin", p.rotor_stuck_margin),
        ("rotor_min_median", p.rotor_min_median),
        ("rotor_ticks", p.rotor_ticks),
        ("n_rotors", air.n_rotors),
        ("rotor_tau", air.rotor_time_constant_s),
        ("slack_fraction", p.tether_slack_fraction),
        ("overload_n", p.tether_overload_n),
        ("tether_ticks", p.tether_ticks),
        ("rigid_window", p.tether_rigid_window_s),
        ("rigid_ref", p.tether_rigid_ref_m),
        ("rigid_motion", p.tether_rigid_motion_m),
        ("rigid_force", p.tether_rigid_force_n),
        ("rigid_recent_s", p.tether_rigid_recent_s),
        ("rigid_recent_m", p.tether_rigid_recent_m),
        ("ahrs_max", p.ahrs_max_offset_rad),
        ("ahrs_ticks", p.ahrs_ticks),
        ("joints", joints),
    ):
        consts[at[name]] = value
    health = nm.NativeHealth(consts)
    return nm.NativeJoints(joints, health.st[health.at_st["joints"]]), health
