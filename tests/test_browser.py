"""The operator page in a real browser: headless Chromium (Debian) driven by Playwright.

Desktop: the page connects, keyboard input moves the simulated hand, stereo frames arrive.
WebXR: IWER (npm, test-only) emulates a Quest-class headset inside the page; its right
controller, with the grip held, moves the simulated right hand; both eyes get drawn.
"""

from __future__ import annotations

import shutil
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from samavatar.teleop.server import RobotSide, TeleopServer, VideoConfig

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
IWER = Path(__file__).parent / "browser" / "node_modules" / "iwer" / "build" / "iwer.min.js"
ARGS = [
    "--headless=new",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--use-gl=swiftshader",
    "--enable-unsafe-swiftshader",
]


@pytest.fixture
def server() -> Iterator[TeleopServer]:
    s = TeleopServer(RobotSide("rig"), "127.0.0.1", 0, video=VideoConfig(width=80, height=60, fps=8.0))
    s.run_in_thread()
    yield s
    s.shutdown()


@pytest.fixture
def browser() -> Iterator[object]:
    from playwright.sync_api import sync_playwright

    assert Path(CHROMIUM).exists(), "Debian's chromium is needed (apt-get install chromium)"
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


def _right_target(server: TeleopServer) -> np.ndarray:
    with server.robot.lock:
        return np.array(server.robot.stack.planner.ref.hand_targets_B[1])


def test_desktop_page_drives_the_robot_and_shows_video(server: TeleopServer, browser) -> None:  # type: ignore[no-untyped-def]
    page = browser.new_page()
    page.goto(server.url)
    page.wait_for_function(
        "window.samavatar && window.samavatar.telemetry && window.samavatar.role === 'operator'", timeout=15000
    )
    start = _right_target(server)
    page.keyboard.down("KeyU")  # the right hand up, the grip held while the key is down
    time.sleep(1.2)
    page.keyboard.up("KeyU")
    time.sleep(0.2)
    moved = _right_target(server) - start
    assert moved[2] > 0.05, moved
    page.wait_for_function("window.samavatar.frames >= 3", timeout=15000)
    assert page.evaluate("window.samavatar.lastFrameAgeMs") is not None
    assert "flying" in page.inner_text("#t-mode")
    page.click("#estop")
    page.wait_for_function("window.samavatar.telemetry.mode === 'estop'", timeout=5000)


def test_webxr_headset_moves_the_hands(server: TeleopServer, browser) -> None:  # type: ignore[no-untyped-def]
    assert IWER.exists(), "run `npm ci --prefix tests/browser` (scripts/setup.sh does) for IWER"
    context = browser.new_context()
    context.add_init_script(path=str(IWER))
    context.add_init_script(
        "window.__xr = new IWER.XRDevice(IWER.metaQuest3); window.__xr.installRuntime({forceInstall: true});"
        "window.__xr.controllers.right.position.set(0.2, 1.0, -0.3);"
        "window.__xr.controllers.left.position.set(-0.2, 1.0, -0.3);"
    )
    page = context.new_page()
    page.goto(server.url)
    page.wait_for_function("window.samavatar && window.samavatar.role === 'operator'", timeout=15000)
    page.wait_for_selector("#xr:not([hidden])", timeout=10000)
    page.click("#xr")  # a user gesture starts the immersive session
    page.wait_for_function("(window.samavatar.xrInputs || 0) > 5", timeout=15000)
    start = _right_target(server)
    page.evaluate("window.__xr.controllers.right.updateButtonValue('squeeze', 1.0)")
    for i in range(1, 21):  # lift the controller 10 cm over ~1 s
        page.evaluate(f"window.__xr.controllers.right.position.set(0.2, {1.0 + 0.005 * i}, -0.3)")
        time.sleep(0.05)
    time.sleep(0.6)
    moved = _right_target(server) - start
    assert moved[2] > 0.05, moved
    page.wait_for_function("(window.samavatar.xrFrames || 0) > 10 && window.samavatar.frames > 0", timeout=15000)


def test_a_task_scene_shows_what_the_referee_sees(browser) -> None:  # type: ignore[no-untyped-def]
    from samavatar.cli import robot_side_for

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
