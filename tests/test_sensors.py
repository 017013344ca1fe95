"""Motion capture: rate, latency and noise as configured."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from samavatar.params import DEFAULT_SIM
from samavatar.sim.sensors import MotionCapture
from samavatar.sim.simulator import Simulator

from .simtools import hold, run_for


def test_latency_and_rate() -> None:
    params = replace(
        DEFAULT_SIM.sensors,
        mocap_position_noise_m=0.0,
        mocap_attitude_noise_rad=0.0,
        mocap_latency_s=0.02,
        mocap_rate_hz=100.0,
    )
    mc = MotionCapture(params, np.random.default_rng(0))
    for k in range(10):
        mc.sample(k * 0.01, np.array([k * 1.0, 0, 0]), np.array([1.0, 0, 0, 0]))
    assert mc.read(0.045)[0][0] == pytest.approx(2.0)  # newest sample at least 20 ms old: t = 0.02
    p, _, v = mc.read(0.055)  # then t = 0.03
    assert p[0] == pytest.approx(3.0)
    assert v[0] > 0.0  # moving at 100 m/s, low-pass filtered


def test_noise_matches_its_setting() -> None:
    sigma = 0.002
    params = replace(DEFAULT_SIM.sensors, mocap_position_noise_m=sigma, mocap_latency_s=0.0)
    mc = MotionCapture(params, np.random.default_rng(1))
    xs = []
    for k in range(2000):
        mc.sample(k * 0.01, np.zeros(3), np.array([1.0, 0, 0, 0]))
        xs.append(mc.read(k * 0.01)[0])
    assert np.std(np.array(xs)[:, 0]) == pytest.approx(sigma, rel=0.1)


def test_measured_state_tracks_the_truth() -> None:
    sim = Simulator("rig", seed=2)
    log = run_for(sim, hold(sim), 2.0)
    err = np.abs(log["p_meas_W"] - log["p_W"]).max()
    assert err < 0.01  # noise and 5 ms latency at hover speeds
    assert np.abs(log["tether_meas_n"] - log["tether_tension_n"]).max() < 2.0
