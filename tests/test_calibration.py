"""`samavatar calibrate`: the identification experiments find what the world holds, the fit moves
its parameters toward the paper's DJI row, and the shipped paper-rig world is the fit's output."""

from __future__ import annotations

import contextlib
import io
import json
import math
from pathlib import Path

import pytest

from samavatar.cli import main
from samavatar.experiments.calibration import (
    FIT,
    PREDICTED,
    PRIORS,
    TOLERANCE,
    Settings,
    experiments,
    prior_world,
    step_response,
)
from samavatar.experiments.validation import METRICS, PAPER
from samavatar.params import DEFAULT_ROBOT
from samavatar.sim.realism import load_world

# one test process runs the module (pytest-xdist): its module fixture is computed once
pytestmark = pytest.mark.xdist_group("calibration")


def start_params(history: list[dict]) -> dict:  # type: ignore[type-arg]
    return history[0]["parameters"]  # type: ignore[no-any-return]


@pytest.fixture(scope="module")
def fast_calibration(tmp_path_factory: pytest.TempPathFactory) -> dict:  # type: ignore[type-arg]
    out = tmp_path_factory.mktemp("calibration")
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["calibrate", "--fast", "--json", "--out", str(out)]) == 0
    report = json.loads(buf.getvalue())
    report["_out"] = out
    return report  # type: ignore[no-any-return]


def test_the_fit_reports_every_figure_and_moves_toward_the_paper(fast_calibration: dict) -> None:  # type: ignore[type-arg]
    r = fast_calibration
    assert set(r["residual"]) == set(METRICS) and set(r["fitted_figures"]) == set(METRICS)
    assert r["target"] == PAPER["dji"]
    assert set(r["parameters"]) == set(FIT)
    # the start, one probe per parameter (the Jacobian), then the Newton steps
    history = json.loads((r["_out"] / "calibration.json").read_text())["history"]
    assert history[0]["evaluation"] == "start" and len(history) == 1 + len(FIT) + r["iterations"]
    # each parameter moves the figure it is fitted to, the way the physics says (common seeds:
    # the probe differs from the start by that parameter alone)
    start = history[0]["dji"]
    for k, figure in FIT.items():
        probe = next(h for h in history if h["evaluation"] == f"Jacobian {k}")
        assert probe["parameters"][k] > start_params(history)[k]
        assert probe["dji"][figure] > start[figure], (k, figure)
    chosen = [h for h in history if h.get("chosen")]
    assert len(chosen) == 1 and chosen[0]["residual"] == r["residual"]


def test_the_fitted_world_file_is_written_and_loads(fast_calibration: dict) -> None:  # type: ignore[type-arg]
    world = load_world(Path(fast_calibration["world_file"]))
    assert world.name == "paper-rig"
    prov = dict(world.provenance)
    assert prov["made_by"] == "samavatar calibrate --fast"
    for k, v in fast_calibration["parameters"].items():
        assert getattr(world.imperfections, k) == pytest.approx(v, rel=1e-5)
    imp = world.imperfections
    assert imp.turbulence_torque_pitch_nm == imp.turbulence_torque_roll_nm  # tied
    assert (fast_calibration["_out"] / "calibration.png").stat().st_size > 10_000


def test_the_identification_experiments_find_what_the_world_holds() -> None:
    # a world with a known build: the tilt test finds its CoM error, the load cell its
    # counterweight error, the step response whether the A3 integrates. In a calm room: in
    # paper-rig's turbulence the free robot's pitch wanders ~2 deg and 40 s holds read the CoM
    # error only to a few centimetres (the README's calibration report)
    calm = {k: 0.0 for k in ("turbulence_force_x_n", "turbulence_force_y_n", "turbulence_force_z_n")}
    calm |= {k: 0.0 for k in ("turbulence_torque_roll_nm", "turbulence_torque_pitch_nm", "turbulence_torque_yaw_nm")}
    world = prior_world().with_imperfections(com_offset_x_m=0.03, counterweight_error_kg=0.6, **calm)
    e = experiments(world, Settings(fast=True))
    st = e["static_tilt"]
    assert st["tilt_stiffness_nm_rad"] > 0.0
    assert st["com_error_x_m"] == pytest.approx(st["truth_com_error_x_m"], abs=0.01)  # 10 s holds: noisy
    lc = e["load_cell"]
    # the guide's Coulomb friction (2 N, 0.2 kg of weight) holds the still counterweight anywhere
    # in its band: the load cell reads the mismatch to within that
    blur_kg = world.imperfections.guide_friction_n / DEFAULT_ROBOT.g + 0.05
    assert lc["counterweight_error_kg"] == pytest.approx(0.6, abs=blur_kg)
    assert not e["step_response"]["integrates"]
    # a P loop against the rope's pendulum stiffness: the step is reached only in part, and stays so
    assert 0.2 < e["step_response"]["steady_error_3s"] < 0.95
    # an integrating A3 shrinks the steady error of the step (whether by enough for the
    # "integrates" flag is open: in this short test it does not fire)
    pi = world.with_imperfections(inner_loop="pi", inner_integral_gain_1_s=2.0)
    assert step_response(pi, Settings(fast=True))["steady_error_3s"] < e["step_response"]["steady_error_3s"]


def test_the_shipped_paper_rig_is_the_calibrations_output() -> None:
    shipped = load_world("paper-rig")
    prov = dict(shipped.provenance)
    assert prov["made_by"] == "samavatar calibrate"  # the full fit, not the fast one
    assert prov["converged"].startswith("True")
    # its priors are the calibration's priors
    for k, (v, _) in PRIORS.items():
        got = getattr(shipped.imperfections, k)
        assert got == v or (isinstance(v, float) and math.isclose(got, v, rel_tol=1e-5)), k
    # every fitted figure within the fit's tolerance of the paper's DJI row, the predicted one near it
    residuals = dict(part.rsplit(" ", 2)[:2] for part in prov["residuals"].split(", "))
    for k in METRICS:
        bound = 30.0 if k in PREDICTED else 100 * TOLERANCE
        assert abs(float(residuals[k])) <= bound, (k, residuals[k])
