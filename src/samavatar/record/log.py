"""A run's log: one row of every signal per tick (the world's truth, what the sensors said, the
command, the onboard estimates), kept in memory as a :class:`RunLog` with its own time axis and,
when a path is given, streamed to an MCAP file (JSON messages with a JSON schema on one channel,
in small chunks flushed as they fill so that a crash loses at most ~0.4 s), which Foxglove, the
``mcap`` CLI and :func:`read_log` open. :class:`SceneSink` is what every sink of a run (this file,
the Foxglove scene, a rosbag2, a live server) offers the loop.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from samavatar.geometry import Array
from samavatar.interfaces import RobotState
from samavatar.params import RobotParams
from samavatar.sim.native import COMMANDED, HEAD_AT, SENSED, TRUTH
from samavatar.sim.simulator import Simulator

if TYPE_CHECKING:
    from samavatar.record.scene import SceneEncoder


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
    panel (:mod:`samavatar.record.scene`). Subclasses say where the bytes go (``_emit``)."""

    STATIC_EVERY_S = math.inf  # a live view repeats the model for a viewer who joins late
    REALTIME = True  # as a live view (``run(live=...)``), the loop keeps to the wall clock for it

    def __init__(self, robot: RobotParams | None = None) -> None:
        self.scene: SceneEncoder | None = None
        self._static_t = -math.inf
        self.closed = False
        if robot is not None:
            from samavatar.record.scene import SceneEncoder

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
