"""The control-validation experiment (fast mode), and the watchdog in simulation."""

from __future__ import annotations

import json

import numpy as np
import pytest

from samavatar.cli import main
from samavatar.control.base import ControllerModel
from samavatar.control.planner import OperatorIntent
from samavatar.control.stack import OnboardStack
from samavatar.experiments.validation import METRICS, Sequence
from samavatar.params import DEFAULT_ROBOT
from samavatar.sim.simulator import Simulator

NOISE_FLOOR_DEG = 0.01  # roll and yaw barely move in this symmetric test: noise decides


@pytest.fixture(scope="module")
def fast_run(tmp_path_factory: pytest.TempPathFactory) -> dict:  # type: ignore[type-arg]
    out = tmp_path_factory.mktemp("validation")
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["validate", "--fast", "--json", "--out", str(out)]) == 0
    summary = json.loads(buf.getvalue())
    summary["_out"] = out
    return summary  # type: ignore[no-any-return]


def test_json_contract(fast_run: dict) -> None:  # type: ignore[type-arg]
    for ctrl in ("dji", "proposed"):
        assert set(METRICS) <= set(fast_run[ctrl])
    assert fast_run["sim_seconds"] > 0 and fast_run["wall_seconds"] > 0


def test_proposed_beats_the_baseline_in_pitch(fast_run: dict) -> None:  # type: ignore[type-arg]
    dji, prop = fast_run["dji"], fast_run["proposed"]
    assert dji["theta_deg"] > 0.3  # the CoM shift really tilts the baseline
    assert prop["theta_deg"] <= 0.65 * dji["theta_deg"]  # the paper: 1.32 vs 2.04 deg


def test_roll_and_yaw_are_not_worse(fast_run: dict) -> None:  # type: ignore[type-arg]
    dji, prop = fast_run["dji"], fast_run["proposed"]
    for k in ("phi_deg", "psi_deg"):
        assert prop[k] <= 1.1 * dji[k] + NOISE_FLOOR_DEG


def test_position_stays_at_the_centimetre_scale(fast_run: dict) -> None:  # type: ignore[type-arg]
    for ctrl in ("dji", "proposed"):
        for k in ("px_m", "py_m", "pz_m"):
            assert fast_run[ctrl][k] < 0.05


def test_figure_json_and_logs_are_written(fast_run: dict) -> None:  # type: ignore[type-arg]
    out = fast_run["_out"]
    assert (out / "validation.png").stat().st_size > 10_000
    assert (
        json.loads((out / "validation.json").read_text())["proposed"]["theta_deg"] == fast_run["proposed"]["theta_deg"]
    )
    for name in ("dji.mcap", "proposed.mcap"):
        assert (out / name).stat().st_size > 1000


def test_sequence_moves_the_com_along_x() -> None:
    from samavatar.mass import com

    seq = Sequence(1.0)
    cs = np.array([com(np.concatenate([seq.joints(t), [0.0, 0.0]])) for t in np.linspace(0, seq.duration_s, 200)])
    span = np.ptp(cs, axis=0)
    assert span[0] > 0.01 and span[0] > 3 * span[1]


def test_watchdog_holds_within_half_a_second_in_simulation() -> None:
    sim = Simulator("rig", seed=0)
    stack = OnboardStack(ControllerModel.nominal(DEFAULT_ROBOT, sim.world.tether_force_n), "proposed")
    state = sim.state()
    stack.start(state)
    shoulder = np.array(DEFAULT_ROBOT.left_arm_mount.p_B)
    last_intent = 0.0
    for _ in range(150):  # 1.5 s of operator input: hands moving, hands closing, climbing
        t = state.t_s
        targets = np.array([shoulder + [0.2, 0.0, -0.35], shoulder * [1, -1, 1] + [0.2, 0.0, -0.35]])
        intent = OperatorIntent(
            t, climb_rate_m_s=0.02, yaw_rate_rad_s=0.1, hand_targets_B=targets, hand_closure=np.array([0.6, 0.6])
        )
        state = sim.step(stack.tick(state, intent))
        last_intent = t
    held_at = None
    motors, closure, z_refs, yaw_rates = [], [], [], []
    for _ in range(150):  # the operator goes silent
        cmd = stack.tick(state, None)
        if held_at is None and stack.supervisor.mode == "hold":
            held_at = state.t_s
        if stack.supervisor.mode == "hold":
            motors.append(np.concatenate([cmd.left_arm_motors_rad, cmd.right_arm_motors_rad]))
            closure.append(cmd.hand_closure.copy())
            z_refs.append(stack.planner.ref.z_m)
            yaw_rates.append(stack.planner.ref.yaw_rate_rad_s)
        state = sim.step(cmd)
    assert held_at is not None and held_at - last_intent <= 0.5 + 0.011
    assert np.ptp(np.array(motors), axis=0).max() < 1e-12  # arms stop
    assert np.ptp(np.array(closure), axis=0).max() == 0.0  # hands keep their grasp
    assert closure[0][0] > 0.2
    assert np.ptp(z_refs) == 0.0 and max(np.abs(yaw_rates)) == 0.0  # altitude held, yaw rate zero
    assert sim.warnings() == {}
