"""Speed and scale, each figure as a ratio or a rate measured in this one run (issue 16's targets).

    .venv/bin/python benchmarks/bench_speed.py [--flights 20] [--engine local|ray] [--json]

- closed loop of the rig (1 ms physics, the 100 Hz hold controller) against the bare mj_step of
  the same scene (target: at most 1.25x), with the native inner loops and with the Python
  reference;
- one fast validation flight (the onboard stack on, paper-rig world, the rig's own physics step:
  2 ms, samavatar.sim.core.SCENE_STEP_S): real-time factor (target at least 50x);
- one task run (power, the scripted operator): real-time factor (target at least 20x);
- both again with every mj_step call timed: the physics' share of each and the real-time factor
  its steps alone would allow (``*_physics_share``, ``*_physics_only_rtf``);
- a validation flight's physics step with the C inner loops in it against the same step of a
  bare copy of its state, run just before it (the cache as the Python between periods leaves
  it) and just after (warm) (``validate_step_{armed,bare_cold,bare_warm}_us``);
- the physics step where a validation flight rests (on the rig's upper stop, arms out) against
  the bare hover step of the same model (``rig_step_ms``);
- where the closed loop's time goes per control period (controller, command, the physics call
  against 10 bare steps of the same state, the sensors' read, the log row);
- the onboard tick (health, supervisor, planner, base, both arms on the pose task, head, hands,
  both estimators) replayed over two recorded flights, the validation sequence (joint targets)
  and teleoperation (both palms moving: the CLIK at work): median and p99 (targets 50 us and
  150 us), the usual tick as one call into C (sam_stack_tick), beside it part by part in C
  (``_parts``) and in numpy (``_reference``), with a bare physics step of the same minutes;
- a sweep of ``--flights`` short validation flights on 2 workers against 1 (target at least 1.8x),
  ``--sweep-pairs`` times, each pair one after the other; the median pair's ratio.

One core for the single-run figures; medians of 3 where cheap. On a 2-core machine the sweep's
2-worker figure has no core to spare for anything else.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np

Recorded = tuple  # (model, [(state, intent), ...], simulator at the end) of a recorded closed-loop flight


def _fly_recorded(world: object, intent_at: object, arm_task: str) -> Recorded:
    from samavatar.control.base import ControllerModel
    from samavatar.control.stack import OnboardStack
    from samavatar.sim.simulator import Simulator

    sim = Simulator("rig", seed=0, spec=world)
    model = ControllerModel.nominal(sim.cad, sim.cad_tether_force_n)
    stack = OnboardStack(model, "proposed", arm_task=arm_task)  # type: ignore[arg-type]
    st = sim.state()
    stack.start(st)
    rec = []
    for _ in range(1475):  # a fast validation flight's length
        intent = intent_at(stack, st.t_s)  # type: ignore[operator]
        rec.append((st, intent))
        st = sim.step(stack.tick(st, intent))
    return model, rec, sim


def _validation_flight(world: object) -> Recorded:
    from samavatar.control.planner import OperatorIntent
    from samavatar.experiments.validation import Sequence

    seq = Sequence(0.25)
    return _fly_recorded(
        world, lambda _s, t: OperatorIntent(t, arm_joint_targets=seq.joints(max(t - 4.0, 0.0))), "pose"
    )


def _pose_flight(world: object) -> Recorded:
    """Both palms on circles of 5 cm in {B} at their start orientation, the head panning, the
    hands closing, a slow climb and turn: every part of the stack at work."""
    from samavatar.control.planner import OperatorIntent

    start: dict[str, np.ndarray] = {}

    def intent(stack: object, t: float) -> OperatorIntent:
        if not start:
            start["p"] = np.array([stack._palm_B(0), stack._palm_B(1)])  # type: ignore[attr-defined]
            start["R"] = np.array([stack.palm_orientation_B(s) for s in range(2)])  # type: ignore[attr-defined]
        c, s = np.cos(1.5 * t), np.sin(1.5 * t)
        circle = 0.05 * np.array([[c - 1.0, s, 0.5 * s], [c - 1.0, -s, 0.5 * s]])
        return OperatorIntent(
            t,
            0.02 * np.sin(0.5 * t),
            0.05 * np.cos(0.3 * t),
            start["p"] + circle,
            np.array([0.3 * s, 0.1]),
            np.full(2, 0.5 + 0.4 * s),
            None,
            start["R"],
        )

    return _fly_recorded(world, intent, "pose")


def _tick_times(flight: Recorded, native: bool, whole: bool = True) -> list[float]:
    """Each tick's time over the replayed flight: the numerics in C (``native``), the usual tick
    as one call into C (``whole``) or part by part, or all in numpy."""
    from samavatar.control.stack import OnboardStack

    model, rec, _ = flight
    stack = OnboardStack(model, "proposed", arm_task="pose", native=native, one_call=whole)
    stack.start(rec[0][0])
    times = []
    for st, intent in rec:
        t0 = time.perf_counter()
        stack.tick(st, intent)
        times.append(time.perf_counter() - t0)
    if stack.tick_errors or stack.supervisor.mode != "flying":
        raise RuntimeError(f"the replayed flight did not fly: {stack.events[:3]}")
    return times


def _task_s(world: object) -> float:
    from samavatar.tasks.runner import run_task

    return float(run_task("power", seed=0, world=world)["sim_seconds"])  # type: ignore[arg-type]


def _timing_steps(run_it: Callable[[], float]) -> tuple[float, float, float]:
    """(wall s, simulated s, s inside mujoco.mj_step) of one run with every mj_step call timed."""
    step, spent = mujoco.mj_step, [0.0]

    def timed(*args: Any, **kwargs: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return step(*args, **kwargs)
        finally:
            spent[0] += time.perf_counter() - t0

    mujoco.mj_step = timed
    try:
        t0 = time.perf_counter()
        sim_s = run_it()
        wall = time.perf_counter() - t0
    finally:
        mujoco.mj_step = step
    return wall, sim_s, spent[0]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--flights", type=int, default=20, help="flights in the sweep")
    ap.add_argument("--sweep-pairs", type=int, default=3, help="sweeps on 1 and then 2 workers (the median pair)")
    ap.add_argument("--engine", choices=["local", "ray"], default="local", help="the sweep's engine")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    from samavatar.cli.sim import hold_controller_for
    from samavatar.experiments.validation import Flight, fly
    from samavatar.parallel import run_many
    from samavatar.params import DEFAULT_SIM
    from samavatar.record.log import ROW_WIDTH, fill_row
    from samavatar.record.loop import run
    from samavatar.sim.realism import load_world
    from samavatar.sim.simulator import Simulator
    from samavatar.tasks.runner import run_task

    out: dict[str, object] = {"mujoco": mujoco.__version__}
    world = load_world("paper-rig")

    # 1. the closed loop against the bare step, same scene; the inner loops in C
    # (samavatar.sim.native) and, beside them, the Python reference. This machine's speed drifts
    # by tens of percent within a minute: each ratio is one closed-loop run of 0.3 s against the
    # bare steps timed just before and just after it (their mean), and the median over 25 such
    # rounds is reported
    sims = {"native": Simulator("rig", sim=DEFAULT_SIM), "reference": Simulator("rig", sim=DEFAULT_SIM, native=False)}
    out["native"] = sims["native"].native
    bare: list[float] = []
    ratio: dict[str, list[float]] = {k: [] for k in sims}

    def bare_step() -> float:  # [s] per 1 ms step of the rig, from its hover keyframe
        sim = sims["reference"]
        mujoco.mj_resetDataKeyframe(sim.model, sim.data, 0)
        t0 = time.perf_counter()
        mujoco.mj_step(sim.model, sim.data, nstep=300)
        return (time.perf_counter() - t0) / 300.0

    for _ in range(25):
        for name, sim in sims.items():
            before = bare_step()
            sim.reset()
            _, wall = run(sim, hold_controller_for(sim), 0.3)
            step = 0.5 * (before + bare_step())
            bare.append(step)
            ratio[name].append(wall / 300.0 / step)
    out["bare_step_us"] = round(1e6 * float(np.median(bare)), 2)
    out["closed_loop_over_bare"] = round(float(np.median(ratio["native"])), 2)
    q1, q3 = np.percentile(ratio["native"], [25, 75])
    out["closed_loop_over_bare_quartiles"] = [round(float(q1), 2), round(float(q3), 2)]
    out["reference_loop_over_bare"] = round(float(np.median(ratio["reference"])), 2)

    # 1b. where the closed loop's time goes, per 10 ms control period (the loop of run() taken
    # apart; the native inner loops): each part's median over 2000 periods, and the physics call
    # (one mj_step of 10 steps with the C loops in it) against 10 bare steps measured beside it
    sim = sims["native"]
    sim.reset()
    hold = hold_controller_for(sim)
    parts: dict[str, list[float]] = {k: [] for k in ("controller", "apply_command", "advance", "state", "log_row")}
    bare10: list[float] = []
    spare = mujoco.MjData(sim.model)
    buf = np.zeros((2000, ROW_WIDTH))
    st = sim.state()
    clock = time.perf_counter
    for i in range(2000):
        t0 = clock()
        cmd = hold(st)
        t1 = clock()
        sim.apply_command(cmd)
        sim._update_faults()
        t2 = clock()
        sim.advance(sim.k_control)
        t3 = clock()
        st = sim.state()
        t4 = clock()
        fill_row(sim, st, None, buf, i)
        t5 = clock()
        for k, a, b in zip(parts, (t0, t1, t2, t3, t4), (t1, t2, t3, t4, t5), strict=True):
            parts[k].append(b - a)
        if i % 10 == 0:  # a bare 10 steps of the same scene now and then, from the flight's own state
            mujoco.mj_copyData(spare, sim.model, sim.data)
            t6 = clock()
            mujoco.mj_step(sim.model, spare, nstep=sim.k_control)
            bare10.append(clock() - t6)
    for k, v in parts.items():
        out[f"period_{k}_us"] = round(1e6 * float(np.median(v)), 1)
    out["period_advance_over_bare_10_steps"] = round(float(np.median(parts["advance"]) / np.median(bare10)), 2)

    # 2. one fast validation flight, the onboard stack on
    f = Flight("proposed", 0, 0.25, world)
    t0 = time.perf_counter()
    r = fly(f)  # settle and record, as `validate --fast` flies each flight
    out["validate_flight_rtf"] = round(r["sim_s"] / (time.perf_counter() - t0), 1)

    # 3. one task run (its simulated seconds over its wall seconds, the scene's build included)
    t0 = time.perf_counter()
    task = run_task("power", seed=0, world=world)
    out["task_power_rtf"] = round(task["sim_seconds"] / (time.perf_counter() - t0), 1)
    out["task_power_loop_rtf"] = round(task["sim_seconds"] / task["wall_seconds"], 1)  # the loop alone

    # 3b. how much of each the physics is: both flown again with every mj_step call timed (the
    # steps with the native inner loops in them); the real-time factor the steps alone would allow
    for name, again in (("validate_flight", lambda: fly(f)["sim_s"]), ("task_power", lambda: _task_s(world))):
        wall, sim_s, in_steps = _timing_steps(again)
        out[f"{name}_physics_share"] = round(in_steps / wall, 2)
        out[f"{name}_physics_only_rtf"] = round(sim_s / in_steps, 1)

    # 3c. what a period's physics call costs beyond the bare steps: in a validation flight, every
    # 5th period's state copied into a spare mjData and stepped as far (no inner loops armed on
    # it) just before the flight's own call, and again just after; per step, medians. Before:
    # the cache as the Python between periods leaves it; after: warm. The flight's own call has
    # the C inner loops in it
    step_fn = mujoco.mj_step
    per_step: dict[str, list[float]] = {"armed": [], "bare_cold": [], "bare_warm": []}
    spares: dict[int, mujoco.MjData] = {}

    def compared(m: mujoco.MjModel, d: mujoco.MjData, nstep: int = 1) -> None:
        s = spares.setdefault(id(m), mujoco.MjData(m))
        every = len(per_step["armed"]) % 5 == 0
        if every:
            mujoco.mj_copyData(s, m, d)
            t0 = time.perf_counter()
            step_fn(m, s, nstep=nstep)
            per_step["bare_cold"].append((time.perf_counter() - t0) / nstep)
        t0 = time.perf_counter()
        step_fn(m, d, nstep=nstep)
        per_step["armed"].append((time.perf_counter() - t0) / nstep)
        if every:
            mujoco.mj_copyData(s, m, d)
            t0 = time.perf_counter()
            step_fn(m, s, nstep=nstep)
            per_step["bare_warm"].append((time.perf_counter() - t0) / nstep)

    mujoco.mj_step = compared
    try:
        fly(f)
    finally:
        mujoco.mj_step = step_fn
    for k, v in per_step.items():
        out[f"validate_step_{k}_us"] = round(1e6 * float(np.median(v)), 1)

    # 4. the onboard tick over a recorded flight (states and intents replayed, so the simulator
    # is not timed): the validation sequence (joint targets) and teleoperation (both palms moving
    # on the pose task: the CLIK runs); the numerics in C and, beside them, the numpy reference
    # 2b. the physics step where a validation flight spends its record: resting on the rig's upper
    # stop (the disc on the ring's faces, mjcf._ring), arms out, against the bare hover step of the
    # same model (the rig's own step: SCENE_STEP_S); each round runs 300 steps from the flight's
    # last state, beside 300 from the hover keyframe
    validation = _validation_flight(world)
    end = validation[2]
    spare = mujoco.MjData(end.model)
    on_stop, hover = [], []
    for _ in range(9):
        mujoco.mj_copyData(spare, end.model, end.data)
        t0 = time.perf_counter()
        mujoco.mj_step(end.model, spare, nstep=300)
        on_stop.append((time.perf_counter() - t0) / 300.0)
        mujoco.mj_resetDataKeyframe(end.model, spare, 0)
        t0 = time.perf_counter()
        mujoco.mj_step(end.model, spare, nstep=300)
        hover.append((time.perf_counter() - t0) / 300.0)
    out["rig_step_ms"] = round(1e3 * float(end.model.opt.timestep), 3)
    out["step_on_stop_us"] = round(1e6 * float(np.median(on_stop)), 1)
    out["step_on_stop_over_bare"] = round(float(np.median(np.array(on_stop) / np.array(hover))), 2)

    for name, flight in (("validation", validation), ("pose", _pose_flight(world))):
        ways = {"": (True, True), "_parts": (True, False), "_reference": (False, False)}
        times: dict[str, list[float]] = {label: [] for label in ways}
        bare_us = []
        for _ in range(3):
            for label, (nat, whole) in ways.items():
                times[label] += _tick_times(flight, nat, whole)
            bare_us.append(1e6 * bare_step())
        for label in ways:
            us = 1e6 * np.asarray(times[label])
            out[f"onboard_tick_{name}{label}_us_p50"] = round(float(np.percentile(us, 50)), 1)
            out[f"onboard_tick_{name}{label}_us_p99"] = round(float(np.percentile(us, 99)), 1)
        out[f"onboard_tick_{name}_bare_step_us"] = round(float(np.median(bare_us)), 1)  # this VM's speed then

    # 5. a sweep of short flights on 1 and 2 workers, in pairs one after the other (this VM's speed
    # moves within minutes: each pair's ratio is taken in the same minute), the median pair
    flights = [Flight("dji", s, 0.05, world) for s in range(args.flights)]
    walls: dict[int, list[float]] = {1: [], 2: []}
    for _ in range(args.sweep_pairs):
        for jobs in (1, 2):
            t0 = time.perf_counter()
            run_many(fly, flights, jobs=jobs, engine=args.engine)  # type: ignore[arg-type]
            walls[jobs].append(time.perf_counter() - t0)
    ratios = np.array(walls[1]) / np.array(walls[2])
    out["sweep_engine"] = args.engine
    out["sweep_1_worker_s"] = [round(w, 1) for w in walls[1]]
    out["sweep_2_workers_s"] = [round(w, 1) for w in walls[2]]
    out["sweep_speedup_2_over_1"] = round(float(np.median(ratios)), 2)
    out["sweep_speedup_pairs"] = [round(float(r), 2) for r in ratios]
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:28s} {v}")


if __name__ == "__main__":
    main()
