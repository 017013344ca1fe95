"""The onboard stack against bad sensor data: validation, the health monitor, the guarded tick."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from samavatar.control.base import ControllerModel
from samavatar.control.health import HealthMonitor
from samavatar.control.link import InputGate
from samavatar.control.planner import OperatorIntent
from samavatar.control.stack import OnboardStack
from samavatar.control.stack_core import TILT_LIMIT_RAD, YAW_RATE_LIMIT_RAD_S
from samavatar.interfaces import Command, RobotState, zeros_state
from samavatar.params import DEFAULT_CONTROL, DEFAULT_ROBOT, POSES

F_T = 147.1


def good_state(t: float = 0.0, z: float = 1.5) -> RobotState:
    s = zeros_state(t)
    s.p_W = np.array([0.0, 0.0, z])
    s.q_lb = np.array(POSES["home"], dtype=float)
    from samavatar.tendons import motors_from_joints

    s.q_motors_rad = np.concatenate([motors_from_joints(s.q_lb[:5]), motors_from_joints(s.q_lb[5:10]), s.q_lb[10:12]])
    s.tether_tension_n = F_T
    s.w_B = np.array([0.001, -0.002, 0.0005])
    return s


def started_stack(one_call: bool = True) -> OnboardStack:
    stack = OnboardStack(ControllerModel.nominal(DEFAULT_ROBOT, F_T), one_call=one_call)
    stack.start(good_state())
    return stack


def assert_safe(cmd: Command) -> None:
    ap = cmd.autopilot
    assert ap.horizontal_mode in ("angle", "rate")
    assert 0.0 <= ap.thrust_fraction <= 1.0
    lim = TILT_LIMIT_RAD if ap.horizontal_mode == "angle" else DEFAULT_CONTROL.base.max_tilt_rate_cmd_rad_s
    for x in (ap.roll, ap.pitch):
        assert math.isfinite(x) and abs(x) <= lim
    assert math.isfinite(ap.yaw_rate) and abs(ap.yaw_rate) <= YAW_RATE_LIMIT_RAD_S
    for v in (cmd.left_arm_motors_rad, cmd.right_arm_motors_rad, cmd.head_rad, cmd.hand_closure):
        if v is not None:
            assert np.all(np.isfinite(v))
    if cmd.hand_closure is not None:
        assert np.all((cmd.hand_closure >= 0.0) & (cmd.hand_closure <= 1.0))


# ----------------------------------------------------------------- property-based

bad_float = st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e300, 0.0, -5.0, 3.0])
maybe_float = st.one_of(st.floats(-10.0, 10.0), bad_float)


def vec(n: int) -> st.SearchStrategy[object]:
    good = st.lists(st.floats(-3.0, 3.0), min_size=n, max_size=n).map(np.array)
    bad = st.lists(maybe_float, min_size=n, max_size=n).map(np.array)
    wrong = st.sampled_from([None, np.zeros(n + 1), np.zeros(0), "junk", np.full((n, 2), 1.0)])
    return st.one_of(good, bad, wrong)


@st.composite
def hostile_state(draw: st.DrawFn) -> RobotState:
    s = good_state(draw(st.floats(0.0, 5.0)))
    for name, n in (
        ("p_W", 3),
        ("v_W", 3),
        ("quat_WB", 4),
        ("euler_rad", 3),
        ("w_B", 3),
        ("q_lb", 12),
        ("dq_lb", 12),
        ("q_motors_rad", 14),
        ("hand_closure", 2),
    ):
        if draw(st.booleans()):
            setattr(s, name, draw(vec(n)))
    if draw(st.booleans()):
        s.t_s = draw(st.one_of(bad_float, st.floats(-100.0, 100.0)))
    if draw(st.booleans()):
        s.tether_tension_n = draw(maybe_float)
    if draw(st.booleans()):
        s.mocap_valid = draw(st.sampled_from([False, None, 1, "yes"]))
    if draw(st.booleans()):
        s.mocap_age_s = draw(st.one_of(bad_float, st.floats(0.0, 10.0)))  # stale
    for name, n in (("ahrs_euler_rad", 3), ("rotor_speed_frac", 6), ("rotor_cmd_frac", 6)):
        if draw(st.booleans()):
            setattr(s, name, draw(vec(n)))
    return s


@st.composite
def hostile_intent(draw: st.DrawFn) -> OperatorIntent | None:
    if draw(st.booleans()):
        return None
    return OperatorIntent(
        draw(st.one_of(bad_float, st.floats(-10.0, 10.0))),
        draw(maybe_float),
        draw(maybe_float),
        draw(st.one_of(st.none(), st.lists(maybe_float, min_size=6, max_size=6).map(lambda v: np.reshape(v, (2, 3))))),
        draw(st.one_of(st.none(), vec(2))),  # type: ignore[arg-type]
        draw(st.one_of(st.none(), vec(2))),  # type: ignore[arg-type]
    )


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(hostile_state(), hostile_intent()), min_size=1, max_size=12))
def test_the_stack_never_raises_and_never_emits_a_bad_command(seq: list[tuple[RobotState, OperatorIntent]]) -> None:
    stack = started_stack()
    for state, intent in seq:
        cmd = stack.tick(state, intent)
        assert_safe(cmd)
    # and a good state afterwards still gives a good command
    assert_safe(stack.tick(good_state(6.0), OperatorIntent(6.0)))


# ----------------------------------------------------------------- one fault at a time


def test_a_good_state_raises_no_fault() -> None:
    mon = HealthMonitor(DEFAULT_ROBOT, F_T)
    for i in range(20):
        s = good_state(0.01 * i)
        s.p_W = s.p_W + np.random.default_rng(i).normal(0.0, 3e-4, 3)  # motion-capture noise
        s.w_B = np.random.default_rng(100 + i).normal(0.0, 0.003, 3)
        h = mon.check(s)
    assert h.active == {} and h.mocap_ok and h.gyro_ok and all(h.arms_ok) and h.tether == "ok"


@pytest.mark.parametrize(
    ("change", "code"),
    [
        (lambda s: setattr(s, "mocap_valid", False), "mocap_dropped"),
        (lambda s: setattr(s, "p_W", np.array([0.0, np.nan, 1.5])), "mocap_invalid"),
        (lambda s: setattr(s, "quat_WB", np.array([2.0, 0.0, 0.0, 0.0])), "mocap_invalid"),
        (lambda s: setattr(s, "mocap_age_s", 0.3), "mocap_stale"),
        (lambda s: setattr(s, "p_W", s.p_W + [0.2, 0.0, 0.0]), "mocap_jump"),
        (lambda s: setattr(s, "w_B", np.array([np.inf, 0.0, 0.0])), "gyro_invalid"),
        (lambda s: s.q_lb.__setitem__(7, np.nan), "encoder_right"),
        (lambda s: s.q_lb.__setitem__(11, 9.0), "encoder_head"),
        (lambda s: setattr(s, "tether_tension_n", math.nan), "tether_invalid"),
    ],
)
def test_each_bad_sample_is_named_at_once(change, code) -> None:  # type: ignore[no-untyped-def]
    mon = HealthMonitor(DEFAULT_ROBOT, F_T)
    mon.check(good_state(0.0))
    s = good_state(0.01)
    change(s)
    h = mon.check(s)
    assert code in h.active, h.active
    assert list(h.active) == [code]  # one bad field spoils only its own part
    safe = h.state
    for v in (safe.p_W, safe.quat_WB, safe.w_B, safe.q_lb, safe.q_motors_rad, safe.hand_closure):
        assert np.all(np.isfinite(v))
    assert math.isfinite(safe.tether_tension_n)


def test_stuck_and_frozen_sensors_need_a_few_ticks() -> None:
    mon = HealthMonitor(DEFAULT_ROBOT, F_T)
    s = good_state(0.0)
    for i in range(6):  # the same gyro sample, tick after tick
        s.t_s = 0.01 * i
        h = mon.check(s)
    p = DEFAULT_CONTROL.health
    assert list(h.active) == ["gyro_stuck"]
    assert h.active["gyro_stuck"] == pytest.approx(0.01 * p.gyro_stuck_ticks)  # that many repeats


def test_rotor_faults_from_esc_telemetry() -> None:
    mon = HealthMonitor(DEFAULT_ROBOT, F_T)
    cmd = np.full(6, 0.27)
    for i in range(5):
        s = good_state(0.01 * i)
        s.p_W = s.p_W + [0.0, 0.0, 1e-4 * i]
        s.w_B = s.w_B + 1e-4 * i
        s.rotor_cmd_frac = cmd
        speed = np.sqrt(cmd)
        speed[3] = 0.05  # out
        speed[1] = 0.99  # stuck at full
        s.rotor_speed_frac = speed
        h = mon.check(s)
    assert "rotor_out_3" in h.active and "rotor_stuck_1" in h.active
    assert h.rotors_out == 1 and h.rotors_stuck == 1


@pytest.mark.parametrize("weak_rotor", [None, 2])
def test_a_spinning_up_rotor_is_not_weak_a_weak_one_is(weak_rotor: int | None) -> None:
    """Out of an e-stop the throttle steps from 0 to hover and, one 50 Hz command later, to 0.5
    (the altitude law's correction); each rotor's thrust follows with the motor's 50 ms lag, so
    its speed trails sqrt(throttle) below 0.8 for longer than the weak-rotor check's 6 ticks.
    Compared with the lagged throttle that is no fault; a rotor giving 0.6 of its thrust is."""
    mon = HealthMonitor(DEFAULT_ROBOT, F_T)
    tau = DEFAULT_ROBOT.airframe.rotor_time_constant_s

    def throttle(t: float) -> float:
        return 0.0 if t < 0.1 else (0.27 if t < 0.14 else 0.5)

    thrust, seen = np.zeros(6), set()
    for i in range(80):  # 0.8 s of 10 ms ticks, the plant integrated at 1 ms in between
        t = 0.01 * i
        for k in range(10):
            thrust += (throttle(t + 0.001 * k) - thrust) * (1.0 - math.exp(-0.001 / tau))
        s = good_state(t)
        s.p_W = s.p_W + [0.0, 0.0, 1e-4 * (i % 3)]
        s.w_B = s.w_B + 1e-4 * (i % 3)
        s.rotor_cmd_frac = np.full(6, throttle(t))
        got = thrust.copy()
        if weak_rotor is not None:
            got[weak_rotor] *= 0.6
        s.rotor_speed_frac = np.sqrt(got)
        seen |= {c for c in mon.check(s).active if c.startswith("rotor")}
    assert seen == (set() if weak_rotor is None else {f"rotor_degraded_{weak_rotor}"})


def test_tether_slack_then_cut() -> None:
    mon = HealthMonitor(DEFAULT_ROBOT, F_T)
    for i in range(150):
        s = good_state(0.01 * i)
        s.p_W = s.p_W + [0.0, 0.0, 1e-4 * (i % 3)]
        s.w_B = s.w_B + 1e-4 * (i % 3)
        s.tether_tension_n = F_T if i < 10 else 0.3
        h = mon.check(s)
        if i == 13:
            assert h.tether == "slack"
    assert h.tether == "cut" and "tether_cut" in h.active


@pytest.mark.parametrize("breaks_away_s", [None, 0.8])
def test_a_jammed_counterweight_is_named_one_that_sticks_then_breaks_away_is_not(breaks_away_s: float | None) -> None:
    """The reference sinks 5 cm/s; the robot stays put and the rope force rises with the thrust
    the altitude law takes off (68 N/m of reference). A jam stays so; a counterweight held by its
    guide's stiction breaks away, and the robot follows (2 cm/s) while it has moved too little
    yet for the window's other tests to tell it from a jam."""
    mon = HealthMonitor(DEFAULT_ROBOT, F_T)
    z_ref0, z0 = 1.5, 1.5
    named_at = None
    for i in range(250):
        t = 0.01 * i
        mon.z_ref = z_ref0 - 0.05 * t
        z = z0
        if breaks_away_s is not None and t > breaks_away_s:
            z = z0 - 0.02 * (t - breaks_away_s)
        s = good_state(t, z)
        # the rope force rises until the guide lets go, then stays (sliding friction ~ sticking)
        t_stuck = t if breaks_away_s is None else min(t, breaks_away_s)
        s.tether_tension_n = F_T + 68.0 * 0.05 * t_stuck
        h = mon.check(s)
        if "tether_rigid" in h.active and named_at is None:
            named_at = t
    if breaks_away_s is None:
        assert named_at is not None and 0.9 <= named_at <= 1.2  # the window's length
    else:
        assert named_at is None


# ----------------------------------------------------------------- the stack's reactions


def test_an_exception_in_a_tick_becomes_hold_then_estop(monkeypatch: pytest.MonkeyPatch) -> None:
    stack = started_stack(one_call=False)  # the planner in Python (the C stack tick has its own: below)
    stack.tick(good_state(0.01), OperatorIntent(0.01))
    assert stack.supervisor.mode == "flying"

    def boom(*args: object) -> None:
        raise RuntimeError("a bug in the planner")

    monkeypatch.setattr(stack.planner, "update", boom)
    cmd = stack.tick(good_state(0.02), OperatorIntent(0.02))
    assert stack.supervisor.mode == "hold" and not cmd.autopilot.motors_off
    assert cmd.autopilot.horizontal_mode == "angle" and cmd.autopilot.roll == 0.0  # level on the autopilot
    assert any("tick_error: RuntimeError: a bug in the planner" in e for _, e in stack.events)
    for i in range(DEFAULT_CONTROL.health.max_tick_errors):
        cmd = stack.tick(good_state(0.03 + 0.01 * i), OperatorIntent(0.03 + 0.01 * i))
    assert stack.supervisor.mode == "estop" and cmd.autopilot.motors_off
    assert_safe(cmd)


def test_an_exception_in_the_c_stack_ticks_glue_becomes_hold_and_flies_on(monkeypatch: pytest.MonkeyPatch) -> None:
    stack = started_stack()
    if stack._fused is None:
        pytest.skip("the C stack tick does not build here")
    for t in (0.005, 0.01):  # (the first tick is the reference's: the monitor has no good state yet)
        stack.tick(good_state(t), OperatorIntent(t))
    assert stack.supervisor.mode == "flying" and stack.fused_ticks == 1

    def boom(*args: object) -> None:
        raise RuntimeError("a bug in the glue")

    monkeypatch.setattr(stack, "_fused_unpack", boom)
    cmd = stack.tick(good_state(0.02), OperatorIntent(0.02))
    assert stack.supervisor.mode == "hold" and not cmd.autopilot.motors_off
    assert cmd.autopilot.horizontal_mode == "angle" and cmd.autopilot.roll == 0.0  # level on the autopilot
    assert any("tick_error: RuntimeError: a bug in the glue" in e for _, e in stack.events)
    assert_safe(cmd)
    monkeypatch.undo()
    for i in range(3):  # the fault gone, the next fresh intent flies again (part by part, then in C)
        s = good_state(0.03 + 0.01 * i)
        s.w_B = s.w_B + 1e-4 * i  # (a gyro that reads the same for long is stuck)
        cmd = stack.tick(s, OperatorIntent(s.t_s))
    assert stack.supervisor.mode == "flying" and stack.fused_ticks >= 2
    assert_safe(cmd)


@pytest.mark.parametrize("one_call", [True, False])
def test_intents_from_before_a_lost_link_never_keep_the_robot_flying(one_call: bool) -> None:
    """After a lost link, intents stamped before it (late, reordered) are stale for good even
    when young enough for the watchdog: once the last good one is older than the timeout, the
    robot holds, through the C stack tick as part by part."""
    stack = started_stack(one_call=one_call)
    modes = []
    for k in range(1, 80):
        t = 0.01 * k
        s = good_state(t)
        s.w_B = s.w_B + 1e-4 * k  # (a gyro that reads the same for long is stuck)
        if k == 10:
            stack.supervisor.link_lost(t)
        # up to the loss and once after it, fresh intents; then ones from just before the loss
        it = OperatorIntent(t if k <= 11 else 0.095)
        stack.tick(s, it)
        modes.append(stack.supervisor.mode)
    timeout = DEFAULT_CONTROL.supervisor.watchdog_timeout_s
    assert modes[10] == "flying" and modes[-1] == "hold"  # back after the link, held by the watchdog
    first_hold = 11 + modes[11:].index("hold")
    assert abs(0.01 * (first_hold + 1) - (0.11 + timeout)) < 0.015
    if one_call:
        assert stack.fused_ticks > 20


def test_stale_intents_are_dropped_and_named() -> None:
    stack = started_stack()
    for i in range(1, 6):
        t = 0.01 * i
        stack.tick(good_state(t), OperatorIntent(t - 0.5, climb_rate_m_s=0.1))  # older than the watchdog
    assert stack.stale_intents == 5
    assert stack.last_health is not None and "link_delayed" in stack.last_health.active
    assert stack.planner.ref.z_m == pytest.approx(1.5)  # the stale climb was never flown


def test_estop_stops_the_rotors_and_reset_clears_intent() -> None:
    stack = started_stack()
    stack.tick(good_state(0.01), OperatorIntent(0.01, yaw_rate_rad_s=0.5))
    stack.supervisor.estop(0.02)
    cmd = stack.tick(good_state(0.02), OperatorIntent(0.02, yaw_rate_rad_s=0.5))
    assert cmd.autopilot.motors_off and cmd.autopilot.thrust_fraction == 0.0
    assert stack.reset_estop(good_state(0.5))
    cmd = stack.tick(good_state(0.51), OperatorIntent(0.45, yaw_rate_rad_s=0.5))  # from before the reset
    assert stack.supervisor.mode == "hold" and cmd.autopilot.yaw_rate == pytest.approx(0.0, abs=1e-9)


def test_mocap_loss_holds_level_on_the_autopilot_and_recovers_where_the_robot_is() -> None:
    stack = started_stack()
    stack.tick(good_state(0.01), OperatorIntent(0.01))
    blind = good_state(0.02)
    blind.mocap_valid = False
    cmd = stack.tick(blind, OperatorIntent(0.02, climb_rate_m_s=0.1))
    assert stack.supervisor.mode == "hold"
    assert cmd.autopilot.horizontal_mode == "angle" and (cmd.autopilot.roll, cmd.autopilot.pitch) == (0.0, 0.0)
    hover = (stack.base.mass_kg * DEFAULT_ROBOT.g - F_T) / DEFAULT_ROBOT.airframe.max_thrust_n
    assert cmd.autopilot.thrust_fraction == pytest.approx(hover, abs=0.01)
    assert any("mocap_dropped" in e for _, e in stack.events)
    back = good_state(0.5, z=1.53)  # it drifted 3 cm while blind
    stack.tick(back, OperatorIntent(0.5))
    assert stack.planner.ref.z_m == pytest.approx(1.53)  # holds where it is, no jump back


def test_input_gate_rate_limit_and_staleness() -> None:
    gate = InputGate(rate_hz=100.0, burst=10.0, max_age_s=0.1)
    # a flood: 1000 messages in 0.1 s pass at most burst + rate x time
    admitted = sum(gate.admit(1.0 + 1e-4 * i, 5.0 + 1e-4 * i) for i in range(1000))
    assert admitted <= 10 + 100 * 0.1 + 1
    assert gate.flooded(1.1) and gate.dropped["rate_limited"] > 900
    # a sender clock offset of 4 s is fine; a message that waited 0.3 s is not
    g2 = InputGate()
    assert g2.admit(10.0, 6.0) and g2.admit(10.02, 6.02)
    assert not g2.admit(10.5, 6.2)
    assert g2.delayed(10.5)


def test_a_caught_hand_stops_squeezing_but_may_still_open() -> None:
    stack = started_stack()
    rng = np.random.default_rng(3)

    def tick(i: int, closure: float) -> Command:
        s = good_state(0.01 * i)
        s.w_B = rng.normal(0.0, 0.003, 3)
        s.hand_closure = np.array([0.3, 0.0])  # the left hand is caught at 0.3 whatever it is told
        return stack.tick(s, OperatorIntent(0.01 * i, hand_closure=np.array([closure, 0.0])))

    for i in range(1, 60):  # the operator closes the left hand
        cmd = tick(i, 1.0)
    assert stack.last_health is not None and "hand_stuck_left" in stack.last_health.active
    assert cmd.hand_closure is not None and cmd.hand_closure[0] <= 0.3 + 1e-9  # no squeezing past where it is
    assert stack.supervisor.mode == "flying"  # a caught finger alone does not stop the robot
    for i in range(60, 100):  # the operator opens it
        cmd = tick(i, 0.0)
    assert cmd.hand_closure is not None and cmd.hand_closure[0] < 0.05
