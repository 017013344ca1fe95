"""Hover, tether and compensation: the simulator against the model's equations."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from samavatar.interfaces import AutopilotCommand, Command
from samavatar.params import DEFAULT_ROBOT, CompensationParams, G
from samavatar.sim.simulator import Simulator

from .simtools import hold, run_for


def test_static_hover_in_the_rig() -> None:
    sim = Simulator("rig", seed=0)
    log = run_for(sim, hold(sim), 6.0).window(4.0)
    m_c = DEFAULT_ROBOT.compensation.counterweight_kg
    assert np.mean(log["tether_tension_n"]) == pytest.approx(m_c * G, rel=0.02)
    assert np.mean(log["thrust_n"]) == pytest.approx((DEFAULT_ROBOT.total_mass_kg - m_c) * G, rel=0.03)
    assert np.mean(log["tether_meas_n"]) == pytest.approx(m_c * G, rel=0.02)  # the load cell agrees
    # [paper]: the drone lifts ~9 of ~24 kg, 27 % of its maximum thrust
    assert 0.25 < np.mean(log["thrust_n"]) / DEFAULT_ROBOT.airframe.max_thrust_n < 0.28


def test_the_hanging_robot_swings_with_the_pendulums_period() -> None:
    # On the crane the robot hangs from the pulley: a sideways swing is a pendulum of the rope's
    # length L whose restoring force is the rope's F_t, m x'' = -F_t x / L (the rotors carry the
    # rest of the weight and hold the body level), so T = 2 pi sqrt(m L / F_t)
    sim = Simulator("crane", seed=0)
    c = hold(sim)
    run_for(sim, c, 1.0)
    sim.push([15.0, 0.0, 0.0], 0.3)
    log = run_for(sim, c, 9.0)
    x = log["p_W"][:, 0] - sim.world.layout.pulley_W[0]
    t = log.t_s
    ups = t[1:][(x[:-1] < 0.0) & (x[1:] >= 0.0)]
    downs = t[1:][(x[:-1] > 0.0) & (x[1:] <= 0.0)]
    crossings = np.sort(np.concatenate([ups, downs]))
    assert len(crossings) >= 4, "it does not swing"
    period = 2.0 * float(np.mean(np.diff(crossings)))
    attach = sim.data.site_xpos[sim.ids.attach_site]
    L = float(np.linalg.norm(sim.world.layout.pulley_W - attach))
    m = sim.robot.total_mass_kg
    expected = 2.0 * np.pi * np.sqrt(m * L / sim.world.tether_force_n)
    assert period == pytest.approx(expected, rel=0.05)
    assert np.ptp(x) > 0.02  # a real swing, not noise


def test_altitude_step_shows_the_counterweight_inertia() -> None:
    # A thrust step (+30 N for 0.4 s) makes the robot climb and the counterweight drop
    # at ~0.8 m/s^2: the rope tension then is m_c (g + a_c), well below m_c g
    sim = Simulator("rig", seed=0)
    c = hold(sim)
    run_for(sim, c, 1.0)
    m_c = DEFAULT_ROBOT.compensation.counterweight_kg
    j = sim.ids.generator_qvel
    tension, accel, speed = [], [], []
    for i in range(80):
        cmd = c(sim.state())
        if i < 40:
            cmd.autopilot.thrust_fraction += 30.0 / DEFAULT_ROBOT.airframe.max_thrust_n
        sim.step(cmd)
        tension.append(sim.tether_tension())
        accel.append(float(sim.data.qacc[j]))
        speed.append(float(sim.data.qvel[j]))
    tension_a, accel_a, speed_a = np.array(tension), np.array(accel), np.array(speed)
    moving = np.abs(accel_a) > 0.3
    assert moving.sum() > 10, "the step must make the counterweight accelerate"
    assert accel_a.min() < -0.5
    guide = sim.sim.world.guide_damping * np.abs(speed_a[moving])  # friction of the guide
    inertia = m_c * accel_a[moving]
    np.testing.assert_array_less(np.abs(tension_a[moving] - m_c * G - inertia), 0.1 * np.abs(inertia) + guide)


def test_springs_keep_the_tension_constant_over_the_travel() -> None:
    sim = Simulator("rig", generator="springs", seed=0)
    c = hold(sim)
    run_for(sim, c, 1.0)
    z0 = c.z_ref_m
    tensions, heights = [], []
    for i in range(600):
        c.z_ref_m = z0 + 0.07 * np.sin(2 * np.pi * i / 300)
        sim.step(c(sim.state()))
        tensions.append(sim.tether_tension())
        heights.append(sim.truth().p_W[2])
    t = np.array(tensions)
    assert np.ptp(heights) > 0.08  # it really travelled (the rig allows 0.17 m)
    f_c = DEFAULT_ROBOT.compensation.n_springs * DEFAULT_ROBOT.compensation.spring_force_n
    assert np.all(np.abs(t / f_c - 1.0) < 0.01)


def test_a_two_to_one_adjuster_doubles_the_force() -> None:
    half = replace(DEFAULT_ROBOT, compensation=CompensationParams(counterweight_kg=7.5))
    doubled = replace(DEFAULT_ROBOT, compensation=CompensationParams(counterweight_kg=7.5, r_c_m=0.10, r_t_m=0.05))
    tensions = []
    for robot in (half, doubled):
        sim = Simulator("rig", robot=robot)
        log = run_for(sim, hold(sim), 4.0).window(3.0)
        tensions.append(np.mean(log["tether_tension_n"]))
    assert tensions[0] == pytest.approx(7.5 * G, rel=0.02)
    assert tensions[1] == pytest.approx(2 * tensions[0], rel=0.02)


def test_adjuster_ratio_is_settable_while_running() -> None:
    robot = replace(DEFAULT_ROBOT, compensation=CompensationParams(counterweight_kg=7.5))
    sim = Simulator("rig", robot=robot)
    c = hold(sim)
    run_for(sim, c, 2.0)
    sim.set_adjuster_ratio(2.0)
    c.tether_force_n = 2 * 7.5 * G  # the operator tells the controller about the new force
    log = run_for(sim, c, 3.0).window(4.0)
    assert np.mean(log["tether_tension_n"]) == pytest.approx(2 * 7.5 * G, rel=0.02)
    with pytest.raises(ValueError, match="adjuster ratio"):
        sim.set_adjuster_ratio(0.0)


def test_the_tether_only_pulls() -> None:
    # Kick the robot upward harder than gravity can pull the counterweight down: the rope
    # goes slack (tension 0) instead of pushing, then catches again
    sim = Simulator("crane", seed=0)
    c = hold(sim)
    run_for(sim, c, 0.5)
    sim.push([0.0, 0.0, 800.0], 0.08)
    tension = [sim.tether_tension() for _ in range(300) if sim.step(c(sim.state())) is not None]
    assert min(tension) == 0.0
    first_slack = tension.index(0.0)
    assert max(tension[first_slack:]) > 0.0  # the rope catches the robot again
    assert sim.warnings() == {}


def test_lateral_push_stays_inside_the_rig() -> None:
    sim = Simulator("rig", seed=0)
    c = hold(sim)
    run_for(sim, c, 1.0)
    sim.push([50.0, 0.0, 0.0], 1.0)
    log = run_for(sim, c, 3.0)
    rig = DEFAULT_ROBOT.rig
    assert log["radial_m"].max() > 0.02  # the push did move it
    assert log["radial_m"].max() <= rig.radius_m + 0.003  # the ring holds (contact softness ~mm)
    tilt = np.degrees(np.abs(log["euler_rad"][:, :2])).max()
    assert tilt <= 30.0
    assert sim.warnings() == {}


def test_rig_stops_hold_roll_pitch_and_height() -> None:
    sim = Simulator("rig", seed=0)
    c = hold(sim)
    # a 320 N m roll couple (far more than the rotors can give) tilts the body onto the rings
    sim.push([0.0, 400.0, 0.0], 1.5, point_local=[0.0, 0.0, 0.8])
    sim.push([0.0, -400.0, 0.0], 1.5, point_local=[0.0, 0.0, 0.0])
    log = run_for(sim, c, 2.0)
    tilt = np.degrees(np.abs(log["euler_rad"][:, :2])).max()
    assert 26.0 < tilt < 33.0  # about +-30 deg
    # full climb and no thrust at all: the stops hold the height within the 17 cm cylinder
    hover = sim.world.hover_thrust_n / DEFAULT_ROBOT.airframe.max_thrust_n
    z0 = sim.world.layout.body_origin_W[2]
    for frac, sign in ((hover + 0.15, 1.0), (0.0, -1.0)):
        sim.reset()
        heights = [sim.truth().p_W[2] for _ in range(200) if sim.step(Command(AutopilotCommand(frac))) is not None]
        travel = sign * (np.array(heights) - z0)
        assert 0.07 < travel.max() < DEFAULT_ROBOT.rig.height_m / 2 + 0.01
    assert sim.warnings() == {}


def test_the_stops_rest_on_the_upper_rings_faces_in_its_tubes_underside_plane() -> None:
    # The stops touch balls in the ring's tube (a closed-form ball-disc contact) instead of its
    # capsules (a general convex solve); the rod still touches the capsules. The balls sit at the
    # capsules' middles with the tube's radius, so a disc rests at the tube's underside.
    sim = Simulator("rig", seed=0)
    m = sim.model
    geoms = [m.geom(g) for g in range(m.ngeom)]
    tubes = [g for g in geoms if g.name.startswith("ring_upper_") and "face" not in g.name]
    faces = [g for g in geoms if g.name.startswith("ring_upper_face_")]
    assert len(tubes) == len(faces) == 32
    assert not [g for g in geoms if g.name.startswith("ring_lower_face_")]  # the stops never reach it

    def touch(a: object, b: object) -> bool:
        return bool((a.contype & b.conaffinity) or (b.contype & a.conaffinity))  # type: ignore[attr-defined]

    for stop in (m.geom("rod_stop_low"), m.geom("rod_stop_high")):
        assert all(touch(stop, f) for f in faces) and not any(touch(stop, t) for t in tubes)
    rod = m.geom("rod")
    assert all(touch(rod, t) for t in tubes) and not any(touch(rod, f) for f in faces)
    for tube, face in zip(tubes, faces, strict=True):
        np.testing.assert_allclose(sim.data.geom_xpos[face.id], sim.data.geom_xpos[tube.id], atol=1e-9)
        assert face.size[0] == tube.size[0]
    tube_r = float(tubes[0].size[0])
    ring_z = float(sim.data.geom_xpos[tubes[0].id][2])
    # a full climb, and no thrust at all: the disc rests flat on the balls, at the tube's underside
    # (from below) or its top (from above), within the pad's give
    hover = sim.world.hover_thrust_n / DEFAULT_ROBOT.airframe.max_thrust_n
    cases = ((hover + 0.15, "rod_stop_low", ring_z - tube_r), (0.0, "rod_stop_high", ring_z + tube_r))
    for frac, name, face_z in cases:
        sim.reset()
        for _ in range(300):
            sim.step(Command(AutopilotCommand(frac)))
        d = sim.data
        stop = m.geom(name)
        touching = {m.geom(int(c.geom[k])).name for c in d.contact[: d.ncon] for k in (0, 1)} - {name}
        assert len(touching) >= 5 and touching <= {f.name for f in faces}
        disc_face = d.geom_xpos[stop.id][2] + (1.0 if name == "rod_stop_low" else -1.0) * stop.size[1]
        assert abs(disc_face - face_z) < 2e-4
    assert sim.warnings() == {}


def test_moving_crane_drags_the_robot_like_a_pendulum() -> None:
    # The suspension point steps 10 cm sideways. With level attitude held, the robot feels
    # F_t (x_s - x) / L sideways (L: rope from attachment to pulley) and swings like a
    # pendulum of that stiffness: compare with the pendulum model integrated alongside.
    sim = Simulator("crane", seed=0)
    c = hold(sim)
    run_for(sim, c, 1.0)
    pulley = sim.world.layout.pulley_W.copy()
    sim.suspension = lambda t: pulley + np.array([0.10, 0.0, 0.0])
    L = float(pulley[2] - sim.data.site_xpos[sim.ids.attach_site][2])
    m = sim.robot.total_mass_kg
    k = sim.world.tether_force_n / L
    x, v = float(sim.truth().p_W[0]), 0.0
    xs, model_x = [], []
    for _ in range(150):
        sim.step(c(sim.state()))
        for _ in range(10):
            a = k / m * (0.10 - x)
            v += a * 0.001
            x += v * 0.001
        xs.append(sim.truth().p_W[0])
        model_x.append(x)
    xs_a, mx = np.array(xs), np.array(model_x)
    assert xs_a.max() > 0.05  # dragged toward the new suspension point
    assert np.abs(xs_a - mx).max() < 0.25 * 0.10 * 2  # within 25 % of the swing's amplitude
