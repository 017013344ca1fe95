"""ROS 2 nodes on Zenoh the way rmw_zenoh_cpp (ROS 2's tier-1 Zenoh middleware) puts them on the
wire, so that ROS 2 programs and this package see each other without a ROS install.

The rules, from rmw_zenoh's design document (docs/design.md) and its liveliness and QoS code:

- a topic's **key expression** is ``<domain_id>/<fully qualified name without its leading and
  trailing slash>/<DDS type name>/<type hash>``, e.g.
  ``0/chatter/std_msgs::msg::dds_::String_/RIHS01_df66...``; the DDS type name of
  ``pkg/msg/Name`` is ``pkg::msg::dds_::Name_``; the hash is REP-2016's RIHS01 (computed here by
  rosbags from the type's definition);
- every entity declares a **liveliness token** ``@ros2_lv/<domain>/<session id>/<node id>/<entity
  id>/<kind>/<enclave>/<namespace>/<node name>[/<topic>/<type>/<hash>/<qos>]`` with each ``/``
  inside a name replaced by ``%`` (an empty name is ``%``), kind ``NN`` node, ``MP`` publisher,
  ``MS`` subscription, ``SS`` / ``SC`` service server / client;
- the **QoS** in a token is ``R:D:H,depth:DLs,DLns:LSs,LSns:LV,LLs,LLns`` where each field is the
  rmw enum's integer (or number) if it differs from rmw_zenoh's default (reliable, volatile, keep
  last 42, infinite deadline, lifespan and lease, automatic liveliness) and empty if not;
- a publication carries a 33-byte **attachment**: sequence number (int64 LE), source time [ns
  since the UNIX epoch] (int64 LE), the GID's length (1 byte, 16), the publisher's GID (16
  bytes); the GID is XXH3-128 of the entity's liveliness key expression (low 64 bits, then high
  64 bits, little-endian);
- a **service** is a Zenoh queryable (declared complete) on the service's key expression, with the
  service type's hash (REP-2016: a description with ``request_message``, ``response_message`` and
  ``event_message`` fields); a request is a ``get`` (target ALL_COMPLETE) with the CDR request
  and the client's attachment; the reply carries the CDR response and an attachment with the
  request's sequence number and client GID;
- sessions are Zenoh peers or clients of a router on ``tcp/localhost:7447`` (programs outside a
  ROS install join as clients); payloads are CDR.
"""

from __future__ import annotations

import math
import struct
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

ADMIN_SPACE = "@ros2_lv"
ROUTER_ENDPOINT = "tcp/localhost:7447"
ATTACHMENT_SIZE = 33
GID_SIZE = 16
KINDS = ("NN", "MP", "MS", "SS", "SC")

# rmw's QoS enums (rmw/types.h; the same integers as rosbags.interfaces)
RELIABLE, BEST_EFFORT = 1, 2
TRANSIENT_LOCAL, VOLATILE = 1, 2
KEEP_LAST, KEEP_ALL = 1, 2
AUTOMATIC, MANUAL_BY_TOPIC = 1, 3
INFINITE = (9223372036, 854775807)  # RMW_DURATION_INFINITE (sec, nsec)


def dds_type_name(ros_type: str) -> str:
    """``std_msgs/msg/String`` -> ``std_msgs::msg::dds_::String_`` (how CDR types are named)."""
    parts = ros_type.split("/")
    if len(parts) != 3 or not all(parts) or parts[1] not in ("msg", "srv", "action"):
        raise ValueError(f"a ROS 2 type is package/msg/Name (or srv, action), got {ros_type!r}")
    pkg, kind, name = parts
    return f"{pkg}::{kind}::dds_::{name}_"


def mangle(name: str) -> str:
    """A name inside a liveliness token: every ``/`` as ``%``; an empty name is ``%``."""
    return name.replace("/", "%") if name else "%"


def fully_qualified(topic: str, namespace: str = "") -> str:
    """``chatter`` in ``/robot1`` -> ``/robot1/chatter``; an absolute name stays as it is."""
    if not topic or any(c.isspace() for c in topic):
        raise ValueError(f"a topic name must be non-empty and without spaces, got {topic!r}")
    if topic.startswith("/"):
        return topic
    ns = namespace.strip("/")
    return f"/{ns}/{topic}" if ns else f"/{topic}"


def topic_keyexpr(domain_id: int, topic: str, ros_type: str, type_hash: str, namespace: str = "") -> str:
    """The key expression a topic's data travels on."""
    if not 0 <= domain_id <= 232:
        raise ValueError(f"ROS_DOMAIN_ID must be in [0, 232], got {domain_id}")
    return f"{domain_id}/{fully_qualified(topic, namespace).strip('/')}/{dds_type_name(ros_type)}/{type_hash}"


@dataclass(frozen=True)
class Qos:
    """A QoS profile in rmw's terms (defaults: rmw_zenoh's)."""

    reliability: int = RELIABLE
    durability: int = VOLATILE
    history: int = KEEP_LAST
    depth: int = 42
    deadline: tuple[int, int] = INFINITE
    lifespan: tuple[int, int] = INFINITE
    liveliness: int = AUTOMATIC
    liveliness_lease: tuple[int, int] = INFINITE

    def keyexpr(self) -> str:
        """The compact form of the liveliness token (a field only where it differs from the default)."""
        d = Qos()

        def f(v: object, default: object) -> str:
            return "" if v == default else str(v)

        return (
            f"{f(self.reliability, d.reliability)}:{f(self.durability, d.durability)}:"
            f"{f(self.history, d.history)},{f(self.depth, d.depth)}:"
            f"{f(self.deadline[0], d.deadline[0])},{f(self.deadline[1], d.deadline[1])}:"
            f"{f(self.lifespan[0], d.lifespan[0])},{f(self.lifespan[1], d.lifespan[1])}:"
            f"{f(self.liveliness, d.liveliness)},{f(self.liveliness_lease[0], d.liveliness_lease[0])},"
            f"{f(self.liveliness_lease[1], d.liveliness_lease[1])}"
        )


SENSOR_QOS = Qos(reliability=BEST_EFFORT, depth=5)  # rclcpp's SensorDataQoS
LATCHED_QOS = Qos(durability=TRANSIENT_LOCAL, depth=1)  # /tf_static, /robot_description


def node_token(domain_id: int, zid: str, node_id: int, name: str, namespace: str = "", enclave: str = "") -> str:
    """A node's liveliness key expression."""
    return f"{ADMIN_SPACE}/{domain_id}/{zid}/{node_id}/{node_id}/NN/{mangle(enclave)}/{mangle(namespace)}/{name}"


def entity_token(
    domain_id: int,
    zid: str,
    node_id: int,
    entity_id: int,
    kind: str,
    node: str,
    topic: str,
    ros_type: str,
    type_hash: str,
    qos: Qos,
    namespace: str = "",
    enclave: str = "",
) -> str:
    """A publisher's, subscription's, service's or client's liveliness key expression."""
    if kind not in KINDS[1:]:
        raise ValueError(f"entity kind must be one of {', '.join(KINDS[1:])}, got {kind!r}")
    return (
        f"{ADMIN_SPACE}/{domain_id}/{zid}/{node_id}/{entity_id}/{kind}/{mangle(enclave)}/{mangle(namespace)}/"
        f"{node}/{mangle(fully_qualified(topic, namespace))}/{dds_type_name(ros_type)}/{type_hash}/{qos.keyexpr()}"
    )


def entity_gid(token: str) -> bytes:
    """The 16-byte GID rmw_zenoh derives from an entity's liveliness key expression."""
    import xxhash

    h = xxhash.xxh3_128_intdigest(token.encode())
    return (h & (2**64 - 1)).to_bytes(8, "little") + (h >> 64).to_bytes(8, "little")


def encode_attachment(seq: int, t_ns: int, gid: bytes) -> bytes:
    """The 33 bytes that travel with every publication."""
    if len(gid) != GID_SIZE:
        raise ValueError(f"a GID has {GID_SIZE} bytes, got {len(gid)}")
    return struct.pack("<qqB", seq, t_ns, GID_SIZE) + gid


def decode_attachment(data: bytes | None) -> tuple[int, int, bytes]:
    """(sequence number, source time [ns], GID) of an attachment; ValueError names what is wrong."""
    if data is None or len(data) != ATTACHMENT_SIZE:
        raise ValueError(
            f"an rmw_zenoh attachment has {ATTACHMENT_SIZE} bytes, got {None if data is None else len(data)}"
        )
    seq, t_ns, n = struct.unpack_from("<qqB", data)
    if n != GID_SIZE:
        raise ValueError(f"the attachment's GID length must be {GID_SIZE}, got {n}")
    return seq, t_ns, bytes(data[17:])


SERVICES = {  # the service types this package speaks: (request, response) in .srv syntax
    "std_srvs/srv/Trigger": ("", "bool success\nstring message\n"),
    "std_srvs/srv/Empty": ("", ""),
    "example_interfaces/srv/AddTwoInts": ("int64 a\nint64 b\n", "int64 sum\n"),
}


def register_service(typestore: Any, srv: str) -> str:
    """Register a service type's request, response, event and service descriptions in a rosbags
    typestore (which holds messages only); returns the service type hash.

    rosidl describes ``char`` as ``uint8`` in a type description, and rosbags keeps ``char`` (it
    matters here: ServiceEventInfo's ``client_gid`` is ``char[16]``); the event's info is hashed
    the way rosidl has it (checked against the design document's AddTwoInts hash)."""
    from rosbags.interfaces import Nodetype
    from rosbags.typesys import get_types_from_msg

    if srv not in SERVICES:
        raise ValueError(f"service type must be one of {', '.join(SERVICES)}, got {srv!r}")
    if srv in typestore.fielddefs:
        return str(typestore.hash_rihs01(srv))
    sei = "service_msgs/msg/ServiceEventInfo"
    consts, fields = typestore.fielddefs[sei]

    def as_uint8(desc: Any) -> Any:
        if desc == (Nodetype.BASE, ("char", 0)):
            return (Nodetype.BASE, ("uint8", 0))
        if desc[0] in (Nodetype.ARRAY, Nodetype.SEQUENCE):
            return (desc[0], (as_uint8(desc[1][0]), desc[1][1]))
        return desc

    typestore.fielddefs[sei] = (consts, [(n, as_uint8(d)) for n, d in fields])  # same CDR: both one byte

    def fix(obj: Any) -> Any:  # rosbags names a srv's parts pkg/srv/msg/Name
        if isinstance(obj, str):
            return obj.replace("/srv/msg/", "/srv/")
        if isinstance(obj, (list, tuple)):
            return type(obj)(fix(x) for x in obj)
        return obj

    request, response = SERVICES[srv]
    event = f"{sei} info\n{srv}_Request[<=1] request\n{srv}_Response[<=1] response\n"
    service = f"{srv}_Request request_message\n{srv}_Response response_message\n{srv}_Event event_message\n"
    defs: dict[str, Any] = {}
    for suffix, text in (("_Request", request), ("_Response", response), ("_Event", event), ("", service)):
        for k, v in get_types_from_msg(text, srv + suffix).items():
            defs[fix(k)] = fix(v)
    typestore.register(defs)
    return str(typestore.hash_rihs01(srv))


def session_config(mode: str = "peer", connect: str = ROUTER_ENDPOINT, listen: str | None = None) -> Any:
    """A Zenoh configuration as rmw_zenoh's defaults have it (no multicast scouting; gossip on)."""
    import json

    import zenoh

    if mode not in ("peer", "client", "router"):
        raise ValueError(f"zenoh mode must be peer, client or router, got {mode!r}")
    c = zenoh.Config()
    c.insert_json5("mode", json.dumps(mode))
    if mode != "router":
        c.insert_json5("connect/endpoints", json.dumps([connect]))
    if listen is not None:
        c.insert_json5("listen/endpoints", json.dumps([listen]))
    c.insert_json5("scouting/multicast/enabled", "false")
    return c


def _endpoint(node: Node, entity_id: int, kind: str, topic: str, ros_type: str, qos: Qos) -> tuple[str, str, str]:
    """(type hash, key expression, liveliness token) of one of a node's publishers, subscriptions,
    services or clients."""
    if kind in ("SS", "SC"):
        type_hash = register_service(node.typestore, ros_type)
    else:
        type_hash = node.typestore.hash_rihs01(ros_type)
    keyexpr = topic_keyexpr(node.domain_id, topic, ros_type, type_hash, node.namespace)
    token = entity_token(
        node.domain_id,
        node.zid,
        node.node_id,
        entity_id,
        kind,
        node.name,
        topic,
        ros_type,
        type_hash,
        qos,
        node.namespace,
    )
    return type_hash, keyexpr, token


SAMPLE_MISS_HEARTBEAT_S = 0.5  # rmw_zenoh's SAMPLE_MISS_DETECTION_HEARTBEAT_PERIOD (500 ms)


def _advanced_publisher(session: Any, keyexpr: str, qos: Qos) -> Any:
    """A Zenoh advanced publisher as rmw_zenoh declares one (rmw_publisher_data.cpp): congestion
    control DROP, the QoS's reliability; TRANSIENT_LOCAL keeps a cache of ``depth`` samples for
    late subscribers (publisher detection on; sample-miss heartbeats every 0.5 s when reliable)."""
    import zenoh
    import zenoh.ext as ze

    reliable = qos.reliability == RELIABLE
    kw: dict[str, Any] = {
        "congestion_control": zenoh.CongestionControl.DROP,
        "reliability": zenoh.Reliability.RELIABLE if reliable else zenoh.Reliability.BEST_EFFORT,
    }
    if qos.durability == TRANSIENT_LOCAL:
        kw.update(cache=ze.CacheConfig(max_samples=qos.depth), publisher_detection=True)
        if reliable:
            kw["sample_miss_detection"] = ze.MissDetectionConfig(
                heartbeat=None, sporadic_heartbeat=SAMPLE_MISS_HEARTBEAT_S
            )
    return ze.declare_advanced_publisher(session, keyexpr, **kw)


def _advanced_subscriber(session: Any, keyexpr: str, qos: Qos, callback: Callable[[Any], None]) -> Any:
    """A Zenoh advanced subscriber as rmw_zenoh declares one (rmw_subscription_data.cpp):
    TRANSIENT_LOCAL detects late publishers and asks their caches for up to ``depth`` samples
    (and recovers missed ones from the heartbeats when reliable)."""
    import zenoh.ext as ze

    kw: dict[str, Any] = {}
    if qos.durability == TRANSIENT_LOCAL:
        kw.update(
            history=ze.HistoryConfig(detect_late_publishers=True, max_samples=qos.depth), subscriber_detection=True
        )
        if qos.reliability == RELIABLE:
            kw["recovery"] = ze.RecoveryConfig(periodic_queries=None, heartbeat=True)
    return ze.declare_advanced_subscriber(session, keyexpr, callback, **kw)


class Publisher:
    """A ROS 2 publisher: its liveliness token, its Zenoh (advanced) publisher, CDR and the attachment."""

    def __init__(self, node: Node, entity_id: int, topic: str, ros_type: str, qos: Qos) -> None:
        self.node, self.topic, self.ros_type, self.qos = node, topic, ros_type, qos
        self.type_hash, self.keyexpr, self.token = _endpoint(node, entity_id, "MP", topic, ros_type, qos)
        self.gid = entity_gid(self.token)
        self._liveliness = node.session.liveliness().declare_token(self.token)
        self._pub = _advanced_publisher(node.session, self.keyexpr, qos)
        self.seq = 0
        self._lock = threading.Lock()

    def publish(self, msg: object) -> None:
        """Serialise ``msg`` (a rosbags message of ``ros_type``) and put it with its attachment."""
        data = self.node.typestore.serialize_cdr(msg, self.ros_type)
        with self._lock:
            self.seq += 1
            att = encode_attachment(self.seq, time.time_ns(), self.gid)
            self._pub.put(bytes(data), attachment=att)

    def close(self) -> None:
        self._pub.undeclare()
        self._liveliness.undeclare()


class Subscription:
    """A ROS 2 subscription: its liveliness token and a Zenoh subscriber that decodes CDR; a
    sample that does not decode or carries a bad attachment is counted and dropped."""

    def __init__(
        self, node: Node, entity_id: int, topic: str, ros_type: str, qos: Qos, callback: Callable[[Any, int], None]
    ) -> None:
        self.node, self.topic, self.ros_type = node, topic, ros_type
        self.type_hash, self.keyexpr, self.token = _endpoint(node, entity_id, "MS", topic, ros_type, qos)
        self.rejected = 0
        self._callback = callback
        self._liveliness = node.session.liveliness().declare_token(self.token)
        self._sub = _advanced_subscriber(node.session, self.keyexpr, qos, self._on_sample)

    def _on_sample(self, sample: Any) -> None:
        try:
            _, t_ns, _ = decode_attachment(None if sample.attachment is None else bytes(sample.attachment))
            msg = self.node.typestore.deserialize_cdr(bytes(sample.payload), self.ros_type)
        except Exception:  # a bad sample from the network: counted, never passed on
            self.rejected += 1
            return
        self._callback(msg, t_ns)

    def close(self) -> None:
        self._sub.undeclare()
        self._liveliness.undeclare()


SERVICE_QOS = Qos(depth=10)  # rclcpp's services default (reliable, volatile, keep last 10)


class Service:
    """A ROS 2 service server: a complete queryable; ``handler(request) -> response`` runs on
    Zenoh's thread. A request that does not decode (or carries a bad attachment) gets no reply
    and is counted; a handler that raises is counted and gets no reply (the client times out)."""

    def __init__(
        self, node: Node, entity_id: int, name: str, srv: str, handler: Callable[[Any], Any], qos: Qos = SERVICE_QOS
    ) -> None:
        self.node, self.name, self.srv = node, name, srv
        self.type_hash, self.keyexpr, self.token = _endpoint(node, entity_id, "SS", name, srv, qos)
        self.rejected = 0
        self.errors = 0
        self._handler = handler
        self._liveliness = node.session.liveliness().declare_token(self.token)
        self._queryable = node.session.declare_queryable(self.keyexpr, self._on_query, complete=True)

    def _on_query(self, query: Any) -> None:
        try:
            seq, _, gid = decode_attachment(None if query.attachment is None else bytes(query.attachment))
            payload = bytes(query.payload) if query.payload is not None else b""
            request = self.node.typestore.deserialize_cdr(payload, f"{self.srv}_Request")
        except Exception:  # a bad request from the network: counted, never handled
            self.rejected += 1
            return
        try:
            response = self._handler(request)
            data = self.node.typestore.serialize_cdr(response, f"{self.srv}_Response")
        except Exception:
            self.errors += 1
            return
        query.reply(query.key_expr, bytes(data), attachment=encode_attachment(seq, time.time_ns(), gid))

    def close(self) -> None:
        self._queryable.undeclare()
        self._liveliness.undeclare()


class Client:
    """A ROS 2 service client: :meth:`call` sends one request and waits for its reply."""

    def __init__(self, node: Node, entity_id: int, name: str, srv: str, qos: Qos = SERVICE_QOS) -> None:
        self.node, self.name, self.srv = node, name, srv
        self.type_hash, self.keyexpr, self.token = _endpoint(node, entity_id, "SC", name, srv, qos)
        self.gid = entity_gid(self.token)
        self.seq = 0
        self._lock = threading.Lock()
        self._liveliness = node.session.liveliness().declare_token(self.token)

    def call(self, request: Any, timeout_s: float = 2.0) -> Any:
        """The response to ``request``; TimeoutError when no server answers in ``timeout_s``."""
        import zenoh

        data = bytes(self.node.typestore.serialize_cdr(request, f"{self.srv}_Request"))
        with self._lock:
            self.seq += 1
            seq = self.seq
        replies = self.node.session.get(
            self.keyexpr,
            payload=data,
            attachment=encode_attachment(seq, time.time_ns(), self.gid),
            target=zenoh.QueryTarget.ALL_COMPLETE,
            timeout=timeout_s,
        )
        for reply in replies:
            if reply.ok is None:
                continue
            sample = reply.ok
            try:
                rseq, _, gid = decode_attachment(None if sample.attachment is None else bytes(sample.attachment))
            except ValueError:
                continue
            if rseq == seq and gid == self.gid:
                return self.node.typestore.deserialize_cdr(bytes(sample.payload), f"{self.srv}_Response")
        raise TimeoutError(f"no reply from service {self.name} ({self.srv}) within {timeout_s} s")

    def close(self) -> None:
        self._liveliness.undeclare()


class Node:
    """One ROS 2 node on its own Zenoh session (a client of the router by default: a program
    outside a ROS install; ``mode="peer"`` as rmw_zenoh's own nodes)."""

    def __init__(
        self,
        name: str,
        *,
        namespace: str = "",
        domain_id: int = 0,
        mode: str = "client",
        connect: str = ROUTER_ENDPOINT,
        distro: str = "jazzy",
    ) -> None:
        import zenoh
        from rosbags.typesys import Stores, get_typestore

        stores = {"jazzy": Stores.ROS2_JAZZY, "kilted": Stores.ROS2_KILTED}  # their type hashes differ
        if distro not in stores:
            raise ValueError(f"ROS 2 distro must be one of {', '.join(stores)}, got {distro!r}")
        if not name or "/" in name:
            raise ValueError(f"a node name must be non-empty and without '/', got {name!r}")
        self.name, self.namespace, self.domain_id = name, namespace, domain_id
        self.typestore = get_typestore(stores[distro])
        self.session = zenoh.open(session_config(mode, connect))
        self.zid = str(self.session.info.zid())
        self.node_id = 0
        self.token = node_token(domain_id, self.zid, self.node_id, name, namespace)
        self._liveliness = self.session.liveliness().declare_token(self.token)
        self._next_id = 10
        self._entities: list[Publisher | Subscription | Service | Client] = []

    def msg(self, ros_type: str, **fields: Any) -> Any:
        """A message of ``ros_type`` (rosbags' class for it)."""
        return self.typestore.types[ros_type](**fields)

    def stamp(self, t_s: float) -> Any:
        ns = max(0, round(t_s * 1e9)) if math.isfinite(t_s) else 0
        return self.msg("builtin_interfaces/msg/Time", sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    def publisher(self, topic: str, ros_type: str, qos: Qos = Qos(depth=10)) -> Publisher:
        p = Publisher(self, self._next_id, topic, ros_type, qos)
        self._next_id += 1
        self._entities.append(p)
        return p

    def subscription(
        self, topic: str, ros_type: str, callback: Callable[[Any, int], None], qos: Qos = Qos(depth=10)
    ) -> Subscription:
        s = Subscription(self, self._next_id, topic, ros_type, qos, callback)
        self._next_id += 1
        self._entities.append(s)
        return s

    def service(self, name: str, srv: str, handler: Callable[[Any], Any]) -> Service:
        s = Service(self, self._next_id, name, srv, handler)
        self._next_id += 1
        self._entities.append(s)
        return s

    def client(self, name: str, srv: str) -> Client:
        c = Client(self, self._next_id, name, srv)
        self._next_id += 1
        self._entities.append(c)
        return c

    def close(self) -> None:
        for e in self._entities:
            e.close()
        self._liveliness.undeclare()
        self.session.close()
