"""The simulator's model against the numpy model: geometry, masses, assets, keyframe."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from samavatar.geometry import rotation_from_quat
from samavatar.kinematics import ARM_DH, HEAD_DH, mount_transform
from samavatar.mass import mass_properties
from samavatar.params import DEFAULT_ROBOT, POSES
from samavatar.sim.world import ASSETS_DIR, asset_texts, build_world

from .conftest import random_q_lb


@pytest.fixture(scope="module")
def rig():  # type: ignore[no-untyped-def]
    w = build_world("rig")
    return w, mujoco.MjData(w.model)


def _place(world, data, q_lb, quat=None):  # type: ignore[no-untyped-def]
    mujoco.mj_resetDataKeyframe(world.model, data, 0)
    if quat is not None:
        data.qpos[world.ids.base_qpos + 3 : world.ids.base_qpos + 7] = quat
    data.qpos[world.ids.arm_qpos] = q_lb[:10]
    data.qpos[world.ids.head_qpos] = q_lb[10:]
    mujoco.mj_forward(world.model, data)
    b = world.ids.base_qpos
    T_WB = np.eye(4)
    T_WB[:3, :3] = rotation_from_quat(data.qpos[b + 3 : b + 7])
    T_WB[:3, 3] = data.qpos[b : b + 3]
    return T_WB


def test_palm_equals_dh_forward_kinematics(rig, rng) -> None:  # type: ignore[no-untyped-def]
    world, data = rig
    mounts = (DEFAULT_ROBOT.left_arm_mount, DEFAULT_ROBOT.right_arm_mount)
    for _ in range(30):
        q = random_q_lb(rng)
        # tilt and turn the base too, so the check covers the base transform
        axis = rng.normal(size=3)
        angle = rng.uniform(0.1, 0.6)
        quat = np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis / np.linalg.norm(axis)])
        T_WB = _place(world, data, q, quat)
        assert np.degrees(np.arccos(np.clip(T_WB[2, 2], -1, 1))) > 1.0  # really tilted
        for side in range(2):
            T = T_WB @ mount_transform(mounts[side]) @ ARM_DH.forward(q[5 * side : 5 * side + 5])
            site = world.ids.palm_sites[side]
            assert np.linalg.norm(data.site_xpos[site] - T[:3, 3]) < 1e-3  # within 1 mm
            np.testing.assert_allclose(data.site_xmat[site].reshape(3, 3), T[:3, :3], atol=1e-6)


def test_head_camera_follows_the_head_chain(rig, rng) -> None:  # type: ignore[no-untyped-def]
    world, data = rig
    for _ in range(10):
        q = random_q_lb(rng)
        T_WB = _place(world, data, q)
        T = T_WB @ mount_transform(DEFAULT_ROBOT.head_mount) @ HEAD_DH.forward(q[10:])
        cam = world.ids.eye_cameras
        mid = 0.5 * (data.cam_xpos[cam[0]] + data.cam_xpos[cam[1]])
        np.testing.assert_allclose(mid, T[:3, :3] @ [0.012, 0, 0] + T[:3, 3], atol=1e-9)
        baseline = np.linalg.norm(data.cam_xpos[cam[0]] - data.cam_xpos[cam[1]])
        assert baseline == pytest.approx(DEFAULT_ROBOT.head.camera.baseline_m)
        # both eyes look along the head link's x axis (MuJoCo cameras look along -z)
        for c in cam:
            np.testing.assert_allclose(-data.cam_xmat[c].reshape(3, 3)[:, 2], T[:3, 0], atol=1e-9)


def _robot_mass_props(world, data):  # type: ignore[no-untyped-def]
    """Mass, CoM and inertia about O' of the robot subtree, in {B}, from MuJoCo's own data."""
    m = world.model
    base = world.ids.base_body
    bodies = [b for b in range(m.nbody) if _in_subtree(m, b, base)]
    R_WB = data.xmat[base].reshape(3, 3)
    o = data.xpos[base]
    mass = sum(m.body_mass[b] for b in bodies)
    com = sum(m.body_mass[b] * data.xipos[b] for b in bodies) / mass
    inertia = np.zeros((3, 3))
    for b in bodies:
        R = R_WB.T @ data.ximat[b].reshape(3, 3)
        p = R_WB.T @ (data.xipos[b] - o)
        inertia += R @ np.diag(m.body_inertia[b]) @ R.T + m.body_mass[b] * (p @ p * np.eye(3) - np.outer(p, p))
    return mass, R_WB.T @ (com - o), inertia


def _in_subtree(m, b, root):  # type: ignore[no-untyped-def]
    while b != 0:
        if b == root:
            return True
        b = m.body_parentid[b]
    return False


@pytest.mark.parametrize("scene", ["rig", "crane"])
def test_mass_and_com_equal_the_mass_model(scene, rng) -> None:  # type: ignore[no-untyped-def]
    world = build_world(scene)
    data = mujoco.MjData(world.model)
    for q in (np.array(POSES["home"]), random_q_lb(rng), random_q_lb(rng)):
        _place(world, data, q)
        mass, com, inertia = _robot_mass_props(world, data)
        mp = mass_properties(q, world.robot)
        assert mass == pytest.approx(mp.mass_kg, rel=0.01)
        assert mass == pytest.approx(mp.mass_kg, rel=1e-9)  # in fact exactly
        # within 1 % of the arm's reach (4.7 mm); the finger masses make the only difference
        assert np.linalg.norm(com - mp.com_B) < 0.01 * DEFAULT_ROBOT.arm.reach_m
        assert np.linalg.norm(com - mp.com_B) < 2e-4
        np.testing.assert_allclose(inertia, mp.inertia_O_B, atol=0.01 * np.abs(mp.inertia_O_B).max())


def test_rotors_match_params() -> None:
    world = build_world("rig")
    m = world.model
    af = DEFAULT_ROBOT.airframe
    for a in world.ids.rotor_act:
        assert m.actuator_ctrlrange[a, 1] == pytest.approx(af.rotor_max_thrust_n)
        assert m.actuator_dynprm[a, 0] == pytest.approx(af.rotor_time_constant_s)
        assert abs(m.actuator_gear[a, 5]) == pytest.approx(af.rotor_torque_coeff_m)
    # alternating spin directions cancel yaw at equal thrust
    assert sum(m.actuator_gear[a, 5] for a in world.ids.rotor_act) == pytest.approx(0.0)


@pytest.mark.parametrize("scene", ["rig", "crane"])
def test_hover_keyframe_starts_in_equilibrium(scene: str) -> None:
    # at rest in the keyframe nothing accelerates: the base (rotors carrying the hover wrench
    # against the rope's F_t), the sagged elastic joints and the counterweight
    world = build_world(scene)  # type: ignore[arg-type]
    data = mujoco.MjData(world.model)
    key = mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_KEY, "hover")
    assert key >= 0
    mujoco.mj_resetDataKeyframe(world.model, data, key)
    mujoco.mj_forward(world.model, data)
    ids = world.ids
    b = ids.base_qvel
    assert np.abs(data.qacc[b : b + 3]).max() < 0.01  # m/s^2 (0.42 m/s^2 before the rope was stretched)
    assert np.abs(data.qacc[b + 3 : b + 6]).max() < 0.01  # rad/s^2
    assert np.abs(data.qacc[ids.arm_qvel]).max() < 0.5  # the 0.1 kg links: 45 rad/s^2 unsagged
    assert np.abs(data.qacc[ids.generator_qvel]).max() < 0.01
    assert world.tether_force_n > 0.0
    tension = abs(float(data.sensordata[ids.tether_tension_adr]))
    assert tension == pytest.approx(world.tether_force_n, rel=0.002)
    # the joints sit where gravity sags them under their stiffness: below home, by under a degree
    sag = data.qpos[ids.arm_qpos] - np.array(POSES["home"][:10])
    assert 0.0 < np.degrees(np.abs(sag)).max() < 1.0
    # and a step of the simulator from there, rotors held at the keyframe, stays put
    for _ in range(20):
        mujoco.mj_step(world.model, data)
    assert np.abs(data.qvel[b : b + 6]).max() < 0.002


def test_assets_are_up_to_date() -> None:
    # the shipped MJCF files are generated from params: regenerate with `samavatar sim --export`
    for name, text in asset_texts().items():
        assert (ASSETS_DIR / name).read_text() == text, f"{name} is stale: run `samavatar sim --export {ASSETS_DIR}`"


def test_asset_files_load_in_plain_mujoco() -> None:
    for scene in ("rig", "crane", "free"):
        m = mujoco.MjModel.from_xml_path(str(ASSETS_DIR / f"scene_{scene}.xml"))
        assert m.nkey == 1
