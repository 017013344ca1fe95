"""The teleoperation server, running: token, TLS, lease, watchdog, hostile input, video, record/replay."""

from __future__ import annotations

import json
import ssl
import subprocess
import time
import urllib.error
import urllib.parse
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from websockets.exceptions import InvalidMessage
from websockets.sync.client import connect

from samavatar.teleop.protocol import ControllerState, InputMessage, Pose, decode_frame, encode, input_json
from samavatar.teleop.replay import replay
from samavatar.teleop.server import TeleopServer
from samavatar.teleop.session import VideoConfig
from samavatar.teleop.side import RobotSide

NO_VIDEO = VideoConfig(enabled=False)


def _start(**kw) -> TeleopServer:  # type: ignore[no-untyped-def]
    host = kw.pop("host", "127.0.0.1")
    server = TeleopServer(RobotSide("rig"), host, 0, **kw)
    server.run_in_thread()
    return server


@pytest.fixture
def server() -> Iterator[TeleopServer]:
    s = _start(video=NO_VIDEO)
    yield s
    s.shutdown()


def _ws_url(s: TeleopServer, token: str | None = None) -> str:
    scheme = "wss" if s.ssl else "ws"
    q = f"?token={token}" if token else ""
    return f"{scheme}://{s.host}:{s.bound_port}/ws{q}"


def _input(seq: int, right_p=(0.2, 1.0, -0.3), grip=1.0, trigger=0.0) -> str:  # type: ignore[no-untyped-def]
    right = ControllerState(Pose(right_p, (1.0, 0.0, 0.0, 0.0)), grip, trigger)
    return input_json(InputMessage(seq, time.time() * 1000, Pose((0, 1.6, 0), (1, 0, 0, 0)), None, right))


def _telemetry(ws, timeout: float = 2.0) -> dict:  # type: ignore[no-untyped-def, type-arg]
    """The newest telemetry: drain what is queued, then take the next one."""
    import contextlib

    with contextlib.suppress(TimeoutError):
        while True:
            ws.recv(timeout=0.0)
    t0 = time.time()
    while time.time() - t0 < timeout:
        m = ws.recv(timeout=timeout)
        if isinstance(m, str) and json.loads(m)["type"] == "telemetry":
            return json.loads(m)  # type: ignore[no-any-return]
    raise AssertionError("no telemetry")


def _messages(ws, kind: str, timeout: float = 2.0) -> dict:  # type: ignore[no-untyped-def, type-arg]
    t0 = time.time()
    while time.time() - t0 < timeout:
        m = ws.recv(timeout=timeout)
        if isinstance(m, str) and json.loads(m)["type"] == kind:
            return json.loads(m)  # type: ignore[no-any-return]
    raise AssertionError(f"no {kind}")


def test_page_is_served_offline(server: TeleopServer) -> None:
    html = urllib.request.urlopen(f"http://127.0.0.1:{server.bound_port}/").read().decode()
    assert "app.js" in html and "http" not in html.replace('href="style.css"', "")  # no external resources
    js = urllib.request.urlopen(f"http://127.0.0.1:{server.bound_port}/app.js").read().decode()
    assert "navigator.xr" in js
    with pytest.raises(urllib.error.HTTPError) as err:
        urllib.request.urlopen(f"http://127.0.0.1:{server.bound_port}/../../etc/passwd")
    assert err.value.code == 404


def test_token_is_required_off_loopback() -> None:
    s = _start(host="127.0.0.2", video=NO_VIDEO)  # loopback range, but not the default address
    try:
        assert s.token
        base = f"http://127.0.0.2:{s.bound_port}/"
        for url, code in ((base, 401), (base + "?token=wrong", 403)):
            with pytest.raises(urllib.error.HTTPError) as err:
                urllib.request.urlopen(url)
            assert err.value.code == code
        page = urllib.request.urlopen(base + f"?token={s.token}")
        assert page.status == 200
        cookie = page.headers["Set-Cookie"]  # the page's own requests carry the token from now on
        assert cookie.startswith(f"samavatar_token={s.token};") and "HttpOnly" in cookie
        assert "SameSite=Strict" in cookie and "Secure" not in cookie  # plain HTTP here
        for asset in ("app.js", "style.css"):
            with pytest.raises(urllib.error.HTTPError) as err:
                urllib.request.urlopen(base + asset)
            assert err.value.code == 401
            req = urllib.request.Request(base + asset, headers={"Cookie": f"samavatar_token={s.token}"})
            assert urllib.request.urlopen(req).status == 200
            bad = urllib.request.Request(base + asset, headers={"Cookie": "samavatar_token=wrong; other=1"})
            with pytest.raises(urllib.error.HTTPError) as err:
                urllib.request.urlopen(bad)
            assert err.value.code == 403
        for junk in ("\u00e9t\u00e9", "a" * 300, "=;;=", "\x00"):  # no 500 for any token
            with pytest.raises(urllib.error.HTTPError) as err:
                urllib.request.urlopen(base + "?token=" + urllib.parse.quote(junk))
            assert err.value.code == 403
        with connect(_ws_url(s), additional_headers={"Cookie": f"samavatar_token={s.token}"}) as ws:
            assert json.loads(ws.recv())["type"] == "welcome"
        with pytest.raises(Exception, match="401"):
            connect(_ws_url(s))
        with pytest.raises(Exception, match="403"):
            connect(_ws_url(s, "wrong"))
        with connect(_ws_url(s, s.token)) as ws:
            assert json.loads(ws.recv())["type"] == "welcome"
    finally:
        s.shutdown()


def test_tls(tmp_path: Path) -> None:
    cert, key = tmp_path / "cert.pem", tmp_path / "key.pem"
    subprocess.run(
        [
            "openssl",
            "req",
            "-x509",
            "-newkey",
            "rsa:2048",
            "-nodes",
            "-keyout",
            str(key),
            "-out",
            str(cert),
            "-days",
            "1",
            "-subj",
            "/CN=127.0.0.1",
        ],
        check=True,
        capture_output=True,
    )
    s = _start(certfile=str(cert), keyfile=str(key), video=NO_VIDEO)
    try:
        ctx = ssl.create_default_context(cafile=str(cert))
        ctx.check_hostname = False
        with connect(_ws_url(s), ssl=ctx) as ws:
            assert json.loads(ws.recv())["type"] == "welcome"
        with pytest.raises((OSError, EOFError, ValueError, TimeoutError, InvalidMessage)):  # plain ws to TLS fails
            connect(f"ws://127.0.0.1:{s.bound_port}/ws", open_timeout=2)
    finally:
        s.shutdown()


def test_one_operator_at_a_time(server: TeleopServer) -> None:
    with connect(_ws_url(server)) as a, connect(_ws_url(server)) as b:
        a.send(encode("hello", role="operator"))
        assert _messages(a, "welcome")["role"] == "watcher"  # the first welcome, before hello
        assert _messages(a, "welcome")["role"] == "operator"
        b.send(encode("hello", role="operator"))
        assert _messages(b, "error")["code"] == "lease_taken"
        b.send(_input(0))
        assert _messages(b, "error")["code"] == "not_operator"
        assert _telemetry(b)["lease"] is False and _telemetry(a)["lease"] is True


def test_operator_moves_the_robot_and_silence_means_hold(server: TeleopServer) -> None:
    with connect(_ws_url(server)) as ws:
        ws.send(encode("hello", role="operator"))
        start = np.array(_telemetry(ws)["hand_targets_B"][1])
        for i in range(60):  # 1.2 s: right hand dragged 10 cm up
            ws.send(_input(i, right_p=(0.2, 1.0 + 0.1 * min(i, 30) / 30, -0.3)))
            time.sleep(0.02)
        t = _telemetry(ws)
        assert t["mode"] == "flying"
        moved = np.array(t["hand_targets_B"][1]) - start
        assert moved[2] > 0.05
        assert 0.0 <= t["input_to_command_ms"] < 50.0
        t_last = time.time()
        mode = "flying"
        while mode != "hold" and time.time() - t_last < 2.0:
            mode = _telemetry(ws)["mode"]
        assert mode == "hold"
        assert time.time() - t_last < 0.5 + 0.25  # 0.5 s watchdog + telemetry period + scheduling


def test_dropped_link_means_hold(server: TeleopServer) -> None:
    with connect(_ws_url(server)) as ws:
        ws.send(encode("hello", role="operator"))
        for i in range(10):
            ws.send(_input(i))
            time.sleep(0.02)
    time.sleep(0.1)
    assert server.robot.stack.supervisor.mode == "hold"
    assert any("link lost" in e for _, e in server.robot.stack.supervisor.events)


def test_hostile_messages_are_rejected_and_never_reach_the_robot(server: TeleopServer) -> None:
    with connect(_ws_url(server)) as ws:
        ws.send(encode("hello", role="operator"))
        ws.send(_input(1))
        time.sleep(0.1)
        seq_before = server.robot.mapper.last_input.seq  # type: ignore[union-attr]
        bad = [
            '{"v":1,"type":"input","seq":2,"t_client_ms":0,"right":{"grip":1e9}}',
            "not json",
            "[]",
            '{"v":1,"type":"input","seq":3,"t_client_ms":NaN}',
            "x" * 5000,
            b"\x00\x01binary",
        ]
        for m in bad:
            ws.send(m)
        codes = [_messages(ws, "error")["code"] for _ in bad]
        assert codes == ["out_of_range", "bad_json", "bad_type", "bad_json", "too_large", "binary"]
        assert server.robot.mapper.last_input.seq == seq_before  # type: ignore[union-attr]
        assert server.rejected >= len(bad)
        ws.send(_input(9))  # and the link still works
        t0 = time.time()
        while server.robot.mapper.last_input.seq != 9 and time.time() - t0 < 3.0:  # type: ignore[union-attr]
            time.sleep(0.02)
        assert server.robot.mapper.last_input.seq == 9  # type: ignore[union-attr]


def _events(ws, seconds: float) -> list[str]:  # type: ignore[no-untyped-def]
    """Every event text that arrives within ``seconds``."""
    out, t0 = [], time.time()
    while time.time() - t0 < seconds:
        try:
            m = ws.recv(timeout=max(0.01, seconds - (time.time() - t0)))
        except TimeoutError:
            break
        if isinstance(m, str) and json.loads(m)["type"] == "event":
            out.append(json.loads(m)["text"])
    return out


def test_estop_latches_reset_holds_and_only_arm_flies(server: TeleopServer) -> None:
    with connect(_ws_url(server)) as ws:
        ws.send(encode("hello", role="operator", client="test"))
        for i in range(10):
            ws.send(_input(i))
            time.sleep(0.02)
        assert _telemetry(ws)["mode"] == "flying"
        ws.send(encode("estop"))
        events = _events(ws, 0.4)
        assert any(e.startswith("EMERGENCY STOP") for e in events), events
        assert any("flying -> estop: emergency stop from client" in e for e in events), events  # the cause, logged
        for i in range(10, 15):
            ws.send(_input(i))
        time.sleep(0.1)
        assert _telemetry(ws)["mode"] == "estop"
        assert server.robot.sim.autopilot.command.thrust_fraction == 0.0
        ws.send(encode("arm"))  # arming does not leave an e-stop
        assert _messages(ws, "error")["code"] == "cannot_arm"
        ws.send(encode("reset"))
        for i in range(15, 40):  # the operator keeps sending input, sticks and all
            ws.send(_input(i))
            time.sleep(0.02)
        t = _telemetry(ws)
        assert t["mode"] == "hold" and t["armed"] is False, t
        assert "e-stop reset by client" in t["mode_cause"] and "disarmed" in t["mode_cause"]
        ws.send(encode("arm"))
        for i in range(40, 50):
            ws.send(_input(i))
            time.sleep(0.02)
        t = _telemetry(ws)
        assert t["mode"] == "flying" and t["armed"] is True
        ws.send(encode("reset"))  # no e-stop to leave: refused, nothing changes
        assert _messages(ws, "error")["code"] == "not_in_estop"
    causes = [e for _, e in server.robot.stack.supervisor.events]
    assert any(c.startswith("hold: armed by client") for c in causes), causes
    assert any(c.startswith("hold -> flying: operator intent resumed") for c in causes), causes


def test_a_watcher_is_refused_and_counted_alone(server: TeleopServer) -> None:
    with connect(_ws_url(server)) as op, connect(_ws_url(server)) as watcher:
        op.send(encode("hello", role="operator"))
        assert _messages(op, "event")["text"].startswith("you hold the lease")
        watcher.send(encode("hello", role="watcher"))
        for i in range(5):
            watcher.send(_input(i))
            watcher.send(encode("reset"))
        time.sleep(0.2)
        assert _telemetry(watcher)["rejected"] == 10
        t = _telemetry(op)
        assert t["rejected"] == 0 and t["lease"] is True and t["lease_free"] is False
        watcher.send(encode("estop"))  # but anyone may stop the robot
        time.sleep(0.1)
        assert _telemetry(op)["mode"] == "estop"


def test_telemetry_says_what_the_operator_must_know(server: TeleopServer) -> None:
    with connect(_ws_url(server)) as ws:
        ws.send(encode("hello", role="operator"))
        t = _telemetry(ws)
        for key in ("lag_ticks", "warnings", "neck_rad", "hand_targets_B", "armed", "mode_cause", "video"):
            assert key in t, key
        assert len(t["hand_targets_B"]) == 2 and len(t["neck_rad"]) == 2
        assert "workspace_right" not in t["warnings"]
        # the hands' contact forces (the onboard estimate): nothing touches them here
        assert len(t["hand_forces_B"]) == 2 and all(len(f) == 3 for f in t["hand_forces_B"])
        assert t["hand_force_valid"] == [True, True]
        assert all(abs(x) < 2.0 for f in t["hand_forces_B"] for x in f), t["hand_forces_B"]
        for i in range(40):  # drag the right controller a metre forward: beyond the arm's reach
            ws.send(_input(i, right_p=(0.2, 1.0, -0.3 - 1.0 * min(i, 10) / 10)))
            time.sleep(0.02)
        assert "workspace_right" in _telemetry(ws)["warnings"]
        server.robot._last_late_wall = time.perf_counter()  # as the loop does when a tick ends late
        server.robot.lag_ticks += 1
        t = _telemetry(ws)
        assert "loop_late" in t["warnings"] and t["lag_ticks"] >= 1


def test_video_size_must_be_a_zed_mini_image() -> None:
    for w, h in ((320, 240), (640, 480), (100, 100)):
        with pytest.raises(ValueError, match="16:9"):
            VideoConfig(w, h)
    VideoConfig(640, 360)
    VideoConfig(1280, 720)


def test_video_frames_are_streamed_with_timestamps(tmp_path: Path) -> None:
    robot = RobotSide("rig")
    robot.start_log(tmp_path / "teleop.mcap")
    s = TeleopServer(robot, "127.0.0.1", 0, video=VideoConfig(width=96, height=54, fps=10.0))
    s.run_in_thread()
    try:
        with connect(_ws_url(s)) as ws:
            frames = []
            t0 = time.time()
            while len(frames) < 3 and time.time() - t0 < 10.0:
                m = ws.recv(timeout=10.0)
                if isinstance(m, bytes):
                    frames.append(decode_frame(m))
            assert len(frames) == 3
            header, jpeg = frames[-1]
            assert header["width"] == 192 and header["height"] == 54 and header["layout"] == "left|right"
            assert jpeg[:2] == b"\xff\xd8"
            assert frames[-1][0]["t_capture_s"] > frames[0][0]["t_capture_s"]
    finally:
        s.shutdown()
    # the page's frames went into the log too, split into the two eyes (at most 5 Hz)
    from mcap.reader import make_reader

    with (tmp_path / "teleop.mcap").open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics is not None
    counts = {c.topic: summary.statistics.channel_message_counts[c.id] for c in summary.channels.values()}
    assert counts["/left_eye/compressed"] == counts["/right_eye/compressed"] >= 1
    assert counts["/left_eye/compressed"] <= 5 * counts["/samavatar/tick"] / 100 + 1
    import io

    from mcap_protobuf.decoder import DecoderFactory
    from PIL import Image

    with (tmp_path / "teleop.mcap").open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        _, _, _, img = next(reader.iter_decoded_messages(topics=["/right_eye/compressed"]))
    assert img.frame_id == "right_camera_optical_frame"
    assert np.asarray(Image.open(io.BytesIO(img.data))).shape == (54, 96, 3)  # one eye: half the frame


def test_record_and_replay(tmp_path: Path) -> None:
    rec = tmp_path / "session.jsonl"
    s = _start(video=NO_VIDEO, record=rec)
    try:
        with connect(_ws_url(s)) as ws:
            ws.send(encode("hello", role="operator"))
            for i in range(40):
                ws.send(_input(i, right_p=(0.2, 1.0, -0.3 - 0.1 * min(i, 20) / 20)))
                time.sleep(0.02)
        first = np.array(s.robot.stack.planner.ref.hand_targets_B[1])
    finally:
        s.shutdown()
    assert len(rec.read_text().splitlines()) >= 40
    s2 = _start(video=NO_VIDEO)
    try:
        n = replay(rec, _ws_url(s2))
        assert n >= 40
        time.sleep(0.3)
        again = np.array(s2.robot.stack.planner.ref.hand_targets_B[1])
        np.testing.assert_allclose(again, first, atol=0.01)  # the replay moved the hand the same way
    finally:
        s2.shutdown()
