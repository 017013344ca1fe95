"""The teleoperation protocol, version 1: every message between an operator station and the robot.

Text messages are JSON objects ``{"v": 1, "type": ..., ...}``; video frames are binary
messages: a 4-byte big-endian header length, a JSON header, then the JPEG of the left and
right images side by side (one JPEG keeps the two eyes in step).

Operator -> robot
    hello      {role: "operator" | "watcher", client: str, wait?: bool}   (again later: take a lease that has
               come free; with wait, an operator refused now is queued and gets the lease when it comes free)
    input      {seq, t_client_ms, head: Pose | null, left: Controller | null, right: Controller | null}
    estop      {}                       (latched on the robot until reset)
    reset      {}                       (leave the e-stop into hold, disarmed: it does not fly)
    arm        {}                       (after a reset: the next operator input flies the robot)
    recenter   {}                       (the current headset and controller poses become neutral)
    release    {}                       (give the lease back: the next waiting operator gets it)
    ping       {t_client_ms}
Robot -> operator
    welcome    {session, role, version, control_rate_hz, video: {width, height, fps}}
    telemetry  {t_s, mode, armed: bool, mode_cause, attitude_deg [3], altitude_m, tether_n,
                thrust_fraction, hands [2], hand_targets_B [2][3], neck_rad [2],
                hand_forces_B [2][3] (N: what touches each hand pushes on it, body frame, the
                onboard estimate), hand_force_valid [2],
                input_seq, input_to_command_ms, lease: bool, lease_free: bool,
                rejected: int (this connection's protocol violations), input_dropped: int (its input
                the gate let go: over the rate or stale), lag_ticks: int, warnings: [str] (stable codes:
                loop_late, autopilot_saturated, workspace_left/right, video_degraded, land_requested,
                input_rate_limited, input_stale, and the onboard health monitor's fault codes),
                faults: {code: t_s} (what the health monitor names now, since when),
                video: {width, height, fps, degraded: bool, note},
                task: {name, success: bool, events [[t_s, name]]} in a task scene}
    pong       {t_client_ms, t_robot_s}
    event      {text, about?: "mode" | "fault" | "lease", t_s?}   (mode changes and faults carry their robot time)
    error      {code, text}

Pose: {p: [x, y, z] metres, q: [w, x, y, z]} in the operator's OpenXR reference space (y up,
-z forward). Controller: a Pose plus {grip, trigger} in [0, 1], {stick: [x, y]} in [-1, 1],
{a, b: bool}. Every device (web page, WebXR, gamepad, keyboard, scripted operator,
recorded session) produces these messages. Anything else - malformed, oversized, out of
range, unknown - is a :class:`ProtocolError` and never reaches the robot.
"""

from __future__ import annotations

import json
import math
import struct
from dataclasses import dataclass, field
from typing import Any, Literal

VERSION = 1
MAX_MESSAGE_BYTES = 4096  # operator messages are small: a full input message is ~600 bytes
MAX_POSITION_M = 10.0  # a tracked pose further than this from the origin is not a real one

OperatorType = Literal["hello", "input", "estop", "reset", "arm", "recenter", "release", "ping"]
_OPERATOR_TYPES = ("hello", "input", "estop", "reset", "arm", "recenter", "release", "ping")


class ProtocolError(ValueError):
    """A message that breaks the protocol; ``code`` is short and stable, the text says why."""

    def __init__(self, code: str, text: str) -> None:
        super().__init__(f"{code}: {text}")
        self.code = code
        self.text = text


@dataclass(frozen=True)
class Pose:
    p: tuple[float, float, float]
    q: tuple[float, float, float, float]  # w, x, y, z (unit)


@dataclass(frozen=True)
class ControllerState:
    pose: Pose | None
    grip: float = 0.0
    trigger: float = 0.0
    stick: tuple[float, float] = (0.0, 0.0)
    a: bool = False
    b: bool = False


@dataclass(frozen=True)
class InputMessage:
    seq: int
    t_client_ms: float
    head: Pose | None
    left: ControllerState | None
    right: ControllerState | None


@dataclass(frozen=True)
class OperatorMessage:
    type: OperatorType
    input: InputMessage | None = None
    role: str = "operator"
    client: str = ""
    wait: bool = False
    t_client_ms: float = 0.0
    raw: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)


# ------------------------------------------------------------------------ parsing


def _number(obj: dict[str, Any], key: str, lo: float, hi: float, where: str, default: float | None = None) -> float:
    if key not in obj:
        if default is not None:
            return default
        raise ProtocolError("missing_field", f"{where}.{key} is required")
    v = obj[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ProtocolError("bad_type", f"{where}.{key} must be a number, got {type(v).__name__}")
    f = float(v)
    if not math.isfinite(f) or f < lo or f > hi:
        raise ProtocolError("out_of_range", f"{where}.{key} must be in [{lo}, {hi}], got {v!r}")
    return f


def _vector(obj: dict[str, Any], key: str, n: int, lo: float, hi: float, where: str) -> tuple[float, ...]:
    v = obj.get(key)
    if not isinstance(v, list) or len(v) != n:
        raise ProtocolError("bad_type", f"{where}.{key} must be a list of {n} numbers")
    return tuple(_number({"x": x}, "x", lo, hi, f"{where}.{key}[{i}]") for i, x in enumerate(v))


def _bool(obj: dict[str, Any], key: str, where: str) -> bool:
    v = obj.get(key, False)
    if not isinstance(v, bool):
        raise ProtocolError("bad_type", f"{where}.{key} must be true or false")
    return v


def _pose(v: Any, where: str) -> Pose | None:
    if v is None:
        return None
    if not isinstance(v, dict):
        raise ProtocolError("bad_type", f"{where} must be an object or null")
    p = _vector(v, "p", 3, -MAX_POSITION_M, MAX_POSITION_M, where)
    q = _vector(v, "q", 4, -1.0001, 1.0001, where)
    n = math.sqrt(sum(x * x for x in q))
    if abs(n - 1.0) > 0.01:
        raise ProtocolError("out_of_range", f"{where}.q must be a unit quaternion, |q| = {n:.4f}")
    return Pose((p[0], p[1], p[2]), (q[0] / n, q[1] / n, q[2] / n, q[3] / n))


def _controller(v: Any, where: str) -> ControllerState | None:
    if v is None:
        return None
    if not isinstance(v, dict):
        raise ProtocolError("bad_type", f"{where} must be an object or null")
    stick = _vector(v, "stick", 2, -1.0, 1.0, where) if "stick" in v else (0.0, 0.0)
    return ControllerState(
        pose=_pose(v.get("pose"), f"{where}.pose"),
        grip=_number(v, "grip", 0.0, 1.0, where, 0.0),
        trigger=_number(v, "trigger", 0.0, 1.0, where, 0.0),
        stick=(stick[0], stick[1]),
        a=_bool(v, "a", where),
        b=_bool(v, "b", where),
    )


def parse_operator_message(data: str | bytes) -> OperatorMessage:
    """Validate one message from an operator station; raise :class:`ProtocolError` if it is not one."""
    if isinstance(data, (bytes, bytearray)):
        raise ProtocolError("binary", "operator messages are JSON text")
    if not isinstance(data, str):
        raise ProtocolError("bad_type", "message must be text")
    if len(data.encode("utf-8", "surrogatepass")) > MAX_MESSAGE_BYTES:
        raise ProtocolError("too_large", f"messages are at most {MAX_MESSAGE_BYTES} bytes")
    try:
        obj = json.loads(data, parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))
    except (ValueError, RecursionError) as exc:
        raise ProtocolError("bad_json", f"not valid JSON ({exc.__class__.__name__})") from None
    if not isinstance(obj, dict):
        raise ProtocolError("bad_type", "a message is a JSON object")
    v = obj.get("v")
    if isinstance(v, bool) or not isinstance(v, int) or v != VERSION:  # true == 1 in Python: not a version
        raise ProtocolError("bad_version", f"protocol version must be {VERSION}, got {obj.get('v')!r}")
    kind = obj.get("type")
    if kind not in _OPERATOR_TYPES:
        raise ProtocolError("bad_type", f"type must be one of {', '.join(_OPERATOR_TYPES)}; got {kind!r}")
    if kind == "hello":
        role = obj.get("role", "operator")
        client = obj.get("client", "")
        if role not in ("operator", "watcher"):
            raise ProtocolError("out_of_range", f"hello.role must be 'operator' or 'watcher', got {role!r}")
        if not isinstance(client, str) or len(client) > 64:
            raise ProtocolError("bad_type", "hello.client must be a string of at most 64 characters")
        wait = obj.get("wait", False)
        if not isinstance(wait, bool):
            raise ProtocolError("bad_type", f"hello.wait must be true or false, got {wait!r}")
        return OperatorMessage("hello", role=role, client=client, wait=wait, raw=obj)
    if kind == "ping":
        return OperatorMessage("ping", t_client_ms=_number(obj, "t_client_ms", 0.0, 1e15, "ping"), raw=obj)
    if kind == "input":
        seq = obj.get("seq")
        if isinstance(seq, bool) or not isinstance(seq, int) or not 0 <= seq < 2**53:
            raise ProtocolError("bad_type", "input.seq must be an integer in [0, 2^53)")
        msg = InputMessage(
            seq=seq,
            t_client_ms=_number(obj, "t_client_ms", 0.0, 1e15, "input"),
            head=_pose(obj.get("head"), "input.head"),
            left=_controller(obj.get("left"), "input.left"),
            right=_controller(obj.get("right"), "input.right"),
        )
        return OperatorMessage("input", input=msg, raw=obj)
    return OperatorMessage(kind, raw=obj)


# ---------------------------------------------------------------------- encoding


def encode(kind: str, **fields_: Any) -> str:
    """A robot -> operator text message."""
    return json.dumps({"v": VERSION, "type": kind, **fields_}, separators=(",", ":"), allow_nan=False)


def pose_json(p: Pose | None) -> dict[str, Any] | None:
    return None if p is None else {"p": list(p.p), "q": list(p.q)}


def input_json(msg: InputMessage) -> str:
    """The wire form of an input message (what a scripted operator or a replay sends)."""

    def ctrl(c: ControllerState | None) -> dict[str, Any] | None:
        if c is None:
            return None
        return {
            "pose": pose_json(c.pose),
            "grip": c.grip,
            "trigger": c.trigger,
            "stick": list(c.stick),
            "a": c.a,
            "b": c.b,
        }

    return encode(
        "input",
        seq=msg.seq,
        t_client_ms=msg.t_client_ms,
        head=pose_json(msg.head),
        left=ctrl(msg.left),
        right=ctrl(msg.right),
    )


def encode_frame(header: dict[str, Any], jpeg: bytes) -> bytes:
    """A binary video message: 4-byte header length, JSON header, JPEG (left | right)."""
    h = json.dumps({"v": VERSION, "type": "frame", **header}, separators=(",", ":")).encode()
    return struct.pack(">I", len(h)) + h + jpeg


def decode_frame(data: bytes) -> tuple[dict[str, Any], bytes]:
    if len(data) < 4:
        raise ProtocolError("bad_frame", "frame shorter than its header length")
    (n,) = struct.unpack(">I", data[:4])
    if n > len(data) - 4:
        raise ProtocolError("bad_frame", "frame header longer than the frame")
    header = json.loads(data[4 : 4 + n])
    return header, data[4 + n :]
