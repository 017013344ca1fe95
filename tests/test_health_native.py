"""The health monitor's C parts (samavatar.control.native) against its numpy reference: the joint
checks, hostile readings, and the usual tick with the state it keeps between ticks."""

from __future__ import annotations

import math
import os
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from samavatar.control import native
from samavatar.control.base import ControllerModel
from samavatar.control.health import HealthMonitor
from samavatar.control.health_state import Health
from samavatar.control.planner import OperatorIntent
from samavatar.control.stack import OnboardStack
from samavatar.interfaces import RobotState, zeros_state
from samavatar.params import DEFAULT_ROBOT, POSES
from samavatar.sim.simulator import Simulator
from tests.test_health import hostile_state

if not native.available(verbose=False):
    if os.environ.get("CI"):  # CI installs a compiler: C numerics that do not build are a failure there
        pytest.fail("the native onboard numerics do not build here", pytrace=False)
    pytest.skip("the native onboard numerics do not build here (no C compiler?)", allow_module_level=True)


def _health_view(h: Health) -> tuple[object, ...]:
    s = h.state
    return (
        sorted(h.active),
        list(h.arms_ok),
        h.head_ok,
        h.rotors_out,
        h.rotors_stuck,
        s.q_lb.tolist(),
        s.dq_lb.tolist(),
        s.q_motors_rad.tolist(),
    )


def test_the_joint_checks_in_c_name_the_same_faults_as_the_reference() -> None:
    """Two monitors, one with the joints' numbers in C, fed the same readings: an encoder stuck
    while its motors move, a NaN joint, one out of its range, a stalled arm motor, a head reading
    gone, then good again; the same faults, the same safe joints, tick by tick."""
    from samavatar.tendons import motors_from_joints

    mons = [HealthMonitor(DEFAULT_ROBOT, 147.1, native=nat) for nat in (False, True)]
    assert mons[1].native and not mons[0].native
    home = np.array(POSES["home"], dtype=float)
    refs = np.concatenate([motors_from_joints(home[:5]), motors_from_joints(home[5:10])])
    seen: set[str] = set()
    for k in range(120):
        t = 0.01 * k
        q = home + 0.05 * np.sin(0.1 * k + np.arange(12))
        qm = np.concatenate([motors_from_joints(q[:5]), motors_from_joints(q[5:10]), q[10:12]])
        r = np.concatenate([motors_from_joints(q[:5]), motors_from_joints(q[5:10])])
        if 20 <= k < 35:
            q[2] = home[2]  # the left elbow's encoder stuck, its motors moving
        if k == 40:
            q[6] = np.nan
        if k == 50:
            q[11] = 5.0  # the neck beyond its range
        if 60 <= k < 75:
            qm[7] = refs[7] - 0.04  # a right-arm motor stalled just beyond motor_stall_error_rad (0.03)
            r[7] = refs[7]
        views = []
        for mon in mons:
            s = zeros_state(t)
            s.p_W = np.array([0.0, 0.0, 1.5])
            s.q_lb, s.q_motors_rad, s.tether_tension_n = q.copy(), qm.copy(), 147.1
            s.dq_lb = np.full(12, 0.01)
            s.w_B = np.array([0.001, -0.002, 0.0005 + 1e-6 * k])
            if k == 90:
                s.q_motors_rad = None  # type: ignore[assignment]  # the motor readings gone: the Python path runs
            views.append(_health_view(mon.check(s, r.copy(), np.zeros(2))))
        assert views[0] == views[1], k
        seen |= set(views[0][0])  # type: ignore[arg-type]
    assert {"encoder_left", "encoder_right", "encoder_head", "motor_stalled_right"} <= seen, seen


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(hostile_state(), min_size=1, max_size=12))
def test_hostile_readings_get_the_same_health_in_c_and_in_numpy(seq: list[RobotState]) -> None:
    mons = [HealthMonitor(DEFAULT_ROBOT, 147.1, native=nat) for nat in (False, True)]
    refs = np.zeros(12)
    for s in seq:
        a, b = (_health_view(m.check(s, refs, np.zeros(2))) for m in mons)
        assert a == b


View = tuple[tuple[object, ...], list[np.ndarray]]


def _full_view(h: Health, mon: HealthMonitor) -> View:
    """Everything a tick gives (and the monitor's record of it): the discrete part, compared
    exactly, and the float arrays, compared to rounding (the C quaternion norm and dot products
    are sums in a fixed order, numpy's may be BLAS's)."""
    s = h.state
    discrete = (
        sorted(h.active.items()),
        h.mocap_ok,
        h.gyro_ok,
        list(h.arms_ok),
        h.head_ok,
        list(h.hands_ok),
        h.rotors_out,
        h.rotors_stuck,
        h.tether,
        h.tether_n,
        h.mocap_recovered,
        s.t_s,
        s.tether_tension_n,
        s.mocap_valid,
        s.mocap_age_s,
        list(mon.events),
        dict(mon.first_seen),
    )
    names = ("p_W", "v_W", "quat_WB", "euler_rad", "w_B", "q_lb", "dq_lb", "q_motors_rad", "hand_closure")
    return discrete, [h.ahrs_offset_rad, *(np.asarray(getattr(s, n)) for n in names)]


def _same_health(a: View, b: View) -> None:
    assert a[0] == b[0]
    for x, y in zip(a[1], b[1], strict=True):
        np.testing.assert_allclose(x, y, rtol=1e-13, atol=1e-15)


def _same_between_ticks(a: HealthMonitor, b: HealthMonitor) -> None:
    """The state a monitor keeps between ticks (its attributes), the same in both."""
    for name in ("_good_t", "_rotor_t", "_mocap_was_ok", "_slack_since", "_hand_stuck_at", "_latched", "active"):
        assert getattr(a, name) == getattr(b, name), name
    for name in ("_gyro_stuck", "_rotor_out", "_rotor_stuck", "_rotor_weak", "_slack", "_overload", "_ahrs"):
        assert getattr(a, name).count == getattr(b, name).count, name
    assert [r.count for r in a._stall + a._hand_stuck] == [r.count for r in b._stall + b._hand_stuck]
    for name in ("_last_w", "_last_closure", "_rotor_cmd_lag", "_ahrs_offset", "_last_qlb", "_enc_runs"):
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None) == (y is None), name
        if x is not None:
            np.testing.assert_allclose(np.asarray(x, dtype=float), np.asarray(y, dtype=float), rtol=1e-13, err_msg=name)
    assert list(a._z_hist) == list(b._z_hist)
    assert (a._good is None) == (b._good is None)
    if a._good is not None and b._good is not None:
        for name in ("t_s", "p_W", "v_W", "quat_WB", "euler_rad", "w_B", "q_lb", "dq_lb", "q_motors_rad"):
            np.testing.assert_allclose(getattr(a._good, name), getattr(b._good, name), rtol=1e-13, atol=1e-15)
        assert a._good.tether_tension_n == b._good.tether_tension_n


def _recorded_monitor_inputs(ticks: int) -> list[tuple[RobotState, np.ndarray, np.ndarray, float]]:
    """What the stack's monitor was given in a closed-loop flight (paper-rig, the validation
    sequence's arm motion): the state, the motor references, the hands' command, z_ref."""
    from samavatar.experiments.validation import Sequence
    from samavatar.sim.realism import load_world

    sim = Simulator("rig", seed=0, spec=load_world("paper-rig"))
    # every tick through health.check (the stack's C tick calls C's directly)
    stack = OnboardStack(ControllerModel.nominal(sim.cad, sim.cad_tether_force_n), "proposed", one_call=False)
    rec: list[tuple[RobotState, np.ndarray, np.ndarray, float]] = []
    check = stack.health.check

    def spy(state: RobotState, refs: np.ndarray, closure: np.ndarray) -> Health:
        rec.append((state, refs.copy(), closure.copy(), stack.health.z_ref))  # type: ignore[arg-type]
        return check(state, refs, closure)

    stack.health.check = spy  # type: ignore[method-assign]
    st_ = sim.state()
    stack.start(st_)
    seq = Sequence(0.25)
    for _ in range(ticks):
        st_ = sim.step(stack.tick(st_, OperatorIntent(st_.t_s, arm_joint_targets=seq.joints(st_.t_s))))
    return rec[1:]  # from the second tick on: the motor references are there


def test_the_health_monitors_usual_tick_in_c_gives_what_the_reference_gives() -> None:
    """Two monitors, one with the usual tick in C, fed a recorded flight with every kind of fault
    injected in turn (a stale and a jumping pose, a stuck gyro, a rotor out and one stuck, a slack
    and an overloaded rope, a biased AHRS, a caught hand, a NaN joint, readings gone, the pose
    lost, a rigid rope) and good readings between them: every field of every tick's health, the
    events and the first sightings agree; C ran the good ticks and handed each fault back."""

    rec = _recorded_monitor_inputs(640)
    f_t = 147.1
    mons = [HealthMonitor(DEFAULT_ROBOT, f_t, native=nat) for nat in (False, True)]
    assert mons[1]._c is not None and mons[0]._c is None
    ran_c = 0
    run = mons[1]._c.run

    def counted() -> bool:
        nonlocal ran_c
        ok = run()
        ran_c += ok
        return ok

    mons[1]._c.run = counted  # type: ignore[method-assign]
    z_hold = None
    for k, (s0, refs, closure_cmd, z_ref) in enumerate(rec):
        s = replace(s0, **{n: np.array(getattr(s0, n), copy=True) for n in ("p_W", "w_B", "q_lb", "hand_closure")})
        s.tether_tension_n = f_t + 0.3 * math.sin(0.2 * k)
        cmd: np.ndarray | None = closure_cmd
        if 100 <= k < 110:
            s.mocap_age_s = 0.1  # the stream froze
        if k == 130:
            s.p_W = s.p_W + np.array([0.2, 0.0, 0.0])
        if 150 <= k < 160:
            s.w_B = np.array([0.01, 0.02, 0.03])
        if 180 <= k < 195:
            s.rotor_speed_frac = s.rotor_speed_frac.copy()  # type: ignore[union-attr]
            # the most loaded rotor (a lightly loaded one is not judged) at 0.3 of the speed its
            # throttle asks: out (under 0.35)
            s.rotor_speed_frac[5] = 0.3 * math.sqrt(s.rotor_cmd_frac[5])  # type: ignore[index]
        if 210 <= k < 220:
            s.rotor_speed_frac = s.rotor_speed_frac.copy()  # type: ignore[union-attr]
            s.rotor_speed_frac[4] = 1.0
        if 240 <= k < 250:
            s.tether_tension_n = 0.4 * f_t  # slack: under half the nominal force
        if 270 <= k < 280:
            s.tether_tension_n = f_t + 60.0
        if 300 <= k < 315:
            s.ahrs_euler_rad = s.euler_rad + np.array([0.0, 0.05, 0.0])  # pitch, then roll
        if 318 <= k < 328:
            s.ahrs_euler_rad = s.euler_rad + np.array([-0.05, 0.0, 0.0])
        if 330 <= k < 345:
            s.hand_closure = np.array([0.3, s.hand_closure[1]])
            cmd = np.array([0.37, closure_cmd[1]])  # 0.07 off: caught (over 0.05)
        if k == 360:
            s.q_lb[3] = np.nan
        if k == 370:
            s.rotor_speed_frac = None
        if k == 371:
            s.ahrs_euler_rad = None
        if k == 372:
            cmd = None
        if 380 <= k < 385:
            s.mocap_valid = False
        if 400 <= k < 560:  # the reference climbs, the robot stays, the rope force falls
            z_hold = s0.p_W[2] if z_hold is None else z_hold
            s.p_W[2] = z_hold
            # 6 cm/s for 0.5 s, then 0.59 times that: the first full window (0.9 s) has 0.39 of
            # its climb in its second half, just over the 0.35 that calls it rigid
            j = k - 400
            z_ref = z_hold + 0.0006 * min(j, 50) + 0.0006 / 1.7 * max(j - 50, 0)
            s.tether_tension_n = f_t - 0.03 * j
        views = []
        for mon in mons:
            mon.z_ref = None if k == 373 else z_ref
            views.append(_full_view(mon.check(s, refs, cmd), mon))
        _same_health(views[0], views[1])
        if k % 7 == 6:  # now and then the state between ticks, taken back from C, too
            if mons[1]._c_owns:
                mons[1]._pull()
            _same_between_ticks(mons[0], mons[1])
    seen = set(mons[0].first_seen)
    want = {"mocap_stale", "mocap_jump", "gyro_stuck", "rotor_out_5", "rotor_stuck_4", "tether_slack"}
    want |= {"tether_overload", "ahrs_bias", "hand_stuck_left", "encoder_left", "mocap_dropped", "tether_rigid"}
    assert want <= seen, (want - seen, seen)
    n_events = len(mons[0].events)  # one per raise and per clear
    assert ran_c > 0.6 * len(rec) and n_events > 20, (ran_c, n_events)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(hostile_state(), min_size=1, max_size=12), st.booleans())
def test_hostile_readings_get_the_whole_same_health_in_c_and_in_the_reference(
    seq: list[RobotState], with_cmd: bool
) -> None:
    mons = [HealthMonitor(DEFAULT_ROBOT, 147.1, native=nat) for nat in (False, True)]
    refs = np.zeros(12)
    for k, s in enumerate(seq):
        cmd = np.full(2, 0.5) if with_cmd else None
        for m in mons:
            m.z_ref = 1.5 + 0.001 * k
        a, b = (_full_view(m.check(s, refs, cmd), m) for m in mons)
        _same_health(a, b)
