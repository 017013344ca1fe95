"""Every command the README shows, run as a user types it, with its effect checked.

The README's shell blocks are read; every ``samavatar`` line must parse with the real
argument parser (so an option the README names exists) and must have an entry in
``RUNS`` below, which runs it and checks what it did. Where a command as written takes
minutes (the full validation, a 50-run sweep) the entry runs it with options that make it
short and says so; everything else runs exactly as written, in a scratch folder.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from samavatar.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def readme_commands() -> list[str]:
    """The commands of the README's ```bash blocks (comments and prompts stripped)."""
    out = []
    for lang, block in re.findall(r"```(\w*)\n(.*?)```", README, flags=re.S):
        for line in block.splitlines():
            if lang != "bash":  # a transcript: only its prompts are commands
                if not line.startswith("$ "):
                    continue
                line = line[2:]
            line = line.split("  #")[0].strip()
            if line and not line.startswith("#"):
                out.append(re.sub(r"\s+", " ", line))
    return out


def _cli(*args: str, cwd: Path, timeout: float = 300.0) -> subprocess.CompletedProcess[str]:
    exe = [sys.executable, "-m", "samavatar"]
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "osmesa")}
    env.pop("DISPLAY", None)
    return subprocess.run([*exe, *args], cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)


class Served:
    """`samavatar teleop ...` running in the background; its printed URL; Ctrl-C to stop."""

    def __init__(self, args: list[str], cwd: Path) -> None:
        env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "osmesa")}
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "samavatar", "teleop", *args],
            cwd=cwd,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=env,
        )
        self.lines: list[str] = []
        t0 = time.time()
        assert self.proc.stdout is not None
        while time.time() - t0 < 60.0:
            line = self.proc.stdout.readline()
            if not line:
                break
            self.lines.append(line)
            m = re.search(r"operator page at (\S+)", line)
            if m:
                self.url = m.group(1)
                return
        self.stop()
        raise AssertionError("teleop did not print its URL: " + "".join(self.lines))

    def ws_url(self, host: str = "127.0.0.1") -> str:
        m = re.match(r"(https?)://([^/]+):(\d+)/(\?token=(\S+))?", self.url)
        assert m, self.url
        scheme = "wss" if m.group(1) == "https" else "ws"
        q = f"?token={m.group(5)}" if m.group(5) else ""
        return f"{scheme}://{host}:{m.group(3)}/ws{q}"

    def stop(self) -> str:
        self.proc.send_signal(signal.SIGINT)
        try:
            rest, _ = self.proc.communicate(timeout=20.0)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            rest, _ = self.proc.communicate()
        assert self.proc.returncode == 0, "".join(self.lines) + (rest or "")
        return "".join(self.lines) + (rest or "")


def _telemetry(url: str, ssl: Any = None, hello: bool = False) -> dict[str, Any]:
    from websockets.sync.client import connect

    from samavatar.teleop.protocol import encode

    with connect(url, ssl=ssl, open_timeout=30.0) as ws:  # a loaded 2-core machine can be slow to start
        if hello:
            ws.send(encode("hello", role="operator", client="readme test"))
        t0 = time.time()
        while time.time() - t0 < 10.0:
            m = ws.recv(timeout=10.0)
            if isinstance(m, str) and json.loads(m)["type"] == "telemetry":
                return json.loads(m)  # type: ignore[no-any-return]
    raise AssertionError("no telemetry")


# ------------------------------------------------------------------- the runs


# As written `samavatar validate` flies 3 x 10 full flights (~6 min on 2 cores). One run here
# serves the README's `bash scripts/run.sh`, `samavatar validate` and `--fast` (the script execs
# `samavatar validate` with its arguments): the fast mode, one flight per controller, the output in
# the scratch folder. tests/test_validation.py checks the figures with more flights.


def run_validate(cwd: Path) -> None:
    out = subprocess.run(
        ["bash", str(ROOT / "scripts" / "run.sh"), "--fast", "--flights", "1", "--out", str(cwd / "runs/validation")],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert out.returncode == 0, out.stderr
    for row in ("RMS errors", "dji (n=1)", "proposed (n=1)", "ratio", "paper dji", "paper proposed", "max |a_c|"):
        assert row in out.stdout, row
    assert (cwd / "runs/validation/validation.png").stat().st_size > 10_000
    summary = json.loads((cwd / "runs/validation/validation.json").read_text())
    assert summary["world"] == "paper-rig"  # the main job runs in the calibrated rig
    assert summary["ratio"]["theta_deg"] < 1.0  # and the proposed controller wins in pitch
    assert "paper ratio" in (cwd / "runs/validation/table.txt").read_text()
    for name in ("dji", "proposed", "whole_body"):
        assert (cwd / f"runs/validation/{name}.mcap").stat().st_size > 10_000


# One run serves `samavatar validate --json` and `--world ideal`: the JSON form, in the ideal world.


def run_validate_json(cwd: Path) -> None:
    out = _cli("validate", "--world", "ideal", "--fast", "--flights", "1", "--json", "--no-output", cwd=cwd)
    assert out.returncode == 0, out.stderr
    s = json.loads(out.stdout)  # stdout is the JSON object alone
    need = {"world", "flights", "dji", "proposed", "whole_body", "dji_sd", "proposed_sd", "ratio", "paper"}
    assert need | {"max_counterweight_accel_m_s2", "sim_seconds", "wall_seconds"} <= set(s)
    assert s["world"] == "ideal" and s["flights"] == 1
    assert s["ratio"]["theta_deg"] < 0.4  # the feedforward cancels most of the CoM torque
    assert s["dji"]["phi_deg"] < 0.1  # no turbulence: roll barely moves
    assert abs(s["offsets"]["dji"]["pz_offset_m"]) < 0.005  # no compensation mismatch
    assert not (cwd / "runs").exists()  # --no-output


def run_validate_sensitivity(cwd: Path) -> None:  # 6 x 6 full flights as written; 1 fast flight each here
    out = _cli("validate", "--sensitivity", "--fast", "--flights", "1", cwd=cwd)
    assert out.returncode == 0, out.stderr
    r = json.loads((cwd / "runs/validation/sensitivity.json").read_text())
    cases = {c["case"]: c for c in r["cases"]}
    assert len(cases) == 6 and "knows half the CoM error" in out.stdout and "whole-body" in out.stdout
    assert r["modes"] == ["proposed", "whole_body"]
    # the whole-body law beats DJI alone on pitch with an integrating A3 and with its copy of
    # b_Phi off by a half either way; the paper's law loses to DJI with the integrator
    for name in ("A3 inner loop PI (1 /s)", "b_Phi model -50 %", "b_Phi model +50 %"):
        assert cases[name]["ratios"]["whole_body"]["ratio"]["theta_deg"] < 1.0, name
    assert cases["A3 inner loop PI (1 /s)"]["ratios"]["proposed"]["ratio"]["theta_deg"] > 1.0
    # knowing the build's CoM error is worth a lot: the pitch ratio drops
    assert cases["knows the CoM error"]["ratio"]["theta_deg"] < 0.8 * cases["as calibrated"]["ratio"]["theta_deg"]
    # an integrating A3 helps the DJI baseline itself
    assert cases["A3 inner loop PI (1 /s)"]["dji"]["theta_deg"] < cases["as calibrated"]["dji"]["theta_deg"]
    assert (cwd / "runs/validation/sensitivity.png").stat().st_size > 10_000


def run_validate_push(cwd: Path) -> None:  # the full ramp and hold as written; the fast profile here
    out = _cli("validate", "--experiment", "push", "--fast", cwd=cwd)
    assert out.returncode == 0, out.stderr
    assert "peak tilt whole-body / proposed" in out.stdout
    r = json.loads((cwd / "runs/validation/push.json").read_text())
    assert r["world"] == "paper-rig" and set(r["controllers"]) == {"dji", "proposed", "whole_body"}
    wb = r["controllers"]["whole_body"]
    assert wb["true_force_hold_n"] > 10.0  # the hand really pressed
    assert wb["estimate_within_bound"], wb  # within 10 % (or 1 N) of MuJoCo's contact force
    assert wb["estimate_time_constant_s"] <= 0.3
    assert r["tilt_ratio_whole_body_proposed"] <= 0.5  # whole-body leans at most half as much
    assert (cwd / "runs/validation/push.png").stat().st_size > 10_000


def run_worlds(cwd: Path) -> None:
    out = _cli("worlds", cwd=cwd)
    assert out.returncode == 0 and "ideal" in out.stdout and "paper-rig" in out.stdout
    out = _cli("worlds", "paper-rig", cwd=cwd)
    assert "made_by: samavatar calibrate" in out.stdout
    assert "compensation.counterweight_error_kg = " in out.stdout and "(real counterweight" in out.stdout
    bad = _cli("worlds", "mars", cwd=cwd)
    assert bad.returncode == 2 and "no such world" in bad.stderr


def run_validate_sweep(cwd: Path) -> None:  # 9 full flights as written; 9 fast ones here
    out = _cli("validate", "--sweep", "--fast", cwd=cwd)
    assert out.returncode == 0, out.stderr
    assert out.stdout.count("the baseline") == 9 and "all cases beat the baseline" in out.stdout
    d = cwd / "runs/validation"
    assert (d / "sweep.png").stat().st_size > 10_000 and "mass x0.80" in (d / "sweep.txt").read_text()
    result = json.loads((d / "sweep.json").read_text())
    assert len(result["cases"]) == 8
    assert result["all_beat_baseline"], result["cases"]  # the controller wins with its model 20 % off


def run_teleop_rig(cwd: Path) -> None:
    s = Served(["--scene", "rig", "--port", "0", "--no-video"], cwd)
    try:
        assert s.url.startswith("http://127.0.0.1:") and "controller proposed" in s.lines[-1]
        t = _telemetry(s.ws_url(), hello=True)
        assert t["mode"] in ("flying", "hold") and t["lease"] is True
    finally:
        s.stop()


def run_openssl(cwd: Path) -> None:
    cmd = next(c for c in readme_commands() if c.startswith("openssl "))
    subprocess.run(cmd, shell=True, cwd=cwd, check=True, capture_output=True, timeout=60)
    assert (cwd / "c.pem").exists() and (cwd / "k.pem").exists()


def run_teleop_lan(cwd: Path) -> None:
    import ssl

    run_openssl(cwd)
    s = Served(["--host", "0.0.0.0", "--cert", "c.pem", "--key", "k.pem", "--port", "0", "--no-video"], cwd)
    try:
        assert s.url.startswith("https://") and "?token=" in s.url  # this machine's name, with the token
        ctx = ssl.create_default_context()
        ctx.check_hostname, ctx.verify_mode = False, ssl.CERT_NONE
        try:
            assert _telemetry(s.ws_url(), ssl=ctx)["mode"] in ("flying", "hold")
        except Exception as exc:
            # In 2 of 5 clean-clone CI runs (never alone, here or in that clone) the first WSS
            # connection after start-up was closed before any HTTP response, with nothing in the
            # server's output. Not understood: said out loud, and tried once more - a server
            # that cannot be reached a second time fails the test.
            import warnings

            warnings.warn(f"first WSS connection to a fresh LAN server failed: {exc!r}", stacklevel=1)
            time.sleep(1.0)
            try:
                assert _telemetry(s.ws_url(), ssl=ctx)["mode"] in ("flying", "hold")
            except Exception as again:  # say what the server said
                raise AssertionError(f"{again!r} (twice); the server printed:\n{s.stop()}") from again
        with pytest.raises(Exception, match="401"):
            _telemetry(s.ws_url().split("?")[0], ssl=ctx)
    finally:
        if s.proc.poll() is None:
            s.stop()


def run_record_and_replay(cwd: Path) -> None:
    from samavatar.teleop.client import OperatorClient

    s = Served(["--record", "runs/session.jsonl", "--port", "0", "--no-video"], cwd)
    try:
        with OperatorClient(s.ws_url()) as op:
            op.move_hand("right", (0.0, 0.1, 0.0), seconds=1.0)
    finally:
        s.stop()
    recorded = (cwd / "runs/session.jsonl").read_text().splitlines()
    assert len(recorded) >= 40
    s = Served(["--port", "0", "--no-video"], cwd)
    try:
        out = _cli("replay", "runs/session.jsonl", "--url", s.ws_url(), cwd=cwd)
        assert out.returncode == 0, out.stderr
        n = int(re.search(r"replayed (\d+) messages", out.stdout).group(1))  # type: ignore[union-attr]
        assert n == len(recorded)
    finally:
        s.stop()


def run_teleop_task(name: str) -> Callable[[Path], None]:
    def run(cwd: Path) -> None:
        s = Served(["--scene", name, "--port", "0", "--no-video"], cwd)
        try:
            t = _telemetry(s.ws_url())
            assert t["task"]["name"] == name and t["task"]["success"] is False
        finally:
            s.stop()

    return run


def run_teleop_scale_pose(cwd: Path) -> None:
    from samavatar.teleop.client import OperatorClient

    moved = {}
    for scale in ("1", "0.5"):
        s = Served(["--scale", scale, "--arm-task", "pose", "--port", "0", "--no-video"], cwd)
        try:
            assert "arm task pose" in s.lines[-1] and f"hand scale {scale}" in s.lines[-1]
            with OperatorClient(s.ws_url()) as op:
                start = op.telemetry()["hand_targets_B"][1][2]
                op.move_hand("right", (0.0, 0.08, 0.0), seconds=1.0)  # 8 cm up
                op.hold_for(0.5)
                moved[scale] = op.telemetry()["hand_targets_B"][1][2] - start
        finally:
            s.stop()
    assert moved["1"] == pytest.approx(0.08, abs=0.01)
    assert moved["0.5"] == pytest.approx(moved["1"] / 2, abs=0.006)  # half the hand motion


def run_tasks_all(cwd: Path) -> None:
    # As written the five scripted operators run ~100 s here; tests/test_tasks.py runs each of them
    # to success. Here: the same command for all five, with the referee alone and a short timeout.
    out = _cli("tasks", "run", "all", "--seed", "3", "--operator", "none", "--timeout", "0.5", cwd=cwd)
    assert out.returncode == 1, out.stdout + out.stderr  # doing nothing fails every task
    lines = out.stdout.splitlines()
    assert [line.split()[0] for line in lines] == ["debris", "retrieval", "reconnection", "securing", "power"]
    assert all("peak tilt" in line and "tether" in line for line in lines)


def run_tasks_video(cwd: Path) -> None:
    # As written: the scripted task (~20 s) and a minute of rendering; tests/test_tasks.py runs the
    # task to success. Here the same video path for 2 s of the scene with the referee alone.
    args = ("tasks", "run", "power", "--video", "runs/power.mp4", "--operator", "none", "--timeout", "2")
    out = _cli(*args, cwd=cwd, timeout=600)
    assert out.returncode == 1, out.stdout + out.stderr  # nobody did the task
    video = (cwd / "runs/power.mp4").read_bytes()
    assert video[4:8] == b"ftyp" and len(video) > 10_000


def run_tasks_none(cwd: Path) -> None:  # the 60 s timeout as written; 2 s here
    out = _cli("tasks", "run", "debris", "--operator", "none", "--timeout", "2", cwd=cwd)
    assert out.returncode == 1 and "fail" in out.stdout and "failed: debris" in out.stderr


def run_tasks_sweep(cwd: Path) -> None:  # 150 scripted runs as written (~90 min on 2 cores); 5 idle short ones here
    out = _cli("tasks", "sweep", "all", "--seeds", "0", "--operator", "none", "--timeout", "0.5", cwd=cwd)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0].startswith("task") and len(lines) == 6 and all("0/1" in line for line in lines[1:])


def run_tasks_sweep_whole_body(cwd: Path) -> None:  # 50 scripted runs as written; 5 idle short ones here
    args = ("tasks", "sweep", "all", "--seeds", "0", "--operator", "none", "--timeout", "0.5", "--json")
    out = _cli(*args, "--controller", "whole-body", cwd=cwd)
    assert out.returncode == 0, out.stderr
    r = json.loads(out.stdout)
    assert set(r) == {"debris", "retrieval", "reconnection", "securing", "power"}
    assert all(v["controller"] == "whole-body" and v["runs"] == 1 for v in r.values())
    bad = _cli("tasks", "run", "debris", "--controller", "pid", cwd=cwd)
    assert bad.returncode == 2 and "invalid choice: 'pid'" in bad.stderr


def run_sim(cwd: Path) -> None:
    out = _cli("sim", "--scene", "rig", "--duration", "10", cwd=cwd)
    assert out.returncode == 0 and "tether tension" in out.stdout and "MuJoCo warnings  none" in out.stdout
    from samavatar.sim.native import available

    assert ("inner loops      C, in the physics step" in out.stdout) == available(verbose=False)


def run_sim_json(cwd: Path) -> None:
    s = json.loads(_cli("sim", "--scene", "rig", "--duration", "10", "--json", cwd=cwd).stdout)
    assert s["tether_tension_n"] == pytest.approx(s["expected_tether_n"], rel=0.05)
    assert isinstance(s["native"], bool)


def run_sim_log(cwd: Path) -> None:
    out = _cli("sim", "--scene", "crane", "--log", "runs/crane.mcap", cwd=cwd)
    assert out.returncode == 0, out.stderr
    from samavatar.record.log import read_log

    log = read_log(cwd / "runs/crane.mcap")
    assert len(log.t_s) >= 900  # 10 s at 100 Hz
    from mcap.reader import make_reader

    with (cwd / "runs/crane.mcap").open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics is not None
    counts = {c.topic: summary.statistics.channel_message_counts[c.id] for c in summary.channels.values()}
    assert counts["/tf"] >= 900 and counts["/robot_model"] == 1 and counts["/left_eye/compressed"] >= 45  # 5 Hz


def run_sim_foxglove(cwd: Path) -> None:  # 60 s as written; 4 s here, a viewer connects and sees the frames
    import json as _json

    from websockets.sync.client import connect

    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "osmesa")}
    args = ["sim", "--duration", "4", "--foxglove", "--foxglove-port", "0", "--quiet"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "samavatar", *args], cwd=cwd, stderr=subprocess.PIPE, text=True, env=env
    )
    try:
        assert proc.stderr is not None
        line = proc.stderr.readline()
        m = re.search(r"open connection (ws://\S+)", line)
        assert m, line
        with connect(m.group(1), subprotocols=["foxglove.sdk.v1"]) as ws:
            topics: set[str] = set()
            while not {"/tf", "/robot_model", "/samavatar/tick"} <= topics:  # else the recv times out
                msg = ws.recv(timeout=10.0)
                if isinstance(msg, str) and _json.loads(msg)["op"] == "advertise":
                    topics |= {c["topic"] for c in _json.loads(msg)["channels"]}
        assert proc.wait(timeout=60) == 0
    finally:
        proc.kill()


def run_sim_ros2_log(cwd: Path) -> None:  # 10 s as written; 1 s here
    out = _cli("sim", "--log-ros2", "runs/rig_bag", "--duration", "1", cwd=cwd)
    assert out.returncode == 0, out.stderr
    from rosbags.rosbag2 import Reader

    with Reader(cwd / "runs/rig_bag") as bag:
        counts = {c.topic: c.msgcount for c in bag.connections}
    assert (
        counts["/tf"] == counts["/joint_states"] == 100
        and counts["/zed/zed_node/left/color/rect/image/compressed"] == 5
    )


def run_sim_ros2(cwd: Path) -> None:  # 60 s as written; 3 s here, through a router on a free port
    import socket
    import threading

    import zenoh

    from samavatar.ros2 import rmw_zenoh as rz

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        endpoint = f"tcp/127.0.0.1:{s.getsockname()[1]}"
    router = zenoh.open(rz.session_config("router", listen=endpoint))
    seen: set[str] = set()
    lock = threading.Lock()

    def on_data(sample: zenoh.Sample) -> None:
        with lock:
            seen.add(str(sample.key_expr).split("/")[1])

    try:
        client = zenoh.open(rz.session_config("client", connect=endpoint))
        client.declare_subscriber("0/**", on_data)
        out = _cli("sim", "--duration", "3", "--ros2", "--ros2-router", endpoint, "--quiet", cwd=cwd)
        client.close()
    finally:
        router.close()
    assert out.returncode == 0, out.stderr
    assert {"tf", "joint_states", "clock", "mocap"} <= seen, seen


def run_sim_springs(cwd: Path) -> None:
    out = _cli("sim", "--generator", "springs", cwd=cwd)
    assert out.returncode == 0 and "tether tension" in out.stdout


def run_sim_export(cwd: Path) -> None:
    out = _cli("sim", "--export", "DIR", cwd=cwd)
    files = out.stdout.split()
    assert out.returncode == 0 and files and all(Path(cwd / f).exists() for f in files)
    import mujoco

    assert mujoco.MjModel.from_xml_path(str(cwd / next(f for f in files if f.endswith("scene_rig.xml")))).nbody > 10


def run_export_urdf(cwd: Path) -> None:
    out = _cli("export", "--urdf", "DIR", cwd=cwd)
    assert out.returncode == 0 and out.stdout.strip() == str(Path("DIR") / "sam_a.urdf")
    import yourdfpy

    u = yourdfpy.URDF.load(str(cwd / "DIR" / "sam_a.urdf"))
    assert len(u.actuated_joint_names) == 12 and "left_camera_optical_frame" in u.link_map


def run_view(cwd: Path) -> None:  # no display here: it must say so and fail cleanly
    out = _cli("view", "--scene", "rig", cwd=cwd)
    assert out.returncode == 3 and "no display" in out.stderr


def run_model(cwd: Path) -> None:
    out = _cli("model", cwd=cwd)
    assert out.returncode == 0 and "hover thrust" in out.stdout and "% of" in out.stdout


def run_faults_list(cwd: Path) -> None:
    out = _cli("faults", "list", cwd=cwd)
    assert out.returncode == 0 and "rotor_out" in out.stdout and "link_flooded" in out.stdout


def run_faults_all(cwd: Path) -> None:
    # As written each flight goes on 3 s after its fault; here the JSON form with 1.6 s (the
    # slowest detection, a jammed counterweight during the operator's dip, comes at 1.5 s)
    out = _cli("faults", "run", "all", "--json", "--after", "1.6", cwd=cwd, timeout=900)
    assert out.returncode == 0, out.stderr
    r = json.loads(out.stdout)
    from samavatar.sim.faults import FAULT_NAMES

    assert list(r) == list(FAULT_NAMES)
    for name, row in r.items():
        assert row["detected"] and row["survived"] and row["unsafe_commands"] == 0, (name, row)
        assert {"detect_s", "reaction", "max_tilt_deg", "max_radial_m"} <= set(row)
        bound = 0.5 if name.startswith("link") else 0.3 if name.startswith(("rotor", "esc")) else None
        if name.startswith(("mocap", "gyro", "encoder", "ahrs")):
            bound = 0.1
        if bound is not None:
            assert row["detect_s"] <= bound, (name, row["detect_s"])


def run_faults_none(cwd: Path) -> None:
    out = _cli("faults", "run", "none", cwd=cwd)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "none" in out.stdout and "false alarms" not in out.stdout


def run_sim_fault(cwd: Path) -> None:
    s = json.loads(_cli("sim", "--duration", "6", "--fault", "rotor_out:2@3", "--json", cwd=cwd).stdout)
    assert s["max_tilt_deg"] > 1.0  # the hold controller knows nothing of it: the robot tilts
    bad = _cli("sim", "--fault", "rotor_out:9@3", cwd=cwd)
    assert bad.returncode == 2 and "target must be in 0..5" in bad.stderr


def run_tasks_fault(cwd: Path) -> None:
    out = _cli(
        "tasks",
        "run",
        "retrieval",
        "--fault",
        "finger_caught:0@2",
        "--log",
        "runs/retrieval.mcap",
        "--timeout",
        "10",
        "--json",
        cwd=cwd,
    )
    r = json.loads(out.stdout)["retrieval"]
    assert "hand_stuck_left" in r["faults_seen"] and not r["success"]  # the left hand could not close
    from samavatar.record.log import read_log

    assert len(read_log(cwd / "runs/retrieval.mcap").t_s) >= 900


def run_teleop_fault(cwd: Path) -> None:  # the fault 20 s in as written; 1 s in here
    s = Served(["--fault", "mocap_dropped@1+2", "--log", "runs/teleop.mcap", "--port", "0", "--no-video"], cwd)
    try:
        t0 = time.time()
        while time.time() - t0 < 20.0:
            t = _telemetry(s.ws_url())
            if "mocap_dropped" in t["faults"]:
                assert t["mode"] == "hold" and "mocap_dropped" in t["warnings"]
                break
        else:
            raise AssertionError("the page was never told")
    finally:
        s.stop()
    from samavatar.record.log import read_log

    assert len(read_log(cwd / "runs/teleop.mcap").t_s) > 100


RUNS: dict[str, Callable[[Path], None]] = {
    "bash scripts/run.sh": run_validate,
    "samavatar validate": run_validate,
    "samavatar validate --fast": run_validate,
    "samavatar validate --json": run_validate_json,
    "samavatar validate --world ideal": run_validate_json,
    "samavatar validate --sweep": run_validate_sweep,
    "samavatar validate --sensitivity": run_validate_sensitivity,
    "samavatar validate --experiment push": run_validate_push,
    "samavatar worlds": run_worlds,
    "samavatar worlds paper-rig": run_worlds,
    "samavatar teleop --scene rig": run_teleop_rig,
    "samavatar teleop --host 0.0.0.0 --cert c.pem --key k.pem": run_teleop_lan,
    "samavatar teleop --record runs/session.jsonl": run_record_and_replay,
    "samavatar replay runs/session.jsonl --url ws://127.0.0.1:8765/ws": run_record_and_replay,
    "samavatar teleop --scale 0.5 --arm-task pose": run_teleop_scale_pose,
    "samavatar tasks run all --seed 3": run_tasks_all,
    "samavatar tasks run power --video runs/power.mp4": run_tasks_video,
    "samavatar tasks run debris --operator none": run_tasks_none,
    "samavatar tasks sweep all --seeds 0-29": run_tasks_sweep,
    "samavatar tasks sweep all --seeds 0-9 --controller whole-body": run_tasks_sweep_whole_body,
    "samavatar teleop --scene power": run_teleop_task("power"),
    "samavatar faults list": run_faults_list,
    "samavatar faults run all": run_faults_all,
    "samavatar faults run all --json": run_faults_all,
    "samavatar faults run none": run_faults_none,
    "samavatar sim --duration 6 --fault rotor_out:2@3": run_sim_fault,
    "samavatar tasks run retrieval --fault finger_caught:0@2 --log runs/retrieval.mcap": run_tasks_fault,
    "samavatar teleop --fault mocap_dropped@20+2 --log runs/teleop.mcap": run_teleop_fault,
    "samavatar sim --scene rig --duration 10": run_sim,
    "samavatar sim --scene rig --duration 10 --json": run_sim_json,
    "samavatar sim --scene crane --log runs/crane.mcap": run_sim_log,
    "samavatar sim --duration 60 --foxglove": run_sim_foxglove,
    "samavatar sim --log-ros2 runs/rig_bag": run_sim_ros2_log,
    "samavatar sim --duration 60 --ros2": run_sim_ros2,
    "samavatar sim --generator springs": run_sim_springs,
    "samavatar sim --export DIR": run_sim_export,
    "samavatar export --urdf DIR": run_export_urdf,
    "samavatar view --scene rig": run_view,
    "samavatar model": run_model,
}
SKIPPED = {  # commands of the README that a test of its own runs
    "bash scripts/test.sh": "CI's own command (.ci/run): it runs this suite",
    "samavatar calibrate": "~3 min as written; tests/test_calibration.py runs its fast mode and checks the output",
    "samavatar ros2 router": "tests/test_ros2_sil.py runs the three, each in its own process (router on a free port)",
    "samavatar ros2 sim --scene rig": "tests/test_ros2_sil.py: flown by ros2 onboard, killed under it, figures checked",
    "samavatar ros2 onboard": "tests/test_ros2_sil.py: flies the fast validation over ROS 2, then is killed mid-flight",
}


def _runners() -> Iterator[tuple[str, Callable[[Path], None]]]:
    seen: set[Callable[[Path], None]] = set()
    for cmd, fn in RUNS.items():
        if fn not in seen:
            seen.add(fn)
            yield cmd, fn


def test_every_readme_command_exists_and_has_a_run() -> None:
    commands = readme_commands()
    assert len(commands) >= 20
    parser = build_parser()
    for cmd in commands:
        if cmd.startswith("samavatar "):
            parser.parse_args(cmd.split()[1:])  # an option the README names must exist (SystemExit if not)
        if cmd.startswith(("samavatar ", "bash ")):
            assert cmd in RUNS or cmd in SKIPPED, f"README command without a test: {cmd}"
    for cmd in RUNS:
        assert cmd in commands or cmd == "bash scripts/run.sh --fast", f"RUNS names a command the README lacks: {cmd}"


def test_teleop_starts_every_task_scene(tmp_path: Path) -> None:
    for name in ("debris", "retrieval", "reconnection", "securing"):  # power: its own README line
        run_teleop_task(name)(tmp_path)


@pytest.mark.parametrize(("cmd", "run"), list(_runners()), ids=[c for c, _ in _runners()])
def test_readme_command(cmd: str, run: Callable[[Path], None], tmp_path: Path) -> None:
    run(tmp_path)
