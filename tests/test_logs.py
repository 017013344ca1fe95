"""Logs that survive a crash: a killed run reads back to within a second of its end; teleop logs too."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from samavatar.record.log import read_log


def test_a_killed_logging_run_keeps_all_but_the_last_second(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    proc = subprocess.Popen(
        [sys.executable, "-m", "samavatar", "sim", "--duration", "600", "--log", str(path)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    assert proc.stderr is not None
    seen, t_seen, t0 = b"", 0.0, time.time()
    try:
        while t_seen < 4.0:  # the progress bar says how far the simulation is
            chunk = os.read(proc.stderr.fileno(), 4096)
            assert chunk, f"the run ended early: {seen[-500:]!r}"
            seen += chunk
            times = re.findall(rb"t=\s*([0-9.]+)s", seen)
            t_seen = float(times[-1]) if times else 0.0
            assert time.time() - t0 < 120.0
        proc.send_signal(signal.SIGKILL)  # at once: the run is at t_seen or a few ms past it
    finally:
        proc.kill()
        proc.wait()
    log = read_log(path)
    assert log.meta.get("truncated") is True and log.meta["scene"] == "rig"
    assert log.t_s[-1] >= t_seen - 1.0, f"read back to {log.t_s[-1]:.2f} s of {t_seen:.2f} s"
    np.testing.assert_allclose(np.diff(log.t_s), 0.01, atol=1e-9)  # every row up to there, in order
    assert np.all(np.isfinite(log["p_W"]))


def test_a_finished_log_reads_whole(tmp_path: Path) -> None:
    from samavatar.cli import main

    path = tmp_path / "whole.mcap"
    assert main(["sim", "--duration", "1", "--log", str(path), "--quiet"]) == 0
    log = read_log(path)
    assert "truncated" not in log.meta and len(log.t_s) == 100


def test_teleop_robot_logs_every_tick(tmp_path: Path) -> None:
    from samavatar.teleop.side import RobotSide

    robot = RobotSide("rig")
    path = tmp_path / "teleop.mcap"
    robot.start_log(path, {"who": "test"})
    for _ in range(50):
        robot.tick()
    robot.close_log()
    log = read_log(path)
    assert len(log.t_s) == 50 and log.meta["who"] == "test"
    np.testing.assert_allclose(log["p_W"][-1], robot.sim.truth().p_W)
