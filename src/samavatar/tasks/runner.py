"""Run a task: scene, robot, an operator on the protocol link, and the referee.

``run_task("debris", seed=3)`` builds the seeded scene in the rig, starts the robot with
the onboard stack (arms on the pose task), lets an operator act through the teleoperation
protocol only (:class:`~samavatar.teleop.local.LocalOperator`), and reports what the
:class:`~samavatar.tasks.monitor.TaskMonitor` saw. Operators: ``none`` (does nothing: every
task must then fail) or ``scripted`` (the per-task script). :func:`sweep` runs tasks over
many seeds (in parallel processes) and :func:`summarise` gives each task's success rate and
worst figures.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from samavatar.control.base import BASE_MODES, BaseMode
from samavatar.record.video import VideoRecorder
from samavatar.sim.faults import Fault
from samavatar.sim.realism import WorldSpec
from samavatar.tasks.monitor import TaskMonitor
from samavatar.tasks.scenes import TASKS, build
from samavatar.tasks.scripts import SCRIPTS
from samavatar.teleop.local import LocalOperator
from samavatar.teleop.side import RobotSide


def run_task(
    task: str,
    seed: int = 0,
    operator: str = "scripted",
    timeout_s: float = 60.0,
    video: str | Path | None = None,
    video_camera: str = "chase",
    faults: Sequence[Fault] = (),
    log: str | Path | None = None,
    world: WorldSpec | None = None,
    controller: BaseMode = "proposed",
    foxglove_port: int | None = None,
    physics_dt_s: float | None = None,
) -> dict[str, Any]:
    """Run one task; with ``video`` an MP4 of it from the chase camera (or the robot's head) is written there.
    With ``foxglove_port`` the run is served live to Foxglove there and keeps to real time.
    ``physics_dt_s``: the simulator's step [s]; None: the props' (1 ms: samavatar.sim.core.SCENE_STEP_S
    says why; benchmarks/bench_step.py --tasks compares 1 and 2 ms).
    ``faults`` are injected into the world (their start times count from the task's start); what the
    onboard stack's health monitor saw is reported under ``faults_seen``."""
    if task not in TASKS:
        raise ValueError(f"task must be one of {', '.join(TASKS)}; got {task!r}")
    if operator not in ("scripted", "none"):
        raise ValueError(f"operator must be 'scripted' or 'none', got {operator!r}")
    if controller not in BASE_MODES:
        raise ValueError(f"controller must be one of {', '.join(BASE_MODES)}; got {controller!r}")
    layout = build(task, seed)
    robot = RobotSide(
        "rig",
        seed=seed,
        props_xml=layout.props_xml,
        arm_task="pose",
        extra_xml=layout.extra_xml,
        world=world,
        controller=controller,
        physics_dt_s=physics_dt_s,
    )
    sim = robot.simulator("a task")
    for f in faults:
        sim.inject(replace(f, start_s=f.start_s + sim.time))
    if log is not None:
        robot.start_log(Path(log), {"task": task, "seed": seed, "operator": operator})
    if foxglove_port is not None:
        sys.stderr.write(f"Foxglove: open connection {robot.start_live(foxglove_port)} (the run keeps to real time)\n")
    op = LocalOperator(robot)
    monitor = TaskMonitor(sim, layout)
    recorder = VideoRecorder(sim, video, video_camera) if video is not None else None
    wall0, sim0 = time.perf_counter(), sim.time

    def on_step() -> None:
        monitor.step()
        if recorder is not None:
            recorder.step()
        if foxglove_port is not None:  # in step with the wall clock, for the person watching
            ahead = (sim.time - sim0) - (time.perf_counter() - wall0)
            if ahead > 0.0:
                time.sleep(ahead)

    op.on_step = on_step
    t0_wall, t0 = time.perf_counter(), sim.time
    result: dict[str, Any] = {
        "task": task,
        "seed": seed,
        "operator": operator,
        "world": world.name if world is not None else "none",
        "controller": robot.stack.base.mode,  # what the onboard stack flies with
    }
    script = SCRIPTS.get(task) if operator == "scripted" else None
    if operator == "scripted" and script is None:
        result["note"] = "no scripted operator for this task yet"
    try:
        if script is not None:
            # first the team's tare (the load cell's mean as the model's F_t: a compensation that does
            # not match the robot floats it onto the rig's stop), then to the working height
            try:
                op.tare_compensation(2.0)
            except ValueError as e:  # a rope or load cell at fault: work on the nominal F_t
                result["tare"] = f"refused: {e}"
            op.wait(2.0)
            op.trim_altitude(float(sim.world.layout.body_origin_W[2]))
            script(op, layout, monitor)
        deadline = t0 + timeout_s
        while not monitor.succeeded():  # a success begun before the deadline gets its hold time
            if sim.time >= deadline + (1.0 if monitor.success_since is not None else 0.0):
                break
            op.wait(0.2)
    finally:
        if recorder is not None:
            recorder.close()  # a readable file even if the run stopped early
        if log is not None:  # what happened, on the log's /events beside the ticks
            for t, text in robot.stack.supervisor.events:
                robot.log_event(t, f"mode {text}")
            for t, text in robot.stack.events:
                robot.log_event(t, text, "warning")
            if monitor.success_since is not None:
                robot.log_event(monitor.success_since, f"{task}: success")
        robot.close_log()
    if recorder is not None:
        result["video"] = {"path": str(recorder.path), "frames": recorder.frames}
    result.update(
        success=monitor.succeeded(),
        duration_s=round((monitor.success_since if monitor.success_since is not None else sim.time) - t0, 2),
        sim_seconds=round(sim.time - t0, 2),
        wall_seconds=round(time.perf_counter() - t0_wall, 2),
        mujoco_warnings=sim.warnings(),
        **monitor.metrics(),
    )
    if faults:
        result["faults"] = [f.describe() for f in faults]
    health = robot.stack.health
    result["faults_seen"] = {code: round(t - t0, 3) for code, t in health.first_seen.items()}
    return result


def _run_one(job: tuple[str, int, str, float, WorldSpec | None, BaseMode]) -> dict[str, Any]:
    task, seed, operator, timeout_s, world, controller = job
    return run_task(task, seed=seed, operator=operator, timeout_s=timeout_s, world=world, controller=controller)


def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Success rate and the worst figures over several runs of one task (a run that did not come
    back counts as a failure, with its error; the figures are over the runs that did)."""
    ok = [r for r in runs if r["success"]]
    measured = [r for r in runs if "error" not in r]
    nan = float("nan")
    out = {
        "controller": runs[0].get("controller", "proposed") if runs else "proposed",
        "runs": len(runs),
        "successes": len(ok),
        "success_rate": round(len(ok) / len(runs), 3) if runs else 0.0,
        "duration_s": [min(r["duration_s"] for r in ok), max(r["duration_s"] for r in ok)] if ok else None,
        "peak_tilt_deg": max((r["peak_tilt_deg"] for r in measured), default=nan),
        "peak_hand_contact_n": max((r["peak_hand_contact_n"] for r in measured), default=nan),
        "tether_tension_range_n": [
            min((r["tether_tension_range_n"][0] for r in measured), default=nan),
            max((r["tether_tension_range_n"][1] for r in measured), default=nan),
        ],
        "failed_seeds": [r["seed"] for r in runs if not r["success"]],
        "wall_seconds_per_run": round(sum(r["wall_seconds"] for r in measured) / len(measured), 2) if measured else nan,
        "mujoco_warnings": sorted({w for r in measured for w in r["mujoco_warnings"]}),
    }
    if len(measured) < len(runs):
        out["errors"] = {str(r["seed"]): r["error"] for r in runs if "error" in r}
    return out


def sweep(
    tasks: list[str],
    seeds: list[int],
    operator: str = "scripted",
    timeout_s: float = 60.0,
    jobs: int = 1,
    progress: Callable[[int, int, dict[str, Any]], None] | None = None,
    world: WorldSpec | None = None,
    controller: BaseMode = "proposed",
) -> dict[str, dict[str, Any]]:
    """Every task over every seed (in ``jobs`` processes); per task, :func:`summarise` of its runs.
    ``progress(done, total, result)`` is called as each run finishes."""
    for t in tasks:
        if t not in TASKS:
            raise ValueError(f"task must be one of {', '.join(TASKS)}; got {t!r}")
    if not seeds:
        raise ValueError("seeds: give at least one")
    if jobs < 1:
        raise ValueError(f"jobs must be at least 1, got {jobs}")
    todo = [(t, s, operator, timeout_s, world, controller) for t in tasks for s in seeds]
    from samavatar.parallel import RunFailed, run_many

    def record(i: int, r: Any) -> dict[str, Any]:
        if isinstance(r, RunFailed):  # its worker died (or it raised): a failure, with why
            t, seed = todo[i][0], todo[i][1]
            return {"task": t, "seed": seed, "success": False, "error": r.error, "controller": controller}
        return dict(r)

    def done(n: int, total: int, i: int, r: Any) -> None:
        if progress is not None:
            progress(n, total, record(i, r))

    results = [record(i, r) for i, r in enumerate(run_many(_run_one, todo, jobs=jobs, on_done=done))]
    return {t: summarise(sorted((r for r in results if r["task"] == t), key=lambda r: int(r["seed"]))) for t in tasks}
