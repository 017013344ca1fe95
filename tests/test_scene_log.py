"""The log's 3D scene for Foxglove: well-known schemas, and transforms that put the robot where the
simulator has it."""

from __future__ import annotations

import io
import json
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yourdfpy
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from PIL import Image

from samavatar.cli.sim import hold_controller_for
from samavatar.geometry import rotation_from_quat
from samavatar.record.log import read_log
from samavatar.record.loop import run
from samavatar.sim.simulator import Simulator
from samavatar.urdf import urdf_text

SCHEMAS = {
    "/samavatar/tick": ("samavatar.sim.tick", "json"),
    "/tf": ("foxglove.FrameTransforms", "protobuf"),
    "/robot_description": ("samavatar.RobotDescription", "json"),
    "/robot_model": ("foxglove.SceneUpdate", "protobuf"),
    "/left_eye/compressed": ("foxglove.CompressedImage", "protobuf"),
    "/right_eye/compressed": ("foxglove.CompressedImage", "protobuf"),
    "/left_eye/calibration": ("foxglove.CameraCalibration", "protobuf"),
    "/right_eye/calibration": ("foxglove.CameraCalibration", "protobuf"),
}


@pytest.fixture(scope="module")
def logged(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Simulator]:
    path = tmp_path_factory.mktemp("scene") / "run.mcap"
    sim = Simulator("rig", seed=1)
    run(sim, hold_controller_for(sim), 1.0, log_path=path, images_hz=10.0, ros2_log=path.with_name("bag"))
    mujoco.mj_kinematics(sim.model, sim.data)  # the final state's poses, for the comparison
    mujoco.mj_camlight(sim.model, sim.data)
    return path, sim


def _decoded(path: Path, topic: str) -> list:  # type: ignore[type-arg]
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return [(m.log_time, d) for _, _, m, d in reader.iter_decoded_messages(topics=[topic])]


def test_the_log_holds_foxgloves_well_known_schemas(logged: tuple[Path, Simulator]) -> None:
    path, _ = logged
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    found = {c.topic: (summary.schemas[c.schema_id].name, c.message_encoding) for c in summary.channels.values()}
    assert found == SCHEMAS
    counts = {c.topic: summary.statistics.channel_message_counts[c.id] for c in summary.channels.values()}  # type: ignore[union-attr]
    assert counts["/samavatar/tick"] == 100 and counts["/tf"] == 101  # every tick, and the fixed frames once
    assert counts["/left_eye/compressed"] == counts["/right_eye/calibration"] == 10  # 10 Hz
    assert len(read_log(path).t_s) == 100  # the tick channel reads back as before


def test_the_transforms_put_the_palms_and_eyes_where_the_simulator_has_them(logged: tuple[Path, Simulator]) -> None:
    path, sim = logged
    tree: dict[str, tuple[str, np.ndarray]] = {}
    for _, msg in _decoded(path, "/tf"):  # the latest transform of every frame: the run's end
        for tf in msg.transforms:
            T = np.eye(4)
            q = tf.rotation
            T[:3, :3] = rotation_from_quat([q.w, q.x, q.y, q.z])
            T[:3, 3] = [tf.translation.x, tf.translation.y, tf.translation.z]
            tree[tf.child_frame_id] = (tf.parent_frame_id, T)

    def in_world(frame: str) -> np.ndarray:
        T = np.eye(4)
        while frame != "world":
            parent, T_p = tree[frame]
            T, frame = T_p @ T, parent
        return T

    m, d = sim.model, sim.data
    for side in ("left", "right"):
        s = m.site(f"{side}_palm_site").id
        got = in_world(f"{side}_palm")
        assert np.linalg.norm(got[:3, 3] - d.site_xpos[s]) < 1e-3
        np.testing.assert_allclose(got[:3, :3], d.site_xmat[s].reshape(3, 3), atol=1e-3)
        c = m.camera(f"{side}_eye").id
        opt = in_world(f"{side}_camera_optical_frame")
        assert np.linalg.norm(opt[:3, 3] - d.cam_xpos[c]) < 1e-3
        # the optical frame looks along the MuJoCo camera's -z; image right is its x, down its -y
        np.testing.assert_allclose(opt[:3, :3], d.cam_xmat[c].reshape(3, 3) @ np.diag([1.0, -1.0, -1.0]), atol=1e-3)


def test_model_description_and_images(logged: tuple[Path, Simulator], tmp_path: Path) -> None:
    path, sim = logged
    [(_, model)] = _decoded(path, "/robot_model")
    links = {e.frame_id for e in model.entities}
    assert {"base_link", "left_link4", "right_palm", "head_link2", "rod"} <= links
    assert all(e.frame_locked and (len(e.cubes) + len(e.cylinders)) > 0 for e in model.entities)
    with path.open("rb") as f:
        [(_, _, raw)] = list(make_reader(f).iter_messages(topics=["/robot_description"]))
    urdf = json.loads(raw.data)["data"]
    assert urdf == urdf_text(sim.robot)
    (tmp_path / "r.urdf").write_text(urdf)
    assert len(yourdfpy.URDF.load(str(tmp_path / "r.urdf")).actuated_joint_names) == 12
    for eye in ("left", "right"):
        images = _decoded(path, f"/{eye}_eye/compressed")
        cals = _decoded(path, f"/{eye}_eye/calibration")
        _, img = images[-1]
        assert img.format == "jpeg" and img.frame_id == f"{eye}_camera_optical_frame"
        pixels = np.asarray(Image.open(io.BytesIO(img.data)))
        assert pixels.shape == (180, 320, 3) and pixels.std() > 5.0  # a picture, not a blank
        _, cal = cals[-1]
        assert (cal.width, cal.height) == (320, 180) and cal.K[0] == pytest.approx(cal.K[4]) and cal.K[2] == 160.0


def test_the_frame_tree_at_any_attitude_and_joint_angles(rng: np.random.Generator) -> None:
    """The encoder's tree (fixed frames + the tick's) against the body pose and the DH chains, far
    from level and home (the simulated runs above stay near both)."""
    from samavatar.geometry import rotation_from_euler
    from samavatar.kinematics import hand_poses_B
    from samavatar.params import DEFAULT_ROBOT
    from samavatar.record.scene import SceneEncoder

    enc = SceneEncoder(DEFAULT_ROBOT)
    fixed = {j.child: (j.parent, j.origin) for j in enc.fixed}
    arm, head = DEFAULT_ROBOT.arm.chain, DEFAULT_ROBOT.head.chain
    lo = np.array([*arm.q_min_rad, *arm.q_min_rad, *head.q_min_rad])
    hi = np.array([*arm.q_max_rad, *arm.q_max_rad, *head.q_max_rad])
    for _ in range(20):
        p, euler, q = rng.uniform(-2.0, 2.0, 3), rng.uniform([-1.2, -1.2, -3.1], [1.2, 1.2, 3.1]), rng.uniform(lo, hi)
        tree = dict(fixed) | {child: (parent, T) for parent, child, T in enc.transforms(p, euler, q)}

        def in_world(frame: str, tree: dict = tree) -> np.ndarray:  # type: ignore[type-arg]
            T = np.eye(4)
            while frame != "world":
                parent, T_p = tree[frame]
                T, frame = T_p @ T, parent
            return T

        T_WB = np.eye(4)
        T_WB[:3, :3], T_WB[:3, 3] = rotation_from_euler(*euler), p
        for name, T_B in zip(("left_palm", "right_palm"), hand_poses_B(q), strict=True):
            np.testing.assert_allclose(in_world(name), T_WB @ T_B, atol=1e-9)


def test_a_live_foxglove_viewer_gets_the_frames_and_the_eyes() -> None:
    """A WebSocket client speaking Foxglove's protocol (foxglove.sdk.v1) to `FoxgloveLive`
    while the loop runs: the channels are advertised with their schemas; the frames and an eye
    arrive and decode."""
    import base64
    import struct
    import threading
    import time

    from mcap.records import Schema
    from websockets.sync.client import connect

    from samavatar.record.live import FoxgloveLive

    sim = Simulator("rig", seed=2)
    live = FoxgloveLive(sim.robot, port=0)
    done, seen = threading.Event(), threading.Event()

    class SeenError(Exception):  # not an error: the viewer has seen what it came for
        pass

    def stop_once_seen(sim: Simulator, i: int) -> None:
        if seen.is_set():
            raise SeenError  # the viewer has what it came for: end the run (it would go on 20 s)

    def fly() -> None:
        try:
            run(sim, hold_controller_for(sim), 20.0, live=live, images_hz=5.0, on_tick=stop_once_seen)
        except SeenError:
            pass
        finally:
            done.set()

    try:
        threading.Thread(target=fly, daemon=True).start()
        with connect(live.url, subprotocols=["foxglove.sdk.v1"]) as ws:
            chans: dict[str, dict] = {}  # type: ignore[type-arg]
            while not {"/tf", "/left_eye/compressed", "/robot_model"} <= set(chans):
                m = ws.recv(timeout=30.0)  # the run starts its render process first: seconds on a busy CPU
                if isinstance(m, str) and json.loads(m)["op"] == "advertise":
                    chans |= {c["topic"]: c for c in json.loads(m)["channels"]}
            assert chans["/tf"]["schemaName"] == "foxglove.FrameTransforms" and chans["/tf"]["encoding"] == "protobuf"
            subs: dict[int, str] = {}

            def subscribe(topics: list[str]) -> None:
                new = {len(subs) + 1 + k: t for k, t in enumerate(topics)}
                subs.update(new)
                msg = [{"id": k, "channelId": chans[t]["id"]} for k, t in new.items()]
                ws.send(json.dumps({"op": "subscribe", "subscriptions": msg}))

            subscribe(["/tf", "/left_eye/compressed"])
            got: dict[str, object] = {}
            while len(got) < 2 and not done.is_set():
                m = ws.recv(timeout=5.0)
                if isinstance(m, str) and json.loads(m)["op"] == "status" and "Unknown channel" in m:
                    # foxglove-sdk 0.30 sends an advertisement before it records the channel for this
                    # client (connected_client.rs, advertise_channels): a subscription that arrives in
                    # between is refused. A viewer asks again, as Foxglove's app does on the next change.
                    cid = int(json.loads(m)["message"].rsplit(":", 1)[1])
                    time.sleep(0.1)
                    subscribe([t for t, c in chans.items() if c["id"] == cid])
                if isinstance(m, bytes) and m[0] == 1:  # message data: opcode, subscription, log time, payload
                    sub, _ = struct.unpack("<IQ", m[1:13])
                    c = chans[subs[sub]]
                    decode = DecoderFactory().decoder_for(
                        "protobuf",
                        Schema(id=sub, name=c["schemaName"], encoding="protobuf", data=base64.b64decode(c["schema"])),
                    )
                    assert decode is not None
                    got[subs[sub]] = decode(m[13:])
        frames = {tf.child_frame_id for tf in got["/tf"].transforms}  # type: ignore[attr-defined]
        assert "base_link" in frames or "left_palm" in frames  # a tick's, or the repeated fixed frames
        pixels = np.asarray(Image.open(io.BytesIO(got["/left_eye/compressed"].data)))  # type: ignore[attr-defined]
        assert pixels.shape == (180, 320, 3)
    finally:
        seen.set()
        done.wait(10.0)
        live.close()


def test_teleops_robot_serves_its_ticks_and_events_live() -> None:
    """`samavatar teleop --foxglove`: the robot side's live view gets every tick and the events."""
    from websockets.sync.client import connect

    from samavatar.teleop.side import RobotSide

    robot = RobotSide("rig")
    url = robot.start_live(port=0)
    try:
        robot.tick()
        robot.log_event(robot.sim.time, "mode idle -> flying: armed")
        with connect(url, subprotocols=["foxglove.sdk.v1"]) as ws:
            topics: set[str] = set()
            while not {"/tf", "/events", "/samavatar/tick"} <= topics:
                m = ws.recv(timeout=5.0)
                if isinstance(m, str) and json.loads(m)["op"] == "advertise":
                    topics |= {c["topic"] for c in json.loads(m)["channels"]}
    finally:
        robot.close_log()
    assert robot._live is None  # closed with the log


def test_the_ros2_flavour_reads_back_with_rosbags(logged: tuple[Path, Simulator]) -> None:
    """The rosbag2 beside the MCAP: ROS 2 types in CDR, the latched topics transient local, the
    joints and frames those of the tick log, the URDF, the eyes."""
    from rosbags.interfaces import QosDurability
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    path, sim = logged
    ts = get_typestore(Stores.ROS2_JAZZY)
    ticks = read_log(path)
    with Reader(path.with_name("bag")) as bag:
        types = {c.topic: c.msgtype for c in bag.connections}
        assert types == {
            "/tf": "tf2_msgs/msg/TFMessage",
            "/tf_static": "tf2_msgs/msg/TFMessage",
            "/robot_description": "std_msgs/msg/String",
            "/joint_states": "sensor_msgs/msg/JointState",
            "/mocap/pose": "geometry_msgs/msg/PoseStamped",
            "/tether/load": "geometry_msgs/msg/WrenchStamped",
            "/zed/zed_node/left/color/rect/image/compressed": "sensor_msgs/msg/CompressedImage",
            "/zed/zed_node/right/color/rect/image/compressed": "sensor_msgs/msg/CompressedImage",
            "/zed/zed_node/left/color/rect/camera_info": "sensor_msgs/msg/CameraInfo",
            "/zed/zed_node/right/color/rect/camera_info": "sensor_msgs/msg/CameraInfo",
        }
        latched = {c.topic for c in bag.connections if c.ext.offered_qos_profiles}
        assert latched == {"/tf_static", "/robot_description"}
        for c in bag.connections:
            if c.topic in latched:
                assert c.ext.offered_qos_profiles[0].durability == QosDurability.TRANSIENT_LOCAL
        msgs: dict[str, list] = {}  # type: ignore[type-arg]
        for c, t, raw in bag.messages():
            msgs.setdefault(c.topic, []).append((t, ts.deserialize_cdr(raw, c.msgtype)))
    [(_, description)] = msgs["/robot_description"]
    assert description.data == urdf_text(sim.robot)
    joints = msgs["/joint_states"]
    assert len(joints) == len(ticks.t_s) == 100
    assert joints[0][1].name[:2] == ["left_q1", "left_q2"] and joints[0][1].name[-1] == "head_q2"
    np.testing.assert_allclose(np.array([m.position for _, m in joints]), ticks["q_lb"], atol=1e-12)
    np.testing.assert_allclose([m.wrench.force.z for _, m in msgs["/tether/load"]], ticks["tether_meas_n"])
    tree: dict[str, tuple[str, np.ndarray]] = {}
    for topic in ("/tf_static", "/tf"):
        for _, m in msgs[topic]:
            for tf in m.transforms:
                T = np.eye(4)
                r = tf.transform.rotation
                T[:3, :3] = rotation_from_quat([r.w, r.x, r.y, r.z])
                T[:3, 3] = [tf.transform.translation.x, tf.transform.translation.y, tf.transform.translation.z]
                tree[tf.child_frame_id] = (tf.header.frame_id, T)
    T, frame = np.eye(4), "left_palm"
    while frame != "world":
        parent, T_p = tree[frame]
        T, frame = T_p @ T, parent
    s = sim.model.site("left_palm_site").id
    assert np.linalg.norm(T[:3, 3] - sim.data.site_xpos[s]) < 1e-3
    _, img = msgs["/zed/zed_node/right/color/rect/image/compressed"][-1]
    assert img.format == "jpeg" and img.header.frame_id == "right_camera_optical_frame"
    assert np.asarray(Image.open(io.BytesIO(bytes(img.data)))).shape == (180, 320, 3)
    _, info = msgs["/zed/zed_node/right/color/rect/camera_info"][-1]
    assert info.p[3] == pytest.approx(-info.k[0] * sim.robot.head.camera.baseline_m)  # Tx = -f B
