"""The onboard stack's numerics in C (samavatar.control.native) against their numpy reference:
the CLIK's velocity, the mass model's frames and properties, the hands' static forces, the
wrench observer, and the whole stack over a flight; the reference taking over where C refuses,
and a clear word where C cannot be built (the health monitor's C parts: test_health_native.py)."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from samavatar.control import native
from samavatar.control.arm import ArmClik
from samavatar.control.base import ControllerModel
from samavatar.control.estimation import HandForceEstimator
from samavatar.control.planner import OperatorIntent
from samavatar.control.stack import OnboardStack
from samavatar.interfaces import Command, RobotState
from samavatar.mass import MassModel
from samavatar.params import DEFAULT_CONTROL, DEFAULT_ROBOT
from samavatar.sim.simulator import Simulator
from samavatar.tendons import tendon_pinv
from tests.test_health import good_state, maybe_float, started_stack, vec

if not native.available(verbose=False):
    if os.environ.get("CI"):  # CI installs a compiler: C numerics that do not build are a failure there
        pytest.fail("the native onboard numerics do not build here", pytrace=False)
    pytest.skip("the native onboard numerics do not build here (no C compiler?)", allow_module_level=True)

# The two paths do the same products in the same order; they differ where LAPACK's LU and SVD
# round differently from the fixed-size C solves (1e-15 of a well-posed solve). Near a
# singularity a solve amplifies that: 1e-10 [rad/s] bounds it over the configurations below.
TOL = 1e-10

LO = np.array(list(DEFAULT_ROBOT.arm.chain.q_min_rad) * 2 + list(DEFAULT_ROBOT.head.chain.q_min_rad))
HI = np.array(list(DEFAULT_ROBOT.arm.chain.q_max_rad) * 2 + list(DEFAULT_ROBOT.head.chain.q_max_rad))


def _arm_configurations(rng: np.random.Generator, n: int) -> list[np.ndarray]:
    """Inside the range, a third with one joint at a limit, some on the straight-arm singularity."""
    arm = ArmClik(native=False)
    out = []
    for k in range(n):
        q = rng.uniform(arm.q_min, arm.q_max)
        if k % 3 == 1:
            j = int(rng.integers(5))
            q[j] = arm.q_min[j] if rng.random() < 0.5 else arm.q_max[j]
        if k % 10 == 9:
            q[1:4] = 0.0  # straight and hanging: sigma_min -> 0, the weight and the damping act
        out.append(np.clip(q, arm.q_min, arm.q_max))
    return out


@pytest.mark.parametrize("task", ["position", "pose"])
def test_the_clik_velocity_in_c_equals_the_reference(task: str) -> None:
    rng = np.random.default_rng(7)
    ref, nat = ArmClik(task=task, native=False), ArmClik(task=task, native=True)  # type: ignore[arg-type]
    assert nat.native and not ref.native
    refused, damped, blocked = 0, 0, 0
    for q in _arm_configurations(rng, 600):
        ref.reset(q)
        nat.reset(q)
        x = ref.palm() + rng.normal(0.0, 0.05, 3)
        R = Rotation.random(random_state=int(rng.integers(2**31))).as_matrix()
        a = ref.velocity_reference(x, R)
        assert nat._native is not None
        if not nat._native.velocity(nat.q, x, R, task == "pose"):
            refused += 1  # C says the reference must answer this one: the public call does
            np.testing.assert_array_equal(nat.velocity(x, R), a)
            continue
        b = nat.velocity(x, R)
        assert np.abs(a - b).max() < TOL, (q, a, b)
        assert abs(nat.last_sigma_min - ref.last_sigma_min) < 1e-12
        assert abs(nat.last_w1 - ref.last_w1) < 1e-9 and abs(nat.last_damping - ref.last_damping) < 1e-9
        damped += ref.last_damping > 0.0
        blocked += bool(np.any(a == 0.0))
    # the cases this covers: damped solves near the singularity, joints taken off at limits, and
    # the C code answering all but the ill-posed few (a solve whose pivot is within rounding of 0)
    assert damped >= 20 and blocked >= 50 and refused <= 40, (damped, blocked, refused)


def test_a_task_left_to_too_few_joints_is_answered_by_the_reference() -> None:
    """q1 at its limit pushing out, the wrist roll useless for the position: the 3 x 4 solve is
    singular to rounding (the three columns that move the palm lie in a plane). C refuses it;
    the reference's answer (its own rounding) is what the arm gets."""
    q = np.array([-1.0471975, 1.01921236, -0.65193348, 0.10257097, -2.81375956])
    x = np.array([-0.28099751, -0.12353617, 0.30109282])
    ref, nat = ArmClik(native=False), ArmClik(native=True)
    ref.reset(q)
    nat.reset(q)
    assert nat._native is not None and not nat._native.velocity(nat.q, x, None, False)
    np.testing.assert_array_equal(nat.velocity(x), ref.velocity(x))


def test_an_arm_stretched_against_two_limits_is_solved_in_c() -> None:
    """q2 at its upper and q3 at its lower limit, both pushed outwards (an arm reaching out, as in
    the power task): three joints are left, the wrist roll among them, so the 3 x 3 position
    Jacobian has rank 2 and the reference takes its SVD path (the lost direction dropped). C does
    the same (one-sided Jacobi) instead of handing the call back."""
    q = np.array([-7.54007915e-04, 1.55417122e00, -1.55620386e00, 2.95389887e-01, 6.84180133e-04])
    rng = np.random.default_rng(11)
    ref, nat = ArmClik(task="pose", native=False), ArmClik(task="pose", native=True)
    ref.reset(q)
    nat.reset(q)
    both = 0
    for _ in range(200):
        x = ref.palm() + rng.normal(0.0, 0.05, 3)
        R = ref.chain.forward(q)[:3, :3] @ Rotation.from_rotvec(rng.normal(0.0, 0.2, 3)).as_matrix()
        a = ref.velocity_reference(x, R)
        if a[1] != 0.0 or a[2] != 0.0:
            continue  # a target these two joints can move toward
        both += 1
        assert nat._native is not None and nat._native.velocity(nat.q, x, R, True)
        assert np.abs(nat.velocity(x, R) - a).max() < TOL
    assert both >= 20


def test_the_palm_pose_in_c_equals_the_chains_forward_kinematics() -> None:
    """ArmClik.pose (the palm's pose for the stack's palm_orientation_B and _palm_B, which the
    teleoperation mapper asks for every tick) in C against DHChain.forward, and the numpy arm's
    pose is the chain's own."""
    rng = np.random.default_rng(11)
    nat, ref = ArmClik(native=True), ArmClik(native=False)
    for q in _arm_configurations(rng, 300):
        T = ref.chain.forward(q)
        np.testing.assert_array_equal(ref.pose(q), T)
        np.testing.assert_allclose(nat.pose(q), T, rtol=0, atol=1e-15)
        nat.reset(q)
        np.testing.assert_allclose(nat.palm(), T[:3, 3], rtol=0, atol=1e-15)
    a = nat.pose()
    a[0, 0] = 9.0  # a new array each call: changing it changes nothing inside
    assert nat.pose()[0, 0] != 9.0


def test_the_mass_model_in_c_equals_the_reference() -> None:
    rng = np.random.default_rng(3)
    robots = (DEFAULT_ROBOT, DEFAULT_ROBOT.without_rod())
    for robot in robots:
        ref, nat = MassModel(robot), native.mass_model(robot, True)
        assert nat.native and not ref.native
        for _ in range(200):
            q = rng.uniform(LO, HI)
            np.testing.assert_allclose(nat.frames(q), ref.frames(q), rtol=0, atol=1e-14)
            a, b = ref.evaluate(q), nat.evaluate(q)
            assert a.mass_kg == b.mass_kg
            for x, y in ((a.com_B, b.com_B), (a.inertia_O_B, b.inertia_O_B), (a.inertia_com_B, b.inertia_com_B)):
                np.testing.assert_allclose(y, x, rtol=0, atol=1e-13)
            np.testing.assert_array_equal(b.inertia_O_B, b.inertia_O_B.T)  # symmetric, as the reference makes it


def test_the_hands_static_forces_in_c_equal_the_reference() -> None:
    rng = np.random.default_rng(5)
    p = DEFAULT_CONTROL.estimation
    ref = HandForceEstimator(DEFAULT_ROBOT, p, 0.02, MassModel(), native=False)
    nat = HandForceEstimator(DEFAULT_ROBOT, p, 0.02, native.mass_model(DEFAULT_ROBOT, True), native=True)
    F_pinv = tendon_pinv(DEFAULT_ROBOT.arm.tendons.ratio)
    localised = 0
    for k in range(300):
        q = rng.uniform(LO, HI)
        qm = np.concatenate([np.zeros(12), q[10:]])
        for side in range(2):  # motors that hold the joints, then a twist of the bands: forces of tens of N
            qm[6 * side : 6 * side + 6] = F_pinv @ q[5 * side : 5 * side + 5]
        qm[:12] += rng.normal(0.0, 0.02, 12)
        g_B = Rotation.random(random_state=k).as_matrix().T @ np.array([0.0, 0.0, -9.81])
        closure = rng.uniform(0.0, 1.0, 2) if k % 2 else None
        a = ref.static_forces(q, qm, g_B, closure)
        b = nat.static_forces(q, qm, g_B, closure)
        for x, y in zip(a, b, strict=True):
            np.testing.assert_allclose(y, x, rtol=1e-9, atol=1e-9)
        grasp = ref.static_forces(q, qm, g_B, None)[2]
        localised += closure is not None and bool(np.any(np.abs(a[2] - grasp) > 1e-6))
    assert localised >= 10  # forces taken at a fingertip, not only at the grasp point


def test_the_hand_force_update_in_c_gives_what_the_reference_gives() -> None:
    """Whole updates in sequence (the filter's state carried): both arms read, one not ok, the
    closure there or not, a NaN reading (the reference's zeroing), every output compared."""
    rng = np.random.default_rng(11)
    p = DEFAULT_CONTROL.estimation
    est = {
        nat: HandForceEstimator(DEFAULT_ROBOT, p, 0.02, native.mass_model(DEFAULT_ROBOT, nat), native=nat)
        for nat in (False, True)
    }
    F_pinv = tendon_pinv(DEFAULT_ROBOT.arm.tendons.ratio)
    q = rng.uniform(LO, HI)
    in_c = 0
    for k in range(240):
        q = np.clip(q + rng.normal(0.0, 0.03, 12), LO, HI)
        qm = np.concatenate([np.zeros(12), q[10:]])
        for side in range(2):
            qm[6 * side : 6 * side + 6] = F_pinv @ q[5 * side : 5 * side + 5]
        qm[:12] += rng.normal(0.0, 0.02, 12)
        R = Rotation.random(random_state=k).as_matrix()
        arms_ok = (k % 17 != 3, k % 23 != 5)
        closure = None if k % 5 == 0 else rng.uniform(-0.1, 1.1, 2)
        q_lb = q.copy()
        if k % 31 == 7:  # a bad encoder: the reference reads it as 0
            q_lb[int(rng.integers(12))] = math.nan
        calls = 0
        if est[True]._native is not None:
            real = est[True]._native.update

            def counted(*a: object, _real: object = real) -> bool:
                nonlocal calls
                ok = _real(*a)  # type: ignore[operator]
                calls += ok
                return bool(ok)

            est[True]._native.update = counted  # type: ignore[method-assign]
        outs = []
        for nat in (False, True):
            e = est[nat].update(0.02 * k, R, q_lb, qm, arms_ok, closure)
            outs.append(
                np.concatenate(
                    [e.force_B.ravel(), e.force_W.ravel(), e.palm_B.ravel(), e.valid.astype(float)]
                    + [est[nat].last_torque_B, est[nat].last_force_W, est[nat].contact_torque_B()]
                    + [est[nat].contact_force_W(), est[nat]._fs]
                )
            )
        np.testing.assert_allclose(outs[1], outs[0], rtol=1e-9, atol=1e-9)
        in_c += calls
    assert in_c >= 200  # C ran the usual updates (the NaN readings went to the reference)


def _recorded_flight(n: int = 500) -> tuple[ControllerModel, list[tuple[RobotState, OperatorIntent]]]:
    """A closed-loop flight on the paper-rig scene with a teleoperation-like intent: both palms
    moving on the pose task, a climb and a turn, the head and both hands."""
    from samavatar.sim.realism import load_world

    sim = Simulator("rig", seed=0, spec=load_world("paper-rig"))
    model = ControllerModel.nominal(sim.cad, sim.cad_tether_force_n)
    stack = OnboardStack(model, "whole-body", arm_task="pose", native=False)
    st = sim.state()
    stack.start(st)
    p0 = np.array([stack._palm_B(0), stack._palm_B(1)])
    R0 = np.array([stack.palm_orientation_B(0), stack.palm_orientation_B(1)])
    out = []
    for _ in range(n):
        t = st.t_s
        a = 0.5 - 0.5 * math.cos(min(t, 4.0) * math.pi / 2.0)
        targets = p0 + a * np.array([[0.08, 0.05 * math.sin(t), 0.10], [0.08, -0.05 * math.sin(t), 0.10]])
        intent = OperatorIntent(
            t,
            0.02 * math.sin(0.5 * t),
            0.05 * math.cos(0.3 * t),
            targets,
            np.array([0.2 * math.sin(t), 0.1]),
            np.array([a, 0.5 * a]),
            None,
            R0,
        )
        out.append((st, intent))
        st = sim.step(stack.tick(st, intent))
    return model, out


def _trace(cmd: Command, stack: OnboardStack) -> np.ndarray:
    ap, e, h = cmd.autopilot, stack.base.estimate, stack.hand_forces.estimate
    assert cmd.left_arm_motors_rad is not None and cmd.right_arm_motors_rad is not None
    assert cmd.head_rad is not None and cmd.hand_closure is not None and e is not None
    return np.concatenate(
        [
            [ap.thrust_fraction, ap.roll, ap.pitch, ap.yaw_rate],
            cmd.left_arm_motors_rad,
            cmd.right_arm_motors_rad,
            cmd.head_rad,
            cmd.hand_closure,
            e.force_W,
            e.torque_B,
            [e.lift_n, float(e.valid)],
            h.force_B.ravel(),
            h.palm_B.ravel(),
            e.force_sd_W,
            e.torque_sd_B,
            e.com_error_B,
            e.slow_torque_B,
        ]
    )


@pytest.fixture(scope="module")
def recorded() -> tuple[ControllerModel, list[tuple[RobotState, OperatorIntent]]]:
    return _recorded_flight()


@pytest.mark.parametrize("mode", ["whole-body", "proposed", "dji"])
def test_the_whole_stack_in_c_flies_the_same_commands_as_the_reference(
    mode: str, recorded: tuple[ControllerModel, list[tuple[RobotState, OperatorIntent]]]
) -> None:
    """Both stacks fed the same recorded states and intents: every command and estimate within TOL."""
    model, flight = recorded
    traces = {}
    for nat in (False, True):
        stack = OnboardStack(model, mode, arm_task="pose", native=nat)  # type: ignore[arg-type]
        assert stack.native == nat
        stack.start(flight[0][0])
        traces[nat] = np.array([_trace(stack.tick(st, it), stack) for st, it in flight])
        assert stack.tick_errors == 0 and stack.supervisor.mode == "flying"
        if nat:  # the usual ticks ran whole in the C stack tick
            assert stack.fused_ticks > 0.95 * len(flight), stack.fused_ticks
    a, b = traces[False], traces[True]
    assert a[-1, 27] == (mode != "dji")  # the observer is valid by the end (not in angle mode): its residual compared
    assert np.abs(a[:, 16:18]).max() > 0.05 and np.abs(a[:, 28:34]).max() > 0.5  # the head turned, the hands pushed
    assert float((np.abs(a - b) / (1.0 + np.abs(a))).max()) < TOL


@pytest.mark.parametrize("mode", ["whole-body", "proposed", "dji"])
def test_every_hand_over_between_the_c_stack_tick_and_the_reference_flies_the_same(
    mode: str, recorded: tuple[ControllerModel, list[tuple[RobotState, OperatorIntent]]]
) -> None:
    """The C stack tick made to hand each tick back in turn (after the health monitor's tick,
    after the command, not at all), with a NaN joint now and then (the whole tick to the
    reference), joint targets for a while, palms out of reach, NaN targets and, in whole-body
    mode, the rod at the rig's wall: the reference's commands and estimates, within TOL, every
    way the state passes between C and Python."""
    model, flight = recorded
    traces = {}
    counts: dict[int, int] = {}
    # whole-body: a wall margin that puts the rod at the rig's wall about half the time (the
    # torque it cancels is then held within the model's account, with the state that keeps)
    base = replace(DEFAULT_CONTROL.base, whole_body_wall_margin_m=0.042, whole_body_cancels_lift=True)
    params = replace(DEFAULT_CONTROL, base=base)
    at_wall = 0
    for nat in (False, True):
        stack = OnboardStack(model, mode, params, arm_task="pose", native=nat)  # type: ignore[arg-type]
        stack.start(flight[0][0])
        rows = []
        for k, (state, it) in enumerate(flight):
            if 150 <= k < 220:  # joint targets (the arms reset, not on the CLIK)
                it = replace(it, arm_joint_targets=np.array(state.q_lb[:10]) + 0.01)
            if 300 <= k < 330:  # palms sent out of reach (pulled back in: clamped)
                it = replace(it, hand_targets_B=np.asarray(it.hand_targets_B) + np.array([0.0, 0.0, -1.0]))
            if k % 41 == 5:  # a NaN in the head's, the palms' or a hand's target (ignored)
                bad = [np.array([math.nan, 0.1]), np.array([0.3, math.nan])]
                it = replace(it, head_yaw_pitch_rad=bad[0], hand_closure=bad[1])
            if k % 41 == 25:
                it = replace(it, hand_targets_B=np.where(np.eye(2, 3) > 0, math.nan, np.asarray(it.hand_targets_B)))
            if k in (111, 112, 400):  # (rarely: each restarts the observer, whose estimate whole-body needs)
                state = replace(state, q_lb=np.where(np.arange(12) == 3, math.nan, state.q_lb))
            if k == 380:  # a pose that jumps (to the rig's wall): the monitor's reference names it
                state = replace(state, p_W=state.p_W + np.array([0.04, 0.0, 0.0]))
            if nat:
                assert stack._fused is not None
                stack._fused.i["hand_back"][0] = (0.0, 2.0, 3.0)[k % 3]
                run = stack._fused.run

                def spy(_run: object = run) -> int:
                    code = _run()  # type: ignore[operator]
                    counts[code] = counts.get(code, 0) + 1
                    return code

                stack._fused.run = spy  # type: ignore[method-assign]
            cmd = stack.tick(state, it)
            at_wall += stack.base.at_rig_wall
            extra = [stack._hold_thrust, stack._hover_bias, *stack.planner.clamped, float(stack.base.saturated)]
            extra += [x for a in stack.arms for x in (a.last_sigma_min, a.last_w1, a.last_damping)]
            extra += [*stack.base.last_com_B, *stack.base.last_feedforward_B, *stack.hands.closure]
            extra += [float(stack.base.at_rig_wall), stack.observer.estimate.t_s]
            rows.append(np.concatenate([_trace(cmd, stack), extra]))
        assert stack.tick_errors == 0
        traces[nat] = np.array(rows)
    a, b = traces[False], traces[True]
    assert float((np.abs(a - b) / (1.0 + np.abs(a))).max()) < TOL
    assert counts.get(0, 0) > 100 and counts.get(2, 0) > 100 and counts.get(3, 0) > 100, counts
    if mode == "whole-body":
        assert 0.2 * len(flight) < at_wall < 1.8 * len(flight), at_wall  # (over both flights)
    clamped = a[:, -19:-17]  # (the extra columns: hold, bias, clamped (2), saturated, 6 + 3 + 3 + 2 + 2)
    assert clamped[300:330].all() and not clamped.all()  # the far palms were pulled back, the others not


@st.composite
def _live_intent(draw: st.DrawFn, t: float) -> OperatorIntent:
    """An intent of time ``t`` whose every other field may be anything an operator station
    might send: good values, NaN and infinities, wrong shapes, wrong types."""
    targets = st.lists(maybe_float, min_size=6, max_size=6).map(lambda v: np.reshape(v, (2, 3)))
    orient = st.sampled_from([np.tile(np.eye(3), (2, 1, 1)), np.full((2, 3, 3), math.nan), np.eye(3), "junk"])
    return OperatorIntent(
        t,
        draw(maybe_float),
        draw(maybe_float),
        draw(st.one_of(st.none(), targets)),
        draw(st.one_of(st.none(), vec(2))),  # type: ignore[arg-type]
        draw(st.one_of(st.none(), vec(2))),  # type: ignore[arg-type]
        draw(st.one_of(st.none(), vec(10))),  # type: ignore[arg-type]
        draw(st.one_of(st.none(), orient)),
    )


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")  # (the planner's numpy on 1e300 palms)
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_any_intent_flies_the_same_through_the_c_stack_tick_as_part_by_part(data: st.DataObject) -> None:
    """Good states (the usual tick's), intents with any content: the C stack tick and the stack
    part by part (the same C numerics, the Python between them) give the same commands, and
    neither raises."""
    stacks = [started_stack(), started_stack(one_call=False)]
    assert stacks[0]._fused is not None and stacks[1]._fused is None
    for k in range(8):
        t = 0.01 * (k + 1)
        s = good_state(t)
        s.w_B = s.w_B + 1e-4 * k  # (a gyro that reads the same for long is stuck)
        it = data.draw(_live_intent(t))
        cmds = [stack.tick(s, it) for stack in stacks]
        rows = []
        for cmd in cmds:
            ap = cmd.autopilot
            assert cmd.left_arm_motors_rad is not None and cmd.right_arm_motors_rad is not None
            head = np.full(2, -9.0) if cmd.head_rad is None else cmd.head_rad
            closure = np.full(2, -9.0) if cmd.hand_closure is None else cmd.hand_closure
            lead = [ap.thrust_fraction, ap.roll, ap.pitch, ap.yaw_rate, float(ap.motors_off)]
            rows.append(np.concatenate([lead, cmd.left_arm_motors_rad, cmd.right_arm_motors_rad, head, closure]))
            assert np.isfinite(rows[-1]).all()
        assert cmds[0].autopilot.horizontal_mode == cmds[1].autopilot.horizontal_mode
        assert float((np.abs(rows[0] - rows[1]) / (1.0 + np.abs(rows[1]))).max()) < TOL
    assert stacks[0].tick_errors == stacks[1].tick_errors
    assert stacks[0].supervisor.mode == stacks[1].supervisor.mode
    named = [e for _, e in stacks[0].events]
    assert named == [e for _, e in stacks[1].events]
    # the first tick is the reference's, the good ones after it are C's; a fault named and reacted
    # to (joint targets far from the static encoders read as stalled motors) sends every tick after
    # it to the reference
    assert stacks[0].fused_ticks > 0 or named, named


def test_without_a_compiler_the_stack_says_so_once_and_runs_the_reference(tmp_path: Path) -> None:
    code = (
        "from samavatar.control.base import ControllerModel\n"
        "from samavatar.control.stack import OnboardStack\n"
        "from samavatar.params import DEFAULT_ROBOT\n"
        "m = ControllerModel.nominal(DEFAULT_ROBOT, 100.0)\n"
        "a = OnboardStack(m, arm_task='pose'); b = OnboardStack(m)\n"
        "print(a.native, b.native)\n"
        "from samavatar.cbuild import BuildError\n"
        "try:\n    OnboardStack(m, native=True)\nexcept BuildError as e:\n    print('refused:', e)\n"
    )
    env = {**os.environ, "CC": "/nonexistent/cc", "PATH": str(tmp_path), "SAMAVATAR_CACHE": str(tmp_path / "c")}
    env.pop("SAMAVATAR_NATIVE", None)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120, check=True)
    assert r.stdout.splitlines()[0] == "False False"
    assert r.stdout.splitlines()[1].startswith("refused: ")
    assert r.stderr.count("native onboard numerics unavailable (no C compiler (cc) found") == 1


def test_samavatar_native_0_runs_the_onboard_reference() -> None:
    code = (
        "from samavatar.control.base import ControllerModel\n"
        "from samavatar.control.stack import OnboardStack\n"
        "from samavatar.params import DEFAULT_ROBOT\n"
        "print(OnboardStack(ControllerModel.nominal(DEFAULT_ROBOT, 100.0)).native)\n"
    )
    env = {**os.environ, "SAMAVATAR_NATIVE": "0"}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120, check=True)
    assert r.stdout.strip() == "False" and r.stderr == ""
