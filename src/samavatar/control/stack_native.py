"""The onboard stack's usual tick in one call into C (onboard.c's ``sam_stack_tick``): the stack's
state packed into its inputs and taken back each tick, and the tick handed back to the Python
reference (:class:`samavatar.control.stack.OnboardStack`) at the step C cannot take."""

from __future__ import annotations

from typing import Any

import numpy as np

from samavatar.control.health_state import Health
from samavatar.control.planner import OperatorIntent, References
from samavatar.control.stack_core import TILT_LIMIT_RAD, YAW_RATE_LIMIT_RAD_S, StackCore
from samavatar.geometry import F8, Array
from samavatar.interfaces import AutopilotCommand, Command, RobotState


class FusedStack(StackCore):
    """The C stack tick's hand-over on a :class:`StackCore`."""

    def _fused_tick(self, state: RobotState, intent: OperatorIntent | None) -> tuple[int, Command | Health | None]:
        """The usual tick in C (sam_stack_tick): (0, the command) when it ran whole; (3, the
        command) when its observation is left to the reference; (2, the Health of this tick)
        when the health monitor's tick ran and the rest is left to the reference; (1, None)
        when none of it ran (not a usual tick; nothing changed)."""
        sup = self.supervisor
        if sup.mode != "flying" or not sup.armed or sup.inhibited or self.reactions or intent is None:
            return 1, None
        if self._frozen_arms[0] is not None or self._frozen_arms[1] is not None:
            return 1, None
        t = getattr(state, "t_s", None)
        if not isinstance(t, float) or t < self._tether_ff_until:
            return 1, None
        # a fresh intent (what _fresh_intent would find): flying, the supervisor's last intent is
        # then at least as young (it flew on one after any lost link or reset), so its watchdog
        # keeps it flying; intent_received runs below, where it changes nothing else
        ti = self._intent_time(intent, t)
        if ti is None:
            return 1, None
        health, base = self.health, self.base
        health.z_ref = self.planner.ref.z_m
        wall = (base._held_torque, base._hold_until, base.at_rig_wall, base.last_cancelled_B)
        try:
            packed = self._fused_pack(state, intent) and health._c_pack(state, self._last_motors, self._last_closure)
        except Exception:  # an intent the reference must judge (it says what is wrong with it)
            packed = False
        code = self._fused.run() if packed and self._fused is not None else 1
        if code in (1, 2):  # the reference's base law runs this tick: the wall's state as it was
            base._held_torque, base._hold_until, base.at_rig_wall, base.last_cancelled_B = wall
        if code == 1:
            return 1, None
        taken = health._c_taken()
        if code == 2:
            return 2, health._c_health(taken)
        return code, self._fused_unpack(taken, intent, ti, code)

    def _fused_pack(self, state: RobotState, intent: OperatorIntent) -> bool:
        """The intent and the stack's state into the C tick's inputs (False: the reference's tick).
        In whole-body mode the observer's share of the base law too (from ``state``: the usual
        tick's safe state is the same; the rig wall's state it changes is put back by the
        caller where the reference then runs the law)."""
        f = self._fused
        assert f is not None
        x, i, ref = f.inp, f.ii, self.planner.ref
        base, f_t = self.base, self.model.tether_force_n
        if base.mode == "whole-body":  # (BaseController.thrust_n, attitude_rates; the others: zero)
            est = base.estimate
            x[i["cancel"]] = x[i["cancel"] + 1] = 0.0
            if est is not None and est.valid:
                if base.p.whole_body_cancels_lift:
                    lim = base.p.whole_body_max_force_n
                    f_t += min(max(est.lift_n - f_t, -lim), lim)
                x[i["cancel"] : i["cancel"] + 2] = base._cancelled_torque(state)
        x[i["climb"]] = float(intent.climb_rate_m_s)
        x[i["yaw_rate"]] = float(intent.yaw_rate_rad_s)
        v = f.i
        taken = []
        for key, value, shape in (
            ("targets", intent.hand_targets_B, (2, 3)),
            ("head", intent.head_yaw_pitch_rad, (2,)),
            ("joints", intent.arm_joint_targets, (10,)),
            ("orient", intent.hand_orientations_B, (2, 3, 3)),
        ):
            a = value if type(value) is np.ndarray and value.dtype is F8 else None
            if a is None and value is not None:
                a = np.asarray(value, dtype=float)
            taken.append(a)
            if a is not None and a.shape == shape:
                x[i[key] - 1] = 1.0  # (each has_ flag just before its field)
                v[key][...] = a
            else:
                x[i[key] - 1] = 0.0
        self._fused_arrays = (taken[2], taken[3])  # the joint targets and orientations, for the planner's ref
        c = intent.hand_closure
        if c is None or (type(c) is np.ndarray and c.dtype is F8 and c.shape == (2,)):
            a = c
        else:
            a = np.asarray(c, dtype=float).reshape(-1)  # (HandCommand's: any two)
        if a is not None and a.shape == (2,):
            x[i["has_closure"]] = 1.0
            v["closure"][:] = a
        else:
            x[i["has_closure"]] = 0.0
        x[i["z_ref"]] = ref.z_m
        x[i["psi_ref"]] = ref.psi_rad
        v["hands_ref"][...] = ref.hand_targets_B
        v["head_ref"][:] = ref.head_yaw_pitch_rad
        x[i["z0"]] = self.planner.z0
        q = v["q_arms"]
        q[:5] = self.arms[0].q
        q[5:] = self.arms[1].q
        v["hand_cmd"][:] = self.hands.closure
        x[i["f_t"]] = f_t
        x[i["hover"]] = self._hover
        x[i["hover_bias"]] = self._hover_bias
        x[i["hold_thrust"]] = self._hold_thrust
        x[i["hand_ticks"]] = self._hand_ticks
        flown = self.observer._queue[0]
        x[i["has_flown"]] = 0.0 if flown is None else 1.0
        if flown is not None:
            k = i["flown"]
            x[k], x[k + 1], x[k + 2] = flown
        v["hand_torque"][:] = self.hand_forces.last_torque_B
        v["hand_force"][:] = self.hand_forces.last_force_W
        return True

    def _fused_unpack(
        self, taken: tuple[Array, float, float, float], intent: OperatorIntent, t_intent: float, code: int
    ) -> Command:
        """What the C tick found, into the stack's parts (as their Python would have left them),
        and the command; with ``code`` 0 the observation's too. ``taken``: the health tick's
        output (last_health, built from it when read); ``t_intent``: the intent's time."""
        f = self._fused
        assert f is not None
        o = f.out.copy()  # the arrays below are views of this copy: new each tick, as the reference's
        v, i = o.tolist(), f.oi
        t = taken[1]
        self._last_health, self._health_later = None, taken
        self._last_t = t
        self._stale_run = 0
        self._stale_t = None
        self.supervisor.intent_received(t_intent)
        joints, orient = self._fused_arrays  # the intent's, as the planner takes them
        joints = joints if v[i["joints_ok"]] else None
        orient = orient if v[i["orient_ok"]] else None
        k, n = i["hands"], i["head"]
        self.planner.ref = References(
            v[i["z"]],
            v[i["psi"]],
            v[i["yaw_rate"]],
            o[k : k + 6].reshape(2, 3),
            joints,
            o[n : n + 2],
            intent.hand_closure,
            orient,
        )
        if v[i["targets_ok"]]:
            k, clamped = i["clamped"], self.planner.clamped
            clamped[0], clamped[1] = v[k] != 0.0, v[k + 1] != 0.0
        base = self.base
        base.tether_force_n = None
        self._tether_lp = None
        if base.moment_ff_B.tolist() != [0.0, 0.0]:  # (no stuck rotor: none to cancel)
            base.moment_ff_B = np.zeros(2)
        base.saturated = v[i["saturated"]] != 0.0
        angle = base.mode == "dji"  # (no attitude law: its outputs stay as they were)
        if not angle:
            k = i["ff"]  # ff, com, inertia in a row
            base.last_feedforward_B, base.last_com_B = o[k : k + 3], o[k + 3 : k + 6]
            base.last_inertia_B = o[k + 6 : k + 15].reshape(3, 3)
        k, d = i["q_arms"], i["diag"]
        left, right = self.arms
        left.q, right.q = o[k : k + 5], o[k + 5 : k + 10]
        if v[i["clik"]] != 0.0:
            left.last_sigma_min, left.last_w1, left.last_damping = v[d : d + 3]
            right.last_sigma_min, right.last_w1, right.last_damping = v[d + 3 : d + 6]
        k = i["hand_cmd"]
        self.hands.closure[:] = o[k : k + 2]
        self._hover_bias = v[i["hover_bias"]]
        self._hold_thrust = v[i["hold_thrust"]]
        k, m, n, c = i["ap"], i["motors"], i["head_q"], i["closure"]
        ap = AutopilotCommand(v[k], v[k + 1], v[k + 2], v[k + 3], "angle" if angle else "rate")
        closure = o[c : c + 2]
        cmd = Command(ap, o[m : m + 6], o[m + 6 : m + 12], o[n : n + 2], closure)
        self._last_motors[:] = o[m : m + 12]
        self._last_closure = closure.copy()
        self.errors_in_a_row = 0
        if code == 0:  # the observation
            self._hand_ticks = int(v[i["hand_ticks"]])
            hf, obs = self.hand_forces, self.observer
            if v[i["hands_read"]]:
                hf.estimate.t_s = t
                hf._take_native()
            obs_code = v[i["obs_code"]]
            if obs_code == -2.0:  # not in angle mode (WrenchObserver.update's not-ok path)
                if obs._started:
                    obs.reset()
                obs.estimate.t_s = t
            else:
                obs._queue.append((ap.thrust_fraction * obs.max_thrust_n, ap.roll, ap.pitch))
                obs._queue.popleft()
            if obs_code >= 0.0:
                obs._started = True
            if obs_code == 0.0:
                obs._take_native(t)
            elif obs_code == 2.0:  # not finite: start again
                obs.reset()
            base.estimate = obs.estimate
        return cmd


def native_stack(stack: StackCore) -> Any:
    """The C stack tick of ``stack`` (its constants filled in), or None where it does not apply:
    a part not in C, no command delay in the observer's model."""
    if not stack.native or stack.observer._delay < 1:
        return None
    if stack.arms[0].task != stack.arms[1].task or not np.array_equal(stack.arms[0].F_pinv, stack.arms[1].F_pinv):
        return None
    from samavatar.control import native as nm

    base, health, hf, obs = stack.base, stack.health, stack.hand_forces, stack.observer
    hc, mass = health._c, base.mass_model.backend
    left, right = stack.arms[0]._native, stack.arms[1]._native
    if (
        hc is None
        or not isinstance(mass, nm.NativeMass)
        or base._native is None
        or hf._native is None
        or obs._native is None
    ):
        return None
    if left is None or right is None:
        return None
    parts = {
        "health": hc._h.ptr,
        "health_in": hc.inp,
        "health_st": hc.st,
        "health_zh": hc.zh,
        "health_out": hc.out,
        "mass": mass._h.ptr,
        "att_in": base._native.inp,
        "att_out": base._native.out,
        "clik_left": left._h.ptr,
        "clik_right": right._h.ptr,
        "hands": hf._native._h.ptr,
        "hands_in": hf._native.up_in,
        "hands_st": hf._native.up_st,
        "hands_out": hf._native.up_out,
        "obs_in": obs._native.inp,
        "obs_st": obs._native.state,
        "obs_out": obs._native.out,
    }
    f = nm.NativeStack(parts, mass.n_frames)
    c, pl, p = f.c, stack.planner, stack.params
    c["dt"][0] = stack.dt
    c["max_climb"][0] = pl.p.max_climb_rate_m_s
    c["band"][0] = pl.p.altitude_band_m
    c["max_yaw_rate"][0] = pl.p.max_yaw_rate_rad_s
    c["max_hand_speed"][0] = pl.p.max_hand_speed_m_s
    c["max_head_rate"][0] = pl.p.max_head_rate_rad_s
    c["reach"][0] = pl.reach
    c["shoulders"][:] = np.concatenate([T[:3, 3] for T in pl.mounts])
    c["mass"][0] = base.mass_kg
    c["g"][0] = stack.model.robot.g
    c["max_thrust"][0] = stack.model.max_thrust_n
    c["b1"][0], c["k1"][0], c["k_yaw"][0] = base.p.b1, base.p.k1, base.p.k_yaw
    c["mounts_inv"][:] = np.concatenate([np.concatenate([T[:3, :3].ravel(), T[:3, 3]]) for T in stack._mounts_inv])
    c["mounts_R"][:] = np.concatenate([T[:3, :3].ravel() for T in stack.mounts])
    c["tilt_offset"][0] = stack.head.tilt_offset
    c["head_lo"][:], c["head_hi"][:] = stack.head.q_min, stack.head.q_max
    c["hand_rate"][0] = stack.hands.max_rate
    c["F_pinv"][:] = stack.arms[0].F_pinv.ravel()
    c["arm_lo"][:], c["arm_hi"][:] = stack.arms[0].q_min, stack.arms[0].q_max
    c["pose"][0] = 1.0 if stack.arms[0].task == "pose" else 0.0
    c["mode"][0] = ("dji", "proposed", "whole-body").index(base.mode)
    c["tilt_lim"][0] = TILT_LIMIT_RAD
    c["rate_lim"][0] = p.base.max_tilt_rate_cmd_rad_s
    c["yaw_lim"][0] = YAW_RATE_LIMIT_RAD_S
    c["hand_every"][0] = stack._hand_every
    return f
