"""Replay a recorded operator session into a running robot, as if the operator were live.

A recording (``samavatar teleop --record FILE``) holds every accepted operator message with
its arrival time. Replay connects as an operator and sends them again with the same
spacing (input messages get fresh timestamps, so latency figures stay meaningful). It reads
its socket all along, reconnects if the link drops, and stops with a clear error if it cannot
go on.
"""

from __future__ import annotations

import contextlib
import json
import ssl
import threading
import time
from pathlib import Path
from typing import Any
from urllib.parse import urlparse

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


def _drain(ws: Any, lease: threading.Event, stats: dict[str, int]) -> None:
    """Read everything the server sends (telemetry, video, events); note when the lease is ours."""
    with contextlib.suppress(Exception):
        for m in ws:
            stats["received"] = stats.get("received", 0) + 1
            if isinstance(m, str):
                obj = json.loads(m)
                if obj.get("type") == "welcome" and obj.get("role") == "operator":
                    lease.set()


class ReplayError(OSError):
    """The replay could not go on (no server, lease taken, connection lost for good)."""


def check_url(url: str) -> None:
    u = urlparse(url)
    if u.scheme not in ("ws", "wss") or not u.hostname:
        raise ValueError(f"--url must look like ws://HOST:PORT/ws (or wss://, with ?token=...); got {url!r}")
    try:
        u.port  # noqa: B018 - raises on a bad port
    except ValueError:
        raise ValueError(f"--url has a bad port: {url!r}") from None


def replay(
    path: str | Path,
    url: str,
    *,
    speed: float = 1.0,
    insecure: bool = False,
    retries: int = 3,
    lease_wait_s: float = 3.0,
    stats: dict[str, int] | None = None,
) -> int:
    """Send a recording to ``url`` (ws://host:port/ws[?token=...]); returns how many messages went.

    It reads everything the server sends (so the server never has to cut it off), waits for the
    lease (``lease_wait_s``), and if the connection drops it reconnects (``retries`` times) and
    goes on from the next message; otherwise it stops with a :class:`ReplayError` saying how far
    it got. ``stats`` (a dict, if given) gets ``received`` (messages read) and ``reconnections``."""
    from websockets.exceptions import InvalidStatus, InvalidURI, WebSocketException
    from websockets.sync.client import connect

    if not speed > 0.0:
        raise ValueError(f"speed must be > 0, got {speed}")
    check_url(url)
    records = load(path)
    ctx: Any = None
    if url.startswith("wss://"):
        ctx = ssl.create_default_context()
        if insecure:
            ctx.check_hostname = False
            ctx.verify_mode = ssl.CERT_NONE
    sent, failures, connected = 0, 0, False
    stats = {} if stats is None else stats
    stats.update(received=0, reconnections=0)
    t0_rec = records[0][0] if records else 0.0
    while sent < len(records):
        try:
            with connect(url, ssl=ctx, max_size=None, open_timeout=5.0, close_timeout=1.0) as ws:
                connected = True
                lease = threading.Event()
                reader = threading.Thread(target=_drain, args=(ws, lease, stats), name="replay-reader", daemon=True)
                reader.start()
                ws.send(encode("hello", role="operator", client="replay"))
                if not lease.wait(lease_wait_s):
                    raise ReplayError(
                        f"another operator holds the lease at {url.split('?')[0]} (waited {lease_wait_s:g} s)"
                    )
                t0_wall = time.perf_counter() - (records[sent][0] - t0_rec) / speed
                for t_rec, text in records[sent:]:
                    delay = (t_rec - t0_rec) / speed - (time.perf_counter() - t0_wall)
                    if delay > 0:
                        time.sleep(delay)
                    msg = json.loads(text)
                    if msg.get("type") == "input":
                        msg["t_client_ms"] = time.time() * 1000.0
                    ws.send(json.dumps(msg))
                    sent += 1
        except ReplayError:
            raise
        except InvalidStatus as exc:
            raise ReplayError(f"the server refused the connection: {exc}") from None
        except InvalidURI as exc:
            raise ValueError(f"--url: {exc}") from None
        except (OSError, WebSocketException, TimeoutError) as exc:
            failures += 1
            if failures > retries:
                what = "lost" if connected else "not possible"
                raise ReplayError(
                    f"connection to {url.split('?')[0]} {what} after {sent} of {len(records)} messages "
                    f"({type(exc).__name__}: {exc}); gave up after {retries} retries"
                ) from None
            stats["reconnections"] = failures
            time.sleep(0.5 * failures)
    return sent
