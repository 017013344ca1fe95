"""`samavatar teleop`: the robot side of teleoperation around the simulator (or, unchanged, a robot).

One process holds:

- the **robot loop** (a thread): the simulator locked to the wall clock at the control
  rate, the onboard stack fed with the operator's latest intent;
- the **video loop** (a thread): left and right head-camera images, side by side, JPEG;
- the **link** (asyncio): HTTP for the operator page, a WebSocket at ``/ws`` for the
  protocol of :mod:`samavatar.teleop.protocol`.

Safety: one operator holds the lease, others watch; no operator input for 0.5 s, or a
dropped link, puts the robot in hold (the supervisor's watchdog); an ``estop`` latches.
Every message is validated first; a bad one gets an ``error`` back, is counted, and never
reaches the robot. Bound to anything but loopback the server asks for an access token on
every HTTP request and WebSocket connection (``?token=`` or ``Authorization: Bearer``) and
can serve TLS (a headset's browser needs HTTPS for WebXR).
"""

from __future__ import annotations

import asyncio
import contextlib
import hmac
import io
import json
import logging
import secrets
import ssl
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from urllib.parse import parse_qs, urlparse

import numpy as np

from samavatar.control.arm import ArmTask
from samavatar.control.base import ControllerModel
from samavatar.control.stack import OnboardStack
from samavatar.sim.mjcf import SceneName
from samavatar.sim.simulator import Simulator
from samavatar.teleop.mapping import TeleopMapper
from samavatar.teleop.protocol import VERSION, ProtocolError, encode, encode_frame, parse_operator_message

log = logging.getLogger("samavatar.teleop")
WEB_DIR = Path(__file__).parent / "web"
LOOPBACK = ("127.0.0.1", "localhost", "::1")
STATIC = {
    "/": ("index.html", "text/html"),
    "/index.html": ("index.html", "text/html"),
    "/app.js": ("app.js", "text/javascript"),
    "/style.css": ("style.css", "text/css"),
}


@dataclass(frozen=True)
class VideoConfig:
    """Per-eye image size and rate. The defaults suit a 2-core CPU rendering with OSMesa
    (~28 ms for a 320 x 240 stereo pair without shadows): 10 frames/s take ~30 % of one
    core and leave the robot loop real time; with a GPU (MUJOCO_GL=egl) ask for more."""

    width: int = 320
    height: int = 240
    fps: float = 10.0
    jpeg_quality: int = 80
    enabled: bool = True

    def __post_init__(self) -> None:
        if not (16 <= self.width <= 2560 and 16 <= self.height <= 1440):
            raise ValueError(f"video size must be within 16..2560 x 16..1440, got {self.width} x {self.height}")
        if not 0.0 < self.fps <= 60.0:
            raise ValueError(f"video fps must be in (0, 60], got {self.fps}")
        if not 10 <= self.jpeg_quality <= 95:
            raise ValueError(f"jpeg quality must be in [10, 95], got {self.jpeg_quality}")


class Recorder:
    """Every accepted operator message with its arrival time (JSON lines), for replay."""

    def __init__(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self._f = path.open("w", encoding="utf-8")
        self._lock = threading.Lock()

    def write(self, t_robot_s: float, text: str) -> None:
        with self._lock:
            self._f.write(json.dumps({"t_s": t_robot_s, "msg": text}) + "\n")
            self._f.flush()

    def close(self) -> None:
        with self._lock:
            self._f.close()


class RobotSide:
    """The simulated robot and its onboard stack, stepped in real time by a thread."""

    def __init__(
        self,
        scene: SceneName = "rig",
        seed: int = 0,
        props_xml: str = "",
        scale: float = 1.0,
        arm_task: ArmTask = "position",
        extra_xml: str = "",
    ) -> None:
        self.sim = Simulator(scene, seed=seed, props_xml=props_xml, extra_xml=extra_xml)
        model = ControllerModel.nominal(self.sim.robot, self.sim.world.tether_force_n)
        self.stack = OnboardStack(model, "proposed", arm_task=arm_task)
        state = self.sim.state()
        self.stack.start(state)
        self.mapper = TeleopMapper(self.stack.planner.ref.hand_targets_B, scale=scale)
        self.mapper.sync_targets(self.stack.planner.ref.hand_targets_B, self._palm_orientations())
        self.lock = threading.Lock()
        self.state = state
        self.input_to_command_ms = 0.0
        self._input_wall: float | None = None
        self._input_seq = -1
        self._stop = threading.Event()
        self.lag_ticks = 0
        # a task scene's referee (samavatar.tasks.monitor.TaskMonitor), stepped after every tick
        self.on_step: Callable[[], None] | None = None
        self.task_status: Callable[[], dict[str, Any]] | None = None

    def on_input(self, msg: Any) -> None:
        with self.lock:
            self.mapper.update(msg, self.sim.time)
            self._input_wall = time.perf_counter()
            self._input_seq = msg.seq

    def tick(self) -> None:
        with self.lock:
            intent = self.mapper.intent()
            cmd = self.stack.tick(self.state, intent)
            if self._input_wall is not None:
                self.input_to_command_ms = 1000.0 * (time.perf_counter() - self._input_wall)
                self._input_wall = None
            self.state = self.sim.step(cmd)
            self.mapper.sync_targets(self.stack.planner.ref.hand_targets_B, self._palm_orientations())
            if self.on_step is not None:
                self.on_step()

    def _palm_orientations(self) -> Any:
        return np.array([self.stack.palm_orientation_B(0), self.stack.palm_orientation_B(1)])

    def run(self, realtime: bool = True) -> None:
        period = self.sim.control_dt
        next_t = time.perf_counter()
        while not self._stop.is_set():
            self.tick()
            next_t += period
            delay = next_t - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            elif realtime:
                self.lag_ticks += 1
                if delay < -0.5:  # far behind: resynchronise rather than run fast to catch up
                    next_t = time.perf_counter()

    def stop(self) -> None:
        self._stop.set()

    def telemetry(self, lease: bool, rejected: int) -> str:
        with self.lock:
            st, sup = self.state, self.stack.supervisor
            ap = self.sim.autopilot.command
            return encode(
                "telemetry",
                t_s=round(st.t_s, 4),
                mode=sup.mode,
                attitude_deg=[round(float(x), 3) for x in np.degrees(st.euler_rad)],
                altitude_m=round(float(st.p_W[2]), 4),
                tether_n=round(st.tether_tension_n, 2),
                thrust_fraction=round(ap.thrust_fraction, 4),
                hands=[round(float(x), 3) for x in st.hand_closure],
                hand_targets_B=np.round(self.stack.planner.ref.hand_targets_B, 4).tolist(),
                input_seq=self._input_seq,
                input_to_command_ms=round(self.input_to_command_ms, 2),
                lease=lease,
                rejected=rejected,
                **({"task": self.task_status()} if self.task_status is not None else {}),
            )

    def render(self, video: VideoConfig) -> tuple[float, bytes]:
        from PIL import Image

        with self.lock:  # copy the state (tens of microseconds), render outside the lock
            t = self.sim.time
            snap = self.sim.snapshot()
        left, right = self.sim.render_eyes(video.width, video.height, data=snap)
        buf = io.BytesIO()
        Image.fromarray(np.concatenate([left, right], axis=1)).save(buf, format="JPEG", quality=video.jpeg_quality)
        return t, buf.getvalue()


class TeleopServer:
    def __init__(
        self,
        robot: RobotSide,
        host: str = "127.0.0.1",
        port: int = 8765,
        *,
        token: str | None = None,
        certfile: str | None = None,
        keyfile: str | None = None,
        video: VideoConfig = VideoConfig(),
        record: Path | None = None,
        telemetry_hz: float = 20.0,
    ) -> None:
        self.robot = robot
        self.host, self.port = host, port
        needs_token = host not in LOOPBACK
        self.token = token if token is not None else (secrets.token_urlsafe(18) if needs_token else None)
        self.ssl: ssl.SSLContext | None = None
        if certfile or keyfile:
            if not (certfile and keyfile):
                raise ValueError("TLS needs both --cert and --key")
            self.ssl = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
            self.ssl.load_cert_chain(certfile, keyfile)
        self.video = video
        self.recorder = Recorder(record) if record is not None else None
        self.telemetry_period = 1.0 / telemetry_hz
        self.rejected = 0
        self.rejections: dict[str, int] = {}
        self.lease_holder: object | None = None
        self.clients: set[Any] = set()
        self._frame: bytes | None = None
        self._frame_seq = 0
        self._threads: list[threading.Thread] = []
        self._server: Any = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self.ready = threading.Event()
        self.bound_port: int | None = None
        self._stop_future: asyncio.Future[None] | None = None

    # ------------------------------------------------------------------- URLs

    @property
    def url(self) -> str:
        scheme = "https" if self.ssl else "http"
        port = self.bound_port or self.port
        q = f"/?token={self.token}" if self.token else "/"
        return f"{scheme}://{self.host}:{port}{q}"

    def _authorised(self, path: str, headers: Any) -> int:
        """0 if allowed, else the HTTP status to answer (401 no token, 403 wrong token)."""
        if self.token is None:
            return 0
        given = parse_qs(urlparse(path).query).get("token", [None])[0]
        auth = headers.get("Authorization", "")
        if given is None and auth.startswith("Bearer "):
            given = auth[len("Bearer ") :]
        if given is None:
            return 401
        return 0 if hmac.compare_digest(given, self.token) else 403

    # ----------------------------------------------------------------- HTTP

    def _process_request(self, connection: Any, request: Any) -> Any:
        from websockets.datastructures import Headers
        from websockets.http11 import Response

        status = self._authorised(request.path, request.headers)
        if status:
            reason = "Unauthorized" if status == 401 else "Forbidden"
            text = "an access token is required" if status == 401 else "wrong access token"
            return Response(status, reason, Headers([("Content-Type", "text/plain")]), text.encode())
        path = urlparse(request.path).path
        if path == "/ws":
            return None  # go on with the WebSocket handshake
        if path in STATIC:
            name, ctype = STATIC[path]
            body = (WEB_DIR / name).read_bytes()
            return Response(200, "OK", Headers([("Content-Type", ctype), ("Cache-Control", "no-store")]), body)
        return Response(404, "Not Found", Headers([("Content-Type", "text/plain")]), b"not found")

    # ------------------------------------------------------------ WebSocket

    def _reject(self, code: str) -> None:
        self.rejected += 1
        self.rejections[code] = self.rejections.get(code, 0) + 1

    def _welcome(self, role: str) -> str:
        fps = self.video.fps if self.video.enabled else 0
        return encode(
            "welcome",
            session=id(self) & 0xFFFF,
            role=role,
            version=VERSION,
            control_rate_hz=1.0 / self.robot.sim.control_dt,
            video={"width": self.video.width, "height": self.video.height, "fps": fps},
        )

    async def _handler(self, ws: Any) -> None:
        self.clients.add(ws)
        role = "watcher"
        try:
            await ws.send(self._welcome(role))
            async for raw in ws:
                try:
                    msg = parse_operator_message(raw)
                except ProtocolError as exc:
                    self._reject(exc.code)
                    await ws.send(encode("error", code=exc.code, text=exc.text))
                    continue
                t_robot = self.robot.sim.time
                if msg.type == "hello":
                    if msg.role == "operator":
                        if self.lease_holder is None:
                            self.lease_holder = ws
                            role = "operator"
                            await ws.send(encode("event", text="you hold the lease: you are in control"))
                        else:
                            await ws.send(
                                encode(
                                    "error", code="lease_taken", text="another operator is in control; you are watching"
                                )
                            )
                    await ws.send(self._welcome(role))
                    continue
                if msg.type == "ping":
                    await ws.send(encode("pong", t_client_ms=msg.t_client_ms, t_robot_s=t_robot))
                    continue
                if msg.type == "estop":  # anyone may stop the robot
                    with self.robot.lock:
                        self.robot.stack.supervisor.estop(t_robot)
                    self._record(t_robot, raw)
                    await self._broadcast(encode("event", text="EMERGENCY STOP"))
                    continue
                if ws is not self.lease_holder:
                    self._reject("not_operator")
                    await ws.send(encode("error", code="not_operator", text="only the lease holder drives the robot"))
                    continue
                self._record(t_robot, raw)
                if msg.type == "input" and msg.input is not None:
                    self.robot.on_input(msg.input)
                elif msg.type == "recenter":
                    with self.robot.lock:
                        self.robot.mapper.recenter()
                elif msg.type == "reset":
                    with self.robot.lock:
                        self.robot.stack.supervisor.reset(t_robot)
                        self.robot.stack.supervisor.arm(t_robot)
        except Exception as exc:  # a broken connection must never take the robot down
            if exc.__class__.__name__ not in ("ConnectionClosedOK", "ConnectionClosedError", "ConnectionClosed"):
                log.warning("connection ended: %r", exc)
        finally:
            self.clients.discard(ws)
            if ws is self.lease_holder:
                self.lease_holder = None
                with self.robot.lock:
                    self.robot.stack.supervisor.link_lost(self.robot.sim.time)
                    self.robot.mapper.link_lost()

    def _record(self, t: float, raw: str | bytes) -> None:
        if self.recorder is not None and isinstance(raw, str):
            self.recorder.write(t, raw)

    async def _broadcast(self, data: str | bytes) -> None:
        for ws in list(self.clients):
            try:
                await ws.send(data)
            except Exception:
                continue

    async def _telemetry_loop(self) -> None:
        while True:
            await asyncio.sleep(self.telemetry_period)
            for ws in list(self.clients):
                try:
                    await ws.send(self.robot.telemetry(ws is self.lease_holder, self.rejected))
                except Exception:
                    continue
            frame = self._frame
            if frame is not None:
                self._frame = None
                await self._broadcast(frame)

    def _video_loop(self) -> None:
        period = 1.0 / self.video.fps
        while not self.robot._stop.is_set():
            t0 = time.perf_counter()
            if self.clients:
                t_capture, jpeg = self.robot.render(self.video)
                self._frame_seq += 1
                self._frame = encode_frame(
                    {
                        "seq": self._frame_seq,
                        "t_capture_s": t_capture,
                        "width": 2 * self.video.width,
                        "height": self.video.height,
                        "layout": "left|right",
                    },
                    jpeg,
                )
            time.sleep(max(0.0, period - (time.perf_counter() - t0)))

    # -------------------------------------------------------------- running

    async def serve(self, on_ready: Callable[[], None] | None = None) -> None:
        from websockets.asyncio.server import serve

        self._loop = asyncio.get_running_loop()
        async with serve(
            self._handler,
            self.host,
            self.port,
            process_request=self._process_request,
            ssl=self.ssl,
            max_size=64 * 1024,
            compression=None,
        ) as server:
            self._server = server
            self.bound_port = int(next(iter(server.sockets)).getsockname()[1])
            telemetry = asyncio.create_task(self._telemetry_loop())
            self.ready.set()
            if on_ready is not None:
                on_ready()
            self._stop_future = self._loop.create_future()
            try:
                await self._stop_future
            finally:
                telemetry.cancel()

    def start_robot(self, realtime: bool = True) -> None:
        t = threading.Thread(target=self.robot.run, args=(realtime,), name="robot", daemon=True)
        t.start()
        self._threads.append(t)
        if self.video.enabled:
            v = threading.Thread(target=self._video_loop, name="video", daemon=True)
            v.start()
            self._threads.append(v)

    def run_in_thread(self) -> threading.Thread:
        """Start everything in the background (for tests and embedding); wait on ``ready``."""
        self.start_robot()

        def main() -> None:
            with contextlib.suppress(asyncio.CancelledError):
                asyncio.run(self.serve())

        t = threading.Thread(target=main, name="teleop-server", daemon=True)
        t.start()
        self._threads.append(t)
        if not self.ready.wait(30.0):
            raise RuntimeError("the teleop server did not start")
        return t

    def shutdown(self) -> None:
        self.robot.stop()
        fut = self._stop_future
        if self._loop is not None and fut is not None and not self._loop.is_closed():

            def finish() -> None:
                if not fut.done():
                    fut.set_result(None)

            self._loop.call_soon_threadsafe(finish)
        for t in self._threads:
            t.join(timeout=5.0)
        if self.recorder is not None:
            self.recorder.close()
        with self.robot.lock:
            self.robot.sim.close()
