"""Run a task: scene, robot, an operator on the protocol link, and the referee.

``run_task("debris", seed=3)`` builds the seeded scene in the rig, starts the robot with
the onboard stack (arms on the pose task), lets an operator act through the teleoperation
protocol only (:class:`~samavatar.teleop.local.LocalOperator`), and reports what the
:class:`~samavatar.tasks.monitor.TaskMonitor` saw. Operators: ``none`` (does nothing: every
task must then fail) or ``scripted`` (a per-task script, where one exists).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from samavatar.sim.video import VideoRecorder
from samavatar.tasks.monitor import TaskMonitor
from samavatar.tasks.scenes import TASKS, build
from samavatar.tasks.scripts import SCRIPTS
from samavatar.teleop.local import LocalOperator
from samavatar.teleop.server import RobotSide


def run_task(
    task: str,
    seed: int = 0,
    operator: str = "scripted",
    timeout_s: float = 60.0,
    video: str | Path | None = None,
    video_camera: str = "chase",
) -> dict[str, Any]:
    """Run one task; with ``video`` an MP4 of it from the chase camera (or the robot's head) is written there."""
    if task not in TASKS:
        raise ValueError(f"task must be one of {', '.join(TASKS)}; got {task!r}")
    if operator not in ("scripted", "none"):
        raise ValueError(f"operator must be 'scripted' or 'none', got {operator!r}")
    layout = build(task, seed)
    robot = RobotSide("rig", seed=seed, props_xml=layout.props_xml, arm_task="pose", extra_xml=layout.extra_xml)
    op = LocalOperator(robot)
    monitor = TaskMonitor(robot.sim, layout)
    recorder = VideoRecorder(robot.sim, video, video_camera) if video is not None else None

    def on_step() -> None:
        monitor.step()
        if recorder is not None:
            recorder.step()

    op.on_step = on_step
    t0_wall, t0 = time.perf_counter(), robot.sim.time
    result: dict[str, Any] = {"task": task, "seed": seed, "operator": operator}
    script = SCRIPTS.get(task) if operator == "scripted" else None
    if operator == "scripted" and script is None:
        result["note"] = "no scripted operator for this task yet"
    try:
        if script is not None:
            script(op, layout, monitor)
        deadline = t0 + timeout_s
        while not monitor.succeeded():  # a success begun before the deadline gets its hold time
            if robot.sim.time >= deadline + (1.0 if monitor.success_since is not None else 0.0):
                break
            op.wait(0.2)
    finally:
        if recorder is not None:
            recorder.close()  # a readable file even if the run stopped early
    if recorder is not None:
        result["video"] = {"path": str(recorder.path), "frames": recorder.frames}
    result.update(
        success=monitor.succeeded(),
        duration_s=round((monitor.success_since if monitor.success_since is not None else robot.sim.time) - t0, 2),
        sim_seconds=round(robot.sim.time - t0, 2),
        wall_seconds=round(time.perf_counter() - t0_wall, 2),
        mujoco_warnings=robot.sim.warnings(),
        **monitor.metrics(),
    )
    return result
