"""The fixed-rate closed loop: sensors -> controller -> command -> physics, logged every tick.

Every control period the controller gets the sensor state and returns a command; the
simulator runs the physics (a whole number of fixed steps) with it. Every signal is kept
in memory (a :class:`RunLog` with its own time axis) and, when a path is given, streamed
to an MCAP file (JSON messages with a JSON schema on one channel, in small chunks flushed as
they fill so that a crash loses at most ~0.4 s), which Foxglove, the ``mcap`` CLI and
:func:`read_log` open. Beside it the file holds the robot for Foxglove's 3D panel
(:mod:`samavatar.sim.scene_log`: its frames every tick, its model, and the eyes' images when
asked for). A run is deterministic for a seed.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from samavatar.geometry import Array
from samavatar.interfaces import Command, RobotState
from samavatar.params import RobotParams
from samavatar.sim.native import COMMANDED, HEAD_AT, SENSED, TRUTH
from samavatar.sim.simulator import Simulator

if TYPE_CHECKING:
    from samavatar.sim.scene_log import SceneEncoder

Controller = Callable[[RobotState], Command]
TickHook = Callable[[Simulator, int], None]

# name -> width; every tick records one row of each
SIGNALS: dict[str, int] = {
    "t_s": 1,
    "p_W": 3,
    "euler_rad": 3,
    "v_W": 3,
    "w_B": 3,
    "p_meas_W": 3,
    "euler_meas_rad": 3,
    "tether_tension_n": 1,
    "tether_meas_n": 1,
    "thrust_n": 1,
    "rotor_thrust_n": 6,
    "generator_pos_m": 1,
    "generator_vel_m_s": 1,
    "radial_m": 1,
    "q_lb": 12,
    "q_motors_rad": 14,
    "hand_closure": 2,
    "cmd_thrust_fraction": 1,
    "cmd_roll": 1,
    "cmd_pitch": 1,
    "cmd_yaw_rate": 1,
    "cmd_rate_mode": 1,
    "autopilot_saturated": 1,
    # the onboard estimates (samavatar.control.estimation); zeros and valid 0 where none ran
    "est_force_W": 3,
    "est_torque_B": 3,
    "est_force_sd_W": 3,
    "est_torque_sd_B": 3,
    "est_valid": 1,
    "est_hand_force_W": 6,
    "est_hand_valid": 2,
}

# A run keeps its log as one (ticks, ROW_WIDTH) array, a row per tick, each signal a view of its
# columns: a tick is written by a few block copies (fill_row) instead of one per signal. The
# world's truth comes first, in the order the simulator writes it (Simulator.truth_into).
_ROW_ORDER = [
    *TRUTH,
    *SENSED,
    *COMMANDED,
    "est_force_W",
    "est_torque_B",
    "est_force_sd_W",
    "est_torque_sd_B",
    "est_valid",
    "est_hand_force_W",
    "est_hand_valid",
]
_HEAD_WIDTHS = {**TRUTH, **SENSED, **dict.fromkeys(COMMANDED, 1)}
if sorted(_ROW_ORDER) != sorted(SIGNALS) or any(w != SIGNALS[k] for k, w in _HEAD_WIDTHS.items()):
    raise RuntimeError("the log row's layout does not cover SIGNALS once each")
ROW: dict[str, slice] = {}
_at = 0
for _name in _ROW_ORDER:
    ROW[_name] = slice(_at, _at + SIGNALS[_name])
    _at += SIGNALS[_name]
ROW_WIDTH = _at
if any(ROW[k] != HEAD_AT[k] for k in HEAD_AT):
    raise RuntimeError("the log row's head is not where the simulator writes it")
_CMD = slice(ROW["cmd_thrust_fraction"].start, ROW["autopilot_saturated"].stop)
_EST = slice(ROW["est_force_W"].start, ROW["est_hand_valid"].stop)
_T = ROW["t_s"].start

_SCHEMA = {
    "title": "samavatar.sim.tick",
    "description": "One control tick of the SAM-A simulator (SI units, radians)",
    "type": "object",
    "properties": {
        name: (
            {"type": "number"}
            if width == 1
            else {"type": "array", "items": {"type": "number"}, "minItems": width, "maxItems": width}
        )
        for name, width in SIGNALS.items()
    },
    "required": list(SIGNALS),
}
TOPIC = "/samavatar/tick"


@dataclass
class RunLog:
    """Every signal of a run at the control rate; ``t_s`` is the time axis."""

    data: dict[str, Array]
    meta: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, name: str) -> Array:
        return self.data[name]

    @property
    def t_s(self) -> Array:
        return self.data["t_s"]

    def window(self, t_from: float, t_to: float = math.inf) -> RunLog:
        sel = (self.t_s >= t_from - 1e-9) & (self.t_s <= t_to + 1e-9)
        return RunLog({k: v[sel] for k, v in self.data.items()}, dict(self.meta))


class SceneSink:
    """What a log or a live view receives, in one encoding: the tick rows (JSON on
    :data:`TOPIC`) and, given the robot, its frames, model, eyes and events for Foxglove's 3D
    panel (:mod:`samavatar.sim.scene_log`). Subclasses say where the bytes go (``_emit``)."""

    STATIC_EVERY_S = math.inf  # a live view repeats the model for a viewer who joins late
    REALTIME = True  # as a live view (``run(live=...)``), the loop keeps to the wall clock for it

    def __init__(self, robot: RobotParams | None = None) -> None:
        self.scene: SceneEncoder | None = None
        self._static_t = -math.inf
        self.closed = False
        if robot is not None:
            from samavatar.sim.scene_log import SceneEncoder

            self.scene = SceneEncoder(robot)

    def _emit(self, topic: str, schema: Any, encoding: str, data: bytes, ns: int) -> None:
        raise NotImplementedError

    def _publish(self, records: list[tuple[str, Any, str, bytes]], t_s: float) -> None:
        ns = max(0, round(t_s * 1e9))
        for topic, schema, encoding, data in records:
            self._emit(topic, schema, encoding, data, ns)

    def write(self, row: dict[str, Any], t_s: float) -> None:
        """One tick row of :data:`SIGNALS` (and the robot's transforms at it)."""
        if self.closed:
            return
        data = {k: (np.asarray(v).tolist() if SIGNALS[k] > 1 else float(v)) for k, v in row.items()}
        self._publish([(TOPIC, _SCHEMA, "json", json.dumps(data).encode())], t_s)
        if self.scene is not None:
            if t_s - self._static_t >= self.STATIC_EVERY_S or self._static_t == -math.inf:
                self._static_t = t_s
                self._publish(self.scene.static(t_s), t_s)
            self._publish(self.scene.tick(row), t_s)

    def eyes(self, t_s: float, jpegs: tuple[bytes, bytes], width: int, height: int) -> None:
        """Both eyes' images (JPEG, ``width`` x ``height`` each) with their calibration."""
        if self.scene is None or self.closed:
            return
        self._publish(self.scene.eyes(t_s, jpegs, width, height), t_s)

    def event(self, t_s: float, text: str, level: str = "info") -> None:
        """One event (a mode change, a fault) as a foxglove.Log on /events."""
        if self.scene is None or self.closed:
            return
        self._publish(self.scene.event(t_s, text, level), t_s)

    def close(self) -> None:
        self.closed = True


class McapSink(SceneSink):
    """Streams tick rows to an MCAP file that survives a crash: small chunks (``CHUNK_BYTES``
    of rows, ~0.4 s at 100 Hz), each flushed to the operating system as soon as it is
    complete, so a killed process loses at most the chunk it was filling; :func:`read_log`
    reads such a truncated file up to its last whole chunk."""

    CHUNK_BYTES = 64 * 1024

    def __init__(self, path: Path, meta: dict[str, Any], robot: RobotParams | None = None) -> None:
        from mcap.writer import Writer

        super().__init__(robot)
        path.parent.mkdir(parents=True, exist_ok=True)
        self._file: IO[bytes] = path.open("wb")
        self._w = Writer(self._file, chunk_size=self.CHUNK_BYTES)
        self._w.start(profile="", library="samavatar")
        self._channels: dict[str, int] = {}
        self._channel(TOPIC, _SCHEMA, "json")  # the ticks' channel first, even for an empty run
        self._w.add_metadata("run", {k: json.dumps(v) for k, v in meta.items()})
        self._file.flush()
        self._seq = 0

    def _channel(self, topic: str, schema: Any, encoding: str) -> int:
        ch = self._channels.get(topic)
        if ch is None:
            if isinstance(schema, dict):
                sid = self._w.register_schema(schema["title"], "jsonschema", json.dumps(schema).encode())
            else:
                sid = self._w.register_schema(schema.name, schema.encoding, bytes(schema.data))
            ch = self._channels[topic] = self._w.register_channel(topic, encoding, sid)
        return ch

    def _emit(self, topic: str, schema: Any, encoding: str, data: bytes, ns: int) -> None:
        self._w.add_message(self._channel(topic, schema, encoding), ns, data, ns, self._seq)
        self._seq += 1

    def write(self, row: dict[str, Any], t_s: float) -> None:
        super().write(row, t_s)
        if not self.closed:
            self._file.flush()  # a no-op until the writer has emitted a whole chunk

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            self._w.finish()  # type: ignore[no-untyped-call]
            self._file.close()


def read_log(path: str | Path) -> RunLog:
    """Read an MCAP log written by :func:`run` (or a teleop / task run) back into a :class:`RunLog`.

    A file cut short (the writer was killed) is read up to its last whole chunk; the log's
    ``meta["truncated"]`` then says so."""
    from mcap.records import Channel, Message, Metadata
    from mcap.stream_reader import StreamReader

    rows: dict[str, list[Any]] = {k: [] for k in SIGNALS}
    meta: dict[str, Any] = {}
    topic_ids: set[int] = set()
    truncated = False
    with Path(path).open("rb") as f:
        try:
            for record in StreamReader(f, record_size_limit=1 << 28).records:
                if isinstance(record, Metadata) and record.name == "run":
                    meta = {k: json.loads(v) for k, v in record.metadata.items()}
                elif isinstance(record, Channel) and record.topic == TOPIC:
                    topic_ids.add(record.id)
                elif isinstance(record, Message) and record.channel_id in topic_ids:
                    row = json.loads(record.data)
                    for k, w in SIGNALS.items():  # a field an older log lacks reads as zeros
                        rows[k].append(row[k] if k in row else (0.0 if w == 1 else [0.0] * w))
        except Exception:  # the end of a file cut short: keep every whole record before it
            truncated = True
    if truncated:
        meta["truncated"] = True
    n = min(len(v) for v in rows.values())
    return RunLog({k: np.array(v[:n], dtype=float) for k, v in rows.items()}, meta)


def estimate_row(stack: Any | None) -> dict[str, Any]:
    """The estimate fields of :data:`SIGNALS` from an :class:`~samavatar.control.stack.OnboardStack`
    (zeros, not valid, for None)."""
    if stack is None:
        return {
            "est_force_W": _Z3,
            "est_torque_B": _Z3,
            "est_valid": 0.0,
            "est_hand_force_W": _Z6,
            "est_hand_valid": _Z2,
        }
    e, h = stack.observer.estimate, stack.hand_forces.estimate
    return {
        "est_force_W": e.force_W,
        "est_torque_B": e.torque_B,
        "est_force_sd_W": e.force_sd_W,
        "est_torque_sd_B": e.torque_sd_B,
        "est_valid": 1.0 if e.valid else 0.0,
        "est_hand_force_W": h.force_W.reshape(6),
        "est_hand_valid": h.valid.astype(float),
    }


_Z2, _Z3, _Z6 = np.zeros(2), np.zeros(3), np.zeros(6)


def tick_row(sim: Simulator, state: RobotState, stack: Any | None = None) -> dict[str, Any]:
    """One row of :data:`SIGNALS`: the world's truth, what the sensors said, what was commanded,
    and (given the onboard stack) what it estimated."""
    tr = sim.truth()
    ap = sim.autopilot.command
    return {
        **estimate_row(stack),
        "t_s": tr.t_s,
        "p_W": tr.p_W,
        "euler_rad": tr.euler_rad,
        "v_W": tr.v_W,
        "w_B": tr.w_B,
        "p_meas_W": state.p_W,
        "euler_meas_rad": state.euler_rad,
        "tether_tension_n": tr.tether_tension_n,
        "tether_meas_n": state.tether_tension_n,
        "thrust_n": tr.thrust_n,
        "rotor_thrust_n": tr.rotor_thrust_n,
        "generator_pos_m": tr.generator_pos_m,
        "generator_vel_m_s": tr.generator_vel_m_s,
        "radial_m": tr.radial_m,
        "q_lb": tr.q_lb,
        "q_motors_rad": state.q_motors_rad,
        "hand_closure": state.hand_closure,
        "cmd_thrust_fraction": ap.thrust_fraction,
        "cmd_roll": ap.roll,
        "cmd_pitch": ap.pitch,
        "cmd_yaw_rate": ap.yaw_rate,
        "cmd_rate_mode": 1.0 if ap.horizontal_mode == "rate" else 0.0,
        "autopilot_saturated": 1.0 if sim.autopilot.saturated else 0.0,
    }


def fill_row(sim: Simulator, state: RobotState, stack: Any | None, buf: Array, i: int) -> None:
    """Row ``i`` of a run's log buffer (``(ticks, ROW_WIDTH)``, C-contiguous float64): the values of
    :func:`tick_row` at the columns of :data:`ROW` (the same numbers; the truth written in C
    where the simulator's inner loops are)."""
    row = buf[i]
    if not sim.log_row_into(buf, i, state):  # else C wrote the command too
        ap = sim.autopilot
        c = ap.command
        rate = 1.0 if c.horizontal_mode == "rate" else 0.0
        row[_CMD] = (c.thrust_fraction, c.roll, c.pitch, c.yaw_rate, rate, 1.0 if ap.saturated else 0.0)
    if stack is None:
        row[_EST] = 0.0
        return
    e, h = stack.observer.estimate, stack.hand_forces.estimate
    row[ROW["est_force_W"]] = e.force_W
    row[ROW["est_torque_B"]] = e.torque_B
    row[ROW["est_force_sd_W"]] = e.force_sd_W
    row[ROW["est_torque_sd_B"]] = e.torque_sd_B
    row[ROW["est_valid"]] = 1.0 if e.valid else 0.0
    row[ROW["est_hand_force_W"]] = h.force_W.reshape(6)
    row[ROW["est_hand_valid"]] = h.valid


def row_signals(row: Array) -> dict[str, Any]:
    """One row of a run's log buffer as :func:`tick_row` gives it (views of ``row``; floats for
    the one-number signals), in the order of :data:`SIGNALS`."""
    return {k: row[ROW[k]] if w > 1 else float(row[ROW[k].start]) for k, w in SIGNALS.items()}


def log_signals(buf: Array) -> dict[str, Array]:
    """A run's log buffer as one contiguous array per signal (:class:`RunLog`'s data)."""
    return {k: np.ascontiguousarray(buf[:, ROW[k]] if w > 1 else buf[:, ROW[k].start]) for k, w in SIGNALS.items()}


class _Eyes:
    """Both eyes' images for a run's sinks (JPEG, once for all of them). A run flown as fast as it
    goes draws them here, between ticks; a run in real time draws them in a render process of
    its own (:class:`samavatar.sim.render_process.StereoRenderProcess`: with OSMesa on a CPU a
    pair takes tens of milliseconds, which would make a 10 ms tick late), started before the
    first tick; it draws the newest pose each time the last drawing is done, each image stamped
    with the tick it shows. Without OpenGL the run goes on without images and says so once."""

    def __init__(self, sim: Simulator, size: tuple[int, int], in_process: bool) -> None:
        self.sim, self.size = sim, size
        self.failed = False
        self._proc: Any = None
        self._busy_t: float | None = None
        if in_process:  # before the first tick (a fresh interpreter: a second or two)
            from samavatar.sim.render_process import RenderProcessError, StereoRenderProcess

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
        from samavatar.sim.scene_log import encode_jpeg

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
    ``live``: live views (:class:`samavatar.sim.live.FoxgloveLive`, the ROS 2 publisher
    :class:`samavatar.ros2.live.Ros2LiveSink`) that get what the log gets; with one the loop
    keeps to real time, so that a person (or another program) can follow.
    ``ros2_log``: also write the ROS 2 flavour of the log there (a rosbag2 directory,
    :mod:`samavatar.sim.ros2_log`).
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
        from samavatar.sim.ros2_log import Ros2BagSink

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
