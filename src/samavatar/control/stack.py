"""The whole onboard stack in one tick: health, supervisor, planner, base outer loop, arms, head, hands.

``OnboardStack.tick(state, intent)`` is what the onboard computer runs every control
period: numpy only, no I/O. It returns the :class:`~samavatar.interfaces.Command` for the
autopilot, the arm motors, the neck and the hands.

It never raises and never lets a bad number out:

1. the :class:`~samavatar.control.health.HealthMonitor` validates every field of the state
   and names each fault; the controllers only see its safe copy;
2. an operator intent older than the watchdog's timeout (or with no valid time) is dropped:
   it never counts as fresh (how late a message may arrive is the link's bound, see
   :class:`~samavatar.control.link.InputGate`);
3. faults keep the supervisor in hold and pick a reaction (see :data:`REACTIONS`);
4. an exception inside the tick becomes a hold command and an event; after
   ``health.max_tick_errors`` in a row, an e-stop;
5. the command is checked last: a non-finite value is replaced by the hold value and
   counted in :attr:`OnboardStack.blocked`, a finite one outside the autopilot's limits is
   clipped to them.

The Python here is the reference. With the native numerics (``native``), the
usual tick (in flight, a fresh intent, no fault named or to name) runs in one call into C
(onboard.c's ``sam_stack_tick``, through :meth:`OnboardStack._fused_tick`): the same steps in
the same order, on the state the Python objects keep, packed in and taken back each tick, so
any tick may go either way. Where C meets what only the reference does (a fault, a rare solve,
a value that is not finite) it hands the tick back at that step and this code runs the rest;
``tests/test_onboard_native.py`` holds the two equal, every hand-over included.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from samavatar.control.arm import ArmTask
from samavatar.control.base import BaseMode, BaseReferences, ControllerModel
from samavatar.control.health_state import Health, number, vector
from samavatar.control.planner import OperatorIntent
from samavatar.control.stack_core import TILT_LIMIT_RAD, YAW_RATE_LIMIT_RAD_S
from samavatar.control.stack_native import FusedStack, native_stack
from samavatar.geometry import Array
from samavatar.interfaces import AutopilotCommand, Command, RobotState
from samavatar.params import DEFAULT_CONTROL, ControlParams


class OnboardStack(FusedStack):
    def __init__(
        self,
        model: ControllerModel,
        mode: BaseMode = "proposed",
        params: ControlParams = DEFAULT_CONTROL,
        arm_task: ArmTask = "position",
        native: bool | None = None,
        one_call: bool = True,
    ) -> None:
        """``native``: the numerics in C (samavatar.control.native) where they build (None),
        always (True: an error where they do not) or never (False: the numpy reference).
        ``one_call``: with them, the usual tick as one call into C (sam_stack_tick); False: part
        by part, each C part called from the Python reference."""
        super().__init__(model, mode, params, arm_task, native)
        self._fused = native_stack(self) if one_call else None

    def start(self, state: RobotState, fly: bool = True) -> None:
        """Take the current state as the starting references (and arm, unless ``fly`` is False)."""
        self._take_references(state)
        if fly:
            self.supervisor.arm(state.t_s)

    def _take_references(self, state: RobotState) -> None:
        if state.mocap_valid is not True or vector(state.p_W, 3) is None or vector(state.q_lb, 12) is None:
            raise ValueError("no valid motion-capture pose and joint reading yet: cannot take the references")
        q = state.q_lb
        for side in range(2):
            self.arms[side].reset(q[5 * side : 5 * side + 5])
            self._frozen_arms[side] = None
        self._last_motors = np.concatenate([self.arms[0].motors(), self.arms[1].motors()])
        palms = np.array([self._palm_B(side) for side in range(2)])
        self.planner.reset(float(state.p_W[2]), float(state.euler_rad[2]), palms, np.array(self.head.view(q[10:12])))

    def reset_estop(self, state: RobotState, why: str = "e-stop reset") -> bool:
        """Leave the e-stop into a disarmed hold, holding where the robot is now (not where it
        was before the stop: altitude, heading, arms and head from the measured state).
        Returns False (and changes nothing) if the robot is not in e-stop or has no valid
        motion-capture pose to hold at."""
        if self.supervisor.mode != "estop":
            return False
        safe = self.health.check(state, self._last_motors, self._last_closure)
        if not safe.mocap_ok:  # no pose to hold at: stay stopped
            return False
        self._take_references(safe.state)
        return self.supervisor.reset(safe.state.t_s, why)

    def tare_tether(self, force_n: float) -> float:
        """Take a measured compensation force (the load cell's mean over a hover) as the model's
        F_t: what a team does before work when the counterweight or springs do not match the
        robot (the altitude law has no integrator: a mismatch dF floats the robot dF / (m k1) off
        its reference, onto the rig's stop if that is closer). The altitude law, the health
        monitor's slack and overload thresholds and the hold thrust all follow it. Returns the
        change [N]. Refused (ValueError, nothing changed) unless finite and within
        ``health.tare_max_change_fraction`` of the nominal force: a reading that far off is a
        broken rope or load cell, not a mismatch to trim away."""
        f = number(force_n)
        nominal = self._nominal_tether_n
        limit = self.params.health.tare_max_change_fraction * nominal
        if f is None or nominal <= 0.0 or abs(f - nominal) > limit:
            raise ValueError(
                f"tare force must be a finite reading within {limit:.1f} N of the nominal "
                f"{nominal:.1f} N; got {force_n!r}"
            )
        change = f - self.model.tether_force_n
        self.model = replace(self.model, tether_force_n=f)
        self.base.model = self.model
        self.health.tether_force_n = f
        robot = self.model.robot
        self._hover = min(max((self.base.mass_kg * robot.g - f) / self.model.max_thrust_n, 0.0), 1.0)
        self._hover_bias = 0.0
        self.events.append((self._last_t, f"tether_tared: F_t {f:.1f} N ({change:+.1f} N)"))
        return change

    def palm_orientation_B(self, side: int) -> Array:
        """Orientation of the palm reference (the CLIK's q_ad) in the body frame."""
        return np.array(self.mounts[side][:3, :3] @ self.arms[side].pose()[:3, :3])

    def _palm_B(self, side: int) -> Array:
        T = self.mounts[side]
        return np.array(T[:3, :3] @ self.arms[side].palm() + T[:3, 3])

    # ------------------------------------------------------------------ the tick

    def tick(self, state: RobotState, intent: OperatorIntent | None) -> Command:
        """One control period. Never raises; the command it returns is always finite.

        Where the C stack tick is built (every part in C), the usual tick (in
        flight, a fresh intent, no fault) runs in one call into it (onboard.c's sam_stack_tick);
        where that call hands a part back (a rare solve, a fault to name), the Python below
        runs that part and the rest, as it does every other tick: it is the reference."""
        code: int = 1
        done: Command | Health | None = None
        if self._fused is not None:
            try:
                code, done = self._fused_tick(state, intent)
            except Exception as exc:  # as in the reference: hold, say so, go on
                code, done = 4, self._guard(self._on_error(exc))
        if code == 0:
            assert isinstance(done, Command)
            self.fused_ticks += 1
            return done
        if code in (3, 4):  # the command is C's (guarded), or the hold of an error; the observation is the reference's
            assert isinstance(done, Command)
            cmd = done
        else:
            try:
                cmd = self._tick(state, intent, done if isinstance(done, Health) else None)
                self.errors_in_a_row = 0
            except Exception as exc:  # the loop that flies must not die: hold, say so, go on
                cmd = self._on_error(exc)
            cmd = self._guard(cmd)
        try:
            self._observe(cmd)
        except Exception as exc:  # an estimate that cannot be made is not used; the command stands
            self.observer.reset()
            self.events.append((self._last_t, f"estimation_error: {type(exc).__name__}: {exc}"[:200]))
        return cmd

    def _observe(self, cmd: Command) -> None:
        """Feed the observer this tick's validated state and the command that leaves the stack;
        its estimate is what the base controller uses next tick."""
        h = self.last_health
        if h is None:
            return
        s = h.state
        ok = h.mocap_ok and h.gyro_ok and all(h.arms_ok) and h.tether != "invalid"
        ok = ok and self.supervisor.mode in ("flying", "hold") and bool(self.base.last_inertia_B.any())
        hf = self.hand_forces
        arms_ok = (h.arms_ok[0], h.arms_ok[1])
        self._hand_ticks += 1
        if self._hand_ticks >= self._hand_every or not all(arms_ok) or not h.mocap_ok:
            self._hand_ticks = 0
            hands = hf.update(s.t_s, s.R_WB, s.q_lb, s.q_motors_rad, arms_ok, s.hand_closure)
            if not h.mocap_ok:  # the arms' forces are known without the pose, their direction in the room is not
                hands.valid[:] = False
                hf.last_torque_B, hf.last_force_W = np.zeros(3), np.zeros(3)
        self.base.estimate = self.observer.update(
            s.t_s,
            s.R_WB,
            s.v_W,
            s.w_B,
            self.base.mass_kg,
            self.base.last_com_B,
            self.base.last_inertia_B,
            h.tether_n,
            cmd.autopilot,
            ok,
            hf.last_torque_B,  # contact_torque_B and contact_force_W of its estimate (the
            hf.last_force_W,  # estimate is the same between its readings)
        )

    def _on_error(self, exc: BaseException) -> Command:
        t = self._last_t
        self.tick_errors += 1
        self.errors_in_a_row += 1
        what = f"{type(exc).__name__}: {exc}"[:200]
        sup = self.supervisor
        if self.errors_in_a_row >= self.params.health.max_tick_errors and sup.mode != "estop":
            self.events.append((t, f"tick_error: {what}; {self.errors_in_a_row} in a row: e-stop"))
            sup.estop(t, f"{self.errors_in_a_row} tick errors in a row")
        elif self.errors_in_a_row == 1:
            self.events.append((t, f"tick_error: {what}; hold"))
            sup.inhibit(t, ("tick_error",))
        if sup.mode in ("idle", "estop"):
            return self._stopped()
        return self._hold_command()

    def _stopped(self) -> Command:
        """Rotors off, arms where their references are, hands as they are."""
        arms = [self._frozen_arms[s] if self._frozen_arms[s] is not None else self.arms[s].motors() for s in range(2)]
        return Command(
            AutopilotCommand(0.0, 0.0, 0.0, 0.0, "angle", motors_off=True),
            arms[0],
            arms[1],
            None,
            self.hands.closure.copy(),
        )

    def _hold_command(self) -> Command:
        """Level on the autopilot's own attitude loop, thrust where it held lately, arms frozen."""
        ap = AutopilotCommand(self._hold_thrust, 0.0, 0.0, 0.0, "angle")
        return Command(ap, self._last_motors[:6].copy(), self._last_motors[6:].copy(), None, self._last_closure.copy())

    def _fresh_intent(self, intent: OperatorIntent | None, t: float, h: Health) -> OperatorIntent | None:
        if intent is None:
            return None
        ti = self._intent_time(intent, t)
        if ti is None:
            ti = number(getattr(intent, "t_s", None))
            if ti != self._stale_t:  # a message that arrived stale (not the last one, ageing: the watchdog's)
                self._stale_t = ti
                self.stale_intents += 1
                self._stale_run += 1
            if self._stale_run >= 3:
                h.active.setdefault("link_delayed", t)
            return None
        self._stale_run = 0
        self._stale_t = None
        return intent

    def _hold_reasons(self, h: Health) -> tuple[str, ...]:
        """Faults that keep the robot in hold (a biased AHRS or a caught finger alone do not)."""
        return tuple(c for c in h.active if not c.startswith(("ahrs_bias", "hand_stuck", "link_delayed")))

    def _update_reactions(self, h: Health, t: float) -> None:
        now = {}
        for code in h.active:
            now[code] = self.reactions.get(code) or reaction_for(code)
            if code not in self.reactions:
                self.events.append((t, f"{code}: {now[code]}"))
        self.reactions = now

    def _tick(self, state: RobotState, intent: OperatorIntent | None, h: Health | None = None) -> Command:
        """The tick (its command before the guard); ``h``: the health monitor's for this tick,
        already found (by the C stack tick, which left the rest to this)."""
        sup = self.supervisor
        self.health.z_ref = self.planner.ref.z_m
        if h is None:
            h = self.health.check(state, self._last_motors, self._last_closure)
        self.last_health = h
        s = h.state
        t = s.t_s
        self._last_t = t
        intent = self._fresh_intent(intent, t, h)
        if intent is not None:
            sup.intent_received(float(intent.t_s))
        self._update_reactions(h, t)
        sup.inhibit(t, self._hold_reasons(h))
        mode = sup.update(t)

        # arms and hands that can no longer be trusted are not driven
        for side in range(2):
            if not h.arms_ok[side] and self._frozen_arms[side] is None:
                self._frozen_arms[side] = s.q_motors_rad[6 * side : 6 * side + 6].copy()
            elif h.arms_ok[side] and self._frozen_arms[side] is not None:
                self.arms[side].reset(s.q_lb[5 * side : 5 * side + 5])  # take up from where the arm is
                self._frozen_arms[side] = None
            if not h.hands_ok[side]:  # stop squeezing: it may still open
                self.hands.closure[side] = min(float(self.hands.closure[side]), float(s.hand_closure[side]))
        if h.mocap_recovered:  # blind a while: hold where the robot is now, not where it was
            self.planner.ref.z_m = min(
                max(float(s.p_W[2]), self.planner.z0 - self.params.planner.altitude_band_m),
                self.planner.z0 + self.params.planner.altitude_band_m,
            )
            self.planner.ref.psi_rad = float(s.euler_rad[2])

        if mode in ("idle", "estop"):
            return self._stopped()
        if mode == "hold" or intent is None:
            held = OperatorIntent(t)  # rates zero, targets kept
            ref = self.planner.update(held, self.dt)
            ref.arm_joint_targets = None
            moving_arms = False
            closure_target = None  # keep the grasp
        else:
            ref = self.planner.update(intent, self.dt)
            moving_arms = h.mocap_ok
            closure_target = intent.hand_closure
        if h.tether == "overload":  # the rope will not pay out: do not push down on it
            self.planner.ref.z_m = min(self.planner.ref.z_m, float(s.p_W[2]))
        if "tether_rigid" in h.active and h.mocap_ok:  # stop pushing against the rope
            self.planner.ref.z_m = float(s.p_W[2])
        ap = self._base_command(h, mode)
        if moving_arms:
            self._drive_arms()
        if h.head_ok:
            head_q: Array | None = self.head.joints(float(ref.head_yaw_pitch_rad[0]), float(ref.head_yaw_pitch_rad[1]))
        else:
            head_q = None  # the neck keeps its last reference
        closure = self.hands.step(closure_target, self.dt)
        for side in range(2):
            if not h.hands_ok[side]:  # no further than it is: opening is still allowed
                closure[side] = self.hands.closure[side] = min(float(closure[side]), float(s.hand_closure[side]))
        arms = [self._frozen_arms[k] if self._frozen_arms[k] is not None else self.arms[k].motors() for k in range(2)]
        return Command(ap, arms[0], arms[1], head_q, closure)

    def _base_command(self, h: Health, mode: str) -> AutopilotCommand:
        s = h.state
        base_ref = BaseReferences(
            self.planner.ref.z_m,
            self.planner.ref.psi_rad,
            0.0,
            0.0,
            self.planner.ref.yaw_rate_rad_s if mode == "flying" else 0.0,
        )
        off = h.ahrs_offset_rad
        if not h.mocap_ok:
            return AutopilotCommand(self._hold_thrust, float(off[0]), float(off[1]), 0.0, "angle")
        # the tether: the model's F_t, or the load cell when the rope no longer behaves
        if h.tether in ("slack", "cut", "overload"):
            self._tether_ff_until = s.t_s + TETHER_SETTLE_S
        if s.t_s < self._tether_ff_until and h.tether != "invalid":
            x = h.tether_n
            self._tether_lp = x if self._tether_lp is None else self._tether_lp + 0.7 * (x - self._tether_lp)
            self.base.tether_force_n = self._tether_lp
        else:
            self._tether_lp = None
            self.base.tether_force_n = None
        self.base.moment_ff_B = self._stuck_rotor_moment(h)
        if not h.gyro_ok:  # level on the autopilot's own loop, altitude and heading on motion capture
            frac = self.base.thrust_n(s, base_ref) / self.model.max_thrust_n
            ap = AutopilotCommand(
                min(max(frac, 0.0), 1.0), float(off[0]), float(off[1]), self.base.yaw_rate(s, base_ref), "angle"
            )
        else:
            ap = self.base(s, base_ref)
            if ap.horizontal_mode == "angle":
                ap.roll += float(off[0])
                ap.pitch += float(off[1])
        n, lost = self.n_rotors, h.rotors_out
        if lost and n > lost:  # the rotors left carry the lost ones' share of the collective
            ap.thrust_fraction = min(1.0, ap.thrust_fraction * n / (n - lost))
        # (a stuck rotor is not subtracted from the collective: the rotors opposite it need
        # thrust to cancel its moment, so the robot climbs to the rig's stop, level)
        if h.tether == "ok" and not lost and math.isfinite(ap.thrust_fraction):
            self._hover_bias += 0.005 * (ap.thrust_fraction - self._hover - self._hover_bias)  # ~2 s
            self._hold_thrust = min(max(self._hover + self._hover_bias, 0.0), 1.0)
        return ap

    def _stuck_rotor_moment(self, h: Health) -> Array:
        """Minus the roll/pitch moment of stuck rotors' thrust beyond their share (the controller's
        copy of the hex-X layout: rotors at 30 + 60 k deg, radius from its airframe figures). The
        autopilot cannot move a stuck rotor, so it realises only (n - 1) / n of a moment it is
        asked for: the feedforward is scaled up by n / (n - 1)."""
        if not h.rotors_stuck:
            return np.zeros(2)
        n, r = self.n_rotors, self.model.robot.airframe.rotor_radius_m
        share = self._hold_thrust * self.model.max_thrust_n / n
        m = np.zeros(2)
        for code in h.active:
            if code.startswith("rotor_stuck_"):
                k = int(code.rsplit("_", 1)[1])
                az = math.radians(30.0) + 2.0 * math.pi * k / n
                excess = self.rotor_max_n - share
                m -= excess * np.array([r * math.sin(az), -r * math.cos(az)])
        return m * 1.5

    def _drive_arms(self) -> None:
        r = self.planner.ref
        if r.arm_joint_targets is not None:
            for side in range(2):
                if self._frozen_arms[side] is None:
                    self.arms[side].reset(r.arm_joint_targets[5 * side : 5 * side + 5])
            return
        for side in range(2):
            if self._frozen_arms[side] is not None:
                continue
            T_inv = self._mounts_inv[side]
            x_d = T_inv[:3, :3] @ r.hand_targets_B[side] + T_inv[:3, 3]
            R_d = None
            if self.arms[side].task == "pose":
                R_B = r.hand_orientations_B[side] if r.hand_orientations_B is not None else None
                R_d = T_inv[:3, :3] @ (R_B if R_B is not None else self.palm_orientation_B(side))
            self.arms[side].step(x_d, R_d)

    # ----------------------------------------------------------- last line of defence

    def _guard(self, cmd: Command) -> Command:
        """Nothing non-finite leaves the stack; finite values are clipped to the autopilot's limits."""
        ap = cmd.autopilot
        bad: list[str] = []
        if ap.horizontal_mode not in ("angle", "rate"):
            bad.append("horizontal_mode")
            ap.horizontal_mode = "angle"
            ap.roll = ap.pitch = 0.0
        lim = TILT_LIMIT_RAD if ap.horizontal_mode == "angle" else self.params.base.max_tilt_rate_cmd_rad_s

        def clip(name: str, v: object, lo: float, hi: float, safe: float) -> float:
            x = number(v)
            if x is None:
                bad.append(name)
                return safe
            return min(max(x, lo), hi)

        ap.thrust_fraction = clip("thrust_fraction", ap.thrust_fraction, 0.0, 1.0, self._hold_thrust)
        ap.roll = clip("roll", ap.roll, -lim, lim, 0.0)
        ap.pitch = clip("pitch", ap.pitch, -lim, lim, 0.0)
        ap.yaw_rate = clip("yaw_rate", ap.yaw_rate, -YAW_RATE_LIMIT_RAD_S, YAW_RATE_LIMIT_RAD_S, 0.0)
        ap.motors_off = ap.motors_off is True
        for k, name in enumerate(("left_arm_motors_rad", "right_arm_motors_rad")):
            v = getattr(cmd, name)
            if v is None:
                continue
            good = vector(v, 6)
            if good is None:
                bad.append(name)
                good = self._last_motors[6 * k : 6 * k + 6].copy()
            setattr(cmd, name, good)
            self._last_motors[6 * k : 6 * k + 6] = good
        if cmd.head_rad is not None:
            head = vector(cmd.head_rad, 2)
            if head is None:
                bad.append("head_rad")
            cmd.head_rad = None if head is None else np.minimum(np.maximum(head, self.head.q_min), self.head.q_max)
        if cmd.hand_closure is not None:
            hands = vector(cmd.hand_closure, 2)
            if hands is None:
                bad.append("hand_closure")
                hands = self._last_closure.copy()
            cmd.hand_closure = np.minimum(np.maximum(hands, 0.0), 1.0)  # np.clip, cheaper on two
            self._last_closure = cmd.hand_closure.copy()
        if bad:
            self.blocked += 1
            self.events.append((self._last_t, f"command_blocked: non-finite {', '.join(bad)} replaced"))
            del self.events[:-1000]
        return cmd


# After a slack rope the counterweight falls, catches the rope and swings for a while: the
# altitude law keeps cancelling the load cell's force (not the model's) this long after.
TETHER_SETTLE_S = 2.0

REACTIONS: dict[str, str] = {
    "mocap": "hold: level on the autopilot's AHRS (angle mode), thrust frozen at hover, arms frozen",
    "gyro": "hold: level on the autopilot's own attitude loop (angle mode), altitude and heading on motion capture",
    "encoder_head": "the neck keeps its last reference",
    "encoder": "hold; that arm is no longer driven; the CoM model takes the motors' encoders",
    "motor_stalled": "hold; that arm is no longer driven",
    "hand_stuck": "that hand no longer closes further (its grasp stays; it may still open)",
    "rotor_out": "hold on the rotors left (thrust scaled up for the lost one); land requested",
    "rotor_degraded": "hold; land requested",
    "rotor_stuck": "hold; land requested",
    "tether_slack": "hold on thrust alone: the altitude law cancels the load-cell force, not the model's",
    "tether_cut": "hold on thrust alone: the altitude law cancels the load-cell force, not the model's",
    "tether_overload": "hold where it is: no descent against the rigid rope; load-cell feedforward",
    "tether_invalid": "the altitude law keeps the model's tether force",
    "tether_rigid": "hold at the height it is at: the altitude reference stops pushing against the rope",
    "ahrs_bias": "angle commands corrected by the AHRS offset (rate mode does not use it)",
    "link_delayed": "stale operator input dropped; hold when none is fresh",
    "tick_error": "hold (e-stop if it repeats)",
}


def reaction_for(code: str) -> str:
    for prefix in sorted(REACTIONS, key=len, reverse=True):
        if code.startswith(prefix):
            return REACTIONS[prefix]
    return "hold"
