"""The ROS 2 flavour of a run's log: a rosbag2 (``metadata.yaml`` + MCAP storage, CDR messages,
ROS 2 Jazzy types) written by ``rosbags``, with no ROS install, that ``ros2 bag play`` replays
and RViz or Foxglove show with the URDF.

=========================================== ================================== ==============================
topic                                       type                               what
=========================================== ================================== ==============================
``/tf``                                     tf2_msgs/msg/TFMessage             ``world`` -> ``base_link`` and
                                                                               the joints, each tick
``/tf_static``                              tf2_msgs/msg/TFMessage             the fixed frames (transient local)
``/robot_description``                      std_msgs/msg/String                the URDF (transient local)
``/joint_states``                           sensor_msgs/msg/JointState         the 12 joints [rad], each tick
``/mocap/pose``                             geometry_msgs/msg/PoseStamped      what motion capture said
``/tether/load``                            geometry_msgs/msg/WrenchStamped    the load cell [N] along the rope
``/zed/zed_node/left/color/rect/image/``    sensor_msgs/msg/CompressedImage    the eyes, when rendered (the
``compressed`` (and ``right``)                                                 ZED ROS 2 wrapper's names)
``/zed/zed_node/left/color/rect/``          sensor_msgs/msg/CameraInfo         their pinhole model
``camera_info`` (and ``right``)
``/rosout``                                 rcl_interfaces/msg/Log             mode changes, faults
=========================================== ================================== ==============================

Stamps are the simulation's time from 0 (``ros2 bag play --clock`` gives it to the nodes).
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from samavatar.geometry import quat_from_euler
from samavatar.params import RobotParams
from samavatar.record.log import SceneSink
from samavatar.record.scene import joint_names

ROS_DISTRO = "jazzy"


def eye_topics(eye: str) -> tuple[str, str]:
    """The ZED ROS 2 wrapper's names of one eye's rectified image (compressed, image_transport's
    suffix) and its camera_info."""
    base = f"/zed/zed_node/{eye}/color/rect"
    return f"{base}/image/compressed", f"{base}/camera_info"


class Ros2Messages(SceneSink):
    """A :class:`~samavatar.record.log.SceneSink` that turns ticks, eyes and events into ROS 2
    messages (rosbags' classes, Jazzy); subclasses say where each goes (``_put``)."""

    SENSORS_FROM_ROWS = True  # False: a subclass publishes the sensors from the robot's state

    def __init__(self, robot: RobotParams) -> None:
        from rosbags.typesys import Stores, get_typestore

        super().__init__(robot)
        assert self.scene is not None
        self._ts = get_typestore(Stores.ROS2_JAZZY)
        self._joint_names = list(joint_names(robot))

    def _put(self, topic: str, msgtype: str, msg: object, t_s: float, latched: bool = False) -> None:
        raise NotImplementedError

    def _m(self, name: str) -> Any:
        return self._ts.types[name]

    def _header(self, t_s: float, frame: str) -> Any:
        ns = max(0, round(t_s * 1e9))
        return self._m("std_msgs/msg/Header")(
            stamp=self._m("builtin_interfaces/msg/Time")(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000),
            frame_id=frame,
        )

    def _quat(self, q: tuple[float, ...]) -> Any:
        return self._m("geometry_msgs/msg/Quaternion")(x=q[1], y=q[2], z=q[3], w=q[0])

    def _tf(self, t_s: float, parent: str, child: str, t: tuple[float, ...], q: tuple[float, ...]) -> Any:
        """A TransformStamped from a translation and a quaternion (w, x, y, z)."""
        return self._m("geometry_msgs/msg/TransformStamped")(
            header=self._header(t_s, parent),
            child_frame_id=child,
            transform=self._m("geometry_msgs/msg/Transform")(
                translation=self._m("geometry_msgs/msg/Vector3")(x=t[0], y=t[1], z=t[2]),
                rotation=self._quat(q),
            ),
        )

    # ------------------------------------------------------------------ what a sink gets

    def write(self, row: dict[str, Any], t_s: float) -> None:
        if self.closed:
            return
        scene = self.scene
        assert scene is not None
        TF = "tf2_msgs/msg/TFMessage"
        if self._static_t == -math.inf or t_s - self._static_t >= self.STATIC_EVERY_S:
            self._static_t = t_s
            fixed = [self._tf(t_s, *pose) for pose in scene.fixed_poses]
            self._put("/tf_static", TF, self._m(TF)(transforms=fixed), t_s, latched=True)
            from samavatar.urdf import urdf_text

            urdf = urdf_text(scene.robot, scene.sim)
            self._put("/robot_description", "std_msgs/msg/String", self._m("std_msgs/msg/String")(data=urdf), t_s, True)
        moving = [self._tf(t_s, *pose) for pose in scene.frame_poses(row["p_W"], row["euler_rad"], row["q_lb"])]
        self._put("/tf", TF, self._m(TF)(transforms=moving), t_s)
        if self.SENSORS_FROM_ROWS:
            self._row_sensors(row, t_s)

    def _row_sensors(self, row: dict[str, Any], t_s: float) -> None:
        """The joints, the motion-capture pose and the load cell as a log row has them."""
        q = np.asarray(row["q_lb"], dtype=float)
        js = self._m("sensor_msgs/msg/JointState")(
            header=self._header(t_s, ""),
            name=self._joint_names,
            position=q.copy(),
            velocity=np.zeros(0),
            effort=np.zeros(0),
        )
        self._put("/joint_states", "sensor_msgs/msg/JointState", js, t_s)
        e = row["euler_meas_rad"]
        q_meas = quat_from_euler(float(e[0]), float(e[1]), float(e[2]))
        p = np.asarray(row["p_meas_W"], dtype=float)
        pose = self._m("geometry_msgs/msg/PoseStamped")(
            header=self._header(t_s, "world"),
            pose=self._m("geometry_msgs/msg/Pose")(
                position=self._m("geometry_msgs/msg/Point")(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                orientation=self._quat(q_meas),
            ),
        )
        self._put("/mocap/pose", "geometry_msgs/msg/PoseStamped", pose, t_s)
        V3 = self._m("geometry_msgs/msg/Vector3")
        load = self._m("geometry_msgs/msg/WrenchStamped")(
            header=self._header(t_s, "tether_attach"),
            wrench=self._m("geometry_msgs/msg/Wrench")(
                force=V3(x=0.0, y=0.0, z=float(row["tether_meas_n"])), torque=V3(x=0.0, y=0.0, z=0.0)
            ),
        )
        self._put("/tether/load", "geometry_msgs/msg/WrenchStamped", load, t_s)

    def eyes(self, t_s: float, jpegs: tuple[bytes, bytes], width: int, height: int) -> None:
        if self.closed:
            return
        assert self.scene is not None
        for eye, jpeg in zip(("left", "right"), jpegs, strict=True):
            frame = f"{eye}_camera_optical_frame"
            data = np.frombuffer(jpeg, dtype=np.uint8)
            img = self._m("sensor_msgs/msg/CompressedImage")(header=self._header(t_s, frame), format="jpeg", data=data)
            image_topic, info_topic = eye_topics(eye)
            self._put(image_topic, "sensor_msgs/msg/CompressedImage", img, t_s)
            K, P = self.scene.pinhole(eye, width, height)
            info = self._m("sensor_msgs/msg/CameraInfo")(
                header=self._header(t_s, frame),
                height=height,
                width=width,
                distortion_model="plumb_bob",
                d=np.zeros(5),
                k=np.array(K),
                r=np.eye(3).ravel(),
                p=np.array(P),
                binning_x=0,
                binning_y=0,
                roi=self._m("sensor_msgs/msg/RegionOfInterest")(
                    x_offset=0, y_offset=0, height=0, width=0, do_rectify=False
                ),
            )
            self._put(info_topic, "sensor_msgs/msg/CameraInfo", info, t_s)

    def event(self, t_s: float, text: str, level: str = "info") -> None:
        if self.closed:
            return
        ns = max(0, round(t_s * 1e9))
        lv = {"info": 20, "warning": 30, "error": 40}[level]  # rcl_interfaces/msg/Log INFO, WARN, ERROR
        log = self._m("rcl_interfaces/msg/Log")(
            stamp=self._m("builtin_interfaces/msg/Time")(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000),
            level=lv,
            name="samavatar",
            msg=text,
            file="",
            function="",
            line=0,
        )
        self._put("/rosout", "rcl_interfaces/msg/Log", log, t_s)


class Ros2BagSink(Ros2Messages):
    """Ros2 messages into a rosbag2 directory ``path`` (replaced)."""

    def __init__(self, path: Path, robot: RobotParams) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer

        super().__init__(robot)
        self.path = Path(path)
        if self.path.exists():
            shutil.rmtree(self.path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._w = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._w.open()
        self._conns: dict[str, Any] = {}

    # ------------------------------------------------------------------ plumbing

    def _conn(self, topic: str, msgtype: str, latched: bool = False) -> Any:
        c = self._conns.get(topic)
        if c is None:
            qos: Any = ()
            if latched:
                from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

                zero = QosTime(0, 0)
                qos = [
                    Qos(
                        QosHistory.KEEP_LAST,
                        1,
                        QosReliability.RELIABLE,
                        QosDurability.TRANSIENT_LOCAL,
                        zero,
                        zero,
                        QosLiveliness.AUTOMATIC,
                        zero,
                        False,
                    )
                ]
            c = self._conns[topic] = self._w.add_connection(
                topic, msgtype, typestore=self._ts, offered_qos_profiles=qos
            )
        return c

    def _put(self, topic: str, msgtype: str, msg: object, t_s: float, latched: bool = False) -> None:
        ns = max(0, round(t_s * 1e9))
        self._w.write(self._conn(topic, msgtype, latched), ns, self._ts.serialize_cdr(msg, msgtype))

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            self._w.close()
