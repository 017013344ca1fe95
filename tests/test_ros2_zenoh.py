"""rmw_zenoh's wire conventions: golden strings from its design document, and a node publishing
through a Zenoh router on loopback to a subscriber that uses only zenoh and rosbags' CDR."""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Iterator

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from samavatar.ros2 import rmw_zenoh as rz

STRING_HASH = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"  # the design document's
ADD_TWO_INTS_HASH = "RIHS01_e118de6bf5eeb66a2491b5bda11202e7b68f198d6f67922cf30364858239c81a"


def test_key_expressions_and_type_names_are_the_design_documents() -> None:
    ts = get_typestore(Stores.ROS2_JAZZY)
    assert ts.hash_rihs01("std_msgs/msg/String") == STRING_HASH  # the library's RIHS01 against the document's
    assert rz.dds_type_name("std_msgs/msg/String") == "std_msgs::msg::dds_::String_"
    assert (
        rz.topic_keyexpr(0, "chatter", "std_msgs/msg/String", STRING_HASH)
        == f"0/chatter/std_msgs::msg::dds_::String_/{STRING_HASH}"
    )
    assert (
        rz.topic_keyexpr(0, "chatter", "std_msgs/msg/String", STRING_HASH, namespace="/robot1")
        == f"0/robot1/chatter/std_msgs::msg::dds_::String_/{STRING_HASH}"
    )
    assert (
        rz.topic_keyexpr(2, "/add_two_ints", "example_interfaces/srv/AddTwoInts", ADD_TWO_INTS_HASH)
        == f"2/add_two_ints/example_interfaces::srv::dds_::AddTwoInts_/{ADD_TWO_INTS_HASH}"
    )
    for bad in ("String", "std_msgs/String", "std_msgs/foo/String", "a//b"):
        with pytest.raises(ValueError, match="package/msg/Name"):
            rz.dds_type_name(bad)
    with pytest.raises(ValueError, match="ROS_DOMAIN_ID"):
        rz.topic_keyexpr(300, "chatter", "std_msgs/msg/String", STRING_HASH)


def test_liveliness_tokens_and_qos_are_the_design_documents() -> None:
    assert rz.node_token(2, "aac3178e146ba6f1fc6e6a4085e77f21", 0, "listener") == (
        "@ros2_lv/2/aac3178e146ba6f1fc6e6a4085e77f21/0/0/NN/%/%/listener"
    )
    sub = rz.entity_token(
        2,
        "aac3178e146ba6f1fc6e6a4085e77f21",
        0,
        10,
        "MS",
        "listener",
        "chatter",
        "std_msgs/msg/String",
        STRING_HASH,
        rz.Qos(depth=10),
    )
    assert sub == (
        "@ros2_lv/2/aac3178e146ba6f1fc6e6a4085e77f21/0/10/MS/%/%/listener/%chatter/std_msgs::msg::dds_::String_/"
        f"{STRING_HASH}/::,10:,:,:,,"
    )
    pub = rz.entity_token(
        2,
        "8b20917502ee955ac4476e0266340d5c",
        0,
        10,
        "MP",
        "talker",
        "/chatter",
        "std_msgs/msg/String",
        STRING_HASH,
        rz.Qos(depth=7),
    )
    assert pub.endswith(f"/0/10/MP/%/%/talker/%chatter/std_msgs::msg::dds_::String_/{STRING_HASH}/::,7:,:,:,,")
    # non-default fields are the rmw enums' integers, defaults stay empty
    assert rz.Qos().keyexpr() == "::,:,:,:,,"
    assert rz.SENSOR_QOS.keyexpr() == "2::,5:,:,:,,"
    assert rz.LATCHED_QOS.keyexpr() == ":1:,1:,:,:,,"
    assert rz.Qos(history=rz.KEEP_ALL, deadline=(1, 500)).keyexpr() == "::2,:1,500:,:,,"
    assert rz.mangle("/robot1/arm") == "%robot1%arm" and rz.mangle("") == "%"
    with pytest.raises(ValueError, match="entity kind"):
        rz.entity_token(0, "z", 0, 1, "NN", "n", "t", "std_msgs/msg/String", STRING_HASH, rz.Qos())


ADD_TWO_INTS_HASH = "RIHS01_e118de6bf5eeb66a2491b5bda11202e7b68f198d6f67922cf30364858239c81a"  # the design document's


def test_service_type_hashes_and_tokens_are_the_design_documents() -> None:
    """A service's hash is REP-2016's over request, response and event (rosidl's char as uint8):
    the design document's AddTwoInts key expression and server / client tokens, to the letter."""
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    assert rz.register_service(ts, "example_interfaces/srv/AddTwoInts") == ADD_TWO_INTS_HASH
    # std_srvs/srv/Empty as ROS 2 Jazzy publishes it (an empty request and response)
    assert rz.register_service(ts, "std_srvs/srv/Empty") == (
        "RIHS01_5888399dedec5ccc85ea6451949fd2c9f97bfdf963f9a588821639fcd31b5d19"
    )
    assert rz.register_service(ts, "std_srvs/srv/Trigger").startswith("RIHS01_")
    assert rz.topic_keyexpr(2, "add_two_ints", "example_interfaces/srv/AddTwoInts", ADD_TWO_INTS_HASH) == (
        "2/add_two_ints/example_interfaces::srv::dds_::AddTwoInts_/" + ADD_TWO_INTS_HASH
    )
    for kind, zid, node in (
        ("SS", "f9980ee0495eaafb3e38f0d19e2eae12", "add_two_ints_server"),
        ("SC", "e1dc8d1b45ae8717fce78689cc655685", "add_two_ints_client"),
    ):
        token = rz.entity_token(
            2,
            zid,
            0,
            10,
            kind,
            node,
            "add_two_ints",
            "example_interfaces/srv/AddTwoInts",
            ADD_TWO_INTS_HASH,
            rz.SERVICE_QOS,
        )
        assert token == (
            f"@ros2_lv/2/{zid}/0/10/{kind}/%/%/{node}/%add_two_ints/example_interfaces::srv::dds_::AddTwoInts_/"
            f"{ADD_TWO_INTS_HASH}/::,10:,:,:,,"
        )
    with pytest.raises(ValueError, match="service type"):
        rz.register_service(ts, "std_srvs/srv/SetBool")


def test_the_attachment_is_33_bytes_and_bad_ones_are_named() -> None:
    gid = rz.entity_gid("@ros2_lv/0/z/0/10/MP/%/%/n/%t/std_msgs::msg::dds_::String_/h/::,:,:,:,,")
    assert len(gid) == 16 and gid == rz.entity_gid(
        "@ros2_lv/0/z/0/10/MP/%/%/n/%t/std_msgs::msg::dds_::String_/h/::,:,:,:,,"
    )
    a = rz.encode_attachment(7, 1_700_000_000_123_456_789, gid)
    assert len(a) == 33 and a[:8] == (7).to_bytes(8, "little") and a[16] == 16 and a[17:] == gid
    assert rz.decode_attachment(a) == (7, 1_700_000_000_123_456_789, gid)
    for bad, why in ((a[:32], "33 bytes"), (None, "33 bytes"), (a[:16] + b"\x08" + a[17:], "GID length")):
        with pytest.raises(ValueError, match=why):
            rz.decode_attachment(bad)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
def router() -> Iterator[str]:
    import zenoh

    endpoint = f"tcp/127.0.0.1:{_free_port()}"
    r = zenoh.open(rz.session_config("router", listen=endpoint))
    try:
        yield endpoint
    finally:
        r.close()


def test_a_node_publishes_through_a_router_to_a_plain_zenoh_subscriber(router: str) -> None:
    """A `JointState` from a node (peer of the router): a subscriber session using only zenoh and
    rosbags' CDR receives it on the documented key expression, with the attachment; it sees the
    node's and the publisher's liveliness tokens; the package's own subscription decodes it and
    drops a sample that is not CDR."""
    import zenoh

    ts = get_typestore(Stores.ROS2_JAZZY)
    want_key = rz.topic_keyexpr(
        0, "joint_states", "sensor_msgs/msg/JointState", ts.hash_rihs01("sensor_msgs/msg/JointState")
    )
    plain = zenoh.open(rz.session_config("client", connect=router))
    got: list[tuple[str, bytes, bytes]] = []
    tokens: list[str] = []
    lock = threading.Lock()

    def on_data(s: zenoh.Sample) -> None:
        with lock:
            got.append((str(s.key_expr), bytes(s.payload), bytes(s.attachment) if s.attachment else b""))

    def on_token(s: zenoh.Sample) -> None:
        with lock:
            tokens.append(str(s.key_expr))

    plain.declare_subscriber("0/**", on_data)
    plain.liveliness().declare_subscriber("@ros2_lv/0/**", on_token, history=True)
    node = rz.Node("sim", connect=router)
    received: list[object] = []
    node.subscription("joint_states", "sensor_msgs/msg/JointState", lambda m, t: received.append(m))
    pub = node.publisher("joint_states", "sensor_msgs/msg/JointState")
    try:
        msg = node.msg(
            "sensor_msgs/msg/JointState",
            header=node.msg("std_msgs/msg/Header", stamp=node.stamp(1.25), frame_id=""),
            name=["left_q1", "left_q2"],
            position=np.array([0.1, -0.2]),
            velocity=np.zeros(0),
            effort=np.zeros(0),
        )
        deadline = time.time() + 10.0
        while time.time() < deadline and (len(got) < 2 or len(received) < 2):
            pub.publish(msg)
            time.sleep(0.1)
        plain.put(want_key, b"not cdr", attachment=b"short")  # garbage on the topic: dropped, counted
        time.sleep(0.3)
    finally:
        sub_rejected = node._entities[0].rejected  # type: ignore[union-attr]
        node.close()
        plain.close()
    with lock:
        data = [g for g in got if g[0] == want_key and g[1] != b"not cdr"]
        assert data, got
        _, payload, att = data[-1]
        decoded = ts.deserialize_cdr(payload, "sensor_msgs/msg/JointState")
        assert decoded.name == ["left_q1", "left_q2"] and np.allclose(decoded.position, [0.1, -0.2])
        assert decoded.header.stamp.sec == 1 and decoded.header.stamp.nanosec == 250_000_000
        seq, t_ns, gid = rz.decode_attachment(att)
        assert seq >= 1 and abs(t_ns - time.time_ns()) < 60e9 and gid == pub.gid == rz.entity_gid(pub.token)
        assert node.token in tokens and pub.token in tokens
        assert pub.token.startswith(f"@ros2_lv/0/{node.zid}/0/") and "/MP/%/%/sim/%joint_states/" in pub.token
    assert len(received) >= 2 and sub_rejected == 1


@pytest.mark.parametrize("command", ["sim --ros2", "ros2 sim"])
def test_sim_publishes_the_robot_to_ros2_through_the_router(router: str, command: str) -> None:
    """`samavatar sim --ros2` (the hold controller) and `samavatar ros2 sim` (the robot that takes
    its commands over ROS 2; here flying its autopilot's failsafe, nobody commands it) against a
    router on loopback; a subscriber with zenoh and rosbags' CDR alone decodes tf, joint_states,
    an eye and the load cell (and `ros2 sim`'s IMU and motion capture), each on its documented
    key expression, each with an attachment whose GID is that of a publisher token it saw."""
    import os
    import subprocess
    import sys

    import zenoh

    ts = get_typestore(Stores.ROS2_JAZZY)
    want = {
        "tf": "tf2_msgs/msg/TFMessage",
        "tf_static": "tf2_msgs/msg/TFMessage",
        "joint_states": "sensor_msgs/msg/JointState",
        "tether/load": "geometry_msgs/msg/WrenchStamped",
        "zed/zed_node/left/color/rect/image/compressed": "sensor_msgs/msg/CompressedImage",
        "clock": "rosgraph_msgs/msg/Clock",
    }
    if command == "ros2 sim":
        want |= {"dji_sdk/imu": "sensor_msgs/msg/Imu", "mocap/pose": "geometry_msgs/msg/PoseStamped"}
    keys = {rz.topic_keyexpr(0, t, ty, ts.hash_rihs01(ty)): (t, ty) for t, ty in want.items()}
    plain = zenoh.open(rz.session_config("client", connect=router))
    samples: dict[str, tuple[bytes, bytes]] = {}
    tokens: set[str] = set()
    lock = threading.Lock()

    def on_data(s: zenoh.Sample) -> None:
        with lock:
            samples[str(s.key_expr)] = (bytes(s.payload), bytes(s.attachment) if s.attachment else b"")

    def on_token(s: zenoh.Sample) -> None:
        with lock:
            tokens.add(str(s.key_expr))

    plain.declare_subscriber("0/**", on_data)
    plain.liveliness().declare_subscriber("@ros2_lv/0/**", on_token, history=True)
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "osmesa")}
    if command == "sim --ros2":
        args = ["sim", "--duration", "4", "--ros2", "--ros2-router", router, "--quiet", "--log-images", "5"]
    else:
        args = ["ros2", "sim", "--wait", "0", "--duration", "4", "--router", router, "--images", "5"]
    proc = subprocess.run(
        [sys.executable, "-m", "samavatar", *args], capture_output=True, text=True, timeout=120, env=env
    )
    plain.close()
    assert proc.returncode == 0, proc.stderr
    assert "node samavatar_sim" in proc.stderr
    with lock:
        assert set(keys) <= set(samples), sorted(set(keys) - set(samples))
        nodes = [t for t in tokens if t.endswith("/NN/%/%/samavatar_sim")]
        assert len(nodes) == 1
        zid = nodes[0].split("/")[2]
        pubs = {t.split("/")[9]: t for t in tokens if f"/{zid}/0/" in t and "/MP/" in t}  # mangled topic -> token
        for key, (topic, ty) in keys.items():
            payload, att = samples[key]
            msg = ts.deserialize_cdr(payload, ty)
            token = pubs[rz.mangle("/" + topic)]
            assert token.split("/")[10:12] == [rz.dds_type_name(ty), ts.hash_rihs01(ty)]
            _, _, gid = rz.decode_attachment(att)
            assert gid == rz.entity_gid(token)
            if topic == "tf":
                assert {t.child_frame_id for t in msg.transforms} >= {"base_link", "left_link1", "head_link2"}
            elif topic == "joint_states":
                assert len(msg.name) == 12 and msg.name[0] == "left_q1"
                assert len(msg.velocity) == (12 if command == "ros2 sim" else 0)  # the encoders' rates to fly on
            elif topic == "dji_sdk/imu":
                assert msg.header.frame_id == "base_link" and abs(msg.angular_velocity.x) < 0.5
                assert abs(msg.orientation.w) > 0.99  # level (the AHRS), quaternion x y z w
            elif topic == "mocap/pose":
                assert msg.header.frame_id == "world" and 1.3 < msg.pose.position.z < 1.7
            elif topic == "tether/load":
                assert 100.0 < msg.wrench.force.z < 250.0  # the load cell reads the counterweight's pull [N]
            elif topic.endswith("compressed"):
                assert msg.format == "jpeg" and bytes(msg.data[:2]) == b"\xff\xd8"
        assert pubs[rz.mangle("/tf_static")].endswith("/:1:,1:,:,:,,")  # latched: transient local, depth 1
        assert pubs[rz.mangle("/zed/zed_node/left/color/rect/image/compressed")].endswith("/2::,5:,:,:,,")


def test_a_service_answers_a_client_through_the_router(router: str) -> None:
    """A Trigger server and a client on two nodes: the reply carries the request's sequence
    number and client GID; a request nobody serves times out with the service named."""
    server = rz.Node("server", connect=router)
    caller = rz.Node("caller", connect=router)
    try:
        calls = []

        def handle(req: object) -> object:
            calls.append(req)
            return server.msg("std_srvs/srv/Trigger_Response", success=True, message="done")

        srv = server.service("/robot/start", "std_srvs/srv/Trigger", handle)
        client = caller.client("/robot/start", "std_srvs/srv/Trigger")
        assert srv.keyexpr == client.keyexpr and "/SS/" in srv.token and "/SC/" in client.token
        req = caller.msg("std_srvs/srv/Trigger_Request", structure_needs_at_least_one_member=0)
        time.sleep(0.3)
        reply = client.call(req)
        assert reply.success and reply.message == "done" and len(calls) == 1
        assert client.call(req).success and client.seq == 2
        nobody = caller.client("/robot/stop", "std_srvs/srv/Trigger")
        with pytest.raises(TimeoutError, match="/robot/stop"):
            nobody.call(req, timeout_s=0.3)
    finally:
        caller.close()
        server.close()


def test_a_latched_topic_reaches_a_subscription_that_joins_late(router: str) -> None:
    """TRANSIENT_LOCAL as rmw_zenoh does it: the publisher keeps its last ``depth`` samples in a
    cache; a TRANSIENT_LOCAL subscription that joins after the publication still gets the
    newest one (a VOLATILE one does not)."""
    pub_node = rz.Node("describer", connect=router)
    sub_node = rz.Node("late", connect=router)
    try:
        pub = pub_node.publisher("/robot_description", "std_msgs/msg/String", rz.LATCHED_QOS)
        time.sleep(0.3)
        for text in ("old", "<robot name='sam_a'/>"):
            pub.publish(pub_node.msg("std_msgs/msg/String", data=text))
        time.sleep(0.3)
        latched: list[str] = []
        volatile: list[str] = []
        sub_node.subscription(
            "/robot_description", "std_msgs/msg/String", lambda m, _: latched.append(m.data), rz.LATCHED_QOS
        )
        sub_node.subscription("/robot_description", "std_msgs/msg/String", lambda m, _: volatile.append(m.data))
        t_end = time.monotonic() + 5.0
        while not latched and time.monotonic() < t_end:
            time.sleep(0.05)
        assert latched == ["<robot name='sam_a'/>"] and volatile == []  # depth 1: only the newest
    finally:
        sub_node.close()
        pub_node.close()
