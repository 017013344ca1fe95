"""The fixed-rate closed loop: sensors -> controller -> command -> physics, recorded every tick.

Every control period the controller gets the sensor state and returns a command; the
simulator runs the physics (a whole number of fixed steps) with it. Every signal is kept
in the run's log (:mod:`samavatar.record.log`: a :class:`RunLog` in memory and, when a path is
given, an MCAP file). Beside it the file holds the robot for Foxglove's 3D panel
(:mod:`samavatar.record.scene`: its frames every tick, its model, and the eyes' images when
asked for). A run is deterministic for a seed.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from samavatar.interfaces import Command, RobotState
from samavatar.record.log import ROW, ROW_WIDTH, McapSink, RunLog, SceneSink, fill_row, log_signals, row_signals
from samavatar.sim.simulator import Simulator

Controller = Callable[[RobotState], Command]
TickHook = Callable[[Simulator, int], None]

_T = ROW["t_s"].start


class _Eyes:
    """Both eyes' images for a run's sinks (JPEG, once for all of them). A run flown as fast as it
    goes draws them here, between ticks; a run in real time draws them in a render process of
    its own (:class:`samavatar.record.render_process.StereoRenderProcess`: with OSMesa on a CPU a
    pair takes tens of milliseconds, which would make a 10 ms tick late), started before the
    first tick; it draws the newest pose each time the last drawing is done, each image stamped
    with the tick it shows. Without OpenGL the run goes on without images and says so once."""

    def __init__(self, sim: Simulator, size: tuple[int, int], in_process: bool) -> None:
        self.sim, self.size = sim, size
        self.failed = False
        self._proc: Any = None
        self._busy_t: float | None = None
        if in_process:  # before the first tick (a fresh interpreter: a second or two)
            from samavatar.record.render_process import RenderProcessError, StereoRenderProcess

            try:
                self._proc = StereoRenderProcess(sim.model, sim.ids.eye_cameras)
            except (RenderProcessError, OSError) as exc:
                sys.stderr.write(f"\nno render process ({exc}): the eyes are drawn between ticks\n")

    @property
    def elsewhere(self) -> bool:
        """The render process has started: the eyes are drawn there."""
        return self._proc is not None

    def _fail(self, exc: Exception) -> None:
        self.failed = True
        sys.stderr.write(f"\nno eye images in the log: cannot render ({type(exc).__name__}: {exc})\n")

    def capture(self, t_s: float) -> tuple[float, tuple[bytes, bytes]] | None:
        """An image tick: the images of now (drawn here), or a drawing asked of the process."""
        if self._proc is not None:
            if self._busy_t is None:  # else the last one is still being drawn: this tick goes without
                try:
                    self._proc.send(self.sim.data, *self.size, separate=True)
                    self._busy_t = t_s
                except Exception as exc:
                    self._fail(exc)
            return None
        try:
            images = self.sim.render_eyes(*self.size)
        except Exception as exc:  # no OpenGL here: the log goes on without images
            self._fail(exc)
            return None
        from samavatar.record.scene import encode_jpeg

        return t_s, (encode_jpeg(images[0]), encode_jpeg(images[1]))

    def collect(self) -> tuple[float, tuple[bytes, bytes]] | None:
        """The process's drawing, once it is done (never waits)."""
        if self._proc is None or self._busy_t is None or not self._proc.ready():
            return None
        t_s, self._busy_t = self._busy_t, None
        try:
            jpegs, _ = self._proc.receive_eyes(timeout_s=1.0)
        except Exception as exc:
            self._fail(exc)
            return None
        return t_s, jpegs

    def close(self) -> None:
        if self._proc is not None:
            self._proc.close()
            self._proc = None


class _Progress:
    """A one-line progress bar on stderr (only when asked for)."""

    def __init__(self, total: int, label: str, enabled: bool) -> None:
        self.total, self.label, self.enabled = total, label, enabled
        self._last = -1.0
        self._t0 = time.perf_counter()
        self._sim_t0: float | None = None

    def update(self, i: int, sim_t: float) -> None:
        if not self.enabled:
            return
        if self._sim_t0 is None:
            self._sim_t0 = sim_t
            self._t0 = time.perf_counter()
        now = time.perf_counter()
        if now - self._last < 0.2 and i < self.total:
            return
        self._last = now
        frac = i / max(self.total, 1)
        bar = "#" * int(30 * frac)
        rtf = (sim_t - self._sim_t0) / max(now - self._t0, 1e-9)
        sys.stderr.write(f"\r{self.label} [{bar:<30}] {100 * frac:5.1f}%  t={sim_t:6.2f}s  {rtf:5.1f}x real time")
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")
            sys.stderr.flush()


def run(
    sim: Simulator,
    controller: Controller,
    duration_s: float,
    *,
    log_path: str | Path | None = None,
    progress: bool = False,
    on_tick: TickHook | None = None,
    label: str = "sim",
    meta: dict[str, Any] | None = None,
    stack: Any | None = None,
    images_hz: float = 0.0,
    image_size: tuple[int, int] = (320, 180),
    live: SceneSink | list[SceneSink] | None = None,
    ros2_log: str | Path | None = None,
    start: Callable[[], None] | None = None,
) -> tuple[RunLog, float]:
    """Run the loop for ``duration_s`` from the simulator's current state.

    ``on_tick(sim, i)`` runs before each control tick (for scripted pushes, references...).
    ``stack``: the onboard stack the controller runs, whose estimates are logged.
    ``images_hz``: with a log, the eyes' images (``image_size`` each) this often (0: none); if
    the simulator cannot render (no OpenGL), the run goes on without them and says so.
    ``live``: live views (:class:`samavatar.record.live.FoxgloveLive`, the ROS 2 publisher
    :class:`samavatar.ros2.live.Ros2LiveSink`) that get what the log gets; with one the loop
    keeps to real time, so that a person (or another program) can follow.
    ``ros2_log``: also write the ROS 2 flavour of the log there (a rosbag2 directory,
    :mod:`samavatar.record.rosbag`).
    ``start``: called once the logs, views and renderer are set up, just before the first tick
    (and the wall clock of a real-time run starts): e.g. to wait for a peer.
    Returns the log and the wall-clock seconds the loop took.
    """
    if not math.isfinite(duration_s) or duration_s <= 0.0:
        raise ValueError(f"duration_s must be > 0, got {duration_s}")
    if not (math.isfinite(images_hz) and 0.0 <= images_hz <= 1.0 / sim.control_dt):
        raise ValueError(f"images_hz must be in [0, {1.0 / sim.control_dt:g}] (the control rate), got {images_hz}")
    n = round(duration_s / sim.control_dt)
    buf = np.zeros((n, ROW_WIDTH))
    info = {"scene": sim.scene, "control_dt_s": sim.control_dt, "physics_dt_s": sim.dt, **(meta or {})}
    sink = McapSink(Path(log_path), info, robot=sim.robot) if log_path is not None else None
    bag: SceneSink | None = None
    if ros2_log is not None:
        from samavatar.record.rosbag import Ros2BagSink

        bag = Ros2BagSink(Path(ros2_log), sim.robot)
    lives = [] if live is None else [live] if isinstance(live, SceneSink) else list(live)
    sinks = [x for x in (sink, *lives, bag) if x is not None]
    every = max(1, round(1.0 / (images_hz * sim.control_dt))) if images_hz > 0.0 and sinks else 0
    realtime = any(x.REALTIME for x in lives)
    eyes = _Eyes(sim, image_size, in_process=realtime) if every else None
    bar = _Progress(n, label, progress)
    try:
        if start is not None:
            start()
    except BaseException:
        for x in (eyes, sink, bag):
            if x is not None:
                x.close()
        raise
    state = sim.state()
    t0 = time.perf_counter()
    try:
        for i in range(n):
            if on_tick is not None:
                on_tick(sim, i)
            cmd = controller(state)
            state = sim.step(cmd)
            fill_row(sim, state, stack, buf, i)
            t_s = float(buf[i, _T])
            if sinks:
                row = row_signals(buf[i])
                for x in sinks:
                    x.write(row, t_s)
            if eyes is not None:
                frame = eyes.capture(t_s) if i % every == 0 else None
                frame = frame or eyes.collect()
                if frame is not None:  # encoded once for every sink
                    for x in sinks:
                        x.eyes(frame[0], frame[1], *image_size)
                if eyes.failed:
                    eyes = None
            if realtime:  # in step with the wall clock, for the person watching
                ahead = t0 + (i + 1) * sim.control_dt - time.perf_counter()
                if ahead > 0.0:
                    time.sleep(ahead)
            bar.update(i + 1, t_s)
    finally:
        if sink is not None:
            sink.close()
        if bag is not None:
            bag.close()
        if eyes is not None:
            eyes.close()
        if images_hz > 0.0:
            sim.close()  # the renderer's GL context, before the interpreter tears OpenGL down
        bar.close()
    wall = time.perf_counter() - t0
    return RunLog(log_signals(buf), info), wall


def hover_summary(log: RunLog, sim: Simulator, wall_s: float, duration_s: float) -> dict[str, Any]:
    """The figures `samavatar sim` prints: means over the last 2 s, peaks over the run."""
    last = log.window(log.t_s[-1] - 2.0)
    tilt = np.degrees(np.arccos(np.clip(np.cos(log["euler_rad"][:, 0]) * np.cos(log["euler_rad"][:, 1]), -1, 1)))
    warnings = sim.warnings()
    return {
        "scene": sim.scene,
        "duration_s": duration_s,
        "tether_tension_n": float(np.mean(last["tether_tension_n"])),
        "thrust_n": float(np.mean(last["thrust_n"])),
        "thrust_fraction": float(np.mean(last["thrust_n"]) / sim.robot.airframe.max_thrust_n),
        "expected_tether_n": sim.world.tether_force_n,
        "expected_thrust_n": sim.world.hover_thrust_n,
        "max_tilt_deg": float(tilt.max()),
        "max_radial_m": float(log["radial_m"].max()),
        "z_range_m": [float(log["p_W"][:, 2].min()), float(log["p_W"][:, 2].max())],
        "real_time_factor": duration_s / wall_s if wall_s > 0 else float("inf"),
        "wall_seconds": wall_s,
        "mujoco_warnings": warnings,
        "native": sim.native,  # the inner loops ran in C (samavatar.sim.native)
        "autopilot_rejections": dict(sim.autopilot.rejections),
        "command_rejections": dict(sim.rejections),
    }
