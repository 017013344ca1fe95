"""Arms as built (motors, tendon map, elastic joints) and the SoftHand."""

from __future__ import annotations

import numpy as np
import pytest

from samavatar.params import POSES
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


def test_holding_force_is_near_the_papers_20_newtons() -> None:
    sim, obj = grasp_bench("connector")
    c = hold(sim)
    left = motors_from_joints(GRASP_Q)
    hold_cmd = with_arms(c, left, None, np.array([1.0, 0.0]))
    run_for(sim, hold_cmd, 2.0)
    c.z_ref_m += 0.07
    run_for(sim, hold_cmd, 2.0)
    table = sim.model.geom("table").id
    sim.model.geom_contype[table] = sim.model.geom_conaffinity[table] = 0  # nothing but the hand holds it
    pull = 0.0
    while pull < 60.0:
        pull += 0.1  # 10 N/s, slow against the hand's dynamics
        sim.data.xfrc_applied[obj, 2] = -pull
        sim.step(hold_cmd(sim.state()))
        if np.linalg.norm(sim.data.xpos[obj] - sim.data.site_xpos[sim.ids.grasp_sites[0]]) > 0.04:
            break
    assert 8.0 < pull < 40.0, f"slipped at {pull:.1f} N"


def test_fingers_adapt_to_the_shape() -> None:
    # one synergy, different shapes: the fingers stop at different angles on each object
    finals = []
    for kind in ("brick", "connector"):
        sim, _ = grasp_bench(kind)
        c = hold(sim)
        run_for(sim, with_arms(c, motors_from_joints(GRASP_Q), None, np.array([1.0, 0.0])), 2.0)
        finals.append(sim.data.qpos[sim.ids.finger_qpos[0]].copy())
    assert np.abs(finals[0] - finals[1]).max() > 0.3
