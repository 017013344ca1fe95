"""`samavatar teleop`: the robot side of teleoperation around the simulator (or, unchanged, a robot).

One process holds:

- the **robot loop** (a thread): the simulator locked to the wall clock at the control
  rate, the onboard stack fed with the operator's latest intent;
- the **video loop** (a thread): left and right head-camera images, side by side, JPEG,
  drawn by a render process of their own (so drawing never holds up a control tick) at a
  rate that gives way when the robot loop runs late;
- the **link** (asyncio): HTTP for the operator page, a WebSocket at ``/ws`` for the
  protocol of :mod:`samavatar.teleop.protocol`.

Safety: one operator holds the lease, others watch (a watcher's input is refused and
counted against that watcher only); no operator input for 0.5 s, or a dropped link, puts
the robot in hold (the supervisor's watchdog); anyone may e-stop; ``reset`` leaves the
e-stop into a disarmed hold and only ``arm`` lets input fly the robot again. Every mode
change is logged with its cause and sent to every client as an ``event``. Every message is
validated first; a bad one gets an ``error`` back, is counted, and never reaches the robot.

Access: bound to anything but loopback the server asks for an access token. The first
request carries it (``?token=`` or ``Authorization: Bearer``); the answer sets it as a
cookie (HttpOnly, SameSite=Strict, Secure under TLS), so the page's script, style sheet and
WebSocket are authorised too. Without the token every request is refused (401; 403 for a
wrong one). With ``--cert/--key`` it serves HTTPS and WSS (a headset's browser needs HTTPS
for WebXR).
"""

from __future__ import annotations

import asyncio
import contextlib
import hmac
import logging
import secrets
import ssl
import sys
import threading
import time
from collections.abc import Callable
from http.cookies import CookieError, SimpleCookie
from pathlib import Path
from typing import Any
from urllib.parse import parse_qs, urlparse

from samavatar.teleop.protocol import VERSION, ProtocolError, encode, encode_frame, parse_operator_message
from samavatar.teleop.session import DEFAULT_VIDEO, Client, Recorder, VideoConfig, VideoState
from samavatar.teleop.side import RobotSide

log = logging.getLogger("samavatar.teleop")
WEB_DIR = Path(__file__).parent / "web"
LOOPBACK = ("127.0.0.1", "localhost", "::1")
COOKIE = "samavatar_token"
STATIC = {
    "/": ("index.html", "text/html; charset=utf-8"),
    "/index.html": ("index.html", "text/html; charset=utf-8"),
    "/app.js": ("app.js", "text/javascript; charset=utf-8"),
    "/style.css": ("style.css", "text/css; charset=utf-8"),
}
SWITCH_INTERVAL_S = 0.0005  # the robot thread waits at most this long for the interpreter lock
SEND_TIMEOUT_S = 5.0  # a client that takes longer than this to take one message is cut off
CLOSE_TIMEOUT_S = 1.0  # the closing handshake of one connection waits at most this long
LEASE_TIMEOUT_S = 2.0  # an operator silent this long loses the lease (the robot holds after 0.4 s)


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
        video: VideoConfig = DEFAULT_VIDEO,
        record: Path | None = None,
        telemetry_hz: float = 20.0,
        allowed_origins: tuple[str, ...] = (),
        allowed_hosts: tuple[str, ...] = (),
    ) -> None:
        self.robot = robot
        self.allowed_origins = set(allowed_origins)
        self.allowed_hosts = {h.lower() for h in allowed_hosts}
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
        self.video_state = VideoState(video.fps)
        self.recorder = Recorder(record) if record is not None else None
        self.telemetry_period = 1.0 / telemetry_hz
        self.rejected = 0
        self.rejections: dict[str, int] = {}
        self.dropped: dict[str, int] = {}  # inputs the gate let go (rate_limited, stale_input), all connections
        self.lease_holder: Any = None  # the operator's connection, or None
        self.clients: dict[Any, Client] = {}
        self._n_clients = 0
        self._frame_seq = 0
        self._threads: list[threading.Thread] = []
        self._server: Any = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self.ready = threading.Event()
        self.bound_port: int | None = None
        self._stop_future: asyncio.Future[None] | None = None
        self._events_sent = len(robot.stack.supervisor.events)
        self._stack_events_sent = len(robot.stack.events)

    # ------------------------------------------------------------------- URLs

    @property
    def url(self) -> str:
        scheme = "https" if self.ssl else "http"
        port = self.bound_port or self.port
        q = f"/?token={self.token}" if self.token else "/"
        host = self.host
        if host in ("0.0.0.0", "::", ""):  # every address: name this machine, as another one on the LAN would
            import socket

            host = socket.gethostname()
        host = f"[{host}]" if ":" in host else host
        return f"{scheme}://{host}:{port}{q}"

    def _given_token(self, path: str, headers: Any) -> tuple[str | None, str]:
        """The token a request carries and where: ``query``, ``bearer``, ``cookie`` or ``""``."""
        given = parse_qs(urlparse(path).query).get("token", [None])[0]
        if given is not None:
            return given, "query"
        auth = headers.get("Authorization", "")
        if auth.startswith("Bearer "):
            return auth[len("Bearer ") :], "bearer"
        raw = headers.get("Cookie", "")
        if raw:
            jar: SimpleCookie = SimpleCookie()
            with contextlib.suppress(CookieError):
                jar.load(raw)
            if COOKIE in jar:
                return jar[COOKIE].value, "cookie"
        return None, ""

    def _authorised(self, path: str, headers: Any) -> int:
        """0 if allowed, else the HTTP status to answer (401 no token, 403 wrong token)."""
        if self.token is None:
            return 0
        given, _ = self._given_token(path, headers)
        if given is None:
            return 401
        ok = hmac.compare_digest(given.encode("utf-8", "surrogateescape"), self.token.encode("utf-8"))
        return 0 if ok else 403

    def _cookie_header(self) -> tuple[str, str]:
        secure = "; Secure" if self.ssl else ""
        return ("Set-Cookie", f"{COOKIE}={self.token}; Path=/; HttpOnly; SameSite=Strict{secure}")

    # ----------------------------------------------------------------- HTTP

    def _host_allowed(self, host_header: str | None) -> bool:
        """Whether the Host header names this server (an IP address, localhost, this machine's
        name, or one given with ``allowed_hosts``): a page whose DNS name was rebound to this
        address still carries its own name and is refused."""
        if not host_header:
            return False
        host = urlparse(f"//{host_header}").hostname
        if host is None:
            return False
        import ipaddress
        import socket

        try:
            ipaddress.ip_address(host)
            return True
        except ValueError:
            pass
        names = {"localhost", self.host.lower(), socket.gethostname().lower(), *self.allowed_hosts}
        with contextlib.suppress(OSError):
            names.add(socket.getfqdn().lower())
        names |= {f"{n}.local" for n in list(names) if "." not in n}
        return host.lower() in names

    def _origin_allowed(self, origin: str, host_header: str) -> bool:
        """Same origin as the page (scheme and host:port of this server), or one of ``allowed_origins``."""
        if origin in self.allowed_origins:
            return True
        u = urlparse(origin)
        scheme = "https" if self.ssl else "http"
        return u.scheme == scheme and u.netloc.lower() == host_header.lower() and not u.path.strip("/")

    def _process_request(self, connection: Any, request: Any) -> Any:
        try:
            return self._answer(request)
        except Exception:  # never a silent close: say so, and answer
            log.exception("request %r failed", getattr(request, "path", "?"))
            from websockets.datastructures import Headers
            from websockets.http11 import Response

            return Response(500, "Internal Server Error", Headers([("Content-Type", "text/plain")]), b"server error")

    def _answer(self, request: Any) -> Any:
        from websockets.datastructures import Headers
        from websockets.http11 import Response

        def refuse(status: int, reason: str, text: str) -> Any:
            log.warning("refused %s %s: %s", request.path.split("?")[0], status, text)
            return Response(status, reason, Headers([("Content-Type", "text/plain")]), text.encode())

        method = getattr(request, "method", "GET")
        if method not in ("GET", "HEAD"):
            r = refuse(405, "Method Not Allowed", f"method {method} not allowed: this server only answers GET and HEAD")
            r.headers["Allow"] = "GET, HEAD"
            return r
        host = request.headers.get("Host")
        if not self._host_allowed(host):
            return refuse(403, "Forbidden", f"host {host!r} is not this server")
        if urlparse(request.path).path == "/ws":
            origin = request.headers.get("Origin")
            if origin is not None and not self._origin_allowed(origin, host or ""):
                return refuse(403, "Forbidden", f"cross-origin WebSocket from {origin!r} refused")
        status = self._authorised(request.path, request.headers)
        if status:
            reason = "Unauthorized" if status == 401 else "Forbidden"
            text = "an access token is required" if status == 401 else "wrong access token"
            return Response(status, reason, Headers([("Content-Type", "text/plain")]), text.encode())
        path = urlparse(request.path).path
        if path == "/ws":
            if method != "GET":
                return refuse(405, "Method Not Allowed", "the WebSocket handshake is a GET")
            return None  # go on with the WebSocket handshake
        if path in STATIC:
            name, ctype = STATIC[path]
            body = (WEB_DIR / name).read_bytes()
            headers = [("Content-Type", ctype), ("Cache-Control", "no-store"), ("X-Content-Type-Options", "nosniff")]
            if self.token is not None and self._given_token(request.path, request.headers)[1] != "cookie":
                headers.append(self._cookie_header())  # the page's own requests then carry the token
            if method == "HEAD":
                headers.append(("Content-Length", str(len(body))))
                return Response(200, "OK", Headers(headers), b"")
            return Response(200, "OK", Headers(headers), body)
        return Response(404, "Not Found", Headers([("Content-Type", "text/plain")]), b"not found")

    # ------------------------------------------------------------ WebSocket

    def _reject(self, c: Client, code: str) -> None:
        self.rejected += 1
        self.rejections[code] = self.rejections.get(code, 0) + 1
        c.rejected += 1
        c.rejections[code] = c.rejections.get(code, 0) + 1

    def _welcome(self, role: str) -> str:
        fps = self.video.fps if self.video.enabled else 0
        return encode(
            "welcome",
            session=id(self) & 0xFFFF,
            role=role,
            version=VERSION,
            control_rate_hz=1.0 / self.robot.robot.control_dt,
            video={"width": self.video.width, "height": self.video.height, "fps": fps},
        )

    async def _sender(self, c: Client) -> None:
        """The only place that writes to this connection: events first, then the newest
        telemetry, then the newest frame. A client that will not take one within
        ``SEND_TIMEOUT_S`` is cut off."""
        ws = c.ws
        try:
            while True:
                await c.wake.wait()
                c.wake.clear()
                while c.events or c.telemetry is not None or c.frame is not None:
                    if c.events:
                        data: str | bytes = c.events.popleft()
                    elif c.telemetry is not None:
                        data, c.telemetry = c.telemetry, None
                    else:
                        assert c.frame is not None
                        data, c.frame = c.frame, None
                    await asyncio.wait_for(ws.send(data), SEND_TIMEOUT_S)
        except TimeoutError:
            log.warning("%s takes no messages (%.0f s): cut off", c.name, SEND_TIMEOUT_S)
            transport = getattr(ws, "transport", None)
            if transport is not None:
                transport.abort()
        except asyncio.CancelledError:
            raise
        except Exception:  # the connection is gone: its handler cleans up
            return

    def _give_lease(self, c: Client, why: str) -> None:
        self.lease_holder = c.ws
        c.role, c.waiting = "operator", False
        c.last_heard = time.monotonic()
        log.info("%s holds the lease (%s)", c.name, why)
        c.telemetry = None  # one made before this would say otherwise: the next one is due in a period
        c.post(encode("event", text=f"you hold the lease: you are in control ({why})", about="lease"))
        c.post(self._welcome("operator"))

    def _free_lease(self, why: str) -> None:
        """The lease holder is gone, gave it back or fell silent: hold, and pass it on."""
        old = self.clients.get(self.lease_holder) if self.lease_holder is not None else None
        self.lease_holder = None
        self.robot.link_lost()
        if old is not None:
            old.role = "watcher"
            old.telemetry = None
            old.post(encode("event", text=f"you no longer hold the lease: {why}", about="lease"))
            old.post(self._welcome("watcher"))
        log.info("lease free: %s", why)
        for c in list(self.clients.values()):
            if c.waiting and c is not old:
                self._give_lease(c, f"passed on: {why}")
                return

    def _check_lease(self) -> None:
        holder = self.clients.get(self.lease_holder) if self.lease_holder is not None else None
        if holder is not None and time.monotonic() - holder.last_heard > LEASE_TIMEOUT_S:
            self._free_lease(f"{holder.name} silent for {LEASE_TIMEOUT_S:.0f} s")

    def _gate_input(self, c: Client, t_client_ms: float | None) -> bool:
        """Rate limit (``t_client_ms`` None, before parsing) or staleness (after) of one
        connection's input (:class:`InputGate`)."""
        now = time.monotonic()
        if t_client_ms is None:
            ok, why = c.gate.take(now), "rate_limited"
        else:
            ok, why = c.gate.fresh(now, t_client_ms / 1000.0), "stale_input"
        if ok:
            return True
        self.dropped[why] = self.dropped.get(why, 0) + 1  # not a protocol violation: counted apart
        if now - c.last_gate_warning > 1.0:  # one reply a second, not one per dropped message
            c.last_gate_warning = now
            text = (
                f"input over {c.gate.rate_hz:.0f} messages/s dropped"
                if why == "rate_limited"
                else f"input older than {1000 * c.gate.max_age_s:.0f} ms dropped"
            )
            c.post(encode("error", code=why, text=text))
        return False

    async def _handler(self, ws: Any) -> None:
        self._n_clients += 1
        c = Client(ws, f"client {self._n_clients}")
        self.clients[ws] = c
        c.sender = asyncio.create_task(self._sender(c))
        try:
            c.post(self._welcome(c.role))
            async for raw in ws:
                if ws is self.lease_holder and isinstance(raw, str) and '"input"' in raw and '"estop"' not in raw:
                    # over the rate: shed before parsing, so a flood is dropped faster than it arrives
                    c.last_heard = time.monotonic()
                    if not self._gate_input(c, None):
                        continue
                try:
                    msg = parse_operator_message(raw)
                except ProtocolError as exc:
                    self._reject(c, exc.code)
                    c.post(encode("error", code=exc.code, text=exc.text))
                    continue
                c.last_heard = time.monotonic()
                t_robot = self.robot.robot.now()
                who = f"{c.name} ({c.client or 'unnamed'}, {c.role})"
                if msg.type == "hello":
                    c.client = msg.client
                    if msg.role == "operator":
                        if self.lease_holder is None or self.lease_holder is ws:
                            self._give_lease(c, "asked for it")
                            continue
                        c.waiting = msg.wait
                        c.post(
                            encode(
                                "error",
                                code="lease_taken",
                                text="another operator is in control; you are watching"
                                + (" and get the lease when it comes free" if msg.wait else ""),
                            )
                        )
                    else:
                        c.waiting = False
                    c.post(self._welcome(c.role))
                    continue
                if msg.type == "ping":
                    c.post(encode("pong", t_client_ms=msg.t_client_ms, t_robot_s=t_robot))
                    continue
                if msg.type == "estop":  # anyone may stop the robot
                    self.robot.estop(f"emergency stop from {who}")
                    self._record(t_robot, raw)
                    self._broadcast(encode("event", text=f"EMERGENCY STOP from {c.name}"))
                    continue
                if ws is not self.lease_holder:
                    self._reject(c, "not_operator")
                    c.post(encode("error", code="not_operator", text="only the lease holder drives the robot"))
                    continue
                if msg.type == "input" and msg.input is not None:
                    if not self._gate_input(c, msg.input.t_client_ms):
                        continue
                    self._record(t_robot, raw)
                    self.robot.on_input(msg.input)
                    continue
                self._record(t_robot, raw)
                if msg.type == "recenter":
                    with self.robot.lock:
                        self.robot.mapper.recenter()
                elif msg.type == "release":
                    self._free_lease(f"released by {c.name}")
                elif msg.type == "reset":
                    if not self.robot.reset(f"e-stop reset by {who}"):
                        c.post(
                            encode(
                                "error",
                                code="not_in_estop",
                                text="reset leaves an e-stop: there is none, or no motion-capture pose to hold at",
                            )
                        )
                elif msg.type == "arm" and not self.robot.arm(f"armed by {who}"):
                    c.post(encode("error", code="cannot_arm", text="arm works in a disarmed hold (after a reset)"))
        except Exception as exc:  # a broken connection must never take the robot down
            if exc.__class__.__name__ not in ("ConnectionClosedOK", "ConnectionClosedError", "ConnectionClosed"):
                log.warning("connection ended: %r", exc)
        finally:
            self.clients.pop(ws, None)
            if c.sender is not None:
                c.sender.cancel()
            if ws is self.lease_holder:
                self._free_lease(f"{c.name} left")

    def _record(self, t: float, raw: str | bytes) -> None:
        if self.recorder is not None and isinstance(raw, str):
            self.recorder.write(t, raw)

    def _broadcast(self, text: str) -> None:
        for c in list(self.clients.values()):
            c.post(text)

    def _post_frame(self, frame: bytes) -> None:
        for c in list(self.clients.values()):
            c.post_frame(frame)

    def _video_report(self) -> dict[str, Any]:
        v = self.video_state
        return {
            "width": self.video.width,
            "height": self.video.height,
            "fps": round(v.fps, 2) if self.video.enabled else 0,
            "render_ms": round(v.render_ms, 1),
            "degraded": v.degraded,
            "note": v.note or v.error,
        }

    def _forward_events(self) -> None:
        """New mode changes (with their causes) and faults (with the reactions) to every client and the log."""
        stack = self.robot.stack
        with self.robot.lock:
            new = stack.supervisor.events[self._events_sent :]
            self._events_sent = len(stack.supervisor.events)
            self._stack_events_sent = min(self._stack_events_sent, len(stack.events))
            faults = stack.events[self._stack_events_sent :]
            self._stack_events_sent = len(stack.events)
        for t, text in new:
            log.info("mode at %.2f s: %s", t, text)
            self._broadcast(encode("event", text=f"mode {text}", about="mode", t_s=round(t, 3)))
            self.robot.log_event(t, f"mode {text}")
        for t, text in faults[-16:]:
            log.warning("fault at %.2f s: %s", t, text)
            self._broadcast(encode("event", text=text, about="fault", t_s=round(t, 3)))
            self.robot.log_event(t, text, "warning")

    async def _telemetry_loop(self) -> None:
        while True:
            await asyncio.sleep(self.telemetry_period)
            try:
                await self._telemetry_once()
            except Exception:  # the link's heartbeat must never stop: log and go on
                log.exception("telemetry failed")

    async def _telemetry_once(self) -> None:
        self._check_lease()
        self._forward_events()
        video = self._video_report()
        warns: tuple[str, ...] = ("video_degraded",) if video["degraded"] or self.video_state.error else ()
        lease_free = self.lease_holder is None
        now = time.monotonic()
        for ws, c in list(self.clients.items()):
            extra = {"video": video, "lease_free": lease_free, "input_dropped": sum(c.gate.dropped.values())}
            mine = warns
            if c.gate.flooded(now):
                mine += ("input_rate_limited",)
            if c.gate.delayed(now):
                mine += ("input_stale",)
            c.post_telemetry(self.robot.telemetry(ws is self.lease_holder, c.rejected, extra, mine))

    def _send_frame_threadsafe(self, frame: bytes) -> None:
        loop = self._loop
        if loop is not None and not loop.is_closed():
            with contextlib.suppress(RuntimeError):
                loop.call_soon_threadsafe(self._post_frame, frame)

    def _video_loop(self) -> None:
        """Render, send, and give way: the robot loop comes first."""
        from samavatar.record.render_process import RenderProcessError, StereoRenderProcess

        cfg, vs = self.video, self.video_state
        floor = min(cfg.min_fps, cfg.fps)  # the rate never gives way below this
        try:
            sim = self.robot.simulator("the operator's video")
            renderer = StereoRenderProcess(sim.model, sim.ids.eye_cameras)
        except (RenderProcessError, OSError, RuntimeError) as exc:  # RuntimeError: not a simulated robot
            vs.error = f"no video: {exc}"
            log.warning("%s", vs.error)
            return
        calm_since = last_change = time.perf_counter()
        lag_seen = self.robot.lag_ticks
        try:
            while not self.robot._stop.is_set():
                t0 = time.perf_counter()
                if self.clients:
                    with self.robot.lock:  # a copy of the state (microseconds); drawing happens elsewhere
                        t_capture = sim.time
                        renderer.send(sim.data, cfg.width, cfg.height, cfg.jpeg_quality)
                    try:
                        jpeg, vs.render_ms = renderer.receive()
                    except RenderProcessError as exc:
                        vs.error = str(exc)
                        log.warning("video stopped: %s", exc)
                        return
                    self._frame_seq += 1
                    header = {
                        "seq": self._frame_seq,
                        "t_capture_s": t_capture,
                        "width": 2 * cfg.width,
                        "height": cfg.height,
                        "layout": "left|right",
                    }
                    self._send_frame_threadsafe(encode_frame(header, jpeg))
                    try:
                        self.robot.log_eyes(t_capture, jpeg)
                    except Exception:  # the log's images are a nicety: the page's video goes on
                        log.exception("eyes not logged")
                # adapt: slower when the robot loop is late or drawing cannot keep up, back up when calm
                now, busy_s = time.perf_counter(), time.perf_counter() - t0
                late = self.robot.lag_ticks > lag_seen
                lag_seen = self.robot.lag_ticks
                if late:
                    calm_since = now
                    if vs.fps > floor and now - last_change > 1.0:
                        vs.fps, last_change = max(floor, vs.fps * 0.75), now
                        vs.note = f"video slowed to {vs.fps:.1f} frames/s: the robot loop ran late"
                elif busy_s > 0.95 / vs.fps:
                    calm_since = now
                    if now - last_change > 1.0:
                        vs.fps, last_change = max(floor, min(vs.fps, 0.9 / busy_s)), now
                        vs.note = f"video at {vs.fps:.1f} frames/s: a frame takes {1000 * busy_s:.0f} ms to draw"
                elif vs.fps < cfg.fps and now - calm_since > 5.0 and now - last_change > 2.0 and busy_s < 0.6 / vs.fps:
                    vs.fps, last_change = min(cfg.fps, vs.fps * 1.2), now
                    vs.note = f"video recovering: {vs.fps:.1f} frames/s"
                vs.degraded = vs.fps < 0.95 * cfg.fps
                if not vs.degraded:
                    vs.note = ""
                time.sleep(max(0.0, 1.0 / vs.fps - (time.perf_counter() - t0)))
        finally:
            renderer.close()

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
            max_size=16 * 1024,  # operator messages are at most 4 KiB
            max_queue=16,
            compression=None,
            close_timeout=CLOSE_TIMEOUT_S,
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
        # Python hands its interpreter lock between threads every 5 ms by default: a control tick
        # woken while the link's thread runs would wait that long, half its 10 ms period.
        sys.setswitchinterval(min(sys.getswitchinterval(), SWITCH_INTERVAL_S))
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
        self.robot.close_log()
        with self.robot.lock:
            self.robot.robot.close()
