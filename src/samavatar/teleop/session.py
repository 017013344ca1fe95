"""The pieces of one operator station session: the video's configuration (its size, rate and
quality, checked) and its state, a connected client's role and queues (a slow reader delays only
itself), and the recorder of every accepted operator message for replay."""

from __future__ import annotations

import asyncio
import json
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from samavatar.control.link import InputGate

ZED_ASPECT = 16.0 / 9.0  # a ZED Mini image (HD720: 1280 x 720); the eye cameras' field of view assumes it


MAX_QUEUED_EVENTS = 64  # replies and events waiting for one slow client


@dataclass(frozen=True)
class VideoConfig:
    """Per-eye image size and rate (16:9, as a ZED Mini). The defaults suit a 2-core CPU
    rendering with OSMesa in a render process of its own (~55 ms a stereo pair); with a GPU
    (MUJOCO_GL=egl) ask for more, e.g. 1280 x 720 at 30 frames/s as the real ZED streams.
    The rate gives way (down to ``min_fps``) when the robot loop runs late or
    rendering cannot keep up, and comes back when it can."""

    width: int = 480
    height: int = 270
    fps: float = 10.0
    jpeg_quality: int = 80
    enabled: bool = True
    min_fps: float = 5.0

    def __post_init__(self) -> None:
        if not (16 <= self.width <= 2560 and 16 <= self.height <= 1440):
            raise ValueError(f"video size must be within 16..2560 x 16..1440, got {self.width} x {self.height}")
        aspect = self.width / self.height
        if abs(aspect / ZED_ASPECT - 1.0) > 0.03:
            raise ValueError(
                f"video size must be 16:9 like the ZED Mini (e.g. 640 x 360, 320 x 180), got {self.width} x "
                f"{self.height} ({aspect:.2f}:1)"
            )
        if not 0.0 < self.fps <= 60.0:
            raise ValueError(f"video fps must be in (0, 60], got {self.fps}")
        if not 0.0 < self.min_fps <= 60.0:
            raise ValueError(f"video min_fps must be in (0, 60], got {self.min_fps}")
        if not 10 <= self.jpeg_quality <= 95:
            raise ValueError(f"jpeg quality must be in [10, 95], got {self.jpeg_quality}")


DEFAULT_VIDEO = VideoConfig()


class Recorder:
    """Every accepted operator message with its arrival time (JSON lines), for replay."""

    def __init__(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self._f = path.open("w", encoding="utf-8")
        self._lock = threading.Lock()

    def write(self, t_robot_s: float, text: str) -> None:
        with self._lock:
            if not self._f.closed:
                self._f.write(json.dumps({"t_s": t_robot_s, "msg": text}) + "\n")
                self._f.flush()

    def close(self) -> None:
        with self._lock:
            self._f.close()


@dataclass
class Client:
    """One WebSocket connection: its role, what it got wrong, and what waits to be sent to it.

    Sending goes through a small outbox with one sender task per connection, so a client that
    reads slowly or not at all only ever delays itself: its replies and events queue (at most
    ``MAX_QUEUED_EVENTS``, the oldest dropped), its telemetry and video frame are each the
    newest only (an older one not yet sent is replaced, never queued)."""

    ws: Any
    name: str
    role: str = "watcher"
    client: str = ""
    rejected: int = 0
    rejections: dict[str, int] = field(default_factory=dict)
    waiting: bool = False  # asked for the lease while it was taken: gets it when it comes free
    last_heard: float = field(default_factory=time.monotonic)
    gate: InputGate = field(default_factory=InputGate)
    events: deque[str] = field(default_factory=lambda: deque(maxlen=MAX_QUEUED_EVENTS))
    telemetry: str | None = None
    frame: bytes | None = None
    wake: asyncio.Event = field(default_factory=asyncio.Event)
    sender: asyncio.Task[None] | None = None
    last_gate_warning: float = 0.0

    def post(self, text: str) -> None:
        self.events.append(text)
        self.wake.set()

    def post_telemetry(self, text: str) -> None:
        self.telemetry = text
        self.wake.set()

    def post_frame(self, frame: bytes) -> None:
        self.frame = frame  # an older one not yet sent is replaced
        self.wake.set()


@dataclass
class VideoState:
    """What the video loop is doing now, and why (reported to the operator)."""

    fps: float
    render_ms: float = 0.0
    degraded: bool = False
    note: str = ""
    error: str = ""
