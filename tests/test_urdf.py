"""The URDF export against the DH chains, the mass model, the params and the simulator's MJCF."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
import yourdfpy

from samavatar.cli import main
from samavatar.kinematics import frames_B, hand_poses_B
from samavatar.mass import MassModel
from samavatar.params import DEFAULT_ROBOT, DEFAULT_SIM, POSES
from samavatar.sim.mjcf import robot_xml
from samavatar.urdf import rpy_from_rotation, urdf_text, write_urdf

ARM = DEFAULT_ROBOT.arm.chain
HEAD = DEFAULT_ROBOT.head.chain
JOINTS = [f"{s}_q{n}" for s in ("left", "right") for n in range(1, 6)] + ["head_q1", "head_q2"]


@pytest.fixture(scope="module")
def urdf(tmp_path_factory: pytest.TempPathFactory) -> yourdfpy.URDF:
    path = write_urdf(tmp_path_factory.mktemp("urdf"))
    return yourdfpy.URDF.load(str(path))


def random_q(rng: np.random.Generator) -> np.ndarray:
    lo = np.array([*ARM.q_min_rad, *ARM.q_min_rad, *HEAD.q_min_rad])
    hi = np.array([*ARM.q_max_rad, *ARM.q_max_rad, *HEAD.q_max_rad])
    return rng.uniform(lo, hi)


def pose(u: yourdfpy.URDF, frame: str, q: np.ndarray) -> np.ndarray:
    """T_B,frame at joint angles q (the scene graph is updated only when q changes)."""
    if getattr(u, "_q_set", None) is None or not np.array_equal(u._q_set, q):
        u.update_cfg(dict(zip(JOINTS, q, strict=True)))
        u._q_set = q.copy()
    return np.asarray(u.get_transform(frame_to=frame, frame_from="base_link"))


def test_rpy_round_trips_including_at_the_poles(rng: np.random.Generator) -> None:
    from samavatar.geometry import rotation_from_euler

    cases = [rng.uniform(-3.0, 3.0, 3) for _ in range(20)]
    cases += [np.array([0.3, np.pi / 2, -0.2]), np.array([-1.0, -np.pi / 2, 0.4])]
    for roll, pitch, yaw in cases:
        R = rotation_from_euler(roll, pitch, yaw)
        np.testing.assert_allclose(rotation_from_euler(*rpy_from_rotation(R)), R, atol=1e-9)


def test_forward_kinematics_equals_the_dh_chains(urdf: yourdfpy.URDF, rng: np.random.Generator) -> None:
    """Palms, the camera frame and every DH frame of both arms and the head, within 1 mm (and 1e-6
    in rotation) at random joint configurations inside the limits."""
    for _ in range(25):
        q = random_q(rng)
        left, right = hand_poses_B(q)
        f = frames_B(q)
        for name, want in (("left_palm", left), ("right_palm", right), ("head_camera_dh", f.head[-1])):
            got = pose(urdf, name if name != "head_camera_dh" else "head_camera", q)
            if name == "head_camera_dh":  # the camera frame sits 12 mm along x2 from DH frame 2
                want = want.copy()
                want[:3, 3] += want[:3, 0] * 0.012
            assert np.linalg.norm(got[:3, 3] - want[:3, 3]) < 1e-3
            np.testing.assert_allclose(got[:3, :3], want[:3, :3], atol=1e-6)
        for side, dh in (("left", f.left_arm), ("right", f.right_arm)):
            for i in range(1, 5):  # DH frame i is the origin of joint i+1: its link's frame at q_{i+1} = 0
                T_joint = pose(urdf, f"{side}_link{i + 1}", q)
                q_next = q[(0 if side == "left" else 5) + i]
                c, s = np.cos(q_next), np.sin(q_next)
                Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
                np.testing.assert_allclose(T_joint[:3, :3], dh[i][:3, :3] @ Rz, atol=1e-6)
                assert np.linalg.norm(T_joint[:3, 3] - dh[i][:3, 3]) < 1e-3


def test_limits_and_masses_equal_params(urdf: yourdfpy.URDF) -> None:
    for side in ("left", "right"):
        for i in range(5):
            j = urdf.joint_map[f"{side}_q{i + 1}"]
            assert (j.limit.lower, j.limit.upper) == pytest.approx((ARM.q_min_rad[i], ARM.q_max_rad[i]), abs=1e-9)
            assert j.limit.effort == pytest.approx(DEFAULT_SIM.arm.max_joint_torques_nm[i])
            assert j.limit.velocity == pytest.approx(DEFAULT_ROBOT.arm.max_joint_speed_rad_s)
            assert urdf.link_map[f"{side}_link{i + 1}"].inertial.mass == pytest.approx(ARM.inertials[i].mass_kg)
        assert urdf.link_map[f"{side}_base"].inertial.mass == pytest.approx(DEFAULT_ROBOT.arm.shoulder_unit.mass_kg)
    for i in range(2):
        j = urdf.joint_map[f"head_q{i + 1}"]
        assert (j.limit.lower, j.limit.upper) == pytest.approx((HEAD.q_min_rad[i], HEAD.q_max_rad[i]), abs=1e-9)
        assert j.limit.effort == pytest.approx(DEFAULT_SIM.head.max_torque_nm)
        assert urdf.link_map[f"head_link{i + 1}"].inertial.mass == pytest.approx(HEAD.inertials[i].mass_kg)
    assert urdf.link_map["base_link"].inertial.mass == pytest.approx(DEFAULT_ROBOT.airframe.mass_kg)
    assert urdf.link_map["rod"].inertial.mass == pytest.approx(DEFAULT_ROBOT.rod.mass_kg)  # type: ignore[union-attr]
    total = sum(link.inertial.mass for link in urdf.robot.links if link.inertial is not None)
    assert total == pytest.approx(MassModel(DEFAULT_ROBOT).mass_kg, rel=1e-12)


def test_inertials_give_the_mass_models_com_and_inertia(urdf: yourdfpy.URDF, rng: np.random.Generator) -> None:
    """Every inertial placed and turned right: the whole body's CoM and inertia about O' from the
    URDF equal mass.MassModel's, at home and at random configurations."""
    model = MassModel(DEFAULT_ROBOT)
    for q in [np.array(POSES["home"], dtype=float)] + [random_q(rng) for _ in range(10)]:
        m_sum, mc, I_O = 0.0, np.zeros(3), np.zeros((3, 3))
        for link in urdf.robot.links:
            if link.inertial is None:
                continue
            T = pose(urdf, link.name, q) @ (np.eye(4) if link.inertial.origin is None else link.inertial.origin)
            m, R, p = link.inertial.mass, T[:3, :3], T[:3, 3]
            m_sum += m
            mc += m * p
            I_O += R @ link.inertial.inertia @ R.T + m * (float(p @ p) * np.eye(3) - np.outer(p, p))
        want = model.evaluate(q)
        np.testing.assert_allclose(mc / m_sum, want.com_B, atol=1e-9)
        np.testing.assert_allclose(I_O, want.inertia_O_B, atol=1e-9)


def test_the_urdf_matches_the_simulators_model(urdf: yourdfpy.URDF, rng: np.random.Generator) -> None:
    """The MJCF the simulator flies and the URDF put the palms and the eyes in the same place: the
    optical frame looks along the MuJoCo camera's -z, image right = its x, image down = its -y."""
    m = mujoco.MjModel.from_xml_string(robot_xml())
    d = mujoco.MjData(m)
    base = m.body("base").id
    for _ in range(5):
        q = random_q(rng)
        for name, value in zip(JOINTS, q, strict=True):
            d.qpos[m.jnt_qposadr[m.joint(name).id]] = value
        mujoco.mj_kinematics(m, d)
        mujoco.mj_camlight(m, d)
        R_WB, p_WB = d.xmat[base].reshape(3, 3), d.xpos[base]

        def in_B(p: np.ndarray, R: np.ndarray, R_WB: np.ndarray = R_WB, p_WB: np.ndarray = p_WB) -> np.ndarray:
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = R_WB.T @ R, R_WB.T @ (p - p_WB)
            return T

        for side in ("left", "right"):
            s = m.site(f"{side}_palm_site").id
            want = in_B(d.site_xpos[s], d.site_xmat[s].reshape(3, 3))
            got = pose(urdf, f"{side}_palm", q)
            assert np.linalg.norm(got[:3, 3] - want[:3, 3]) < 1e-3
            np.testing.assert_allclose(got[:3, :3], want[:3, :3], atol=1e-6)
            c = m.camera(f"{side}_eye").id
            cam = in_B(d.cam_xpos[c], d.cam_xmat[c].reshape(3, 3))
            opt = pose(urdf, f"{side}_camera_optical_frame", q)
            assert np.linalg.norm(opt[:3, 3] - cam[:3, 3]) < 1e-3
            np.testing.assert_allclose(opt[:3, :3], cam[:3, :3] @ np.diag([1.0, -1.0, -1.0]), atol=1e-6)
    left = pose(urdf, "left_camera_optical_frame", q)
    right = pose(urdf, "right_camera_optical_frame", q)
    baseline = left[:3, :3].T @ (right[:3, 3] - left[:3, 3])
    np.testing.assert_allclose(baseline, [DEFAULT_ROBOT.head.camera.baseline_m, 0.0, 0.0], atol=1e-9)  # right eye at +x


def test_export_cli_writes_a_file_that_loads(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["export", "--urdf", str(tmp_path / "out"), "--no-rod"]) == 0
    path = Path(capsys.readouterr().out.strip())
    assert path == tmp_path / "out" / "sam_a.urdf"
    u = yourdfpy.URDF.load(str(path))
    assert "rod" not in u.link_map and "tether_attach" in u.link_map
    assert sorted(u.actuated_joint_names) == sorted(JOINTS)
    assert path.read_text() == urdf_text(DEFAULT_ROBOT.without_rod())
