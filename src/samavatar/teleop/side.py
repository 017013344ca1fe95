"""The robot side of teleoperation: a robot, its onboard stack and the operator's mapping, run in
real time by a thread.

:class:`RobotSide` composes a :class:`~samavatar.robot.Robot` (simulated or real), the onboard
stack (:class:`~samavatar.control.stack.OnboardStack`, unchanged) and the operator's mapping
(:class:`~samavatar.teleop.mapping.TeleopMapper`): teleoperation, the task runner, the scripted
operators and the experiments use it (or a robot directly), never :mod:`samavatar.teleop.server`.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from samavatar.control.arm import ArmTask
from samavatar.control.base import BaseMode
from samavatar.control.stack import OnboardStack
from samavatar.interfaces import AutopilotCommand
from samavatar.params import DEFAULT_SIM
from samavatar.record.log import McapSink, SceneSink, tick_row
from samavatar.robot import Robot, SimRobot
from samavatar.sim.mjcf import SceneName
from samavatar.sim.realism import WorldSpec
from samavatar.sim.simulator import Simulator
from samavatar.teleop.mapping import TeleopMapper
from samavatar.teleop.protocol import encode

log = logging.getLogger(__name__)
LATE_WINDOW_S = 2.0  # a late control tick within this long shows as a warning


SATURATION_WINDOW_S = 1.0  # an autopilot command clipped within this long shows as a warning


class RobotSide:
    """A robot (:class:`Robot`), its onboard stack and the operator's mapping, stepped in real
    time by a thread: what teleoperation, the task runner and the scripted operators drive.

    ``robot`` is the robot to fly; without one, a :class:`SimRobot` is built from ``scene``,
    ``seed``, ``props_xml``, ``extra_xml`` and ``world``, at ``physics_dt_s`` (None: the scene's
    step, samavatar.sim.core.physics_step_s). :attr:`sim` is the simulator behind a
    simulated robot (None for another robot): logs of the true state, camera images and task
    referees need it."""

    def __init__(
        self,
        scene: SceneName = "rig",
        seed: int = 0,
        props_xml: str = "",
        scale: float = 1.0,
        arm_task: ArmTask = "position",
        extra_xml: str = "",
        world: WorldSpec | None = None,
        controller: BaseMode = "proposed",
        robot: Robot | None = None,
        physics_dt_s: float | None = None,
    ) -> None:
        if robot is None:
            params = None if physics_dt_s is None else replace(DEFAULT_SIM, physics_dt_s=physics_dt_s)
            robot = SimRobot(
                Simulator(scene, seed=seed, props_xml=props_xml, extra_xml=extra_xml, spec=world, sim=params)
            )
        self.robot = robot
        self.sim: Simulator | None = robot.sim if isinstance(robot, SimRobot) else None
        # the onboard software flies the robot as designed, never the plant's true figures
        self.stack = OnboardStack(robot.controller_model(), controller, arm_task=arm_task)
        state = robot.state()
        self.stack.start(state)
        self.mapper = TeleopMapper(self.stack.planner.ref.hand_targets_B, scale=scale)
        self.mapper.sync_targets(self.stack.planner.ref.hand_targets_B, self._palm_orientations())
        self.lock = threading.Lock()
        self.state = state
        self.input_to_command_ms = 0.0
        self.input_to_command_samples: deque[float] = deque(maxlen=20000)  # for benchmarks
        self._input_wall: float | None = None
        self._input_seq = -1
        self._stop = threading.Event()
        self.lag_ticks = 0
        self.ticks = 0
        self.loop_errors = 0
        self._last_late_wall = -1e9
        self._last_saturated_t = -1e9
        # a task scene's referee (samavatar.tasks.monitor.TaskMonitor), stepped after every tick
        self.on_step: Callable[[], None] | None = None
        self.task_status: Callable[[], dict[str, Any]] | None = None
        self._sink: McapSink | None = None
        self._live: SceneSink | None = None  # a live Foxglove view (samavatar.record.live)
        self._eyes_logged_t = -math.inf
        self._flown = AutopilotCommand()

    def simulator(self, what: str) -> Simulator:
        if self.sim is None:
            raise RuntimeError(f"{what} needs the simulated robot (the true state), not {self.robot.name}")
        return self.sim

    def start_log(self, path: Path, meta: dict[str, Any] | None = None) -> None:
        """Stream every tick (truth, sensors, commands) to an MCAP file that survives a crash."""
        sim = self.simulator("a log")
        info = {"scene": sim.scene, "control_dt_s": sim.control_dt, "physics_dt_s": sim.dt}
        with self.lock:
            self._sink = McapSink(path, {**info, **(meta or {})}, robot=sim.robot)

    def start_live(self, port: int = 8765, host: str = "127.0.0.1") -> str:
        """Serve every tick live to Foxglove (:class:`samavatar.record.live.FoxgloveLive`); its URL."""
        from samavatar.record.live import FoxgloveLive

        live = FoxgloveLive(self.simulator("the live view").robot, host=host, port=port)
        with self.lock:
            self._live = live
        return live.url

    LOG_EYES_HZ = 5.0  # the page's frames into the log and the live view at most this often

    def log_eyes(self, t_s: float, side_by_side_jpeg: bytes) -> None:
        """One of the page's frames (left | right, one JPEG) into the log and the live view, if
        open and if the last one is 1 / LOG_EYES_HZ old."""
        if (self._sink is None and self._live is None) or t_s - self._eyes_logged_t < 1.0 / self.LOG_EYES_HZ:
            return
        import io

        from PIL import Image

        from samavatar.record.scene import encode_jpeg

        self._eyes_logged_t = t_s
        both = np.asarray(Image.open(io.BytesIO(side_by_side_jpeg)).convert("RGB"))
        h, w = both.shape[0], both.shape[1] // 2
        jpegs = (encode_jpeg(both[:, :w]), encode_jpeg(both[:, w : 2 * w]))  # once for both sinks
        with self.lock:
            for sink in (self._sink, self._live):
                if sink is not None:
                    sink.eyes(t_s, jpegs, w, h)

    def log_event(self, t_s: float, text: str, level: str = "info") -> None:
        """An event (mode change, fault) into the log and the live view, if open (foxglove.Log on /events)."""
        with self.lock:
            for sink in (self._sink, self._live):
                if sink is not None:
                    sink.event(t_s, text, level)

    def close_log(self) -> None:
        with self.lock:
            if self._sink is not None:
                self._sink.close()
                self._sink = None
            if self._live is not None:
                self._live.close()
                self._live = None

    # ------------------------------------------------------------ operator side

    def on_input(self, msg: Any) -> None:
        with self.lock:
            self.mapper.update(msg, self.robot.now())
            self._input_wall = time.perf_counter()
            self._input_seq = msg.seq

    def estop(self, why: str) -> None:
        with self.lock:
            self.stack.supervisor.estop(self.robot.now(), why)

    def reset(self, why: str) -> bool:
        """Leave the e-stop into a disarmed hold at the current state (False if not in e-stop)."""
        with self.lock:
            done = self.stack.reset_estop(self.state, why)
            if done:
                self.mapper.release()
                self.mapper.sync_targets(self.stack.planner.ref.hand_targets_B, self._palm_orientations())
            return done

    def arm(self, why: str) -> bool:
        with self.lock:
            return self.stack.supervisor.arm(self.robot.now(), why)

    def link_lost(self) -> None:
        with self.lock:
            self.stack.supervisor.link_lost(self.robot.now())
            self.mapper.link_lost()

    # --------------------------------------------------------------- the loop

    def tick(self) -> None:
        with self.lock:
            intent = self.mapper.intent()
            cmd = self.stack.tick(self.state, intent)
            if self._input_wall is not None:
                self.input_to_command_ms = 1000.0 * (time.perf_counter() - self._input_wall)
                self.input_to_command_samples.append(self.input_to_command_ms)
                self._input_wall = None
            if self.stack.base.saturated and self.stack.supervisor.mode in ("flying", "hold"):
                self._last_saturated_t = self.robot.now()
            self._flown = cmd.autopilot
            self.robot.send(cmd)
            self.state = self.robot.wait()
            self.ticks += 1
            if self.sim is not None and (self._sink is not None or self._live is not None):
                row = tick_row(self.sim, self.state, self.stack)
                if self._sink is not None:
                    try:
                        self._sink.write(row, self.sim.time)
                    except (OSError, ValueError) as exc:  # a full disk stops the log, not the robot
                        log.warning("log stopped: %s", exc)
                        self._sink = None
                if self._live is not None:
                    try:
                        self._live.write(row, self.sim.time)
                    except Exception as exc:  # a viewer's trouble stops the live view, not the robot
                        log.warning("live view stopped: %s", exc)
                        self._live = None
            self.mapper.sync_targets(self.stack.planner.ref.hand_targets_B, self._palm_orientations())
            if self.on_step is not None:
                self.on_step()

    def _palm_orientations(self) -> Any:
        return np.array([self.stack.palm_orientation_B(0), self.stack.palm_orientation_B(1)])

    def run(self, realtime: bool = True) -> None:
        period = self.robot.control_dt
        next_t = time.perf_counter()
        while not self._stop.is_set():
            try:
                self.tick()
            except Exception:  # the onboard stack never raises; this is the world or the link: go on
                self.loop_errors += 1
                if self.loop_errors <= 10 or self.loop_errors % 1000 == 0:
                    log.exception("robot loop error %d", self.loop_errors)
            next_t += period
            delay = next_t - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            elif realtime:
                self.lag_ticks += 1
                self._last_late_wall = time.perf_counter()
                if delay < -0.5:  # far behind: resynchronise rather than run fast to catch up
                    next_t = time.perf_counter()
                time.sleep(0)  # behind, but let the link's thread have the interpreter for a moment

    def stop(self) -> None:
        self._stop.set()

    @property
    def late_recently(self) -> bool:
        return time.perf_counter() - self._last_late_wall < LATE_WINDOW_S

    # ------------------------------------------------------------- reporting

    def warnings(self) -> list[str]:
        """What the operator must know now, as stable codes (the page words them)."""
        out = []
        if self.late_recently:
            out.append("loop_late")
        if self.robot.now() - self._last_saturated_t < SATURATION_WINDOW_S:
            out.append("autopilot_saturated")
        for side, name in enumerate(("left", "right")):
            if self.stack.planner.clamped[side] and self.mapper.clutch[side].held:
                out.append(f"workspace_{name}")
        faults = self.faults()
        out += list(faults)
        if any(c.startswith("rotor_") for c in faults):
            out.append("land_requested")
        return out

    def faults(self) -> dict[str, float]:
        """What the onboard health monitor names now, with when each was first seen."""
        h = self.stack.last_health
        return dict(h.active) if h is not None else {}

    def telemetry(
        self, lease: bool, rejected: int, extra: dict[str, Any] | None = None, more_warnings: tuple[str, ...] = ()
    ) -> str:
        with self.lock:
            st, sup = self.state, self.stack.supervisor
            ap = self.sim.autopilot.command if self.sim is not None else self._flown
            cause = sup.events[-1][1] if sup.events else ""
            return encode(
                "telemetry",
                t_s=round(st.t_s, 4),
                mode=sup.mode,
                armed=sup.armed,
                mode_cause=cause,
                attitude_deg=[round(float(x), 3) for x in np.degrees(st.euler_rad)],
                altitude_m=round(float(st.p_W[2]), 4),
                tether_n=round(st.tether_tension_n, 2),
                thrust_fraction=round(ap.thrust_fraction, 4),
                hands=[round(float(x), 3) for x in st.hand_closure],
                hand_targets_B=np.round(self.stack.planner.ref.hand_targets_B, 4).tolist(),
                neck_rad=[round(float(x), 4) for x in st.q_lb[10:12]],
                hand_forces_B=np.round(self.stack.hand_forces.estimate.force_B, 2).tolist(),
                hand_force_valid=[bool(v) for v in self.stack.hand_forces.estimate.valid],
                input_seq=self._input_seq,
                input_to_command_ms=round(self.input_to_command_ms, 2),
                lease=lease,
                rejected=rejected,
                lag_ticks=self.lag_ticks,
                warnings=self.warnings() + list(more_warnings),
                faults={k: round(v, 3) for k, v in self.faults().items()},
                **(extra or {}),
                **({"task": self.task_status()} if self.task_status is not None else {}),
            )
