"""URDF of SAM-A for RViz, Foxglove and other ROS tools, generated from :mod:`samavatar.params`
(the same figures and :mod:`samavatar.description` the MJCF of :mod:`samavatar.sim.mjcf` is built from).

``samavatar export --urdf DIR`` writes ``DIR/sam_a.urdf``.

Frames (REP 103: x forward, y left, z up; metres, radians, kilograms):

- ``base_link`` is the body frame {B} (O', the airframe's reference point); ``imu_link`` sits
  on it; ``rotor0`` .. ``rotor5`` in the rotor plane; on the rig, ``rod`` and ``tether_attach``.
- Each chain (``left_``, ``right_`` arm, ``head_``) starts at ``<chain>_base``, the DH frame
  {0} placed by its mount. URDF turns a child about an axis through the child's own origin,
  and a DH joint i turns about z_{i-1}, so the moving link ``<chain>_link<i>`` has for frame
  DH frame i-1 turned by q_i (the joint's frame), and its inertial and shapes are placed by
  the fixed part of DH row i. DH frame i itself is the next joint's origin; the chain's last
  DH frame is a fixed link: ``left_palm`` / ``right_palm`` (frame 5, z out of the palm),
  ``head_camera`` (frame 2, x along the optical axis).
- Cameras: ``left_camera_link`` / ``right_camera_link`` (x along the view, y left, z up) and
  their ``*_optical_frame`` (z along the view, x right, y down), 6.3 cm apart.

Joint limits are the software limits of ``params`` (the simulator's hard stops lie
``mechanical_margin_rad`` outside them); effort is each joint's torque limit, velocity the
stack's joint-speed cap. The SoftHands' fingers are drawn open and fixed: their one synergy
motor is not a URDF joint.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from samavatar.description import FINGERS, rotor_layout
from samavatar.geometry import Array
from samavatar.kinematics import dh_transform, mount_transform
from samavatar.params import DEFAULT_ROBOT, DEFAULT_SIM, ChainParams, Inertial, RobotParams, SimParams

ROBOT_NAME = "sam_a"
URDF_FILE = f"{ROBOT_NAME}.urdf"


def _f(x: float) -> str:
    s = f"{x:.12g}"
    return "0" if s in ("-0", "0") else s


def _v(v: Array | tuple[float, ...] | list[float]) -> str:
    return " ".join(_f(float(x)) for x in v)


def rpy_from_rotation(R: Array) -> Array:
    """URDF's fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll); at pitch +-90 deg
    (where only roll -+ yaw is defined) yaw is 0."""
    M = np.asarray(R, dtype=float)
    r20 = float(M[2, 0])
    if abs(r20) < 1.0 - 1e-9:
        return np.array([math.atan2(M[2, 1], M[2, 2]), math.asin(-r20), math.atan2(M[1, 0], M[0, 0])], dtype=float)
    if r20 < 0.0:  # pitch +90 deg: R = Ry(90) Rx(roll)
        return np.array([math.atan2(M[0, 1], M[1, 1]), math.pi / 2.0, 0.0])
    return np.array([math.atan2(-M[0, 1], M[1, 1]), -math.pi / 2.0, 0.0])  # pitch -90 deg


def _origin(parent: ET.Element, T: Array) -> None:
    if np.allclose(T, np.eye(4), atol=1e-15):
        return
    ET.SubElement(parent, "origin", xyz=_v(T[:3, 3]), rpy=_v(rpy_from_rotation(T[:3, :3])))


def _pose(R: Array | None = None, p: Array | tuple[float, ...] = (0.0, 0.0, 0.0)) -> Array:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    T[:3, 3] = p
    return T


_Point = Array | tuple[float, ...]


def _segment(a: _Point, b: _Point) -> tuple[Array, float]:
    """The pose of a cylinder (length along its z) from point a to point b, and its length."""
    pa, pb = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    d = pb - pa
    n = float(np.linalg.norm(d))
    z = d / n
    x = np.cross([0.0, 1.0, 0.0], z) if abs(z[1]) < 0.9 else np.cross(z, [1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    return _pose(np.column_stack([x, np.cross(z, x), z]), (pa + pb) / 2.0), n


@dataclass(frozen=True)
class Joint:
    """One URDF joint: the child's frame in the parent's is ``origin`` (then Rz(q) if revolute)."""

    name: str
    kind: str  # "revolute" or "fixed"
    parent: str
    child: str
    origin: Array


@dataclass(frozen=True)
class Shape:
    """One visual shape of a link: a box (``size`` its full edges) or a cylinder (``size`` =
    (diameter, diameter, length), along its z), placed by ``pose`` in the link's frame."""

    link: str
    kind: str  # "box" or "cylinder"
    pose: Array
    size: tuple[float, float, float]
    rgba: tuple[float, float, float, float]


class RobotDescription:
    """The robot's tree: links, joints and shapes (what the URDF and the log's 3D scene draw)."""

    def __init__(self) -> None:
        self.root = ET.Element("robot", name=ROBOT_NAME)
        self.links: dict[str, ET.Element] = {}
        self.joints: list[Joint] = []
        self.shapes: list[Shape] = []
        self._materials: dict[str, tuple[float, float, float, float]] = {}

    def material(self, name: str, rgba: str) -> None:
        if name not in self._materials:
            m = ET.SubElement(self.root, "material", name=name)
            ET.SubElement(m, "color", rgba=rgba)
            r, g, b, a = (float(x) for x in rgba.split())
            self._materials[name] = (r, g, b, a)

    def link(self, name: str, inertial: Inertial | None = None, at: Array | None = None) -> ET.Element:
        """A link; ``inertial`` (com and principal axes in the frame ``at`` places in the link's frame)."""
        el = ET.SubElement(self.root, "link", name=name)
        self.links[name] = el
        if inertial is not None:
            T = (np.eye(4) if at is None else at) @ _pose(None, inertial.com_m)
            i = ET.SubElement(el, "inertial")
            _origin(i, T)
            ET.SubElement(i, "mass", value=_f(inertial.mass_kg))
            ixx, iyy, izz = inertial.inertia_kgm2
            ET.SubElement(i, "inertia", ixx=_f(ixx), ixy="0", ixz="0", iyy=_f(iyy), iyz="0", izz=_f(izz))
        return el

    def shape(self, link: str, T: Array, geometry: tuple[str, dict[str, str]], material: str, collide: bool) -> None:
        kinds = ("visual", "collision") if collide else ("visual",)
        g_kind, dims = geometry
        if g_kind == "box":
            sx, sy, sz = (float(x) for x in dims["size"].split())
            size = (sx, sy, sz)
        else:
            d, n = 2.0 * float(dims["radius"]), float(dims["length"])
            size = (d, d, n)
        self.shapes.append(Shape(link, g_kind, T.copy(), size, self._materials[material]))
        for kind in kinds:
            el = ET.SubElement(self.links[link], kind)
            _origin(el, T)
            g = ET.SubElement(el, "geometry")
            ET.SubElement(g, geometry[0], geometry[1])
            if kind == "visual":
                ET.SubElement(el, "material", name=material)

    def cylinder(self, link: str, a: _Point, b: _Point, r: float, material: str, collide: bool = False) -> None:
        """A cylinder from point a to point b (the link's frame), radius r."""
        T, n = _segment(a, b)
        self.shape(link, T, ("cylinder", {"radius": _f(r), "length": _f(n)}), material, collide)

    def box(
        self, link: str, half: tuple[float, ...], p: _Point, material: str, T: Array | None = None, collide: bool = True
    ) -> None:
        """A box of half sizes ``half`` centred at p, in the frame T (default: the link's)."""
        pose = (np.eye(4) if T is None else T) @ _pose(None, p)
        self.shape(link, pose, ("box", {"size": _v([2.0 * h for h in half])}), material, collide)

    def joint(self, name: str, kind: str, parent: str, child: str, T: Array, **limit: float) -> None:
        el = ET.SubElement(self.root, "joint", name=name, type=kind)
        self.joints.append(Joint(name, kind, parent, child, T.copy()))
        _origin(el, T)
        ET.SubElement(el, "parent", link=parent)
        ET.SubElement(el, "child", link=child)
        if kind == "revolute":
            ET.SubElement(el, "axis", xyz="0 0 1")
            ET.SubElement(
                el,
                "limit",
                lower=_f(limit["lower"]),
                upper=_f(limit["upper"]),
                effort=_f(limit["effort"]),
                velocity=_f(limit["velocity"]),
            )

    def fixed(self, parent: str, child: str, T: Array, inertial: Inertial | None = None) -> None:
        self.link(child, inertial)
        self.joint(f"{child}_joint", "fixed", parent, child, T)

    def text(self) -> str:
        ET.indent(self.root, space="  ")
        body = ET.tostring(self.root, encoding="unicode")
        return '<?xml version="1.0"?>\n' + body + "\n"


def _chain(
    u: RobotDescription,
    prefix: str,
    chain: ChainParams,
    efforts: tuple[float, ...],
    velocity: float,
) -> list[Array]:
    """The moving links of one chain from ``<prefix>_base``; returns each DH row's fixed part T0_i."""
    parent = f"{prefix}_base"
    fixed_parts = [dh_transform(link, 0.0) for link in chain.links]  # T_{i-1,i}(q) = Rz(q) T0_i
    T_prev = np.eye(4)
    for i, body in enumerate(chain.inertials):
        n = i + 1
        name = f"{prefix}_link{n}"
        u.link(name, body, at=fixed_parts[i])
        lo, hi = chain.q_min_rad[i], chain.q_max_rad[i]
        u.joint(
            f"{prefix}_q{n}", "revolute", parent, name, T_prev, lower=lo, upper=hi, effort=efforts[i], velocity=velocity
        )
        parent, T_prev = name, fixed_parts[i]
    return fixed_parts


def urdf_text(robot: RobotParams = DEFAULT_ROBOT, sim: SimParams = DEFAULT_SIM) -> str:
    """The robot as URDF (one string); see the module's docstring for the frames."""
    return describe(robot, sim).text()


def describe(robot: RobotParams = DEFAULT_ROBOT, sim: SimParams = DEFAULT_SIM) -> RobotDescription:
    """The robot's tree (links, joints, shapes) from ``params``."""
    u = RobotDescription()
    for name, rgba in (
        ("frame", "0.15 0.15 0.15 1"),
        ("arm", "0.85 0.85 0.88 1"),
        ("unit", "0.3 0.3 0.35 1"),
        ("rotor", "0.6 0.6 0.6 0.35"),
        ("rod", "0.7 0.6 0.3 1"),
        ("hand", "0.1 0.1 0.1 1"),
    ):
        u.material(name, rgba)

    # ---- airframe
    af = robot.airframe
    u.link("base_link", af.inertial)
    u.box("base_link", (0.2, 0.2, 0.06), (0.0, 0.0, -0.04), "frame")
    u.cylinder("base_link", (0.0, 0.0, -0.18), (0.0, 0.0, -0.10), 0.14, material="frame", collide=True)
    for sy in (1.0, -1.0):
        for sx in (1.0, -1.0):  # landing gear legs
            u.cylinder(
                "base_link",
                (0.15 * sx, 0.2 * sy, -0.08),
                (0.2 * sx, 0.3 * sy, -0.45),
                0.012,
                material="frame",
                collide=True,
            )
    u.fixed("base_link", "imu_link", np.eye(4))
    for k, (angle, _) in enumerate(rotor_layout(robot)):
        c, s = math.cos(angle), math.sin(angle)
        r = af.rotor_radius_m
        u.cylinder("base_link", (0.0, 0.0, 0.0), (r * c, r * s, 0.0), 0.02, material="frame")
        u.fixed("base_link", f"rotor{k}", _pose(None, (r * c, r * s, 0.0)))
        u.cylinder(f"rotor{k}", (0.0, 0.0, 0.046), (0.0, 0.0, 0.054), 0.27, material="rotor")

    # ---- the rig's rod
    if robot.rod is not None:
        rod = robot.rod
        u.fixed("base_link", "rod", np.eye(4), rod.inertial)
        u.cylinder("rod", (0.0, 0.0, 0.08), (0.0, 0.0, rod.length_m), rod.radius_m, material="rod", collide=True)
        u.fixed("rod", "tether_attach", _pose(None, (0.0, 0.0, robot.tether_attach_height_m)))
    else:
        u.fixed("base_link", "tether_attach", _pose(None, (0.0, 0.0, 0.1)))

    # ---- arms
    hand = sim.hand
    for side, mount in (("left", robot.left_arm_mount), ("right", robot.right_arm_mount)):
        su = robot.arm.shoulder_unit
        u.fixed("base_link", f"{side}_base", mount_transform(mount), su)
        u.box(f"{side}_base", (0.05, 0.06, 0.05), su.com_m, "unit", collide=False)
        T0 = _chain(u, side, robot.arm.chain, sim.arm.max_joint_torques_nm, robot.arm.max_joint_speed_rad_s)
        for i, link in enumerate(robot.arm.chain.links):
            name = f"{side}_link{i + 1}"
            if link.a_m > 0.0:  # the segment back to the previous frame's origin, in frame i
                T, n = _segment((-link.a_m, 0.0, 0.0), (0.0, 0.0, 0.0))
                u.shape(name, T0[i] @ T, ("cylinder", {"radius": "0.022", "length": _f(n)}), "arm", True)
            if i == 3:  # the forearm to the wrist, along z4
                T, n = _segment((0.0, 0.0, 0.02), (0.0, 0.0, 0.16))
                u.shape(name, T0[i] @ T, ("cylinder", {"radius": "0.02", "length": _f(n)}), "arm", True)
        palm = f"{side}_palm"
        u.fixed(f"{side}_link5", palm, T0[4])
        u.box(palm, hand.palm_half_size_m, (0.0, 0.0, -hand.palm_half_size_m[2]), "hand")
        u.fixed(palm, f"{side}_grasp_point", _pose(None, (0.0, 0.0, hand.grasp_point_z_m)))
        bases = {"thumb": (-hand.finger_base_x_m, 0.0), "index": (hand.finger_base_x_m, hand.finger_spread_m)}
        bases["ring"] = (hand.finger_base_x_m, -hand.finger_spread_m)
        for finger in FINGERS:  # open, straight along z5
            bx, by = bases[finger]
            u.cylinder(
                palm, (bx, by, 0.0), (bx, by, 2.0 * hand.phalanx_length_m), hand.phalanx_radius_m, material="hand"
            )

    # ---- head
    head = robot.head
    u.fixed("base_link", "head_base", mount_transform(robot.head_mount), head.base)
    u.box("head_base", (0.035, 0.035, 0.04), (0.0, 0.0, 0.03), "unit", collide=False)
    hs = sim.head
    T0 = _chain(u, "head", head.chain, (hs.max_torque_nm,) * head.chain.dof, hs.max_speed_rad_s)
    u.box("head_link2", (0.03, 0.04, 0.09), (-0.02, 0.0, 0.0), "unit", T=T0[1])
    u.fixed("head_link2", "head_camera", T0[1] @ _pose(None, (0.012, 0.0, 0.0)))
    # camera link: x along the view (+x2), y left (+z2: image right is -z2), z up (-y2)
    R_link = np.column_stack([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
    # optical frame in the camera link: z along the view, x right (-y), y down (-z)
    R_opt = np.column_stack([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])
    b = head.camera.baseline_m
    for eye, z in (("left", b / 2.0), ("right", -b / 2.0)):
        u.fixed("head_camera", f"{eye}_camera_link", _pose(R_link, (0.0, 0.0, z)))
        u.fixed(f"{eye}_camera_link", f"{eye}_camera_optical_frame", _pose(R_opt))
    return u


def write_urdf(directory: str | Path, robot: RobotParams = DEFAULT_ROBOT, sim: SimParams = DEFAULT_SIM) -> Path:
    """Write ``sam_a.urdf`` into ``directory`` (created); returns its path."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    path = out / URDF_FILE
    path.write_text(urdf_text(robot, sim))
    return path
