"""A scripted operator: the same protocol messages a person's devices send, from Python.

    with OperatorClient("ws://127.0.0.1:8765/ws") as op:
        op.move_hand("right", dx_m=(0.0, 0.1, 0.0), seconds=1.0)   # OpenXR displacement, grip held

It keeps virtual devices (headset, two controllers) and sends them at the operator input
rate; :meth:`telemetry` returns the newest telemetry; :meth:`ping` measures the round trip.
"""

from __future__ import annotations

import contextlib
import json
import time
from dataclasses import dataclass, field
from types import TracebackType
from typing import Any

from samavatar.teleop.protocol import ControllerState, InputMessage, Pose, decode_frame, encode, input_json


@dataclass
class VirtualController:
    p: list[float]
    grip: float = 0.0
    trigger: float = 0.0
    stick: list[float] = field(default_factory=lambda: [0.0, 0.0])

    def state(self) -> ControllerState:
        return ControllerState(
            Pose((self.p[0], self.p[1], self.p[2]), (1.0, 0.0, 0.0, 0.0)),
            self.grip,
            self.trigger,
            (self.stick[0], self.stick[1]),
        )


class OperatorClient:
    def __init__(self, url: str, rate_hz: float = 50.0, role: str = "operator", ssl: Any = None) -> None:
        self.url, self.rate_hz, self.role, self._ssl = url, rate_hz, role, ssl
        self.left = VirtualController([-0.2, 1.0, -0.3])
        self.right = VirtualController([0.2, 1.0, -0.3])
        self.head = Pose((0.0, 1.6, 0.0), (1.0, 0.0, 0.0, 0.0))
        self.seq = 0
        self.frames: list[tuple[dict[str, Any], float]] = []  # (header, wall time received)
        self.last_telemetry: dict[str, Any] | None = None
        self.errors: list[dict[str, Any]] = []
        self._ws: Any = None
        self._cm: Any = None

    def __enter__(self) -> OperatorClient:
        from websockets.sync.client import connect

        self._cm = connect(self.url, ssl=self._ssl, max_size=None)
        self._ws = self._cm.__enter__()
        self._ws.send(encode("hello", role=self.role, client="scripted"))
        return self

    def __exit__(self, et: type[BaseException] | None, e: BaseException | None, tb: TracebackType | None) -> None:
        self._cm.__exit__(et, e, tb)

    def _drain(self) -> None:
        with contextlib.suppress(TimeoutError):
            while True:
                m = self._ws.recv(timeout=0.0)
                if isinstance(m, bytes):
                    self.frames.append((decode_frame(m)[0], time.time()))
                    continue
                d = json.loads(m)
                if d["type"] == "telemetry":
                    self.last_telemetry = d
                elif d["type"] == "error":
                    self.errors.append(d)

    def send_input(self) -> None:
        msg = InputMessage(self.seq, time.time() * 1000.0, self.head, self.left.state(), self.right.state())
        self._ws.send(input_json(msg))
        self.seq += 1
        self._drain()

    def hold_for(self, seconds: float) -> None:
        """Keep sending the current device state for a while."""
        end = time.perf_counter() + seconds
        while time.perf_counter() < end:
            self.send_input()
            time.sleep(1.0 / self.rate_hz)

    def move_hand(self, side: str, dx_m: tuple[float, float, float], seconds: float) -> None:
        """Drag one controller by dx (OpenXR frame) over ``seconds`` with its grip held, then let go."""
        c = self.right if side == "right" else self.left
        start = list(c.p)
        c.grip = 1.0
        n = max(1, int(seconds * self.rate_hz))
        for i in range(1, n + 1):
            c.p = [start[k] + dx_m[k] * i / n for k in range(3)]
            self.send_input()
            time.sleep(1.0 / self.rate_hz)
        c.grip = 0.0
        self.send_input()

    def ping(self) -> float:
        """Round trip in milliseconds."""
        t0 = time.time() * 1000.0
        self._ws.send(encode("ping", t_client_ms=t0))
        while True:
            m = self._ws.recv(timeout=2.0)
            if isinstance(m, str) and json.loads(m)["type"] == "pong":
                return time.time() * 1000.0 - t0
            if isinstance(m, bytes):
                self.frames.append((decode_frame(m)[0], time.time()))

    def telemetry(self) -> dict[str, Any]:
        self._drain()
        if self.last_telemetry is None:
            m = self._ws.recv(timeout=2.0)
            while not (isinstance(m, str) and json.loads(m)["type"] == "telemetry"):
                m = self._ws.recv(timeout=2.0)
            self.last_telemetry = json.loads(m)
        return self.last_telemetry
