"""The operator page in a real browser: headless Chromium (Debian) driven by Playwright.

Judged by what the operator sees and does: the pixels of the video and of each eye in the
headset, the mode banner, what a click or a key press changes on the robot.

Desktop: the page connects, keyboard input moves the simulated hand, the video shows,
e-stop from the button, the Esc key and a gamepad; reset lands in hold and a stray Enter
changes nothing; only ARM flies again. Off loopback over HTTPS: the page with its token
loads its script and style, drives the robot, and stops it; without the token nothing
loads. WebXR: IWER (npm, test-only) emulates a Quest 3 inside the page; after Enter VR each
eye of the XR framebuffer shows its own camera image, the controllers drive the hands, B
e-stops, A + X held resets and arms.
"""

from __future__ import annotations

import ssl
import subprocess
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from samavatar.teleop.headless import CHROMIUM, HEADLESS_ARGS, WEBGL_ARGS
from samavatar.teleop.server import TeleopServer
from samavatar.teleop.session import VideoConfig
from samavatar.teleop.side import RobotSide

# one test process runs the module (pytest-xdist): one browser, and the pages' real-time loops do not compete
pytestmark = pytest.mark.xdist_group("browser")

IWER = Path(__file__).parent / "browser" / "node_modules" / "iwer" / "build" / "iwer.min.js"
ARGS = [*HEADLESS_ARGS, *WEBGL_ARGS]
VIDEO = VideoConfig(width=320, height=180, fps=6.0)


def _server(host: str = "127.0.0.1", video: VideoConfig = VIDEO, **kw: Any) -> TeleopServer:
    s = TeleopServer(RobotSide("rig"), host, 0, video=video, **kw)
    s.run_in_thread()
    return s


@pytest.fixture
def server() -> Iterator[TeleopServer]:
    s = _server()
    yield s
    s.shutdown()


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    from playwright.sync_api import sync_playwright

    assert Path(CHROMIUM).exists(), "Debian's chromium is needed (apt-get install chromium)"
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


def _right_target(server: TeleopServer) -> np.ndarray:
    with server.robot.lock:
        return np.array(server.robot.stack.planner.ref.hand_targets_B[1])


def _mode(server: TeleopServer) -> str:
    with server.robot.lock:
        return server.robot.stack.supervisor.mode


def _wait(pred: Any, timeout: float = 5.0) -> bool:
    t0 = time.time()
    while time.time() - t0 < timeout:
        if pred():
            return True
        time.sleep(0.05)
    return bool(pred())


def _banner(page: Any) -> tuple[str, str]:
    """The banner's word and its background colour as the operator sees them."""
    word = page.inner_text("#banner-mode")
    colour = page.evaluate("getComputedStyle(document.getElementById('banner')).backgroundColor")
    return word, colour


def _operator_page(context: Any, url: str) -> Any:
    page = context.new_page()
    page.goto(url)
    page.wait_for_function(
        "window.samavatar && window.samavatar.telemetry && window.samavatar.role === 'operator'", timeout=15000
    )
    return page


def _canvas_brightness(page: Any) -> float:
    return float(
        page.evaluate(
            """() => { const c = document.getElementById('video');
                const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
                let s = 0; for (let i = 0; i < d.length; i += 4) s += d[i] + d[i + 1] + d[i + 2];
                return s / (3 * d.length / 4); }"""
        )
    )


def test_desktop_page_drives_stops_resets_and_arms(server: TeleopServer, browser: Any) -> None:
    context = browser.new_context()
    context.add_init_script(  # a gamepad whose Back button the test presses
        "window.__backPressed = false; navigator.getGamepads = () => [{ axes: [0, 0, 0, 0], buttons:"
        " Array.from({length: 17}, (_, i) => ({ pressed: i === 8 && window.__backPressed,"
        " value: i === 8 && window.__backPressed ? 1 : 0 })) }];"
    )
    page = _operator_page(context, server.url)
    assert page.is_visible("#estop") and not page.is_visible("#reset") and not page.is_visible("#arm")
    word, colour = _banner(page)
    assert word == "FLYING" and colour == "rgb(23, 105, 43)"  # green
    start = _right_target(server)
    page.keyboard.down("KeyU")  # the right hand up, the grip held while the key is down
    time.sleep(1.2)
    page.keyboard.up("KeyU")
    time.sleep(0.2)
    assert (_right_target(server) - start)[2] > 0.05
    page.wait_for_function("window.samavatar.frames >= 3", timeout=15000)
    assert page.evaluate("window.samavatar.lastFrameAgeMs") is not None
    assert _canvas_brightness(page) > 20.0  # the video shows a scene, not a black box

    # e-stop from the button; the page shows it large and red
    page.click("#estop")
    assert _wait(lambda: _mode(server) == "estop")
    page.wait_for_function("document.getElementById('banner-mode').textContent === 'E-STOP'", timeout=5000)
    assert _banner(page)[1] == "rgb(192, 20, 28)"
    assert server.robot.sim.autopilot.command.thrust_fraction == 0.0

    # reset: hold, disarmed; the button keeps no focus and a stray Enter (or Space) changes nothing
    page.wait_for_selector("#reset:not([hidden])", timeout=5000)
    page.click("#reset")
    assert _wait(lambda: _mode(server) == "hold")
    assert page.evaluate("document.activeElement === document.body")
    page.keyboard.press("Enter")
    page.keyboard.press("Space")
    page.keyboard.down("KeyU")  # input alone does not fly a disarmed robot
    time.sleep(0.8)
    page.keyboard.up("KeyU")
    assert _mode(server) == "hold" and not server.robot.stack.supervisor.armed
    page.wait_for_function("document.getElementById('banner-mode').textContent === 'HOLD'", timeout=5000)
    assert "ARM" in page.inner_text("#banner-text")
    assert _banner(page)[1] == "rgb(184, 122, 0)"  # amber

    page.click("#arm")  # the deliberate action
    assert _wait(lambda: _mode(server) == "flying")
    page.wait_for_function("document.getElementById('banner-mode').textContent === 'FLYING'", timeout=5000)

    # the Esc key and the gamepad's Back button stop it too
    page.keyboard.press("Escape")
    assert _wait(lambda: _mode(server) == "estop")
    page.click("#reset")
    assert _wait(lambda: _mode(server) == "hold")
    page.click("#arm")
    assert _wait(lambda: _mode(server) == "flying")
    page.evaluate("window.__backPressed = true")
    assert _wait(lambda: _mode(server) == "estop")
    causes = [e for _, e in server.robot.stack.supervisor.events]
    assert sum("-> estop: emergency stop from client" in c for c in causes) == 3, causes
    log = page.inner_text("#log")
    assert "E-STOP sent (gamepad Back)" in log and "E-STOP sent (Esc key)" in log
    assert "flying -> estop" in log  # mode changes reach the page with their cause


def test_a_watcher_page_never_sends_input(server: TeleopServer, browser: Any) -> None:
    context = browser.new_context()
    op = _operator_page(context, server.url)
    watcher = context.new_page()
    watcher.goto(server.url)
    watcher.wait_for_function("window.samavatar.telemetry && window.samavatar.role === 'watcher'", timeout=15000)
    time.sleep(1.5)
    assert watcher.evaluate("window.samavatar.inputsSent") == 0
    assert watcher.evaluate("window.samavatar.telemetry.rejected") == 0
    assert op.evaluate("window.samavatar.telemetry.rejected") == 0
    assert "watching" in watcher.inner_text("#banner-text")
    op.close()  # the operator leaves: the watcher may take control, deliberately
    watcher.wait_for_selector("#take:not([hidden])", timeout=5000)
    watcher.click("#take")
    watcher.wait_for_function("window.samavatar.role === 'operator'", timeout=5000)


def test_a_page_whose_script_cannot_run_says_so(server: TeleopServer, browser: Any) -> None:
    context = browser.new_context()
    page = context.new_page()
    page.route("**/app.js", lambda route: route.abort())
    page.goto(server.url)
    time.sleep(0.5)
    assert "NO SCRIPT" in page.inner_text("#banner-mode")
    assert "cannot drive or stop the robot" in page.inner_text("#banner-text")
    assert not page.is_visible("#estop")  # no inert E-STOP button


def _self_signed(tmp_path: Path, host: str) -> tuple[Path, Path]:
    cert, key = tmp_path / "cert.pem", tmp_path / "key.pem"
    subprocess.run(
        ["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", str(key), "-out", str(cert)]
        + ["-days", "1", "-subj", f"/CN={host}", "-addext", f"subjectAltName=IP:{host}"],
        check=True,
        capture_output=True,
    )
    return cert, key


def test_off_loopback_over_https_with_the_token(tmp_path: Path, browser: Any) -> None:
    host = "127.0.0.2"  # in the loopback range, but not a loopback name: the server asks for a token
    cert, key = _self_signed(tmp_path, host)
    s = _server(host, VideoConfig(width=160, height=90, fps=4.0), certfile=str(cert), keyfile=str(key))
    try:
        assert s.url.startswith(f"https://{host}:") and s.token
        base = s.url.split("?")[0]
        ctx = ssl.create_default_context(cafile=str(cert))
        for path in ("", "app.js", "style.css", "ws"):  # without the token every request is refused
            with pytest.raises(urllib.error.HTTPError) as err:
                urllib.request.urlopen(base + path, context=ctx)
            assert err.value.code == 401, path
        context = browser.new_context(ignore_https_errors=True)
        refused = context.new_page()
        response = refused.goto(base)
        assert response is not None and response.status == 401
        assert refused.evaluate("typeof window.samavatar") == "undefined"

        requests: dict[str, int] = {}
        page = context.new_page()
        page.on("response", lambda r: requests.__setitem__(r.url.split("?")[0].rsplit("/", 1)[-1], r.status))
        page.goto(s.url)
        page.wait_for_function("window.samavatar && window.samavatar.role === 'operator'", timeout=15000)
        assert requests.get("app.js") == 200 and requests.get("style.css") == 200, requests
        assert "token" not in page.url  # kept out of the address bar; the HttpOnly cookie carries it
        assert page.evaluate("document.cookie") == ""  # and no script can read it
        page.wait_for_function(  # the style sheet applied: the banner turns green once the page's input flies it
            "getComputedStyle(document.getElementById('banner')).backgroundColor === 'rgb(23, 105, 43)'", timeout=5000
        )
        start = _right_target(s)
        page.keyboard.down("KeyU")
        time.sleep(1.2)
        page.keyboard.up("KeyU")
        assert (_right_target(s) - start)[2] > 0.05
        page.wait_for_function("window.samavatar.frames >= 2", timeout=15000)
        page.click("#estop")
        assert _wait(lambda: _mode(s) == "estop")
        page.reload()  # the cookie keeps the page authorised without the token in the URL
        page.wait_for_function("window.samavatar && window.samavatar.telemetry", timeout=15000)
        assert page.inner_text("#banner-mode") == "E-STOP"
    finally:
        s.shutdown()


# --------------------------------------------------------------------- the headset

# Test-only: after each XR frame the app draws, read the XR framebuffer back (both eyes
# side by side, as IWER lays them out) and draw the page's latest video frame at each eye's
# size, so that the test can compare what each eye shows with the camera image it should show.
XR_CAPTURE = """
window.__xr = new IWER.XRDevice(IWER.metaQuest3);
window.__xr.installRuntime({forceInstall: true});
window.__xr.stereoEnabled = true;  // a headset: one view per eye (IWER starts in mono)
window.__xr.controllers.right.position.set(0.2, 1.0, -0.3);
window.__xr.controllers.left.position.set(-0.2, 1.0, -0.3);
window.__xrWant = false; window.__xrShot = null;
const __raf = XRSession.prototype.requestAnimationFrame;
XRSession.prototype.requestAnimationFrame = function (cb) {
  return __raf.call(this, (t, frame) => {
    cb(t, frame);
    if (!window.__xrWant || typeof latestBitmap === "undefined" || !latestBitmap) return;
    const gl = this.renderState.baseLayer.context;
    const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
    const px = new Uint8Array(w * h * 4);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    const S = 4;  // keep every 4th pixel each way: enough to compare, small enough to hand over
    const sub = (data, dw, dh) => {
      const out = [];
      for (let y = 0; y < dh; y += S) for (let x = 0; x < dw; x += S) {
        const i = 4 * (y * dw + x); out.push(data[i], data[i + 1], data[i + 2]);
      }
      return out;
    };
    const ref = [];
    for (const half of [0, 1]) {
      const c = new OffscreenCanvas(w / 2, h), g = c.getContext("2d");
      g.drawImage(latestBitmap, half * latestBitmap.width / 2, 0, latestBitmap.width / 2, latestBitmap.height,
                  0, 0, w / 2, h);
      ref.push(sub(g.getImageData(0, 0, w / 2, h).data, w / 2, h));
    }
    window.__xrShot = { w: Math.ceil(w / S), h: Math.ceil(h / S), ew: Math.ceil(w / 2 / S), px: sub(px, w, h), ref };
    window.__xrWant = false;
  });
};
"""


def _eye(shot: dict[str, Any], eye: int) -> np.ndarray:
    """One eye of the captured XR framebuffer (subsampled), top row first, RGB."""
    w, h, ew = shot["w"], shot["h"], shot["ew"]
    img = np.array(shot["px"], dtype=np.uint8).reshape(h, w, 3)[::-1]
    return img[:, eye * ew : (eye + 1) * ew].astype(float)


def _ref(shot: dict[str, Any], eye: int) -> np.ndarray:
    return np.array(shot["ref"][eye], dtype=np.uint8).reshape(shot["h"], shot["ew"], 3).astype(float)


def test_webxr_each_eye_sees_its_camera_and_the_controllers_drive(server: TeleopServer, browser: Any) -> None:
    assert IWER.exists(), "run `npm ci --prefix tests/browser` (scripts/setup.sh does) for IWER"
    context = browser.new_context()
    context.add_init_script(path=str(IWER))
    context.add_init_script(XR_CAPTURE)
    page = _operator_page(context, server.url)
    page.wait_for_function("window.samavatar.frames >= 1", timeout=15000)
    page.wait_for_selector("#xr:not([hidden])", timeout=10000)
    page.click("#xr")  # a user gesture starts the immersive session
    page.wait_for_function("window.samavatar.xrInputs > 5 && window.samavatar.xrVideoUploads > 0", timeout=15000)
    assert page.evaluate("window.samavatar.glErrors") == []  # shaders compiled, program linked, no GL error

    page.evaluate("window.__xrWant = true")
    page.wait_for_function("window.__xrShot !== null", timeout=10000)
    shot = page.evaluate("window.__xrShot")
    hud = page.evaluate("window.samavatarHudRect")  # clip-space rectangle of the HUD, kept out of the comparison
    rows = slice(int(shot["h"] * (1.0 - hud[1]) / 2.0) + 2, shot["h"] - 2)  # below the HUD
    eyes = [_eye(shot, i)[rows] for i in (0, 1)]
    refs = [_ref(shot, i)[rows] for i in (0, 1)]
    for i in (0, 1):
        assert eyes[i].mean() > 20.0, f"eye {i} is black"
        own = float(np.abs(eyes[i] - refs[i]).mean())
        other = float(np.abs(eyes[i] - refs[1 - i]).mean())
        assert own < 12.0, f"eye {i} does not show its camera image (mean error {own:.1f})"
        assert own < 0.7 * other, f"eye {i} matches the other camera as well as its own ({own:.1f} vs {other:.1f})"
    assert float(np.abs(eyes[0] - eyes[1]).mean()) > 2.0  # the two eyes differ (stereo)
    full = [_eye(shot, i) for i in (0, 1)]
    hud_rows = slice(int(shot["h"] * (1.0 - hud[3]) / 2.0) + 2, int(shot["h"] * (1.0 - hud[1]) / 2.0) - 2)
    hud_cols = slice(int(shot["ew"] * (1 + hud[0]) / 2) + 2, int(shot["ew"] * (1 + hud[2]) / 2) - 2)
    banner = full[0][hud_rows, hud_cols][:2]  # the HUD's top band: the mode's colour (green: flying)
    assert banner[..., 1].mean() > banner[..., 0].mean() + 15, banner.mean(axis=(0, 1))

    # the right controller, with the grip held, moves the right hand
    start = _right_target(server)
    page.evaluate("window.__xr.controllers.right.updateButtonValue('squeeze', 1.0)")
    for i in range(1, 21):  # lift the controller 10 cm over ~1 s
        page.evaluate(f"window.__xr.controllers.right.position.set(0.2, {1.0 + 0.005 * i}, -0.3)")
        time.sleep(0.05)
    time.sleep(0.6)
    assert (_right_target(server) - start)[2] > 0.05
    page.evaluate("window.__xr.controllers.right.updateButtonValue('squeeze', 0.0)")

    # B e-stops; A + X held for a second resets into hold, and again arms
    page.evaluate("window.__xr.controllers.right.updateButtonValue('b-button', 1.0)")
    assert _wait(lambda: _mode(server) == "estop")
    page.evaluate("window.__xr.controllers.right.updateButtonValue('b-button', 0.0)")
    page.wait_for_function("window.samavatar.telemetry.mode === 'estop'", timeout=5000)
    time.sleep(0.3)
    page.evaluate("window.__xrWant = true")  # the HUD turns red
    page.wait_for_function("window.__xrShot !== null && window.samavatar.telemetry.mode === 'estop'", timeout=5000)
    banner = _eye(page.evaluate("window.__xrShot"), 0)[hud_rows, hud_cols][:2]
    assert banner[..., 0].mean() > banner[..., 1].mean() + 40, banner.mean(axis=(0, 1))

    def both(value: float) -> None:
        page.evaluate(f"window.__xr.controllers.right.updateButtonValue('a-button', {value})")
        page.evaluate(f"window.__xr.controllers.left.updateButtonValue('x-button', {value})")

    both(1.0)
    time.sleep(0.4)  # too short: nothing
    both(0.0)
    time.sleep(0.3)
    assert _mode(server) == "estop"
    both(1.0)
    assert _wait(lambda: _mode(server) == "hold", timeout=4.0)
    both(0.0)
    page.wait_for_function("window.samavatar.telemetry.mode === 'hold'", timeout=5000)
    assert not server.robot.stack.supervisor.armed
    both(1.0)
    assert _wait(lambda: _mode(server) == "flying", timeout=4.0)
    both(0.0)


def test_a_task_scene_shows_what_the_referee_sees(browser: Any) -> None:
    from samavatar.cli.teleop import robot_side_for

    robot = robot_side_for("power", seed=1)
    s = TeleopServer(robot, "127.0.0.1", 0, video=VideoConfig(enabled=False))
    s.run_in_thread()
    try:
        page = browser.new_page()
        page.goto(s.url)
        page.wait_for_selector("#task-row:not([hidden])", timeout=15000)
        assert "power: in progress" in page.inner_text("#t-task")
        with robot.lock:  # a person's hand flips the lever up
            robot.sim.data.qpos[robot.sim.model.joint("switch").qposadr[0]] = -1.4
        page.wait_for_function("document.getElementById('t-task').textContent.includes('switch_on')", timeout=5000)
    finally:
        s.shutdown()


def test_the_page_names_a_fault_and_the_lease_can_be_released(browser: Any) -> None:
    """Motion capture drops out 4 s in: the operator page says so in words, in red, with the
    robot in HOLD; the release button gives the lease back."""
    robot = RobotSide("rig")
    robot.sim.inject("mocap_dropped@4.0+30")  # after the page is connected: it sees the event too
    s = TeleopServer(robot, "127.0.0.1", 0, video=VideoConfig(enabled=False))
    s.run_in_thread()
    try:
        page = _operator_page(browser.new_context(), s.url)
        # the fault comes 4 s of simulated time in: on a loaded machine that is later on the wall clock
        assert _wait(lambda: "mocap_dropped" in robot.faults(), timeout=60.0)
        page.wait_for_function(
            "document.getElementById('warnings').textContent.includes('MOTION CAPTURE lost the body')", timeout=15000
        )
        assert _banner(page)[0] == "HOLD"
        colour = page.evaluate(
            "getComputedStyle(document.querySelector(\"#warnings span[data-code='mocap_dropped']\")).backgroundColor"
        )
        assert colour == "rgb(163, 18, 26)"  # a severe warning: on red
        page.wait_for_function("document.getElementById('log').textContent.includes('mocap_dropped')", timeout=5000)
        page.click("#release")
        assert _wait(lambda: s.lease_holder is None)
        page.wait_for_selector("#take:not([hidden])", timeout=5000)  # free again: the page offers it
        shot = page.screenshot()
        assert len(shot) > 5000
    finally:
        s.shutdown()


def _lean_on_right_hand(server: TeleopServer, force_n: float, seconds: float) -> None:
    """Something pushes on the right hand (a world-frame force where it holds things, in the simulator)."""
    import mujoco

    with server.robot.lock:
        sim = server.robot.sim
        site = int(mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_SITE, "right_grasp_site"))
        body = mujoco.mj_id2name(sim.model, mujoco.mjtObj.mjOBJ_BODY, int(sim.model.site_bodyid[site]))
        sim.push((0.0, 0.0, force_n), seconds, body=body, point_local=sim.model.site_pos[site].copy())


def _last_pulse(page: Any, side: str) -> Any:
    """What the emulated controller's haptic actuator was last asked (IWER keeps it)."""
    return page.evaluate(
        f"""() => {{ const a = window.__xr.controllers.{side}.inputSource.gamepad.hapticActuators[0];
            const k = Object.getOwnPropertySymbols(a)[0]; return a[k].lastPulse; }}"""
    )


def test_a_pressed_hand_shows_its_force_and_pulses_the_headsets_controller(server: TeleopServer, browser: Any) -> None:
    assert IWER.exists(), "run `npm ci --prefix tests/browser` (scripts/setup.sh does) for IWER"
    context = browser.new_context()
    context.add_init_script(path=str(IWER))
    context.add_init_script(XR_CAPTURE)  # the emulated Quest 3 and its two controllers
    page = _operator_page(context, server.url)
    assert page.inner_text("#t-force-r").endswith(" N")  # the estimate is shown from the start
    idle = float(page.inner_text("#t-force-r").split()[0])
    assert idle < 2.0  # nothing touches the hands yet
    _lean_on_right_hand(server, 12.0, 30.0)
    page.wait_for_function("parseFloat(document.getElementById('t-force-r').textContent) > 9", timeout=10000)
    time.sleep(1.5)  # settled (the estimate's time constant is 0.1 s; the arm rings a little after a touch)
    shown = float(page.inner_text("#t-force-r").split()[0])
    assert shown == pytest.approx(12.0, abs=2.0)
    assert float(page.inner_text("#t-force-l").split()[0]) < 2.0  # the other hand felt nothing
    bar = page.locator("#f-r").bounding_box()
    track = page.locator("#f-r").locator("..").bounding_box()
    assert bar is not None and track is not None
    assert bar["width"] / track["width"] == pytest.approx(shown / 30.0, abs=0.05)  # the bar: full at 30 N
    import io

    from PIL import Image

    # what the operator sees: the track's pixels are blue (#3b9be0) up to the force's share of 30 N;
    # the page redraws with each telemetry message, so the figure is read on both sides of the
    # screenshot and a pair that moved in between is taken again (once, on two busy cores, a
    # screenshot showed no bar at all beside a figure of 12.2 N read before it)
    for _ in range(10):
        before = page.inner_text("#t-force-r")
        png = page.locator("#f-r").locator("..").screenshot()
        if page.inner_text("#t-force-r") == before and before.endswith(" N"):
            break
    shown = float(before.split()[0])
    assert shown == pytest.approx(12.0, abs=2.0)
    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), float)
    blue_cols = ((img[..., 2] > 180) & (img[..., 0] < 110)).any(axis=0)
    assert blue_cols.mean() == pytest.approx(shown / 30.0, abs=0.06)
    # the headset: the right controller pulses with the force, capped; the left one does not
    page.wait_for_selector("#xr:not([hidden])", timeout=10000)
    page.click("#xr")
    page.wait_for_function("window.samavatar.xrInputs > 5", timeout=15000)
    assert _wait(lambda: _last_pulse(page, "right") is not None, timeout=5.0)
    pulse = _last_pulse(page, "right")
    assert pulse["value"] == pytest.approx(min(shown / 20.0, 0.6), abs=0.12) and 0 < pulse["duration"] <= 100
    assert _last_pulse(page, "left") is None
    t1 = pulse["startTime"]
    assert _wait(lambda: _last_pulse(page, "right")["startTime"] > t1, timeout=2.0)  # it keeps pulsing
    # the off switch (IWER's view of the session covers the page: the click is dispatched to the box)
    page.locator("#haptics").dispatch_event("click")
    assert not page.is_checked("#haptics")
    time.sleep(0.3)
    t2 = _last_pulse(page, "right")["startTime"]
    time.sleep(0.8)
    assert _last_pulse(page, "right")["startTime"] == t2
    context.close()
