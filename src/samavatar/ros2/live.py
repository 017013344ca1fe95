"""The simulated robot published live to ROS 2 (over rmw_zenoh's conventions, :mod:`.rmw_zenoh`):
the same topics, types and frames as the log's ROS 2 flavour (:mod:`samavatar.record.rosbag`), plus
``/clock`` (rosgraph_msgs/msg/Clock) for nodes on simulated time.

``samavatar sim --ros2`` runs it (in real time) as a client of the Zenoh router at
``--ros2-router`` (rmw_zenoh's default ``tcp/localhost:7447``; start one with ``ros2 run
rmw_zenoh_cpp rmw_zenohd`` or ``samavatar ros2 router``). The latched topics (``/tf_static``,
``/robot_description``) are kept in a publication cache for late subscribers (TRANSIENT_LOCAL, as
rmw_zenoh does) and published again every 2 s for plain Zenoh subscribers.
"""

from __future__ import annotations

from typing import Any

from samavatar.params import RobotParams
from samavatar.record.rosbag import Ros2Messages
from samavatar.ros2 import rmw_zenoh as rz


class Ros2LiveSink(Ros2Messages):
    """One ROS 2 node (``samavatar_sim``) with a publisher per topic, made on first use."""

    STATIC_EVERY_S = 2.0
    CLOCK_IN_WRITE = True  # False: a subclass publishes /clock itself

    def __init__(
        self,
        robot: RobotParams,
        *,
        router: str = rz.ROUTER_ENDPOINT,
        domain_id: int = 0,
        node: str = "samavatar_sim",
        distro: str = "jazzy",
    ) -> None:
        super().__init__(robot)
        self.node = rz.Node(node, connect=router, domain_id=domain_id, distro=distro)
        self._pubs: dict[str, rz.Publisher] = {}

    def _put(self, topic: str, msgtype: str, msg: object, t_s: float, latched: bool = False) -> None:
        pub = self._pubs.get(topic)
        if pub is None:
            if latched:
                qos = rz.LATCHED_QOS
            elif topic.endswith("/image/compressed"):  # sensor data: the newest image matters, not every one
                qos = rz.SENSOR_QOS
            else:
                qos = rz.Qos(depth=10)
            pub = self._pubs[topic] = self.node.publisher(topic, msgtype, qos)
        pub.publish(msg)

    def write(self, row: dict[str, Any], t_s: float) -> None:
        super().write(row, t_s)
        if not self.closed and self.CLOCK_IN_WRITE:
            clock = self._m("rosgraph_msgs/msg/Clock")(clock=self.node.stamp(t_s))
            self._put("/clock", "rosgraph_msgs/msg/Clock", clock, t_s)

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            self.node.close()
