"""A live Foxglove WebSocket server (foxglove-sdk) publishing what a run's log holds: the tick
rows, the robot's frames, model and eyes, and its events (:mod:`samavatar.record.scene`).

``--foxglove`` on ``samavatar sim`` and ``samavatar teleop`` starts one (port 8765 by default,
``--foxglove-port``); open Foxglove, "Open connection", ``ws://127.0.0.1:8765``. The model and
the fixed frames are repeated every 2 s, so a viewer who connects late still sees the robot.
"""

from __future__ import annotations

import json
from typing import Any

from samavatar.params import RobotParams
from samavatar.record.log import SceneSink

DEFAULT_PORT = 8765


class FoxgloveLive(SceneSink):
    """The server and its channels (one per topic, made on first use)."""

    STATIC_EVERY_S = 2.0

    def __init__(self, robot: RobotParams | None, host: str = "127.0.0.1", port: int = DEFAULT_PORT) -> None:
        import foxglove

        super().__init__(robot)
        self._fg = foxglove
        self._ctx = foxglove.Context()
        self.server = foxglove.start_server(name="samavatar", host=host, port=port, context=self._ctx)
        self.port: int = int(self.server.port)
        self.url = f"ws://{host}:{self.port}"
        self._channels: dict[str, Any] = {}

    def _emit(self, topic: str, schema: Any, encoding: str, data: bytes, ns: int) -> None:
        ch = self._channels.get(topic)
        if ch is None:
            fg = self._fg
            if isinstance(schema, dict):
                sch = fg.Schema(name=schema["title"], encoding="jsonschema", data=json.dumps(schema).encode())
            else:
                sch = fg.Schema(name=schema.name, encoding=schema.encoding, data=bytes(schema.data))
            ch = self._channels[topic] = fg.Channel(topic, schema=sch, message_encoding=encoding, context=self._ctx)
        ch.log(data, log_time=ns)

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            self.server.stop()
