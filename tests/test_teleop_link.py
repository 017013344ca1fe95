"""A link one client cannot break: slow and broken clients, other origins, floods, a silent lease holder."""

from __future__ import annotations

import contextlib
import json
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from samavatar.teleop.protocol import encode
from samavatar.teleop.server import LEASE_TIMEOUT_S, TeleopServer
from samavatar.teleop.session import VideoConfig
from tests.test_teleop_server import _input, _messages, _start, _telemetry

NO_VIDEO = VideoConfig(enabled=False)


@pytest.fixture
def server() -> Iterator[TeleopServer]:
    s = _start(video=NO_VIDEO)
    yield s
    s.shutdown()


def _url(s: TeleopServer) -> str:
    return f"ws://127.0.0.1:{s.bound_port}/ws"


def _raw_upgrade(port: int, *, rcvbuf: int = 4096) -> socket.socket:
    """A WebSocket client at the socket level: it does the handshake, then whatever the test wants."""
    sock = socket.socket()
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
    sock.connect(("127.0.0.1", port))
    sock.sendall(
        (
            f"GET /ws HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
            "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n"
        ).encode()
    )
    return sock


def _masked_frame(payload: bytes, opcode: int = 1) -> bytes:
    n = len(payload)
    head = bytes([0x80 | opcode])
    if n < 126:
        head += bytes([0x80 | n])
    elif n < 65536:
        head += bytes([0x80 | 126]) + n.to_bytes(2, "big")
    else:
        head += bytes([0x80 | 127]) + n.to_bytes(8, "big")
    mask = b"\x01\x02\x03\x04"
    return head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload))


def test_slow_and_broken_clients_do_not_delay_the_operator() -> None:
    """While a never-reading client, a half-closed one, one that sends 46 bytes of garbage and
    falls silent, and one that sends an oversized frame are connected, the operator's telemetry
    keeps its rate (no gap over 200 ms beyond its period) and video keeps coming."""
    server = _start(video=VideoConfig(width=320, height=180, fps=10.0))
    port = server.bound_port
    assert port is not None
    bad: list[socket.socket] = []
    try:
        with connect(_url(server), max_size=2**22) as op:
            op.send(encode("hello", role="operator", client="test"))
            _messages(op, "welcome")
            never_reads = _raw_upgrade(port)
            half_closed = _raw_upgrade(port)
            half_closed.shutdown(socket.SHUT_WR)
            garbage = _raw_upgrade(port)
            time.sleep(0.2)
            garbage.sendall(bytes(range(46)))  # not a WebSocket frame
            oversized = _raw_upgrade(port)
            time.sleep(0.2)
            with contextlib.suppress(OSError):
                oversized.sendall(_masked_frame(b"x" * (1 << 20)))  # 1 MiB: over the 16 KiB limit
            bad += [never_reads, half_closed, garbage, oversized]
            gaps, frames, last = [], 0, None
            t_end = time.time() + 6.0
            while time.time() < t_end:
                op.send(_input(1 + frames))
                m = op.recv(timeout=2.0)
                if isinstance(m, bytes):
                    frames += 1
                    continue
                if json.loads(m)["type"] == "telemetry":
                    now = time.time()
                    if last is not None:
                        gaps.append(now - last)
                    last = now
            period = server.telemetry_period
            assert len(gaps) > 0.5 * 6.0 / period
            assert max(gaps) < period + 0.2, f"telemetry gap {max(gaps):.3f} s"
            assert frames >= 6  # the video went on too
    finally:
        for sock in bad:
            sock.close()
        server.shutdown()


def test_cross_origin_websocket_and_foreign_host_are_refused(server: TeleopServer) -> None:
    port = server.bound_port
    with pytest.raises(InvalidStatus) as err:
        connect(_url(server), origin="http://evil.example")  # type: ignore[arg-type]
    assert err.value.response.status_code == 403
    with pytest.raises(InvalidStatus):
        connect(_url(server), origin="null")  # type: ignore[arg-type]
    with pytest.raises(InvalidStatus):
        connect(_url(server), origin=f"http://localhost:{port + 1}")  # type: ignore[arg-type]  # another port
    with connect(_url(server), origin=f"http://127.0.0.1:{port}") as ws:  # type: ignore[arg-type]  # the page itself
        assert json.loads(ws.recv(timeout=2.0))["type"] == "welcome"
    # DNS rebinding: a page at evil.example whose name now points here still says evil.example
    import http.client

    for method, host, want in (
        ("GET", f"evil.example:{port}", 403),
        ("GET", f"127.0.0.1:{port}", 200),
        ("HEAD", f"localhost:{port}", 200),
        ("POST", f"127.0.0.1:{port}", 405),
        ("PUT", f"127.0.0.1:{port}", 405),
    ):
        c = http.client.HTTPConnection("127.0.0.1", port, timeout=5)
        c.putrequest(method, "/", skip_host=True)
        c.putheader("Host", host)
        c.endheaders()
        r = c.getresponse()
        body = r.read()
        assert r.status == want, (method, host, r.status, body)
        if method == "HEAD":
            assert body == b"" and int(r.getheader("Content-Length") or 0) > 100
        c.close()


def test_a_flood_is_rate_limited_and_never_queues_more_than_100_ms(server: TeleopServer, tmp_path: Path) -> None:
    """An operator in another process sends valid input as fast as it can; a watcher reads the
    robot's telemetry. The newest input the robot executed was never more than 100 ms old when
    it was used (+ the telemetry period and the way back), and most of the flood was dropped."""
    out = tmp_path / "sent.json"
    flooder = subprocess.Popen(
        [sys.executable, str(Path(__file__).with_name("flood_client.py")), _url(server), "3", str(out)]
    )
    seen: list[tuple[int, float]] = []
    executed: list[tuple[int, float]] = []  # (seq, wall time) as the robot takes each input
    take = server.robot.on_input

    def on_input(msg: Any) -> None:
        executed.append((msg.seq, time.time()))
        take(msg)

    server.robot.on_input = on_input  # type: ignore[method-assign]
    with connect(_url(server)) as watcher:
        t_end = time.time() + 4.0
        while time.time() < t_end:
            m = watcher.recv(timeout=2.0)
            if isinstance(m, str) and (tm := json.loads(m))["type"] == "telemetry" and tm["input_seq"] > 0:
                seen.append((tm["input_seq"], time.time()))
    assert flooder.wait(timeout=30) == 0
    sent = {int(k): v for k, v in json.loads(out.read_text()).items()}
    assert len(sent) > 3 * 500, "the flood was not a flood"  # far over the 120 messages/s the gate admits
    assert len(seen) > 20 and len({seq for seq, _ in seen}) > 10  # the operator kept control, at the gate's rate
    ages = [t - sent[seq] for seq, t in executed]
    assert max(ages) < 0.1 + 0.02, f"an input {max(ages):.3f} s old was executed"  # + the least delay seen
    assert len(executed) < 0.5 * len(sent)  # at most the gate's rate got through
    assert len(executed) <= 20 + 120 * 3.5
    assert sum(server.dropped.values()) > 0.5 * len(sent) and not server.rejections  # dropped, not violations


def test_the_lease_passes_on_when_its_holder_goes_silent(server: TeleopServer) -> None:
    with connect(_url(server)) as a, connect(_url(server)) as b:
        _messages(a, "welcome")  # every connection starts as a watcher
        _messages(b, "welcome")
        a.send(encode("hello", role="operator", client="a"))
        assert _messages(a, "welcome")["role"] == "operator"
        b.send(encode("hello", role="operator", client="b", wait=True))  # and queue for it
        assert _messages(b, "error")["code"] == "lease_taken"
        a.send(_input(1))
        t0 = time.time()
        _messages(b, "welcome")  # watching, for now
        while (event := _messages(b, "event", timeout=LEASE_TIMEOUT_S + 2.0)).get("about") != "lease":
            pass  # (the robot's mode events come too: it holds 0.4 s after a's last input)
        waited = time.time() - t0
        assert "you hold the lease" in event["text"]
        assert _messages(b, "welcome")["role"] == "operator"
        assert LEASE_TIMEOUT_S - 0.1 < waited < LEASE_TIMEOUT_S + 1.0
        t0 = time.time()
        while not (tb := _telemetry(b))["lease"]:  # (a telemetry made just before the hand-over may come first)
            assert time.time() - t0 < 2.0, tb
        while (ta := _telemetry(a))["t_s"] < tb["t_s"]:
            pass  # a read nothing for 2 s: what is still buffered for it is old
        assert not ta["lease"]
        a.send(_input(2))  # too late: a watches now
        assert _messages(a, "error")["code"] == "not_operator"
        # b gives it back by message; a asks again and gets it
        b.send(encode("release"))
        t0 = time.time()
        while not (tb := _telemetry(b))["lease_free"]:  # (a telemetry already on its way says otherwise)
            assert time.time() - t0 < 2.0, tb
        assert not tb["lease"]
        a.send(encode("hello", role="operator", client="a"))
        assert _messages(a, "welcome")["role"] == "operator"


def test_replay_reads_its_socket_and_stops_cleanly(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    """A 9 s replay into a server sending video all along goes through whole (a replay that
    read nothing would be cut off after SEND_TIMEOUT_S once its buffers filled); into a server
    that goes away it stops with an error saying how far it got."""
    import logging

    from samavatar.teleop.replay import ReplayError, replay
    from tests.test_teleop_server import _input as input_msg

    rec = tmp_path / "session.jsonl"
    n = 450  # 9 s at 50 Hz
    rec.write_text("".join(json.dumps({"t_s": 0.02 * i, "msg": input_msg(i)}) + "\n" for i in range(n)))
    server = _start(video=VideoConfig(width=480, height=270, fps=10.0))
    try:
        stats: dict[str, int] = {}
        with caplog.at_level(logging.WARNING, logger="samavatar.teleop"):
            assert replay(rec, _url(server), stats=stats) == n
        assert not [r for r in caplog.records if "cut off" in r.getMessage()]
        assert stats["reconnections"] == 0
        assert stats["received"] > 0.7 * 9.0 / server.telemetry_period  # it read the telemetry all along
        url = _url(server)
    finally:
        server.shutdown()
    with pytest.raises(ReplayError, match=r"not possible after 0 of 450 messages"):
        replay(rec, url, retries=1)
    with pytest.raises(ValueError, match="--url must look like"):
        replay(rec, "http://127.0.0.1:8765/ws")
