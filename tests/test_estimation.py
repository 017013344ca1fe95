"""The momentum observer (samavatar.control.estimation) against the maths it is built on, and
in the simulator against a known push."""

from __future__ import annotations

import math

import numpy as np
import pytest

from samavatar.control.base import ControllerModel
from samavatar.control.estimation import WrenchObserver
from samavatar.control.planner import OperatorIntent
from samavatar.control.stack import OnboardStack
from samavatar.dynamics import E3, RigidBody, forward_dynamics
from samavatar.geometry import skew
from samavatar.interfaces import AutopilotCommand
from samavatar.params import DEFAULT_CONTROL, EstimationParams, ParameterError
from samavatar.sim.realism import load_world
from samavatar.sim.simulator import Simulator

P = EstimationParams()
DT = 0.01
B = np.array([20.0, 20.0])  # the autopilot's rate gain, as the observer's model has it
TAU_ROTOR = 0.05
MAX_THRUST = 300.0


def _expm(w: np.ndarray) -> np.ndarray:
    th = float(np.linalg.norm(w))
    if th < 1e-12:
        return np.eye(3)
    k = skew(w / th)
    return np.eye(3) + math.sin(th) * k + (1.0 - math.cos(th)) * k @ k


def fly_synthetic(
    seconds: float,
    force_W: np.ndarray,
    torque_B: np.ndarray,
    *,
    step_at_s: float = 1.0,
    model_com_error_B: np.ndarray | None = None,
    angle_mode_between: tuple[float, float] | None = None,
    params: EstimationParams = P,
) -> tuple[WrenchObserver, list[tuple[float, np.ndarray, np.ndarray, bool, np.ndarray]]]:
    """A rigid body (dynamics.forward_dynamics, 1 ms steps) flown at 100 Hz by a level-keeping
    rate law through the command path the observer assumes (delay, M = b (w_d - w), rotor lag);
    a constant external wrench from ``step_at_s``. Returns the observer and its estimates."""
    m, g = 24.0, 9.81
    body = RigidBody(m, np.array([0.01, -0.005, -0.2]), np.diag([2.2, 2.4, 1.5]), np.array([0.0, 0.0, 0.8]), g)
    model_c = body.com_B + (np.zeros(3) if model_com_error_B is None else -model_com_error_B)
    f_t = m * g - 100.0
    obs = WrenchObserver(params, DT, MAX_THRUST, (20.0, 20.0), TAU_ROTOR, 0.8, g)
    R, w, v = np.eye(3), np.zeros(3), np.zeros(3)
    line: list[tuple[float, np.ndarray] | None] = [None] * round(P.command_delay_s / DT)
    thrust, moment = m * g - f_t, np.zeros(2)
    out = []
    sub, h = 10, DT / 10
    a = 1.0 - math.exp(-h / TAU_ROTOR)
    for k in range(round(seconds / DT)):
        t = k * DT
        on = t >= step_at_s
        rp = np.array([math.atan2(R[2, 1], R[2, 2]), -math.asin(R[2, 0])])
        rates = -4.0 * rp
        mode = "angle" if angle_mode_between and angle_mode_between[0] <= t < angle_mode_between[1] else "rate"
        cmd = AutopilotCommand((m * g - f_t) / MAX_THRUST, float(rates[0]), float(rates[1]), 0.0, mode)
        est = obs.update(t, R, v, w, m, model_c, body.inertia_O_B, f_t, cmd, True)
        out.append((t, est.force_W.copy(), est.torque_B.copy(), est.valid, est.com_error_B.copy()))
        line.append((cmd.thrust_fraction * MAX_THRUST, rates) if mode == "rate" else (m * g - f_t, np.zeros(2)))
        flown = line.pop(0)
        for _ in range(sub):
            t_cmd, m_cmd = (m * g - f_t, np.zeros(2)) if flown is None else (flown[0], B * (flown[1] - w[:2]))
            thrust += a * (t_cmd - thrust)
            moment = moment + a * (m_cmd - moment)
            fe, te = (force_W, torque_B) if on else (np.zeros(3), np.zeros(3))
            acc, wd = forward_dynamics(body, R, w, thrust, np.array([*moment, 0.0]), f_t * E3, fe, te)
            v, w, R = v + acc * h, w + wd * h, R @ _expm(w * h)
    return obs, out


def _at(out: list, t: float) -> tuple:  # type: ignore[type-arg]
    return out[round(t / DT)]  # type: ignore[no-any-return]


def test_the_observer_follows_a_step_wrench_through_its_first_order_lag() -> None:
    f, tau = np.array([3.0, -2.0, 5.0]), np.array([1.5, -0.8, 0.0])
    _, out = fly_synthetic(4.0, f, tau)
    kf, kt = P.force_bandwidth_rad_s, P.torque_bandwidth_rad_s
    assert not _at(out, 0.9)[3] or np.allclose(_at(out, 0.9)[1], 0.0, atol=0.02)  # nothing to find yet
    assert np.allclose(_at(out, 0.9)[2], 0.0, atol=0.01)
    # one time constant after the step: 1 - 1/e of it (the discrete lag is a little faster)
    assert _at(out, 1.0 + 1.0 / kt)[2][:2] == pytest.approx((1 - math.exp(-1)) * tau[:2], rel=0.15)
    assert _at(out, 1.0 + 1.0 / kf)[1] == pytest.approx((1 - math.exp(-1)) * f, rel=0.15)
    # five time constants: the wrench itself
    assert _at(out, 1.0 + 5.0 / kf)[1] == pytest.approx(f, rel=0.02)
    assert _at(out, 1.0 + 5.0 / kt)[2][:2] == pytest.approx(tau[:2], rel=0.02)
    assert _at(out, 3.9)[3]  # valid once it has run three time constants of its slowest row


def test_a_steady_torque_from_a_com_off_the_model_is_read_as_that_com_error() -> None:
    dc = np.array([0.02, -0.01, 0.0])  # the body's CoM is 2 cm ahead and 1 cm right of the model's
    quick = EstimationParams(com_time_constant_s=1.0)  # 1 s instead of 5: the same maths, a shorter flight
    _, out = fly_synthetic(8.0, np.zeros(3), np.zeros(3), model_com_error_B=dc, params=quick)
    last = out[-1]
    assert last[4][:2] == pytest.approx(dc[:2], abs=0.0005)  # within half a millimetre
    mg = 24.0 * 9.81
    assert last[2][:2] == pytest.approx([-mg * dc[1], mg * dc[0]], rel=0.02)  # up x dc m g


def test_without_rate_mode_it_stops_and_starts_again() -> None:
    obs, out = fly_synthetic(5.0, np.zeros(3), np.array([1.0, 0.0, 0.0]), angle_mode_between=(2.0, 2.5))
    assert obs.resets >= 2  # the first start, and the gap
    assert not _at(out, 2.2)[3]  # no moment model in angle mode: not valid
    assert not _at(out, 2.6)[3]  # starting again: not valid until it has settled
    assert _at(out, 4.9)[3] and _at(out, 4.9)[2][0] == pytest.approx(1.0, rel=0.05)
    for _, fo, to, _, _ in out:
        assert np.all(np.isfinite(fo)) and np.all(np.isfinite(to))


def test_a_bad_sample_resets_it_and_nothing_non_finite_comes_out() -> None:
    obs = WrenchObserver(P, DT, MAX_THRUST, (20.0, 20.0), TAU_ROTOR, 0.8, 9.81)
    cmd = AutopilotCommand(0.45, 0.0, 0.0, 0.0, "rate")
    I3 = np.eye(3)
    for k in range(50):
        obs.update(k * DT, I3, np.zeros(3), np.zeros(3), 24.0, np.zeros(3), I3, 100.0, cmd, True)
    bad = obs.update(0.5, I3, np.array([np.nan, 0.0, 0.0]), np.zeros(3), 24.0, np.zeros(3), I3, 100.0, cmd, True)
    assert not bad.valid and np.all(np.isfinite(bad.force_W)) and np.all(np.isfinite(bad.torque_B))
    assert not obs.update(0.51, I3, np.zeros(3), np.zeros(3), 24.0, np.zeros(3), I3, math.nan, cmd, True).valid


def test_estimation_parameters_are_checked() -> None:
    with pytest.raises(ParameterError, match=r"estimation\.torque_bandwidth_rad_s"):
        EstimationParams(torque_bandwidth_rad_s=0.0)


def test_in_the_simulator_the_estimate_finds_a_push_on_a_hand_and_whole_body_stays_level() -> None:
    # ideal world (no turbulence, the model's CoM): hover, then 5 N up at a point 0.3 m ahead of
    # and below O' (where a hand would be): force (0, 0, 5) N, torque about O' (0, -1.5, 0) N m.
    # whole-body subtracts the torque it finds: the robot stays level (the proposed law, which
    # knows nothing of it, leans 0.3 deg here, measured)
    sim = Simulator("rig", seed=0, spec=load_world("ideal"))
    stack = OnboardStack(ControllerModel.nominal(sim.cad, sim.cad_tether_force_n), "whole-body", DEFAULT_CONTROL)
    state = sim.state()
    stack.start(state)
    push_at = sim.time + 3.0
    sim.push((0.0, 0.0, 5.0), 5.0, point_local=(0.3, 0.0, -0.3), start_s=push_at)
    before, after, pitch = [], [], []
    while sim.time < push_at + 4.0:
        state = sim.step(stack.tick(state, OperatorIntent(state.t_s)))
        est = stack.observer.estimate
        if push_at - 1.0 <= sim.time < push_at:
            assert est.valid
            before.append(np.concatenate([est.force_W, est.torque_B]))
        elif sim.time >= push_at + 3.0:  # 6 time constants of the force rows after the push
            assert est.valid
            after.append(np.concatenate([est.force_W, est.torque_B]))
        if sim.time >= push_at + 1.0:
            pitch.append(abs(float(sim.truth().euler_rad[1])))
    found = np.mean(after, axis=0) - np.mean(before, axis=0)  # means over 1 s: the force rows' noise is ~0.5 N
    assert found[2] == pytest.approx(5.0, abs=0.5)
    assert found[4] == pytest.approx(-1.5, abs=0.15)
    assert abs(found[3]) < 0.15
    assert math.degrees(max(pitch)) < 0.2


@pytest.mark.parametrize("where", ["grasp point", "ring fingertip"])
def test_a_push_on_a_hand_is_read_from_the_arms_joints_within_a_tenth_and_in_under_0_3_s(where: str) -> None:
    import mujoco

    from samavatar.params import DEFAULT_SIM

    # the push acts where a grasped object sits, or on the end of the ring finger's pad: two of
    # the places the estimate may take a force to act (a force 5 cm off every one of them, on
    # the palm's centre, still reads with an error: 12 N straight up there reads ~9.4 N)
    sim = Simulator("rig", seed=0, spec=load_world("ideal"))
    if where == "grasp point":
        site = int(mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_SITE, "left_grasp_site"))
        body = mujoco.mj_id2name(sim.model, mujoco.mjtObj.mjOBJ_BODY, int(sim.model.site_bodyid[site]))
        point = sim.model.site_pos[site].copy()
    else:
        h = DEFAULT_SIM.hand
        body, point = "left_ring_2", np.array([0.0, 0.0, h.phalanx_length_m + h.phalanx_radius_m])
    stack = OnboardStack(ControllerModel.nominal(sim.cad, sim.cad_tether_force_n), "whole-body", DEFAULT_CONTROL)
    state = sim.state()
    stack.start(state)
    push = np.array([4.0, -3.0, 8.0])  # world frame, 9.4 N
    t_push = sim.time + 2.0
    sim.push(push, 3.0, body=body, point_local=point, start_s=t_push)
    rest, steady, rise = [], [], None
    while sim.time < t_push + 3.0:
        state = sim.step(stack.tick(state, OperatorIntent(state.t_s)))
        hf = stack.hand_forces.estimate
        assert hf.valid.all()
        t = sim.time - t_push
        if -1.0 <= t < 0.0:
            rest.append(hf.force_W.copy())
        elif t >= 2.0:
            steady.append(hf.force_W.copy())
        if rise is None and t >= 0.0 and float(hf.force_W[0] @ push) >= (1 - math.exp(-1)) * float(push @ push):
            rise = t
    assert np.abs(np.mean(rest, axis=0)).max() < 0.5  # nothing touches: the links' weight is explained
    left, right = np.mean(steady, axis=0)
    for k in range(3):
        assert left[k] == pytest.approx(push[k], abs=max(0.1 * abs(push[k]), 1.0)), k
    assert np.abs(right).max() < 0.5  # the other hand felt nothing
    assert rise is not None and rise <= 0.3  # a time constant of at most 0.3 s


def test_the_hand_forces_equal_the_statics_written_out_link_by_link() -> None:
    # tau + G = -J_v^T f for each arm, with G the links' gravity torque summed link by link with
    # np.cross in the arm's own base frame and J_v the Jacobian of the contact point, both rotated
    # into {B} by the mount: what the estimator computes in one pass in {B}
    from samavatar.control.estimation import HandForceEstimator
    from samavatar.kinematics import DHChain, mount_transform
    from samavatar.params import DEFAULT_ROBOT
    from samavatar.tendons import motors_from_joints, tendon_matrix

    robot, p = DEFAULT_ROBOT, DEFAULT_CONTROL.estimation
    est = HandForceEstimator(robot, p, 0.01)
    chain, Ft = DHChain.from_params(robot.arm.chain), tendon_matrix(robot.arm.tendons.ratio)
    links = robot.arm.chain.inertials
    rng = np.random.default_rng(4)
    for _ in range(5):
        q_lb = rng.uniform(-1.0, 1.0, 12)  # the motors a few degrees off the joints: a few N m
        r = robot.arm.tendons.ratio
        q_m = np.concatenate([motors_from_joints(q_lb[5 * s : 5 * s + 5] + rng.normal(0, 0.05, 5), r) for s in (0, 1)])
        g_B = rng.normal(size=3) * 4.0
        f, sigma, palm = est.static_forces(q_lb, q_m, g_B)
        for side, mount in enumerate((robot.left_arm_mount, robot.right_arm_mount)):
            Tm = mount_transform(mount)
            Rm = Tm[:3, :3]
            q, g = q_lb[5 * side : 5 * side + 5], Rm.T @ g_B
            T = chain.frames(q)
            tau = np.array(p.arm_joint_stiffness_nm_rad) * (Ft @ q_m[6 * side : 6 * side + 6] - q)
            G = np.zeros(5)
            for j in range(5):
                for k in range(j, 5):
                    p_k = T[k + 1, :3, :3] @ np.array(links[k].com_m) + T[k + 1, :3, 3]
                    G[j] += T[j, :3, 2] @ np.cross(p_k - T[j, :3, 3], links[k].mass_kg * g)
            point = T[-1, :3, 3] + p.hand_contact_z_m * T[-1, :3, 2]
            Jv = np.column_stack([np.cross(T[j, :3, 2], point - T[j, :3, 3]) for j in range(5)])
            # 5 equations, 3 unknowns: damped least squares (1e-6 m^2, as the estimator's)
            f_ref = -np.linalg.solve(Jv @ Jv.T + 1e-6 * np.eye(3), Jv @ (tau + G))
            np.testing.assert_allclose(f[side], Rm @ f_ref, rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(palm[side], Rm @ point + Tm[:3, 3], atol=1e-12)
            assert sigma[side] == pytest.approx(np.linalg.svd(Jv, compute_uv=False)[-1], rel=1e-9)


def test_a_fingertip_force_is_located_on_its_fingertip_and_read_exactly() -> None:
    # torques made by a force at one candidate point (the statics written out with np.cross in
    # the arm's own frame): the estimator picks that point, among the grasp point and the three
    # fingertips curled by the closure, and reads the force back; a force under the threshold
    # is taken at the grasp point
    from samavatar.control.estimation import HandForceEstimator
    from samavatar.kinematics import DHChain, mount_transform
    from samavatar.params import DEFAULT_ROBOT
    from samavatar.tendons import motors_from_joints, tendon_matrix

    robot, p = DEFAULT_ROBOT, DEFAULT_CONTROL.estimation
    est = HandForceEstimator(robot, p, 0.02)
    chain, Ft = DHChain.from_params(robot.arm.chain), tendon_matrix(robot.arm.tendons.ratio)
    K, r = np.array(p.arm_joint_stiffness_nm_rad), robot.arm.tendons.ratio
    links = robot.arm.chain.inertials
    rng = np.random.default_rng(11)
    g_B = np.array([0.0, 0.0, -robot.g])

    def motors_for(q_lb: np.ndarray, local: np.ndarray, f_B: np.ndarray) -> np.ndarray:
        q_m = []
        for side, mount in enumerate((robot.left_arm_mount, robot.right_arm_mount)):
            Rm = mount_transform(mount)[:3, :3]
            q, g = q_lb[5 * side : 5 * side + 5], Rm.T @ g_B
            T = chain.frames(q)
            G = np.zeros(5)
            for j in range(5):
                for n in range(j, 5):
                    p_n = T[n + 1, :3, :3] @ np.array(links[n].com_m) + T[n + 1, :3, 3]
                    G[j] += T[j, :3, 2] @ np.cross(p_n - T[j, :3, 3], links[n].mass_kg * g)
            point = T[-1, :3, :3] @ local[side] + T[-1, :3, 3]
            Jv = np.column_stack([np.cross(T[j, :3, 2], point - T[j, :3, 3]) for j in range(5)])
            tau = -Jv.T @ (Rm.T @ f_B[side]) - G  # the transmission's torque that balances f
            qm = motors_from_joints(q + tau / K, r)
            np.testing.assert_allclose(Ft @ qm, q + tau / K, atol=1e-12)
            q_m.append(qm)
        return np.concatenate(q_m + [np.zeros(2)])

    picked = set()
    for trial in range(8):
        q_lb = np.array([0.3, 1.0, -0.6, -0.4, 0.2] * 2) + rng.uniform(-0.2, 0.2, 10)
        q_lb = np.concatenate([q_lb, [0.0, 0.0]])
        closure = rng.uniform(0.0, 0.6, 2)
        k = trial % 4
        local = est.contact_candidates(closure)
        f_true = rng.normal(size=(2, 3))
        f_true *= 12.0 / np.linalg.norm(f_true, axis=1, keepdims=True)
        T_palms = est.mass_model.frames(q_lb)[est.mass_model.arm_frame_slots][:, -1]
        f, _, where = est.static_forces(q_lb, motors_for(q_lb, local[:, k], f_true), g_B, closure)
        np.testing.assert_allclose(f, f_true, rtol=1e-3, atol=1e-3)  # the 1e-6 m^2 damping of the solve
        np.testing.assert_allclose(where, np.einsum("sij,sj->si", T_palms[:, :3, :3], local[:, k]) + T_palms[:, :3, 3])
        picked.add(k)
        # 1 N on a fingertip: too small to locate, taken at the grasp point
        _, _, at = est.static_forces(q_lb, motors_for(q_lb, local[:, 1], f_true / 12.0), g_B, closure)
        np.testing.assert_allclose(at, T_palms[:, :3, 3] + p.hand_contact_z_m * T_palms[:, :3, 2], atol=1e-12)
    assert picked == {0, 1, 2, 3}


def test_the_fingertips_curl_with_the_closure_as_the_hand_model_bends_them() -> None:
    from samavatar.control.estimation import HandForceEstimator
    from samavatar.params import DEFAULT_ROBOT, DEFAULT_SIM

    p, h = DEFAULT_CONTROL.estimation, DEFAULT_SIM.hand
    est = HandForceEstimator(DEFAULT_ROBOT, p, 0.02)
    open_, closed = est.contact_candidates(np.array([0.0, 1.0]))
    tip = 2 * h.phalanx_length_m + h.phalanx_radius_m  # straight fingers: the pads' ends
    np.testing.assert_allclose(open_[1:, 2], tip)
    np.testing.assert_allclose(open_[1:, 0], [h.finger_base_x_m, h.finger_base_x_m, -h.finger_base_x_m])
    np.testing.assert_allclose(open_[0], [0.0, 0.0, p.hand_contact_z_m])
    assert p.hand_curl_rad == pytest.approx(h.synergy_length_closed / 6)  # six joints on one tendon
    assert np.all(closed[1:3, 0] < open_[1:3, 0]) and closed[3, 0] > open_[3, 0]  # toward the centre line
    assert np.all(closed[1:, 2] < open_[1:, 2])
