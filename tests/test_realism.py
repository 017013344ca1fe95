"""Worlds and their imperfections: files, validation, and each effect against its model."""

from __future__ import annotations

import math
from dataclasses import fields
from pathlib import Path

import mujoco
import numpy as np
import pytest

from samavatar.control.base import ControllerModel
from samavatar.interfaces import AutopilotCommand, Command
from samavatar.params import DEFAULT_ROBOT, G, ParameterError
from samavatar.sim.realism import (
    IDEAL,
    WORLDS_DIR,
    Imperfections,
    WorldSpec,
    ideal_world,
    load_world,
    world_names,
)
from samavatar.sim.simulator import Simulator
from samavatar.teleop.side import RobotSide


def test_shipped_worlds_load_with_their_provenance() -> None:
    assert {"ideal", "paper-rig"} <= set(world_names())
    ideal = load_world("ideal")
    assert ideal.imperfections == Imperfections()  # the paper's model: nothing added
    assert ideal.to_toml() == ideal_world().to_toml()  # the file is what its generator writes
    rig = load_world("paper-rig")
    assert rig.name == "paper-rig" and rig.version >= 1
    prov = dict(rig.provenance)
    assert prov["made_by"].startswith("samavatar calibrate")
    assert "Table IV" in prov["method"]
    # every prior carries its reason in the file
    for key in ("prior.sdk_rate_hz", "prior.guide_friction_n", "prior.downwash_cda_m2"):
        assert len(prov[key].split(": ", 1)[1]) > 10
    assert rig.imperfections.counterweight_error_kg != 0.0 and rig.imperfections.com_offset_x_m != 0.0


def test_a_world_file_round_trips(tmp_path: Path) -> None:
    rig = load_world("paper-rig")
    path = rig.save(tmp_path / "mine.toml")
    again = load_world(path)
    assert again.imperfections == rig.imperfections and again.sensors == rig.sensors
    assert again.provenance == rig.provenance
    text = path.read_text()
    assert "# first-order motor lag" in text  # each figure with its reason


@pytest.mark.parametrize(
    ("text", "names"),
    [
        ('[world]\nname = "x"\n[aero]\nturbulence_tau_s = -1.0\n', "aero.turbulence_tau_s"),
        ('[world]\nname = "x"\n[aero]\nwind = 3.0\n', "aero.wind"),
        ('[world]\nname = "x"\n[weather]\nrain = 1\n', "[weather]"),
        ('[world]\nname = "x"\n[autopilot]\ninner_loop = "pid"\n', "autopilot.inner_loop"),
        ('[world]\nname = "x"\n[sensing]\nmocap_dropout = 1.5\n', "sensing.mocap_dropout"),
        ('[world]\nname = "x"\n[sensors]\ngyro_noise_rad_s = -0.1\n', "sensors.gyro_noise_rad_s"),
        ('[world]\nname = "x"\n[build]\nbuild_seed = 1.5\n', "build.build_seed"),
        ("[world]\nname = \n", "not valid TOML"),
    ],
)
def test_a_bad_world_file_names_its_field(tmp_path: Path, text: str, names: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ParameterError, match=names.replace("[", r"\[").replace("]", r"\]")):
        load_world(path)


def test_an_unknown_world_lists_the_shipped_ones() -> None:
    with pytest.raises(ParameterError, match="paper-rig"):
        load_world("mars")


def test_the_robot_as_built_differs_from_its_cad_and_the_controller_flies_the_cad() -> None:
    rig = load_world("paper-rig")
    sim = Simulator("rig", spec=rig)
    assert sim.cad == DEFAULT_ROBOT
    built = sim.robot
    imp = rig.imperfections
    assert built.airframe.com_B[0] != DEFAULT_ROBOT.airframe.com_B[0]
    assert built.compensation.counterweight_kg == pytest.approx(15.0 + imp.counterweight_error_kg)
    # the compiled plant carries the build: the airframe body's mass and CoM
    body = sim.model.body("base").id
    assert sim.model.body_mass[body] == pytest.approx(built.airframe.mass_kg)
    # the same build seed builds the same robot; another seed another one
    assert WorldSpec(imperfections=imp).build_robot(DEFAULT_ROBOT)[0] == built
    other = rig.with_imperfections(build_seed=imp.build_seed + 1).build_robot(DEFAULT_ROBOT)[0]
    assert other.airframe.mass_kg != built.airframe.mass_kg
    # the onboard stack's model is the CAD's, with the CAD's tether force (15 kg), not the plant's
    robot = RobotSide("rig", world=rig)
    model = robot.stack.base.model
    assert isinstance(model, ControllerModel)
    assert model.robot == DEFAULT_ROBOT
    assert model.tether_force_n == pytest.approx(15.0 * G)
    assert robot.sim.world.tether_force_n == pytest.approx((15.0 + imp.counterweight_error_kg) * G)


def test_an_ideal_world_file_flies_like_no_world() -> None:
    a, b = Simulator("rig", seed=3), Simulator("rig", seed=3, spec=IDEAL)
    cmd = Command(AutopilotCommand(0.27, 0.01, -0.02, 0.1, "rate"))
    for _ in range(50):
        sa, sb = a.step(cmd), b.step(cmd)
    np.testing.assert_allclose(sa.p_W, sb.p_W, atol=1e-12)
    np.testing.assert_allclose(sa.euler_rad, sb.euler_rad, atol=1e-12)


def _only(**changes: object) -> WorldSpec:
    return WorldSpec(name="test", imperfections=Imperfections(**changes))  # type: ignore[arg-type]


def test_turbulence_is_an_ornstein_uhlenbeck_process_of_its_figures() -> None:
    sim = Simulator("rig", seed=1, spec=_only(turbulence_torque_roll_nm=2.0, turbulence_force_y_n=0.5))
    R = np.eye(3)
    n = 60000  # 240 s at the 250 Hz inner loop
    xs = np.empty((n, 6))
    for i in range(n):
        sim._world_tick(R)
        xs[i] = sim._turb
    dt = sim.k_ap * sim.dt
    assert np.std(xs[:, 3]) == pytest.approx(2.0, rel=0.15)
    assert np.std(xs[:, 1]) == pytest.approx(0.5, rel=0.15)
    assert np.std(xs[:, 4]) == 0.0 and np.std(xs[:, 0]) == 0.0  # only the axes asked for
    lag = round(1.0 / dt)  # correlation after one time constant: e^-1
    r = np.corrcoef(xs[:-lag, 3], xs[lag:, 3])[0, 1]
    assert r == pytest.approx(math.exp(-1.0), abs=0.1)


def test_downwash_pushes_a_hand_under_a_rotor_by_the_disk_loading() -> None:
    cda = 0.01
    sim = Simulator("rig", spec=_only(downwash_cda_m2=cda))
    sim.step()
    # put the left palm under rotor 0 (azimuth 30 deg), 0.4 m below the disk
    d, ids = sim.data, sim.ids
    R = d.xmat[ids.base_body].reshape(3, 3)
    rotor = sim._rotor_xy[0]
    target_B = np.array([rotor[0], rotor[1], -0.4])
    palm = d.site_xpos[ids.palm_sites[0]] - d.xpos[ids.base_body]
    shift = R @ target_B - palm
    d.site_xpos[ids.palm_sites[0]] += shift  # the downwash model reads the palm's place
    sim._world_tick(R)
    thrust = d.actuator_force[ids.rotor_act][0]
    area = math.pi * sim.spec.imperfections.prop_radius_m**2  # type: ignore[union-attr]
    expected = thrust * cda / area  # fully developed wake: 2 rho v_i^2 = T / A
    np.testing.assert_allclose(sim._ext_hands[0], -R[:, 2] * expected, rtol=1e-9)
    assert 0.3 < expected < 1.5  # newtons: a real but small push
    # the right hand at home sits inside the rotors' ring, under no disk: it feels none
    assert np.all(sim._ext_hands[1] == 0.0)


def test_the_sdk_takes_commands_at_50_hz_and_hands_them_on_late() -> None:
    sim = Simulator("rig", spec=_only(sdk_rate_hz=50.0, sdk_latency_s=0.02))
    base = sim.autopilot.command.thrust_fraction
    sim.step(Command(AutopilotCommand(base)))
    sim.step(Command(AutopilotCommand(base)))  # t = 0.02: a sample boundary has passed
    t_sent = sim.time
    cmd = Command(AutopilotCommand(base + 0.05))
    seen = None
    for _ in range(10):
        sim.apply_command(cmd)
        for _ in range(sim.k_control // sim.k_ap):
            sim.advance(sim.k_ap)
            if seen is None and sim.autopilot.command.thrust_fraction > base + 0.01:
                seen = sim.time
    assert seen is not None
    # taken at the next 20 ms sample (0..20 ms after sending), flown 20 ms after that
    assert 0.02 - 1e-6 <= seen - t_sent <= 0.04 + sim.k_ap * sim.dt + 1e-6


def test_mocap_drops_and_jitters_as_told() -> None:
    sim = Simulator("rig", seed=2, spec=_only(mocap_dropout=0.1, mocap_jitter_s=0.002))
    ages = []
    for _ in range(300):
        s = sim.step()
        ages.append(s.mocap_age_s)
    samples = 300 * sim.control_dt * sim.sim.sensors.mocap_rate_hz
    assert sim.mocap.dropped / samples == pytest.approx(0.1, abs=0.04)
    lat = sim.sim.sensors.mocap_latency_s
    assert min(ages) >= lat - 1e-9  # never earlier than its latency
    assert max(ages) < lat + 4.0 / sim.sim.sensors.mocap_rate_hz + 0.01


def test_the_a3_holds_its_biased_level_in_angle_mode() -> None:
    # the AHRS believes level when the body is tilted by its bias; the DJI loop levels that belief
    bias = math.radians(0.5)
    sim = Simulator("rig", seed=0, spec=_only(ahrs_bias_sd_rad=bias))
    drawn = sim._ahrs_world.copy()
    frac = sim.world.hover_thrust_n / sim.robot.airframe.max_thrust_n
    for _ in range(300):
        s = sim.step(Command(AutopilotCommand(frac, 0.0, 0.0, 0.0, "angle")))
    level = Simulator("rig", seed=0)
    for _ in range(300):
        s0 = level.step(Command(AutopilotCommand(frac, 0.0, 0.0, 0.0, "angle")))
    tilt = s.euler_rad[:2] - s0.euler_rad[:2]
    k = int(np.argmax(np.abs(drawn)))
    assert abs(drawn[k]) > math.radians(0.2)  # the draw is not negligible
    # theta = -bias k b / (k b + kappa): the loop's stiffness against the rope's pendulum stiffness
    # (F_t l ~ 118 N m/rad against k b = 80 N m/rad): a third to a half of the bias, the other way
    assert -0.7 < tilt[k] / drawn[k] < -0.2


@pytest.mark.parametrize("loop", ["p", "pi"])
def test_an_integrating_inner_loop_removes_the_steady_tilt(loop: str) -> None:
    changes: dict[str, object] = {"com_offset_x_m": 0.03}
    if loop == "pi":
        changes.update(inner_loop="pi", inner_integral_gain_1_s=2.0)
    sim = Simulator("rig", seed=0, spec=_only(**changes))
    frac = sim.world.hover_thrust_n / sim.robot.airframe.max_thrust_n
    pitch = []
    for _ in range(800):
        pitch.append(sim.step(Command(AutopilotCommand(frac, 0.0, 0.0, 0.0, "angle"))).euler_rad[1])
    steady = abs(float(np.mean(pitch[-100:])))
    if loop == "p":
        assert steady > math.radians(0.5)  # a 3 cm CoM error tilts a P loop
    else:
        assert steady < math.radians(0.1)


def test_the_counterweight_error_reaches_the_load_cell_and_friction_the_guide() -> None:
    sim = Simulator("rig", seed=0, spec=_only(counterweight_error_kg=0.8, guide_friction_n=2.0))
    joint = sim.model.joint("counterweight").id
    assert sim.model.dof_frictionloss[sim.model.jnt_dofadr[joint]] == pytest.approx(2.0)
    mujoco.mj_forward(sim.model, sim.data)
    assert sim.tether_tension() == pytest.approx(15.8 * G, rel=0.003)


def test_rotors_scatter_per_build_and_fluctuate_per_flight() -> None:
    sim = Simulator("rig", seed=0, spec=_only(rotor_gain_sd_frac=0.03, thrust_noise_frac=0.02))
    gains = sim._build_gain
    assert np.std(gains) > 0.005 and np.all(np.abs(gains - 1.0) < 0.15)
    sim.advance(1)
    asked = sim._rotor_throttle
    got = sim.data.ctrl[sim.ids.rotor_act]
    rel = got / (asked * gains) - 1.0
    assert 0.0 < np.std(rel) < 0.06  # the 2 % fluctuation on top of the build's scatter


def test_every_imperfection_has_a_reason() -> None:
    for f in fields(Imperfections):
        assert len(f.metadata["why"]) > 15, f.name
    assert (WORLDS_DIR / "paper-rig.toml").is_file()
