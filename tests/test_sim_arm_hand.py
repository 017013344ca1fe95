"""Arms as built (motors, tendon map, elastic joints) and the SoftHand."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from samavatar.params import DEFAULT_SIM, POSES
from samavatar.sim.simulator import Simulator
from samavatar.tendons import motors_from_joints

from .conftest import random_q_lb
from .simtools import GRASP_Q, grasp_bench, hold, run_for, with_arms


def test_motor_commands_bring_the_joints_where_intended(rng: np.random.Generator) -> None:
    sim = Simulator("rig", seed=0)
    c = hold(sim)
    for _ in range(4):
        q = random_q_lb(rng)
        lo, hi = np.array(sim.robot.arm.chain.q_min_rad), np.array(sim.robot.arm.chain.q_max_rad)
        q[:5], q[5:10] = np.clip(q[:5], lo + 0.05, hi - 0.05), np.clip(q[5:10], lo + 0.05, hi - 0.05)
        run_for(sim, with_arms(c, motors_from_joints(q[:5]), motors_from_joints(q[5:10])), 3.0)
        err = np.degrees(np.abs(sim.truth().q_lb[:10] - q[:10]))
        assert err.max() < 1.0, f"joint errors {np.round(err, 2)} deg"
    assert sim.warnings() == {}


def test_motor_speed_limits_the_joint_speed() -> None:
    # the elbow motors turn at most ~4.1 rad/s, so a joint moves at most r * that through F
    sim = Simulator("rig", seed=0)
    c = hold(sim)
    target = np.array(POSES["home"])[:5] + [0.0, 0.8, 0.0, 0.0, 0.0]
    speeds = []
    f = with_arms(c, motors_from_joints(target), None)
    for _ in range(60):
        sim.step(f(sim.state()))
        speeds.append(abs(sim.data.qvel[sim.ids.arm_qvel[1]]))
    elbow_motor = sim.robot.arm.motors[1].max_output_speed_rad_s
    r = sim.robot.arm.tendons.ratio
    # motors 2 and 3 run in opposite directions (F^+ splits the move), so q2 moves at <= 2 r v_max
    assert max(speeds) < 2 * r * elbow_motor * 1.3
    assert max(speeds) > 0.5 * r * elbow_motor  # and it does move near that speed


def _table_under_the_home_palm() -> tuple[Simulator, int]:
    """The rig with a fixed table 5 mm under the left palm at home (the soft fingers fold on it)."""
    import mujoco

    probe = Simulator("rig")
    palm = probe.model.geom("left_palm").id
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    R = probe.data.geom_xmat[palm].reshape(3, 3)
    lowest = min((probe.data.geom_xpos[palm] + R @ (c * probe.model.geom_size[palm]))[2] for c in corners)
    del mujoco
    x, y, _ = probe.data.site_xpos[probe.ids.palm_sites[0]]
    table = f'<geom name="table" class="prop" type="box" size="0.2 0.2 0.02" pos="{x} {y} {lowest - 0.025}"/>'
    sim = Simulator("rig", props_xml=table)
    return sim, sim.model.geom("table").id


def _table_force(sim: Simulator, table: int) -> float:
    import mujoco

    total = np.zeros(3)
    for i in range(sim.data.ncon):
        con = sim.data.contact[i]
        if table in (con.geom1, con.geom2):
            f = np.zeros(6)
            mujoco.mj_contactForce(sim.model, sim.data, i, f)
            total += con.frame.reshape(3, 3).T @ f[:3]  # contact frame -> world
    return float(np.linalg.norm(total))


def test_pushing_a_hand_into_a_table_deflects_the_joints_elastically() -> None:
    # Bench test, as the paper's traction tests: the airframe clamped, the table fixed
    sim, table = _table_under_the_home_palm()
    sim.clamp_base()
    c = hold(sim)
    home = np.array(POSES["home"])[:5]
    raised = home + [0.0, 0.3, 0.0, 0.0, 0.0]
    pressing = home + [0.0, -0.3, 0.0, 0.0, 0.0]  # swing the arm down and back, through the table
    q = np.array(POSES["home"])
    q[:5] = raised
    sim.set_joint_configuration(q)
    run_for(sim, with_arms(c, motors_from_joints(raised), None), 1.0)
    free = sim.truth().q_lb[:5] - sim.arm_joints_for_motors(0)
    run_for(sim, with_arms(c, motors_from_joints(home), None), 1.5)
    run_for(sim, with_arms(c, motors_from_joints(pressing), None), 2.0)
    pressed = sim.truth().q_lb[:5] - sim.arm_joints_for_motors(0)
    force = _table_force(sim, table)
    run_for(sim, with_arms(c, motors_from_joints(raised), None), 2.5)
    released = sim.truth().q_lb[:5] - sim.arm_joints_for_motors(0)
    assert np.degrees(np.abs(free)).max() < 1.0
    assert np.degrees(np.abs(pressed)).max() > 5.0  # the bands give instead of the table
    assert force > 5.0
    assert np.degrees(np.abs(released - free)).max() < 0.5  # then they spring back
    assert sim.warnings() == {}


@pytest.mark.parametrize("kind", ["brick", "connector"])
def test_hand_grasps_and_lifts(kind: str) -> None:
    sim, obj = grasp_bench(kind)
    c = hold(sim)
    left = motors_from_joints(GRASP_Q)
    run_for(sim, with_arms(c, left, None, np.zeros(2)), 1.0)
    z0 = sim.data.xpos[obj][2]
    run_for(sim, with_arms(c, left, None, np.array([1.0, 0.0])), 2.0)
    c.z_ref_m += 0.07
    run_for(sim, with_arms(c, left, None, np.array([1.0, 0.0])), 2.0)
    grasp = sim.data.site_xpos[sim.ids.grasp_sites[0]]
    assert sim.data.xpos[obj][2] - z0 > 0.04  # lifted with the robot
    assert np.linalg.norm(sim.data.xpos[obj] - grasp) < 0.04  # and still in the hand
    assert sim.warnings() == {}


def test_an_open_hand_leaves_the_object_behind() -> None:
    sim, obj = grasp_bench("connector")
    c = hold(sim)
    left = motors_from_joints(GRASP_Q)
    run_for(sim, with_arms(c, left, None, np.zeros(2)), 1.0)
    z0 = sim.data.xpos[obj][2]
    c.z_ref_m += 0.07
    run_for(sim, with_arms(c, left, None, np.zeros(2)), 2.0)
    assert abs(sim.data.xpos[obj][2] - z0) < 0.01


def _lifted(kind: str) -> tuple[Simulator, int, Any]:
    """The object grasped and lifted 7 cm, the table gone: only the hand holds it."""
    sim, obj = grasp_bench(kind)
    c = hold(sim)
    hold_cmd = with_arms(c, motors_from_joints(GRASP_Q), None, np.array([1.0, 0.0]))
    run_for(sim, hold_cmd, 2.0)
    c.z_ref_m += 0.07
    run_for(sim, hold_cmd, 2.0)
    table = sim.model.geom("table").id
    sim.model.geom_contype[table] = sim.model.geom_conaffinity[table] = 0
    return sim, obj, hold_cmd


def _slip_pull(kind: str) -> float:
    sim, obj, hold_cmd = _lifted(kind)
    pull = 0.0
    while pull < 80.0:
        pull += 0.1  # 10 N/s, slow against the hand's dynamics
        sim.data.xfrc_applied[obj, 2] = -pull
        sim.step(hold_cmd(sim.state()))
        if np.linalg.norm(sim.data.xpos[obj] - sim.data.site_xpos[sim.ids.grasp_sites[0]]) > 0.04:
            break
    return pull


def test_holding_force_is_the_papers_20_newtons() -> None:
    # [paper]: holding force ~20 N. The 5 cm brick is the SoftHand-sized case; a slim cylinder
    # is wrapped tighter and holds more
    brick = _slip_pull("brick")
    assert 17.0 < brick < 27.0, f"the brick slipped at {brick:.1f} N"
    connector = _slip_pull("connector")
    assert connector > 17.0, f"the connector slipped at {connector:.1f} N"


def _slip_torque(kind: str, axis: int) -> float:
    """Torque about a world axis at which the object turns 25 deg in the palm (10 N m/s)."""
    sim, obj, hold_cmd = _lifted(kind)
    palm = int(sim.model.site_bodyid[sim.ids.grasp_sites[0]])

    def rel() -> np.ndarray:
        return sim.data.xmat[palm].reshape(3, 3).T @ sim.data.xmat[obj].reshape(3, 3)

    r0 = rel()
    tau = 0.0
    while tau < 6.0:
        tau += 0.01
        sim.data.xfrc_applied[obj, 3 + axis] = tau
        sim.step(hold_cmd(sim.state()))
        turned = np.degrees(np.arccos(np.clip((np.trace(rel() @ r0.T) - 1.0) / 2.0, -1.0, 1.0)))
        gone = np.linalg.norm(sim.data.xpos[obj] - sim.data.site_xpos[sim.ids.grasp_sites[0]]) > 0.04
        if turned > 25.0 or gone:
            break
    return tau


def test_holding_torque_is_the_papers_2_newton_metres() -> None:
    # [paper]: holding torque 2 N m; the brick about the axis across the fingers (world x here)
    best = _slip_torque("brick", 0)
    assert 1.7 < best < 3.0, f"the brick turned under {best:.2f} N m"
    # about the other axes the three fingers give less, but the hand still holds the weight's lever
    assert _slip_torque("brick", 2) > 0.8


def test_arm_holds_the_papers_30_newtons_without_folding() -> None:
    # [paper]: 30 N at the end effector. Airframe clamped; the push at the palm in each direction,
    # at home and reaching forward: the elastic joints give a few degrees, none reaches its limit
    limits = np.array(DEFAULT_SIM.arm.max_joint_torques_nm)
    home, reach = np.array(POSES["home"])[:5], np.array([0.0, 1.3, -0.4, 1.0, 0.0])
    # the worst cases: the elbow's lever at home, the straight-ish arm's down and sideways loads
    cases = ((home, [30.0, 0.0, 0.0]), (home, [0.0, 0.0, 30.0]), (reach, [0.0, 0.0, -30.0]), (reach, [0.0, 30.0, 0.0]))
    for q_left, force in cases:
        sim = Simulator("rig")
        sim.clamp_base()
        q = np.array(POSES["home"])
        q[:5] = q_left
        sim.set_joint_configuration(q)
        c = hold(sim)
        cmd = with_arms(c, motors_from_joints(q_left), None)
        run_for(sim, cmd, 1.0)
        p0 = sim.data.site_xpos[sim.ids.palm_sites[0]].copy()
        q0 = sim.truth().q_lb[:5]
        hand = int(sim.model.site_bodyid[sim.ids.palm_sites[0]])
        sim.push(force, 3.0, body=sim.model.body(hand).name)
        run_for(sim, cmd, 2.5)
        tau = np.abs(sim.data.actuator_force[sim.ids.arm_act[:5]])
        moved = np.linalg.norm(sim.data.site_xpos[sim.ids.palm_sites[0]] - p0)
        assert np.all(tau < 0.95 * limits), (q_left, force, tau)
        assert 0.002 < moved < 0.08, (q_left, force, moved)  # compliant, not folded
        assert np.degrees(np.abs(sim.truth().q_lb[:5] - q0)).max() < 8.0
        assert np.linalg.norm(sim.truth().v_W) < 1e-6  # held still: a static equilibrium


def test_wrist_holds_the_papers_6_newton_metres() -> None:
    sim = Simulator("rig")
    sim.clamp_base()
    c = hold(sim)
    home = np.array(POSES["home"])[:5]
    cmd = with_arms(c, motors_from_joints(home), None)
    run_for(sim, cmd, 1.0)
    hand = int(sim.model.site_bodyid[sim.ids.palm_sites[0]])
    axis_W = sim.data.xmat[hand].reshape(3, 3)[:, 2]  # z5: the wrist's axis
    sim.data.xfrc_applied[hand, 3:] = 6.0 * axis_W
    for _ in range(200):
        sim.data.xfrc_applied[hand, 3:] = 6.0 * axis_W
        sim.step(cmd(sim.state()))
    q5 = sim.truth().q_lb[4]
    tau5 = abs(float(sim.data.actuator_force[sim.ids.arm_act[4]]))
    assert tau5 == pytest.approx(6.0, rel=0.1)  # the band carries it ...
    assert tau5 < DEFAULT_SIM.arm.max_joint_torques_nm[4]  # ... inside its limit
    assert 5.0 < abs(np.degrees(q5)) < 30.0  # turning elastically, not spinning


def test_fingers_adapt_to_the_shape() -> None:
    # one synergy, different shapes: the fingers stop at different angles on each object
    finals = []
    for kind in ("brick", "connector"):
        sim, _ = grasp_bench(kind)
        c = hold(sim)
        run_for(sim, with_arms(c, motors_from_joints(GRASP_Q), None, np.array([1.0, 0.0])), 2.0)
        finals.append(sim.data.qpos[sim.ids.finger_qpos[0]].copy())
    assert np.abs(finals[0] - finals[1]).max() > 0.3


def _finger_speed_at_rest(margin: float, dt_s: float = 0.002) -> tuple[float, float]:
    """(the fingers' armature, their largest speed [rad/s]) over 2 s of the rig at rest, hands open,
    with the synergy's step margin at ``margin``."""
    from dataclasses import replace

    base = replace(DEFAULT_SIM, physics_dt_s=dt_s)
    sim = Simulator("rig", sim=replace(base, hand=replace(base.hand, synergy_step_margin=margin)), seed=0)
    m, d = sim.model, sim.data
    fingers = set(sim.ids.finger_qpos.ravel().tolist())
    dofs = [int(m.jnt_dofadr[j]) for j in range(m.njnt) if int(m.jnt_qposadr[j]) in fingers]
    assert len(dofs) == 12
    top = 0.0
    for k in range(300):
        sim.step()
        if k >= 100:
            top = max(top, float(np.abs(d.qvel[dofs]).max()))
    return float(m.dof_armature[dofs[0]]), top


def test_the_synergy_loop_is_stable_at_the_rigs_step_and_chatters_past_its_limit() -> None:
    """MuJoCo (4.2 on) integrates the synergy tendon's damping explicitly (it spans several
    branches): stable while 6 kv dt / armature < 2. The fingers' armature keeps the 1 ms margin
    (1.2) at every step: 0.0001 at 1 ms (the tasks' figure), 0.0002 at the rig's 2 ms. Just inside
    the limit (1.9) the open hands rest; just past it (2.1) they chatter at rad/s."""
    h = DEFAULT_SIM.hand
    assert h.finger_armature(0.001) == h.joint_armature == 0.0001
    assert h.finger_armature(0.002) == pytest.approx(0.0002, rel=1e-12)
    arm, quiet = _finger_speed_at_rest(h.synergy_step_margin)
    assert arm == pytest.approx(0.0002) and quiet < 0.05
    arm, inside = _finger_speed_at_rest(1.9)
    assert arm == pytest.approx(6 * h.synergy_kv * 0.002 / 1.9) and inside < 0.05
    _, past = _finger_speed_at_rest(2.1)
    assert past > 1.0
