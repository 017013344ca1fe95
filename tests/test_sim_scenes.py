"""Every scene runs under random commands without a MuJoCo warning; runs repeat for a seed."""

from __future__ import annotations

import json

import numpy as np
import pytest

from samavatar.interfaces import AutopilotCommand, Command
from samavatar.params import DEFAULT_ROBOT, DEFAULT_SIM
from samavatar.record.log import read_log
from samavatar.record.loop import run
from samavatar.sim.simulator import Simulator
from samavatar.tendons import motors_from_joints

from .conftest import random_q_lb
from .simtools import hold, run_for


def _random_commands(sim: Simulator, seconds: float, rng: np.random.Generator) -> None:
    hover = sim.world.hover_thrust_n / DEFAULT_ROBOT.airframe.max_thrust_n
    cmd = Command()
    for i in range(int(seconds / sim.control_dt)):
        if i % 10 == 0:
            q = random_q_lb(rng)
            mode = "angle" if rng.random() < 0.5 else "rate"
            cmd = Command(
                AutopilotCommand(
                    thrust_fraction=hover + rng.uniform(-0.08, 0.08),
                    roll=rng.uniform(-0.15, 0.15),
                    pitch=rng.uniform(-0.15, 0.15),
                    yaw_rate=rng.uniform(-0.5, 0.5),
                    horizontal_mode=mode,
                ),
                left_arm_motors_rad=motors_from_joints(q[:5]),
                right_arm_motors_rad=motors_from_joints(q[5:10]),
                head_rad=q[10:],
                hand_closure=rng.uniform(0, 1, 2),
            )
        sim.step(cmd)


@pytest.mark.parametrize(
    ("scene", "generator"), [("rig", "counterweight"), ("rig", "springs"), ("crane", None), ("free", None)]
)
def test_scene_steps_under_random_commands_without_warnings(scene: str, generator: str | None) -> None:
    rng = np.random.default_rng(7)
    sim = Simulator(scene, generator=generator, seed=3)  # type: ignore[arg-type]
    if scene == "crane":
        sim.suspension = lambda t: sim.world.layout.pulley_W + [0.2 * np.sin(t), 0.1 * t, 0.0]
    _random_commands(sim, 2.0, rng)
    assert sim.warnings() == {}
    assert np.all(np.isfinite(sim.data.qpos)) and np.all(np.isfinite(sim.data.qvel))
    assert sim.time == pytest.approx(2.0)


def test_runs_are_deterministic_for_a_seed() -> None:
    a = run_for(Simulator("rig", seed=5), hold(Simulator("rig")), 1.0)
    b = run_for(Simulator("rig", seed=5), hold(Simulator("rig")), 1.0)
    c = run_for(Simulator("rig", seed=6), hold(Simulator("rig")), 1.0)
    for k in ("p_W", "p_meas_W", "tether_meas_n", "q_lb"):
        np.testing.assert_array_equal(a[k], b[k])
    assert not np.array_equal(a["p_meas_W"], c["p_meas_W"])  # the seed drives the sensor noise


def test_log_round_trips_through_mcap(tmp_path) -> None:  # type: ignore[no-untyped-def]
    sim = Simulator("rig", seed=1)
    path = tmp_path / "run.mcap"
    log, _ = run(sim, hold(sim), 0.5, log_path=path, meta={"seed": 1})
    back = read_log(path)
    assert back.meta["scene"] == "rig" and back.meta["seed"] == 1
    assert len(back.t_s) == 50
    for k in log.data:
        np.testing.assert_allclose(back[k], log[k], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(np.diff(back.t_s), 0.01)  # logged at the control rate


def test_control_period_is_a_whole_number_of_steps() -> None:
    sim = Simulator("rig", sim=DEFAULT_SIM)
    assert sim.k_control * sim.dt == pytest.approx(sim.control_dt)
    assert sim.k_control == 10 and sim.k_ap == 4 and sim.k_bus == 5


def test_each_scene_steps_at_the_step_chosen_for_it() -> None:
    """The rig and the crane at 2 ms, the rig with a task's props and the free scene at 1 ms
    (samavatar.sim.core.SCENE_STEP_S gives the evidence; the tests below keep a sample of
    it); an explicit SimParams wins."""
    from dataclasses import replace

    from samavatar.sim.core import physics_step_s
    from samavatar.tasks.scenes import build

    assert Simulator("rig").dt == Simulator("crane").dt == 0.002
    assert Simulator("free").dt == 0.001
    layout = build("power", 0)
    assert physics_step_s("rig", layout.props_xml, layout.extra_xml) == 0.001
    assert Simulator("rig", sim=DEFAULT_SIM).dt == 0.001
    assert Simulator("rig", sim=replace(DEFAULT_SIM, physics_dt_s=0.002)).dt == 0.002


# flights of the fast sequence (flight_seeds(0, mode, 30)[i]) that recorded the climb's arrival at
# the rig's upper stop (|a_c| 1.1-1.7 m/s^2) while the fast settle was 4 s: at 1 ms proposed 7 and 23,
# whole-body 11; at 2 ms proposed 0, 7 and 23, whole-body 27
ARRIVALS = (("proposed", 0), ("proposed", 7), ("proposed", 23), ("whole-body", 11), ("whole-body", 27))


@pytest.mark.parametrize("dt", [0.001, 0.002])
def test_the_fast_settle_keeps_the_climb_to_the_stop_out_of_the_record(dt: float) -> None:
    """The guard of the fast settle (SETTLE_FAST_S) at both steps: a climb may turn back short of
    the rig's upper stop and reach it seconds later, and which flights do so flips with the step
    or the rope's figures (SCENE_STEP_S). Each flight that once let that arrival into its record
    now settles first: |a_c| at most 0.42 m/s^2, under the paper's 0.7. With a 4 s settle three of
    them fail at either step (1.09-1.74)."""
    from samavatar.experiments.validation import Flight, flight_seeds, fly
    from samavatar.sim.realism import load_world

    world = load_world("paper-rig")
    for mode, i in ARRIVALS:
        r = fly(Flight(mode, flight_seeds(0, mode, 30)[i], 0.25, world, physics_dt_s=dt))
        assert r["max_counterweight_accel_m_s2"] < 0.7, (mode, i, dt, r["max_counterweight_accel_m_s2"])


@pytest.mark.parametrize("world", ["paper-rig", "ideal"])
def test_the_crane_flies_at_2_ms_as_at_1_ms(world: str) -> None:
    """The guard of the crane's 2 ms step: the validation's arm motions flown there (two seeds,
    the paper's controller) give the same roll, pitch and horizontal RMS and the same largest tilt
    within 1 % seed for seed (bench_step --scene crane over 4 seeds and both controllers: 0.5 %)."""
    from samavatar.experiments.validation import scene_flight
    from samavatar.sim.realism import load_world

    spec = load_world(world)
    for seed in (0, 1):
        a, b = (scene_flight("crane", "proposed", seed, spec, physics_dt_s=dt) for dt in (0.001, 0.002))
        for k in ("theta_deg", "phi_deg", "px_m", "py_m", "max_tilt_deg"):
            assert b[k] == pytest.approx(a[k], rel=0.01), (world, seed, k)


def test_the_free_scene_keeps_1_ms_a_runaway_flight_goes_another_way_at_2_ms() -> None:
    """The guard of the free scene's 1 ms step: in paper-rig the free robot, tilted by the build's
    CoM error, accelerates away, and its first seed's flight at 2 ms is another one (the largest
    tilt 10.2 deg at 1 ms, 19.4 at 2 ms). The day it is not, the free scene may take 2 ms."""
    from samavatar.experiments.validation import scene_flight
    from samavatar.sim.realism import load_world

    spec = load_world("paper-rig")
    a, b = (scene_flight("free", "proposed", 0, spec, physics_dt_s=dt) for dt in (0.001, 0.002))
    assert a["px_m"] > 10.0 and b["px_m"] > 10.0  # away from where it started, both
    assert b["max_tilt_deg"] > 1.5 * a["max_tilt_deg"]


def test_a_task_keeps_1_ms_its_grasp_goes_another_way_at_2_ms() -> None:
    """The guard of the props' 1 ms step: in the ideal world (the tasks' own) reconnection seed 13
    mates at 1 ms and not at 2 ms, one of the three seeds (13, 24, 28) that the sweep in
    SCENE_STEP_S's comment loses at 2 ms (MuJoCo 4.2; under 4.1 seed 4 was the sample, and mates
    at both steps now). The day it mates at 2 ms too, run that sweep again
    (benchmarks/bench_step.py --tasks)."""
    from samavatar.sim.realism import load_world
    from samavatar.tasks.runner import run_task

    world = load_world("ideal")
    mated = {}
    for dt in (0.001, 0.002):
        r = run_task("reconnection", seed=13, world=world, timeout_s=35.0, physics_dt_s=dt)
        assert not r["mujoco_warnings"], (dt, r["mujoco_warnings"])
        mated[dt] = r["success"]
    assert mated == {0.001: True, 0.002: False}


def test_bad_commands_are_rejected_and_the_run_goes_on() -> None:
    sim = Simulator("rig")
    c = hold(sim)
    cmd = c(sim.state())
    cmd.left_arm_motors_rad = np.array([np.nan] * 6)
    cmd.right_arm_motors_rad = np.zeros(4)
    cmd.hand_closure = np.array([2.0, -1.0])
    cmd.autopilot.thrust_fraction = float("nan")
    before = sim.servos.ref.copy()
    sim.step(cmd)
    assert "left_arm_motors_rad: not finite" in sim.rejections
    assert any(k.startswith("right_arm_motors_rad: shape") for k in sim.rejections)
    assert "hand_closure: out of [0, 1]" in sim.rejections
    assert "thrust_fraction: not finite" in sim.autopilot.rejections
    np.testing.assert_array_equal(sim.servos.ref[:12], before[:12])  # nothing reached the motors
    np.testing.assert_array_equal(sim.hand_target, [1.0, 0.0])
    assert np.isfinite(sim.autopilot.command.thrust_fraction)
    run_for(sim, c, 0.5)
    assert sim.warnings() == {}


def test_cli_sim_json(capsys) -> None:  # type: ignore[no-untyped-def]
    from samavatar.cli import main

    assert main(["sim", "--scene", "rig", "--duration", "3", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    for key in ("tether_tension_n", "thrust_n", "max_tilt_deg", "max_radial_m", "real_time_factor"):
        assert isinstance(s[key], float)
    # the default world (paper-rig) carries a heavier counterweight than the design's 15 kg
    assert s["tether_tension_n"] == pytest.approx(s["expected_tether_n"], rel=0.02)
    assert s["expected_tether_n"] > 15 * 9.80665
    assert s["mujoco_warnings"] == {}


def test_cli_view_without_display(monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    from samavatar.cli import main

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view", "--scene", "rig"]) == 3
    assert "no display" in capsys.readouterr().err


def test_stereo_pair_renders_two_views() -> None:
    sim = Simulator("rig")
    try:
        left, right = sim.render_eyes(160, 120)
    finally:
        sim.close()
    assert left.shape == right.shape == (120, 160, 3) and left.dtype == np.uint8
    assert left.std() > 5.0  # a scene, not a blank frame
    diff = np.abs(left.astype(int) - right.astype(int)).mean()
    assert diff > 1.0  # 63 mm apart: the two eyes see different images


@pytest.mark.parametrize("mode", ["dji", "proposed"])
def test_a_2_ms_step_flies_the_fast_validation_as_1_ms_does(mode: str) -> None:
    """The evidence for a 2 ms step in the rig (benchmarks/bench_step.py over 5 seeds and three
    controllers: <= 0.6 % paired): three flights of the fast sequence, seeds 0-2, at 1 and 2 ms
    (the 200 Hz bus then on its own clock): every RMS figure within 2 % seed for seed (p_y, a few
    mm, moves most: -1.2 % for proposed seed 1); the counterweight's peak acceleration, the
    maximum of a noisy signal, on their mean within 10 % (+3.6 % for dji, +2.0 % for proposed; one
    flight's peak moves by up to 26 %, dji seed 3, and bench_step's 5-seed means by -2.0 to +2.0 %)."""
    from samavatar.experiments.validation import Flight, fly
    from samavatar.sim.realism import load_world

    world = load_world("paper-rig")
    peaks: dict[float, list[float]] = {0.001: [], 0.002: []}
    for seed in range(3):
        a, b = (fly(Flight(mode, seed, 0.25, world, physics_dt_s=dt)) for dt in (0.001, 0.002))
        for k in ("theta_deg", "phi_deg", "psi_deg", "px_m", "py_m", "pz_m"):
            assert b[k] == pytest.approx(a[k], rel=0.02), (seed, k)
        assert b["sim_s"] == a["sim_s"]
        for dt, r in ((0.001, a), (0.002, b)):
            peaks[dt].append(r["max_counterweight_accel_m_s2"])
    assert np.mean(peaks[0.002]) == pytest.approx(np.mean(peaks[0.001]), rel=0.1)
