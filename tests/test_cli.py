"""`samavatar model`, as a user runs it."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import pytest

from samavatar.cli import main
from samavatar.params import DEFAULT_ROBOT, G


def _run_json(capsys: pytest.CaptureFixture[str], *args: str) -> dict[str, object]:
    assert main(["model", "--json", *args]) == 0
    return json.loads(capsys.readouterr().out)  # type: ignore[no-any-return]


def test_model_json_contract(capsys: pytest.CaptureFixture[str]) -> None:
    s = _run_json(capsys)
    for key in ("total_mass_kg", "tether_force_n", "hover_thrust_n", "hover_thrust_fraction", "com_home_B"):
        assert key in s
    assert s["total_mass_kg"] == pytest.approx(24.0, abs=0.5)
    assert s["tether_force_n"] == pytest.approx(15 * G, rel=1e-6)
    assert s["hover_thrust_n"] == pytest.approx((DEFAULT_ROBOT.total_mass_kg - 15) * G, rel=1e-4)
    assert s["hover_thrust_fraction"] == pytest.approx(0.27, abs=0.015)
    com = s["com_home_B"]
    assert isinstance(com, list) and len(com) == 3 and all(isinstance(x, float) for x in com)


def test_model_untethered_without_rod(capsys: pytest.CaptureFixture[str]) -> None:
    s = _run_json(capsys, "--no-rod", "--untethered")
    assert s["rod_mass_kg"] == 0.0 and s["tether_force_n"] == 0.0
    assert s["hover_thrust_n"] == pytest.approx(DEFAULT_ROBOT.mass_without_rod_kg * G, rel=1e-4)


def test_model_text(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["model"]) == 0
    out = capsys.readouterr().out
    for needle in ("total", "CoM c", "inertia I_O'", "reach", "hover thrust", "% of"):
        assert needle in out


def test_console_script_runs() -> None:
    exe = shutil.which("samavatar")
    cmd = [exe] if exe else [sys.executable, "-m", "samavatar"]
    out = subprocess.run([*cmd, "model", "--json"], check=True, capture_output=True, text=True).stdout
    assert json.loads(out)["hover_thrust_fraction"] > 0.0


def test_bad_argument_is_a_clear_error() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "samavatar", "model", "--pose", "bogus"], capture_output=True, text=True
    )
    assert out.returncode == 2 and "invalid choice" in out.stderr


def test_tasks_run_json_is_keyed_by_task(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["tasks", "run", "all", "--operator", "none", "--timeout", "0.3", "--json"]) == 1  # all fail
    out = json.loads(capsys.readouterr().out)
    assert list(out) == ["debris", "retrieval", "reconnection", "securing", "power"]
    for r in out.values():
        assert r["success"] is False and isinstance(r["duration_s"], float)


def test_tasks_sweep_reports_the_rate_per_task(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["tasks", "sweep", "power", "--seeds", "0,2", "--operator", "none", "--timeout", "0.3", "--jobs", "1"]
    assert main([*args, "--json"]) == 0
    r = json.loads(capsys.readouterr().out)["power"]
    assert r["runs"] == 2 and r["successes"] == 0 and r["success_rate"] == 0.0 and r["failed_seeds"] == [0, 2]
    lo, hi = r["tether_tension_range_n"]
    assert 100.0 < lo <= hi < 200.0
    assert main([*args, "--quiet"]) == 0
    assert "power" in capsys.readouterr().out.splitlines()[1]


def test_seeds_are_parsed_and_bad_ones_named() -> None:
    from samavatar.cli.options import parse_seeds

    assert parse_seeds("0-3") == [0, 1, 2, 3]
    assert parse_seeds("5, 1-2,2") == [5, 1, 2]
    for bad in ("3-1", "x", "-2", ""):
        with pytest.raises(ValueError, match="--seeds"):
            parse_seeds(bad)


def test_every_option_says_what_it_does_and_its_default() -> None:
    import argparse

    from samavatar.cli import build_parser

    def parsers(p: argparse.ArgumentParser) -> list[argparse.ArgumentParser]:
        out = [p]
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                for sub in a.choices.values():
                    out += parsers(sub)
        return out

    for p in parsers(build_parser()):
        text = p.format_help().split("options:", 1)[1]  # the options, not the usage line
        for a in p._actions:
            if isinstance(a, (argparse._HelpAction, argparse._VersionAction, argparse._SubParsersAction)):
                continue
            assert a.help, f"{p.prog} {a.dest}: no help text"
            if a.option_strings and not isinstance(a, argparse._StoreTrueAction):
                entry = text.split(a.option_strings[-1], 1)[1].split("\n  -", 1)[0]
                assert "(default:" in entry, (p.prog, a.dest)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["sim", "--duration", "1e308x"], "--duration"),
        (["sim", "--duration", "-1"], "--duration"),
        (["teleop", "--port", "70000"], "--port"),
        (["teleop", "--video-width", "320", "--video-height", "240", "--no-video"], "16:9"),
        (["teleop", "--scale", "0"], "--scale"),
    ],
)
def test_bad_options_are_named_and_nothing_starts(args: list[str], needle: str) -> None:
    out = subprocess.run([sys.executable, "-m", "samavatar", *args], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and needle in out.stderr and "Traceback" not in out.stderr, out.stderr
