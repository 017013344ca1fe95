"""Replay a recorded operator session into a running robot, as if the operator were live.

A recording (``samavatar teleop --record FILE``) holds every accepted operator message with
its arrival time. Replay connects as an operator and sends them again with the same
spacing (input messages get fresh timestamps, so latency figures stay meaningful).
"""

from __future__ import annotations

import json
import ssl
import time
from pathlib import Path
from typing import Any

from samavatar.teleop.protocol import encode


def load(path: str | Path) -> list[tuple[float, str]]:
    out = []
    with Path(path).open(encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line:
                continue
            try:
                rec = json.loads(line)
                out.append((float(rec["t_s"]), str(rec["msg"])))
            except (ValueError, KeyError, TypeError) as exc:
                raise ValueError(f"{path}:{n}: not a recording line ({exc})") from None
    return out


def replay(path: str | Path, url: str, *, speed: float = 1.0, insecure: bool = False) -> int:
    """Send a recording to ``url`` (ws://host:port/ws[?token=...]); returns how many messages went."""
    from websockets.sync.client import connect

    if not speed > 0.0:
        raise ValueError(f"speed must be > 0, got {speed}")
    records = load(path)
    ctx: Any = None
    if url.startswith("wss://"):
        ctx = ssl.create_default_context()
        if insecure:
            ctx.check_hostname = False
            ctx.verify_mode = ssl.CERT_NONE
    sent = 0
    with connect(url, ssl=ctx, max_size=None) as ws:
        ws.send(encode("hello", role="operator", client="replay"))
        t0_wall = time.perf_counter()
        t0_rec = records[0][0] if records else 0.0
        for t_rec, text in records:
            delay = (t_rec - t0_rec) / speed - (time.perf_counter() - t0_wall)
            if delay > 0:
                time.sleep(delay)
            msg = json.loads(text)
            if msg.get("type") == "input":
                msg["t_client_ms"] = time.time() * 1000.0
            ws.send(json.dumps(msg))
            sent += 1
    return sent
