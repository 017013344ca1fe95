"""The inner loops in C (samavatar.sim.native) against the Python reference: the same random
numbers drawn, the same trajectories (within TOL: the rounding of a few small matrix products
differs), the reference taking over for pushes and faults, and a clear word where C cannot run."""

from __future__ import annotations

import itertools
import math
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pytest

from samavatar.control.base import ControllerModel
from samavatar.control.planner import OperatorIntent
from samavatar.control.stack import OnboardStack
from samavatar.experiments.validation import Sequence
from samavatar.interfaces import Command, RobotState
from samavatar.params import DEFAULT_SIM, SimParams
from samavatar.sim import native
from samavatar.sim.core import StepClock
from samavatar.sim.realism import load_world
from samavatar.sim.simulator import Simulator

if not native.available(verbose=False):
    if os.environ.get("CI"):  # CI installs a compiler: a native path that does not build is a failure there
        pytest.fail("the native inner loops do not build here", pytrace=False)
    pytest.skip("the native inner loops do not build here (no C compiler?)", allow_module_level=True)

# [m], [rad], and relative to 1 + |value| for forces [N]: the two paths round a few small matrix
# products differently (1e-13), which a nearly slack rope amplifies most (1e-9 N at 3 N of
# tension); four orders of magnitude below any sensor's noise (mocap 0.3 mm, AHRS 0.5 mrad, load cell 0.2 N)
TOL = 1e-8


def _gap(a: list[np.ndarray] | np.ndarray, b: list[np.ndarray] | np.ndarray) -> float:
    """The largest difference, relative to 1 + |value| (absolute for small values, relative for forces)."""
    x, y = np.asarray(a), np.asarray(b)
    return float((np.abs(x - y) / (1.0 + np.abs(x))).max())


def _truth(sim: Simulator) -> np.ndarray:
    tr = sim.truth()
    scalars = [tr.tether_tension_n, tr.thrust_n, tr.generator_pos_m, tr.generator_vel_m_s, tr.radial_m]
    return np.concatenate([tr.p_W, tr.quat_WB, tr.euler_rad, tr.v_W, tr.w_B, tr.q_lb, tr.rotor_thrust_n, scalars])


def _sensed(st: RobotState) -> np.ndarray:
    """Every field of what the onboard software is told."""
    assert st.ahrs_euler_rad is not None and st.rotor_speed_frac is not None and st.rotor_cmd_frac is not None
    return np.concatenate(
        [
            [st.t_s, st.tether_tension_n, st.mocap_age_s, float(st.mocap_valid)],
            st.p_W,
            st.v_W,
            st.quat_WB,
            st.euler_rad,
            st.w_B,
            st.q_lb,
            st.dq_lb,
            st.q_motors_rad,
            st.hand_closure,
            st.ahrs_euler_rad,
            st.rotor_speed_frac,
            st.rotor_cmd_frac,
        ]
    )


def _same_draws(a: Simulator, b: Simulator) -> None:
    assert a.rng.bit_generator.state == b.rng.bit_generator.state
    assert a._rng_world.bit_generator.state == b._rng_world.bit_generator.state
    assert a._rng_telemetry.bit_generator.state == b._rng_telemetry.bit_generator.state


def test_the_validation_sequence_flies_the_same_in_c_and_in_python() -> None:
    """The paper-rig world (SDK rate and latency, turbulence, downwash, thrust noise, AHRS drift,
    mocap jitter and dropouts) under the onboard stack flying the fast validation sequence:
    attitude and position traces equal within TOL, every random number the same."""
    world = load_world("paper-rig")
    seq = Sequence(0.25)
    sims = {nat: Simulator("rig", seed=4, spec=world, native=nat) for nat in (False, True)}
    assert sims[True].native and not sims[False].native
    traces: dict[bool, list[np.ndarray]] = {True: [], False: []}
    meas: dict[bool, list[np.ndarray]] = {True: [], False: []}
    for nat, sim in sims.items():
        stack = OnboardStack(ControllerModel.nominal(sim.cad, sim.cad_tether_force_n), "proposed")
        st = sim.state()
        stack.start(st)
        for _ in range(round(seq.duration_s / sim.control_dt)):
            intent = OperatorIntent(st.t_s, arm_joint_targets=seq.joints(max(st.t_s - 4.0, 0.0)))
            st = sim.step(stack.tick(st, intent))
            traces[nat].append(_truth(sim))
            meas[nat].append(_sensed(st))
    a, b = np.array(traces[False]), np.array(traces[True])
    assert _gap(a, b) < TOL
    assert np.ptp(a[:, 6:9], axis=0).max() > 0.01  # it moved: the comparison is not of two resting states
    assert _gap(meas[False], meas[True]) < TOL  # every sensor too
    _same_draws(sims[False], sims[True])
    assert sims[True].mocap.dropped == sims[False].mocap.dropped > 0  # dropouts happened, the same ones
    ap_a, ap_b = sims[False].autopilot, sims[True].autopilot
    assert ap_a.command.horizontal_mode == ap_b.command.horizontal_mode
    assert abs(ap_a.command.thrust_fraction - ap_b.command.thrust_fraction) < TOL
    assert ap_a.saturation_count == ap_b.saturation_count


def _command(sim: Simulator, i: int, n: int, home: np.ndarray) -> Command:
    """Arms, neck and hands moving, the thrust stepping, angle and rate modes: every path of the loop."""
    t = sim.time
    cmd = Command()
    ap = cmd.autopilot
    ap.thrust_fraction = sim.world.hover_thrust_n / sim.robot.airframe.max_thrust_n + 0.02 * (i // 40 % 2)
    ap.roll = 0.02 * math.sin(3.0 * t)
    ap.horizontal_mode = "rate" if i // 60 % 2 else "angle"
    ap.yaw_rate = 0.05
    cmd.left_arm_motors_rad = home[:6] + 0.3 * math.sin(2.0 * t)
    cmd.right_arm_motors_rad = home[6:12] - 0.2 * math.sin(1.5 * t)
    cmd.head_rad = np.array([0.2 * math.sin(t), 0.1])
    cmd.hand_closure = np.array([0.5 + 0.5 * math.sin(2.0 * t), 1.0 if i > n // 2 else 0.0])
    return cmd


def _drive(sim: Simulator, n: int, out: list[np.ndarray]) -> None:
    home = sim.servos.ref.copy()
    for i in range(n):
        st = sim.step(_command(sim, i, n, home))
        out.append(np.concatenate([_truth(sim), _sensed(st)]))


@pytest.mark.parametrize("scene", ["rig", "free", "crane"])
def test_every_part_of_the_loop_is_the_same_in_each_scene(scene: str) -> None:
    """Without a world, a crane whose suspension point moves: the same trajectories."""

    def suspension(t: float) -> np.ndarray:
        return np.array([0.3 * math.sin(0.5 * t), 0.0, 4.0])

    kw = {"suspension": suspension} if scene == "crane" else {}
    out: dict[bool, list[np.ndarray]] = {True: [], False: []}
    sims = {}
    for nat in (False, True):
        sims[nat] = Simulator(scene, seed=1, native=nat, **kw)  # type: ignore[arg-type]
        _drive(sims[nat], 250, out[nat])
    assert _gap(out[False], out[True]) < TOL
    _same_draws(sims[False], sims[True])
    assert np.allclose(sims[True].servos.q, sims[False].servos.q, atol=TOL, rtol=0)
    assert np.array_equal(sims[True].hand_closure, sims[False].hand_closure)
    if scene == "crane":
        assert np.allclose(sims[True].data.mocap_pos, sims[False].data.mocap_pos, atol=1e-12)


def test_pushes_and_faults_run_on_the_reference_and_hand_back() -> None:
    """A push and a rotor fault in mid-flight: those periods run in Python, the rest in C; the
    flight equals the reference's from end to end."""
    out: dict[bool, list[np.ndarray]] = {True: [], False: []}
    for nat in (False, True):
        sim = Simulator("rig", seed=2, spec=load_world("paper-rig"), native=nat)
        sim.push([0.0, 15.0, 0.0], 0.2, start_s=0.5)
        sim.inject("esc_degraded:1@1.2+0.3=0.8")
        sim.inject("tether_slack@0.2+0.3=0.05")  # a fault of the model, not of the inner loops: C flies it
        _drive(sim, 200, out[nat])
        if nat:
            assert 200 - 20 - 30 - 2 <= sim.native_periods < 200 - 20 - 30 + 2  # all but the push's and the ESC's
        else:
            assert sim.native_periods == 0
    a, b = np.array(out[False]), np.array(out[True])
    assert _gap(a, b) < TOL
    assert np.abs(a[50:70, 0:3] - a[49, 0:3]).max() > 1e-3  # the push moved it


def test_a_long_advance_keeps_every_sample_and_release() -> None:
    """advance(n) over many periods at once (more mocap samples and SDK releases than one C call
    holds): the same as the reference's."""
    sims = {nat: Simulator("crane", seed=3, spec=load_world("paper-rig"), native=nat) for nat in (False, True)}
    for sim in sims.values():
        sim.apply_command(_command(sim, 0, 1, sim.servos.ref.copy()))
        sim.advance(1000)  # 1 s: 120 mocap samples, 50 SDK releases
    a, b = sims[False], sims[True]
    assert b.native_periods > 1 and len(a.mocap.samples()) == len(b.mocap.samples()) == 64  # the buffer's depth
    assert _gap(_truth(a), _truth(b)) < TOL
    pairs = zip(a.mocap.samples(), b.mocap.samples(), strict=True)
    assert all(_gap(x[2], y[2]) < TOL and x[0] == y[0] for x, y in pairs)
    _same_draws(a, b)


@pytest.mark.parametrize(
    "sensors",
    [{"joint_encoder_noise_rad": 1e-3, "gyro_noise_rad_s": 0.0}, {"tether_load_cell_noise_n": 0.0}],
    ids=["noisy encoders, a noise-free gyro", "a noise-free load cell"],
)
def test_the_sensors_read_in_c_draw_what_python_draws(sensors: dict[str, float]) -> None:
    """Simulator.state in C (sam_sense: the motion capture's buffer and filter, the noise) with
    the noises switched on and off that the default figures leave as they are (no world: a
    world's spec brings its own sensor figures): the same sensed values, every generator drawn
    alike."""
    figures = replace(DEFAULT_SIM, sensors=replace(DEFAULT_SIM.sensors, **sensors))
    out: dict[bool, list[np.ndarray]] = {True: [], False: []}
    sims = {}
    for nat in (False, True):
        sims[nat] = Simulator("rig", seed=5, sim=figures, native=nat)
        assert sims[nat].sim.sensors == figures.sensors
        _drive(sims[nat], 150, out[nat])
    assert _gap(out[False], out[True]) < TOL
    _same_draws(sims[False], sims[True])
    rows, nt = np.array(out[True]), len(_truth(sims[True]))
    err = rows[:, nt + 20 : nt + 32] - rows[:, 16:28]  # the encoders against the true joints
    if sensors.get("joint_encoder_noise_rad"):
        assert 0.7e-3 < err.std() < 1.3e-3
    else:
        assert not err.any()


def test_sensor_faults_in_c_read_what_python_reads() -> None:
    """The tracker frozen, then jumping; the gyro stuck; an encoder stuck then NaN: the state's
    faults act on what C read (its motion-capture buffer too) as on what Python read."""
    out: dict[bool, list[np.ndarray]] = {True: [], False: []}
    for nat in (False, True):
        sim = Simulator("rig", seed=7, spec=load_world("paper-rig"), native=nat)
        for f in ("mocap_frozen@0.3+0.2", "mocap_jump@0.7+0.1", "gyro_stuck@0.4+0.3", "encoder_stuck:3@0.2+0.5"):
            sim.inject(f)
        home, rows = sim.servos.ref.copy(), out[nat]
        for i in range(120):
            st = sim.step(_command(sim, i, 120, home))
            rows.append(np.concatenate([_truth(sim), _sensed(st)]))
        assert sim.native == nat and (sim.native_periods > 100 if nat else sim.native_periods == 0)
    a, b = np.array(out[False]), np.array(out[True])
    assert _gap(a, b) < TOL
    nt = len(_truth(sim))
    p = b[:, nt + 4 : nt + 7]  # the sensed position (after the truth and t, tension, age, valid)
    assert np.abs(p[31:48] - p[30]).max() == 0.0  # frozen: the same pose, tick after tick
    assert p[72, 0] - p[66, 0] > 0.05  # the jump (0.1 m along x)


def test_the_log_row_in_c_is_tick_row() -> None:
    """run()'s log row (fill_row: the truth, the sensed values and the command written in C)
    against tick_row's, signal by signal, with the onboard stack's estimates, native and
    reference, a push's periods (the reference flying, the row written in Python) among them: the
    same numbers (the radial distance to the last bit: libm's hypot against Python's)."""
    from samavatar.record.log import ROW_WIDTH, SIGNALS, fill_row, row_signals, tick_row

    world = load_world("paper-rig")
    seq = Sequence(0.25)
    for nat in (True, False):
        sim = Simulator("rig", seed=3, spec=world, native=nat)
        sim.push([0.0, 10.0, 0.0], 0.1, start_s=1.0)
        stack = OnboardStack(ControllerModel.nominal(sim.cad, sim.cad_tether_force_n), "proposed")
        st = sim.state()
        stack.start(st)
        buf = np.full((200, ROW_WIDTH), np.nan)
        for i in range(200):
            intent = OperatorIntent(st.t_s, arm_joint_targets=seq.joints(max(st.t_s - 1.0, 0.0)))
            st = sim.step(stack.tick(st, intent))
            want = tick_row(sim, st, stack)
            fill_row(sim, st, stack, buf, i)
            got = row_signals(buf[i])
            assert list(got) == list(SIGNALS)
            for k, w in SIGNALS.items():
                x = np.asarray(want.get(k, np.zeros(w)), dtype=float)
                if k == "radial_m":
                    assert got[k] == pytest.approx(float(x), rel=1e-15, abs=1e-300)
                else:
                    assert np.array_equal(np.asarray(got[k]), x), (nat, i, k)
        assert not np.isnan(buf).any()  # every column written
        assert (180 <= sim.native_periods < 195) if nat else sim.native_periods == 0  # the push's ran in Python
        fill_row(sim, st, None, buf, 0)  # without a stack: no estimates
        assert not buf[0, -21:].any()
        with pytest.raises(IndexError):
            fill_row(sim, st, None, buf, 200)


def _with_rates(dt: float = 0.001, inner_hz: float = 250.0, bus_hz: float = 200.0) -> SimParams:
    return replace(
        DEFAULT_SIM,
        physics_dt_s=dt,
        autopilot=replace(DEFAULT_SIM.autopilot, inner_rate_hz=inner_hz),
        arm=replace(DEFAULT_SIM.arm, motor_bus_rate_hz=bus_hz),
    )


def test_a_clock_of_no_whole_number_of_steps_ticks_at_the_first_step_at_or_after_its_time() -> None:
    bus = StepClock(200.0, 0.002)  # the paper's 200 Hz bus on 2 ms steps
    assert bus.every == 0 and bus.period_s == pytest.approx(0.005)
    assert [k for k in range(12) if bus.ticks(k)] == [0, 3, 5, 8, 10]  # 0, 6, 10, 16, 20 ms
    assert [bus.next_after(k) for k in (0, 2, 3, 4, 5)] == [3, 3, 5, 5, 8]
    inner = StepClock(250.0, 0.002)
    assert inner.every == 2 and [k for k in range(6) if inner.ticks(k)] == [0, 2, 4]
    rng = np.random.default_rng(0)
    for _ in range(200):  # ticks() and next_after() agree, and the ticks keep the rate
        dt = 0.001 * int(rng.integers(1, 4))
        clock = StepClock(float(rng.uniform(20.0, 1.0 / dt)), dt)  # at most one tick a step (SimParams says so)
        ks = [k for k in range(3000) if clock.ticks(k)]
        assert all(clock.next_after(a) == b for a, b in itertools.pairwise(ks))
        assert abs(len(ks) - 3000 * clock.dt_ns / clock.period_ns) <= 1.0 + 1e-9


@pytest.mark.parametrize(
    "rates",
    [{"inner_hz": 1000.0 / 7.0, "bus_hz": 1000.0 / 11.0}, {"dt": 0.002}],
    ids=["ticks every 7 and 11 steps", "2 ms steps, the 200 Hz bus on its own clock"],
)
def test_other_clocks_fly_the_same_in_c_and_in_python(rates: dict[str, float]) -> None:
    world = load_world("paper-rig")
    out: dict[bool, list[np.ndarray]] = {True: [], False: []}
    for nat in (False, True):
        sim = Simulator("rig", seed=8, spec=world, sim=_with_rates(**rates), native=nat)
        assert sim.native == nat
        _drive(sim, 150, out[nat])
        assert sim.time == pytest.approx(1.5)
    assert _gap(out[False], out[True]) < TOL


def test_clocks_the_c_loop_cannot_hold_run_the_reference_with_a_word(capsys: pytest.CaptureFixture[str]) -> None:
    """An inner loop at 4 Hz: more steps between two of its ticks than one call of the C loop holds.
    native=None runs the reference and says why; native=True refuses."""
    slow = _with_rates(inner_hz=4.0)
    sim = Simulator("rig", sim=slow)
    assert not sim.native
    sim.step()
    Simulator("rig", sim=slow)  # said once
    assert capsys.readouterr().err.count("fewer than between two ticks of its clocks") == 1
    with pytest.raises(native.NativeUnavailableError, match="between two ticks"):
        Simulator("rig", sim=slow, native=True)


def test_two_threads_fly_two_native_simulators_as_each_alone() -> None:
    """The armed state is per thread: two simulators flown at once in two threads (MuJoCo's step
    lets go of the GIL) give what each gives alone."""
    import threading

    def fly(scene: str, out: list[np.ndarray]) -> None:
        _drive(Simulator(scene, seed=6, native=True), 150, out)

    alone: dict[str, list[np.ndarray]] = {"rig": [], "free": []}
    for scene, out in alone.items():
        fly(scene, out)
    together: dict[str, list[np.ndarray]] = {"rig": [], "free": []}
    threads = [threading.Thread(target=fly, args=(scene, out)) for scene, out in together.items()]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for scene in alone:
        assert np.array_equal(np.array(alone[scene]), np.array(together[scene]))


def test_a_replaced_callback_is_an_error_not_a_silent_reference() -> None:
    sim = Simulator("rig", native=True)
    mujoco.set_mjcb_control(None)
    try:
        with pytest.raises(RuntimeError, match="mjcb_control was replaced"):
            sim.step()
    finally:
        mujoco.set_mjcb_control(native._CALLBACK)
    sim.step()  # installed again: it flies on


def test_without_a_compiler_the_simulator_says_so_once_and_runs_the_reference(tmp_path: Path) -> None:
    code = (
        "from samavatar.sim.simulator import Simulator\n"
        "a = Simulator('rig'); b = Simulator('free')\n"
        "a.step(); print(a.native, b.native)\n"
        "from samavatar.sim.native import NativeUnavailableError\n"
        "try:\n    Simulator('rig', native=True)\nexcept NativeUnavailableError as e:\n    print('refused:', e)\n"
    )
    env = {**os.environ, "CC": "/nonexistent/cc", "PATH": str(tmp_path), "SAMAVATAR_CACHE": str(tmp_path / "c")}
    env.pop("SAMAVATAR_NATIVE", None)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120, check=True)
    assert r.stdout.splitlines() == ["False False", "refused: no C compiler (cc) found: install gcc, or set CC"]
    assert r.stderr.count("native inner loops unavailable (no C compiler (cc) found") == 1


def test_samavatar_native_0_asks_for_the_reference() -> None:
    code = "from samavatar.sim.simulator import Simulator; print(Simulator('rig').native)"
    env = {**os.environ, "SAMAVATAR_NATIVE": "0"}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120, check=True)
    assert r.stdout.strip() == "False" and r.stderr == ""
