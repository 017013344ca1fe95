"""The robot's figures: the paper's numbers, and clear errors on bad ones."""

from __future__ import annotations

import math
import re
from dataclasses import replace

import pytest

from samavatar.params import (
    DEFAULT_ROBOT,
    AirframeParams,
    ArmParams,
    ChainParams,
    CompensationParams,
    DHLink,
    GearMotor,
    Inertial,
    Mount,
    ParameterError,
    RigParams,
    RodParams,
    TendonParams,
)


def test_paper_masses() -> None:
    r = DEFAULT_ROBOT
    assert r.airframe.mass_kg == 9.5
    assert r.arm.mass_kg == pytest.approx(2.85)
    assert r.arm.shoulder_unit.mass_kg == pytest.approx(2.0)
    assert r.arm.chain.moving_mass_kg == pytest.approx(0.85)
    assert r.arm.chain.inertials[-1].mass_kg == pytest.approx(0.35)  # the SoftHand
    assert r.head.mass_kg == pytest.approx(1.5)
    assert r.rod is not None and r.rod.mass_kg == 7.0
    # [paper]: m_fb + sum m_i ~ 17 kg, ~ 24 kg on the tether with the rod
    assert r.mass_without_rod_kg == pytest.approx(17.0, abs=0.5)
    assert r.total_mass_kg == pytest.approx(24.0, abs=0.5)


def test_paper_figures() -> None:
    r = DEFAULT_ROBOT
    assert r.arm.tendons.ratio == pytest.approx(0.021 / 0.048)
    assert [m.gear_ratio for m in r.arm.motors] == [83.0, 204.8, 204.8, 204.8, 204.8, 111.0]
    assert r.compensation.counterweight_kg == 15.0
    assert r.compensation.adjuster_ratio == 1.0
    assert r.rig.radius_m == 0.047 and r.rig.height_m == 0.17
    assert r.rig.max_tilt_rad == pytest.approx(math.radians(30))
    assert r.arm.max_ee_force_n == 30.0 and r.arm.max_ee_torque_nm == 6.0
    assert r.hand.max_holding_force_n == 20.0 and r.hand.max_holding_torque_nm == 2.0
    assert r.arm.reach_m == pytest.approx(0.47)
    assert r.n_joints == 12


def test_arms_mirror_symmetric_mounts() -> None:
    left, right = DEFAULT_ROBOT.left_arm_mount, DEFAULT_ROBOT.right_arm_mount
    assert left.p_B[0] == right.p_B[0] and left.p_B[2] == right.p_B[2]
    assert left.p_B[1] == -right.p_B[1] > 0.0
    assert left.p_B[2] < 0.0  # the arms hang below the drone


def test_motor_output_speed_follows_gear_ratio() -> None:
    m = GearMotor("x", 100.0, 6000.0)
    assert m.max_output_speed_rad_s == pytest.approx(6000 * 2 * math.pi / 60 / 100)


@pytest.mark.parametrize(
    ("build", "field"),
    [
        (lambda: AirframeParams(mass_kg=-1.0), "airframe.mass_kg"),
        (lambda: AirframeParams(rotor_max_thrust_n=0.0), "airframe.rotor_max_thrust_n"),
        (lambda: Inertial("arm.link2", -0.1, (0, 0, 0), (1, 1, 1)), "arm.link2.mass_kg"),
        (lambda: Inertial("hand", 0.3, (0, 0, 0), (1.0, 1.0, 3.0)), "triangle inequality"),
        (lambda: Inertial("hand", 0.3, (0, 0, math.nan), (1, 1, 1)), "hand.com_m[2]"),
        (lambda: RodParams(mass_kg=0.0), "rod.mass_kg"),
        (lambda: RodParams(com_height_m=2.0), "rod.com_height_m"),
        (lambda: TendonParams(r_m_m=0.0), "tendons.r_m_m"),
        (lambda: CompensationParams(counterweight_kg=-15.0), "compensation.counterweight_kg"),
        (lambda: CompensationParams(r_t_m=0.0), "compensation.r_t_m"),
        (lambda: CompensationParams(kind="magnets"), "compensation.kind"),  # type: ignore[arg-type]
        (lambda: RigParams(max_tilt_rad=2.0), "rig.max_tilt_rad"),
        (lambda: Mount("head_mount", (0, 0, 0), ((1, 0, 0), (0, 1, 0), (0, 0, 2))), "head_mount.R_B0"),
        (lambda: Mount("head_mount", (0, 0, 0), ((1, 0, 0), (0, 1, 0), (0, 0, -1))), "proper rotation"),
        (lambda: GearMotor("wrist", 0.0, 1000.0), "wrist.gear_ratio"),
        (lambda: DHLink(math.inf, 0.0, 0.0, 0.0), "DHLink.a_m"),
        (lambda: replace(DEFAULT_ROBOT, g=0.0), "robot.g"),
    ],
)
def test_bad_parameters_name_the_field(build: object, field: str) -> None:
    with pytest.raises(ParameterError, match=re.escape(field)):
        build()  # type: ignore[operator]


def test_chain_lengths_must_agree() -> None:
    arm = DEFAULT_ROBOT.arm.chain
    with pytest.raises(ParameterError, match=r"arm\.q_min_rad must have 5 entries"):
        ChainParams("arm", arm.links, arm.inertials, arm.q_min_rad[:4], arm.q_max_rad)
    with pytest.raises(ParameterError, match=r"arm\.q_min_rad\[1\]"):
        ChainParams("arm", arm.links, arm.inertials, (0, 2, 0, 0, 0), arm.q_max_rad)
    with pytest.raises(ParameterError, match=r"arm\.motors must list 6 motors"):
        ArmParams(motors=DEFAULT_ROBOT.arm.motors[:5])


def test_params_are_frozen() -> None:
    with pytest.raises(AttributeError):
        DEFAULT_ROBOT.airframe.mass_kg = 1.0  # type: ignore[misc]


def test_without_rod() -> None:
    free = DEFAULT_ROBOT.without_rod()
    assert free.rod is None
    assert free.total_mass_kg == pytest.approx(DEFAULT_ROBOT.mass_without_rod_kg)
    assert free.tether_attach_height_m == 0.0


def test_the_step_must_divide_the_control_period_and_be_no_slower_than_the_on_board_clocks() -> None:
    from samavatar.params import DEFAULT_SIM

    sim = replace(DEFAULT_SIM, physics_dt_s=0.002)  # the 200 Hz bus then ticks on its own clock: allowed
    assert sim.steps_per(sim.control_rate_hz) == 5
    with pytest.raises(ParameterError, match=r"sim\.control_rate_hz \(100.0 Hz\) must make its period a whole"):
        replace(DEFAULT_SIM, physics_dt_s=0.003)
    with pytest.raises(ParameterError, match=r"autopilot\.inner_rate_hz \(250.0 Hz\) must be at most the physics"):
        replace(DEFAULT_SIM, physics_dt_s=0.005)
    fast_bus = replace(DEFAULT_SIM.arm, motor_bus_rate_hz=2000.0)
    with pytest.raises(ParameterError, match=r"arm_compliance\.motor_bus_rate_hz \(2000.0 Hz\) must be at most"):
        replace(DEFAULT_SIM, arm=fast_bus)
