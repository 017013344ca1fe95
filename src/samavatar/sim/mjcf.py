"""MJCF of SAM-A and its scenes, generated from :mod:`samavatar.params` (the one source of truth).

The robot file (``sam_a.xml``) holds the hexacopter with its six rotors, the two arms
built on the DH frames of Table II, the SoftHands, the head with its stereo camera pair
and, on the rig, the rod. A scene file includes it and adds the world: floor, tether,
force generator, rig or crane, lights, and the ``hover`` keyframe.

Body frames of the arm and head links *are* the DH frames: the hinge of joint i sits at
the origin of frame i-1 about z_{i-1}, expressed in frame i. That makes the simulated
palm pose equal to DH forward kinematics by construction, and a test checks it.

``samavatar sim --export DIR`` (or ``python -m samavatar.sim.world DIR``) writes the files;
the copies in ``sim/assets/`` are checked against this generator by the tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from samavatar.description import ARM_SIDES, FINGERS, rotor_layout
from samavatar.geometry import Array, quat_from_rotation
from samavatar.kinematics import dh_transform, mount_transform
from samavatar.params import DEFAULT_ROBOT, DEFAULT_SIM, Inertial, RobotParams, SimParams

SceneName = Literal["rig", "crane", "free"]
SCENES: tuple[SceneName, ...] = ("rig", "crane", "free")
GeneratorKind = Literal["counterweight", "springs"]


# contype / conaffinity bits
ENV = 1  # tables, props: touch each other, the floor and the robot
ROBOT = 2  # robot links: touch the environment only (no self-collision)
RING = 4  # rig rings' tubes: touch only the rod
ROD = 8
FLOOR = 16  # the floor touches props and the landing gear only (the arms never reach it)
STOP = 32  # the rod's stops: touch only the upper ring's faces (see _ring)
RING_FACE = 64


def _f(x: float) -> str:
    """A number as MJCF gets it: 9 significant digits; rounding noise of a rotation (|x| < 1e-12 m
    or rad, e.g. 3e-34 from cos(pi/2), which differs between numpy builds) is 0."""
    if abs(x) < 1e-12:
        return "0"
    return f"{x:.9g}"


def _v(v: Array | tuple[float, ...] | list[float]) -> str:
    return " ".join(_f(float(x)) for x in v)


def _quat(R: Array) -> str:
    return _v(quat_from_rotation(R))


def _inertial(b: Inertial) -> str:
    return f'<inertial pos="{_v(b.com_m)}" mass="{_f(b.mass_kg)}" diaginertia="{_v(b.inertia_kgm2)}"/>'


@dataclass
class _Xml:
    lines: list[str] = field(default_factory=list)
    depth: int = 0

    def add(self, line: str) -> None:
        self.lines.append("  " * self.depth + line)

    def open(self, line: str) -> None:
        self.add(line)
        self.depth += 1

    def close(self, tag: str) -> None:
        self.depth -= 1
        self.add(f"</{tag}>")

    def text(self) -> str:
        return "\n".join(self.lines) + "\n"


# --------------------------------------------------------------------------- robot


def _chain_body_pose(T_prev_i: Array) -> tuple[Array, Array, Array]:
    """(pos, R, joint pos / axis in frame i) for a DH link whose joint turns about z_{i-1}."""
    R = T_prev_i[:3, :3]
    p = T_prev_i[:3, 3]
    joint_pos = -R.T @ p  # origin of frame i-1 seen from frame i
    joint_axis = R.T @ np.array([0.0, 0.0, 1.0])
    return p, R, np.concatenate([joint_pos, joint_axis])


def _hand(x: _Xml, side: str, robot: RobotParams, sim: SimParams) -> None:
    """SoftHand in palm frame 5: z5 points out of the palm along the hand; fingers curl to +x5/-x5."""
    h = sim.hand
    x.add(
        f'<geom name="{side}_palm" class="robot" type="box" size="{_v(h.palm_half_size_m)}" '
        f'pos="0 0 {_f(-h.palm_half_size_m[2])}" rgba="0.2 0.2 0.2 1"/>'
    )
    x.add(f'<site name="{side}_palm_site" pos="0 0 0" size="0.01" rgba="1 0 0 1"/>')
    x.add(f'<site name="{side}_grasp_site" pos="0 0 {_f(h.grasp_point_z_m)}" size="0.008" rgba="0 1 0 0.5"/>')
    spread = h.finger_spread_m
    # thumb on the -x5 side, index and ring groups on the +x5 side, side by side in y5
    bases = {
        "thumb": ((-h.finger_base_x_m, 0.0, 0.0), 1.0),
        "index": ((h.finger_base_x_m, spread, 0.0), -1.0),
        "ring": ((h.finger_base_x_m, -spread, 0.0), -1.0),
    }
    for finger in FINGERS:
        (bx, by, _), sign = bases[finger]
        # hinge axis along y5: positive angle curls the finger toward the palm centre line
        axis = f"0 {_f(sign)} 0"
        x.open(f'<body name="{side}_{finger}_1" pos="{_f(bx)} {_f(by)} 0">')
        x.add(
            f'<inertial pos="0 0 {_f(h.phalanx_length_m / 2)}" mass="{_f(h.phalanx_mass_kg)}" '
            f'diaginertia="{_v((2e-6, 2e-6, 5e-7))}"/>'
        )
        x.add(f'<joint name="{side}_{finger}_1" class="finger" axis="{axis}"/>')
        x.add(f'<geom class="fingertip" fromto="0 0 0 0 0 {_f(h.phalanx_length_m)}"/>')
        x.open(f'<body name="{side}_{finger}_2" pos="0 0 {_f(h.phalanx_length_m)}">')
        x.add(
            f'<inertial pos="0 0 {_f(h.phalanx_length_m / 2)}" mass="{_f(h.phalanx_mass_kg)}" '
            f'diaginertia="{_v((2e-6, 2e-6, 5e-7))}"/>'
        )
        x.add(f'<joint name="{side}_{finger}_2" class="finger" axis="{axis}"/>')
        x.add(f'<geom class="fingertip" fromto="0 0 0 0 0 {_f(h.phalanx_length_m)}"/>')
        x.close("body")
        x.close("body")


def _arm(x: _Xml, side: str, robot: RobotParams, sim: SimParams) -> None:
    mount = robot.left_arm_mount if side == "left" else robot.right_arm_mount
    T = mount_transform(mount)
    x.open(f'<body name="{side}_arm_base" pos="{_v(T[:3, 3])}" quat="{_quat(T[:3, :3])}">')
    x.add(_inertial(robot.arm.shoulder_unit))
    su = robot.arm.shoulder_unit
    x.add(f'<geom class="visual" type="box" size="0.05 0.06 0.05" pos="{_v(su.com_m)}" rgba="0.3 0.3 0.35 1"/>')
    chain = robot.arm.chain
    for i, (link, body) in enumerate(zip(chain.links, chain.inertials, strict=True)):
        p, R, jnt = _chain_body_pose(dh_transform(link, 0.0))
        n = i + 1
        x.open(f'<body name="{side}_link{n}" pos="{_v(p)}" quat="{_quat(R)}">')
        if n == chain.dof:  # the fingers carry part of the hand's mass
            finger_mass = len(FINGERS) * 2 * sim.hand.phalanx_mass_kg
            body = Inertial(body.name, body.mass_kg - finger_mass, body.com_m, body.inertia_kgm2)
        x.add(_inertial(body))
        lo, hi = chain.q_min_rad[i], chain.q_max_rad[i]
        stop = sim.arm.mechanical_margin_rad
        x.add(
            f'<joint name="{side}_q{n}" class="arm" pos="{_v(jnt[:3])}" axis="{_v(jnt[3:])}" '
            f'range="{_f(lo - stop)} {_f(hi + stop)}"/>'
        )
        # link geometry: the segment from the previous frame's origin to this one
        if link.a_m > 0.0:
            x.add(f'<geom class="link" fromto="{_f(-link.a_m)} 0 0 0 0 0" size="0.022"/>')
        if n == 4:  # forearm to the wrist, along z4
            x.add(f'<geom class="link" fromto="0 0 0.02 0 0 {_f(0.16)}" size="0.02"/>')
    x.add(f'<site name="{side}_palm" pos="0 0 0" size="0.012" rgba="1 0.2 0.2 1"/>')
    _hand(x, side, robot, sim)
    for _ in chain.links:
        x.close("body")
    x.close("body")


def _head(x: _Xml, robot: RobotParams, sim: SimParams) -> None:
    T = mount_transform(robot.head_mount)
    x.open(f'<body name="head_base" pos="{_v(T[:3, 3])}" quat="{_quat(T[:3, :3])}">')
    x.add(_inertial(robot.head.base))
    x.add('<geom class="visual" type="box" size="0.035 0.035 0.04" pos="0 0 0.03" rgba="0.25 0.25 0.3 1"/>')
    chain = robot.head.chain
    cam = robot.head.camera
    for i, (link, body) in enumerate(zip(chain.links, chain.inertials, strict=True)):
        p, R, jnt = _chain_body_pose(dh_transform(link, 0.0))
        n = i + 1
        x.open(f'<body name="head_link{n}" pos="{_v(p)}" quat="{_quat(R)}">')
        x.add(_inertial(body))
        x.add(
            f'<joint name="head_q{n}" class="head" pos="{_v(jnt[:3])}" axis="{_v(jnt[3:])}" '
            f'range="{_f(chain.q_min_rad[i] - 0.05)} {_f(chain.q_max_rad[i] + 0.05)}"/>'
        )
        if n == 2:
            x.add('<geom class="link" type="box" size="0.03 0.04 0.09" pos="-0.02 0 0" rgba="0.15 0.15 0.18 1"/>')
            fovy = math.degrees(cam.vertical_fov_rad)
            # camera looks along +x2; image right is -z2 (body right), image up is -y2
            for eye, z in (("left", cam.baseline_m / 2.0), ("right", -cam.baseline_m / 2.0)):
                x.add(f'<camera name="{eye}_eye" pos="0.012 0 {_f(z)}" xyaxes="0 0 -1 0 -1 0" fovy="{_f(fovy)}"/>')
            x.add('<site name="head_camera" pos="0.012 0 0" size="0.01" rgba="0 0 1 1"/>')
    for _ in chain.links:
        x.close("body")
    x.close("body")


def _airframe(x: _Xml, robot: RobotParams, sim: SimParams) -> None:
    af = robot.airframe
    x.add(_inertial(af.inertial))
    x.add('<geom name="hub" class="robot" type="box" size="0.2 0.2 0.06" pos="0 0 -0.04" rgba="0.15 0.15 0.15 1"/>')
    x.add('<geom class="robot" type="cylinder" size="0.14 0.04" pos="0 0 -0.14" rgba="0.3 0.3 0.3 1"/>')
    for k, (angle, spin) in enumerate(rotor_layout(robot)):
        c, s = math.cos(angle), math.sin(angle)
        r = af.rotor_radius_m
        x.add(
            f'<geom class="visual" type="capsule" fromto="0 0 0 {_f(r * c)} {_f(r * s)} 0" size="0.02" '
            'rgba="0.2 0.2 0.2 1"/>'
        )
        x.add(
            f'<geom class="visual" type="cylinder" size="0.27 0.004" pos="{_f(r * c)} {_f(r * s)} 0.05" '
            f'rgba="{"0.8 0.3 0.3 0.25" if k < 2 else "0.6 0.6 0.6 0.25"}"/>'
        )
        x.add(
            f'<site name="rotor{k}" pos="{_f(r * c)} {_f(r * s)} 0" size="0.02" '
            f'rgba="{"1 0 0 1" if spin > 0 else "0 0 1 1"}"/>'
        )
    # landing gear legs
    for sy in (1.0, -1.0):
        for sx in (1.0, -1.0):
            x.add(
                f'<geom class="gear" type="capsule" fromto="{_f(0.15 * sx)} {_f(0.2 * sy)} -0.08 '
                f'{_f(0.2 * sx)} {_f(0.3 * sy)} -0.45" size="0.012" rgba="0.4 0.4 0.4 1"/>'
            )
    x.add('<site name="imu" pos="0 0 0" size="0.01"/>')
    x.add('<site name="body_origin" pos="0 0 0" size="0.005"/>')


def robot_xml(robot: RobotParams = DEFAULT_ROBOT, sim: SimParams = DEFAULT_SIM) -> str:
    """The robot file: default classes, bodies, tendons and actuators (no world)."""
    a, hd, h = sim.arm, sim.head, sim.hand
    x = _Xml()
    x.open('<mujoco model="sam_a">')
    x.open("<default>")
    x.open('<default class="sam_a">')
    x.add('<geom contype="0" conaffinity="0" group="1" density="0"/>')
    x.open('<default class="visual">')
    x.add('<geom contype="0" conaffinity="0" group="1" mass="0"/>')
    x.close("default")
    x.open('<default class="robot">')
    x.add(f'<geom contype="{ROBOT}" conaffinity="{ENV}" group="2" mass="0" friction="1 0.02 0.001"/>')
    x.close("default")
    x.open('<default class="gear">')
    x.add(f'<geom contype="{ROBOT}" conaffinity="{ENV | FLOOR}" group="2" mass="0" friction="1 0.02 0.001"/>')
    x.close("default")
    x.open('<default class="link">')
    x.add(f'<geom type="capsule" contype="{ROBOT}" conaffinity="{ENV}" group="2" mass="0" rgba="0.85 0.85 0.88 1"/>')
    x.close("default")
    x.open('<default class="fingertip">')
    x.add(
        f'<geom type="capsule" size="{_f(h.phalanx_radius_m)}" contype="{ROBOT}" conaffinity="{ENV}" group="2" '
        f'mass="0" condim="4" friction="{_f(h.friction)} 0.02 0.001" solref="0.004 1" rgba="0.1 0.1 0.1 1"/>'
    )
    x.close("default")
    x.open('<default class="arm">')
    x.add(f'<joint type="hinge" limited="true" damping="{_f(a.joint_damping)}" armature="{_f(a.armature)}"/>')
    x.add(f'<position kp="{_f(a.elbow_stiffness_nm_rad)}" kv="{_f(a.band_damping)}" forcelimited="true"/>')
    x.close("default")
    x.open('<default class="head">')
    x.add(f'<joint type="hinge" limited="true" damping="{_f(hd.joint_damping)}" armature="{_f(hd.armature)}"/>')
    x.add(
        f'<position kp="{_f(hd.stiffness_nm_rad)}" kv="{_f(hd.damping)}" '
        f'forcelimited="true" forcerange="{_f(-hd.max_torque_nm)} {_f(hd.max_torque_nm)}"/>'
    )
    x.close("default")
    x.open('<default class="finger">')
    x.add(
        f'<joint type="hinge" limited="true" range="-0.1 {_f(h.joint_range_rad)}" stiffness="{_f(h.joint_stiffness)}" '
        f'springref="0" damping="{_f(h.joint_damping)}" armature="{_f(h.finger_armature(sim.physics_dt_s))}"/>'
    )
    x.close("default")
    x.open('<default class="rotor">')
    af = robot.airframe
    x.add(
        f'<general dyntype="filter" dynprm="{_f(af.rotor_time_constant_s)}" gaintype="fixed" gainprm="1" '
        f'biastype="none" ctrllimited="true" ctrlrange="0 {_f(af.rotor_max_thrust_n)}"/>'
    )
    x.close("default")
    x.close("default")
    x.close("default")

    x.open("<worldbody>")
    x.open('<body name="base" childclass="sam_a" pos="0 0 1">')
    x.add('<freejoint name="base"/>')
    _airframe(x, robot, sim)
    if robot.rod is not None:
        rod = robot.rod
        rod_friction = f"{_f(sim.rig.contact_friction)} 0.005 0.0001"
        x.open('<body name="rod" pos="0 0 0">')
        x.add(_inertial(rod.inertial))
        x.add(
            f'<geom name="rod" type="capsule" fromto="0 0 0.08 0 0 {_f(rod.length_m)}" size="{_f(rod.radius_m)}" '
            f'contype="{ROD}" conaffinity="{RING}" group="2" mass="0" rgba="0.7 0.6 0.3 1" friction="{rod_friction}"/>'
        )
        off = sim.rig.stop_offset_m(robot.rig, rod.radius_m)
        h0 = sim.rig.upper_ring_rod_height_m
        for name, hgt in (("rod_stop_low", h0 - off), ("rod_stop_high", h0 + off)):
            x.add(
                f'<geom name="{name}" type="cylinder" pos="0 0 {_f(hgt)}" '
                f'size="{_f(sim.rig.stop_radius_m)} {_f(sim.rig.stop_thickness_m / 2)}" '
                f'contype="{STOP}" conaffinity="{RING_FACE}" group="2" mass="0" rgba="0.7 0.6 0.3 0.6" '
                f'friction="{rod_friction}" priority="1" solref="{_f(sim.rig.stop_pad_timeconst_s)} 1"/>'
            )
        x.add(f'<site name="tether_attach" pos="0 0 {_f(robot.tether_attach_height_m)}" size="0.015"/>')
        x.add(f'<site name="rod_ring_point" pos="0 0 {_f(sim.rig.upper_ring_rod_height_m)}" size="0.005"/>')
        x.close("body")
    else:
        x.add('<site name="tether_attach" pos="0 0 0.1" size="0.015"/>')
    for side in ARM_SIDES:
        _arm(x, side, robot, sim)
    _head(x, robot, sim)
    x.close("body")
    x.close("worldbody")

    x.open("<tendon>")
    for side in ARM_SIDES:
        joints = " ".join(f'<joint joint="{side}_{f}_{k}" coef="1"/>' for f in FINGERS for k in (1, 2))
        x.add(f'<fixed name="{side}_synergy">{joints}</fixed>')
    x.close("tendon")

    x.open("<actuator>")
    for k, (_, spin) in enumerate(rotor_layout(robot)):
        km = af.rotor_torque_coeff_m
        x.add(f'<general name="rotor{k}" class="rotor" site="rotor{k}" gear="0 0 1 0 0 {_f(-km * spin)}"/>')
    for side in ARM_SIDES:
        for n in range(1, 6):
            kp = a.joint_stiffness_nm_rad[n - 1]
            lo, hi = robot.arm.chain.q_min_rad[n - 1], robot.arm.chain.q_max_rad[n - 1]
            x.add(
                f'<position name="{side}_q{n}" class="arm" joint="{side}_q{n}" kp="{_f(kp)}" '
                f'kv="{_f(a.band_damping_per_joint[n - 1])}" ctrlrange="{_f(lo - 0.2)} {_f(hi + 0.2)}" '
                f'forcerange="{_f(-a.max_joint_torques_nm[n - 1])} {_f(a.max_joint_torques_nm[n - 1])}"/>'
            )
    for n in (1, 2):
        lo, hi = robot.head.chain.q_min_rad[n - 1], robot.head.chain.q_max_rad[n - 1]
        x.add(f'<position name="head_q{n}" class="head" joint="head_q{n}" ctrlrange="{_f(lo)} {_f(hi)}"/>')
    for side in ARM_SIDES:
        x.add(
            f'<position name="{side}_hand" tendon="{side}_synergy" kp="{_f(h.synergy_kp)}" '
            f'kv="{_f(h.synergy_kv)}" ctrlrange="0 {_f(h.synergy_length_closed)}" forcelimited="true" '
            f'forcerange="{_f(-h.synergy_max_force)} {_f(h.synergy_max_force)}"/>'
        )
    x.close("actuator")

    x.open("<sensor>")
    x.add('<gyro name="gyro" site="imu"/>')
    x.add('<accelerometer name="accelerometer" site="imu"/>')
    x.add('<framepos name="body_pos" objtype="site" objname="body_origin"/>')
    x.add('<framequat name="body_quat" objtype="site" objname="body_origin"/>')
    x.close("sensor")
    x.close("mujoco")
    return x.text()


# --------------------------------------------------------------------------- scenes


@dataclass(frozen=True)
class SceneLayout:
    """World positions that a scene uses (and the simulator needs to know)."""

    scene: SceneName
    body_origin_W: Array  # nominal O'
    pulley_W: Array | None  # suspension point (first pulley)
    adjuster_W: Array | None  # second pulley / force adjuster
    generator_W: Array | None  # counterweight or spring cart at the nominal pose
    upper_ring_W: Array | None


def scene_layout(scene: SceneName, robot: RobotParams = DEFAULT_ROBOT, sim: SimParams = DEFAULT_SIM) -> SceneLayout:
    w = sim.world
    o = np.array([0.0, 0.0, w.body_height_m])
    if scene == "free":
        return SceneLayout(scene, o, None, None, None, None)
    pulley = np.array([0.0, 0.0, w.pulley_height_m])
    adjuster = pulley + np.array([w.adjuster_offset_m, 0.0, 0.0])
    generator = adjuster + np.array([0.0, 0.0, -w.generator_drop_m])
    ring = None
    if scene == "rig":
        ring = o + np.array([0.0, 0.0, sim.rig.upper_ring_rod_height_m])
    return SceneLayout(scene, o, pulley, adjuster, generator, ring)


def _ring(
    x: _Xml, name: str, center: Array, clearance: float, tube: float, n: int, friction: float, faces: bool
) -> None:
    """A ring of n capsules around the z axis: inner free radius ``clearance``; they touch the rod.

    ``faces``: n balls of the tube's radius at the capsules' middles as well, which the rod's
    stops rest on instead of the capsules. A disc resting on the ring touches their underside in
    the capsules' underside plane, at the capsules' radius from the axis, and MuJoCo solves a ball
    against a disc in closed form where a capsule against a disc takes its general convex solver:
    on the stop, some 25 capsule-disc pairs (each one whose bounding sphere overlaps the disc's)
    took over half the rig's step (benchmarks/bench_speed.py, part 2b). On a tilted disc the
    contact moves at most half a capsule (7.5 mm) along the ring and comes ~0.13 mm later per
    degree of tilt."""
    R = clearance + tube
    half = math.pi / n
    for k in range(n):
        a0, a1 = 2 * k * half - half * 1.05, 2 * k * half + half * 1.05
        p0 = center + R * np.array([math.cos(a0), math.sin(a0), 0.0]) / math.cos(half)
        p1 = center + R * np.array([math.cos(a1), math.sin(a1), 0.0]) / math.cos(half)
        x.add(
            f'<geom name="{name}_{k}" type="capsule" fromto="{_v(p0)} {_v(p1)}" size="{_f(tube)}" '
            f'contype="{RING}" conaffinity="{ROD}" group="2" rgba="0.6 0.6 0.65 1" '
            f'friction="{_f(friction)} 0.005 0.0001"/>'
        )
    for k in range(n if faces else 0):
        a0, a1 = 2 * k * half - half * 1.05, 2 * k * half + half * 1.05
        mid = np.array([math.cos(a0) + math.cos(a1), math.sin(a0) + math.sin(a1), 0.0]) / 2.0
        c = center + R * mid / math.cos(half)
        x.add(
            f'<geom name="{name}_face_{k}" type="sphere" pos="{_v(c)}" size="{_f(tube)}" '
            f'contype="{RING_FACE}" conaffinity="{STOP}" group="3" rgba="0.6 0.6 0.65 0" '
            f'friction="{_f(friction)} 0.005 0.0001"/>'
        )


def scene_xml(
    scene: SceneName,
    robot: RobotParams | None = None,
    sim: SimParams = DEFAULT_SIM,
    generator: GeneratorKind | None = None,
    robot_file: str = "sam_a.xml",
    props_xml: str = "",
    extra_xml: str = "",
) -> str:
    """A scene file including the robot file: world, tether, force generator, rig or crane.

    ``props_xml`` is inserted into the worldbody (tables, bricks, connectors of a task); give
    prop geoms ``class="prop"`` so they touch the robot, each other and the floor.
    """
    if scene not in SCENES:
        raise ValueError(f"scene must be one of {SCENES}, got {scene!r}")
    if robot is None:
        robot = DEFAULT_ROBOT if scene == "rig" else DEFAULT_ROBOT.without_rod()
    gen = generator or robot.compensation.kind
    if gen not in ("counterweight", "springs"):
        raise ValueError(f"generator must be 'counterweight' or 'springs', got {gen!r}")
    lay = scene_layout(scene, robot, sim)
    x = _Xml()
    x.open(f'<mujoco model="sam_a_{scene}">')
    x.add(f'<include file="{robot_file}"/>')
    x.add(f'<option timestep="{_f(sim.physics_dt_s)}" integrator="implicitfast" cone="elliptic" impratio="3"/>')
    x.add('<compiler angle="radian" autolimits="true"/>')
    x.add('<statistic center="0 0 1.4" extent="2.5"/>')
    x.open("<visual>")
    x.add('<headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>')
    x.add('<global offwidth="1280" offheight="720"/>')
    x.close("visual")
    x.open("<default>")
    x.open('<default class="prop">')
    x.add(
        f'<geom contype="{ENV}" conaffinity="{ENV | ROBOT | FLOOR}" condim="4" friction="0.9 0.02 0.001" '
        'rgba="0.75 0.55 0.35 1"/>'
    )
    x.close("default")
    x.close("default")
    x.open("<asset>")
    x.add(
        '<texture name="grid" type="2d" builtin="checker" rgb1="0.25 0.27 0.3" rgb2="0.35 0.37 0.4" '
        'width="512" height="512"/>'
    )
    x.add('<material name="grid" texture="grid" texrepeat="8 8" reflectance="0.1"/>')
    x.close("asset")
    x.open("<worldbody>")
    x.add('<light pos="0 0 6" dir="0 0 -1" directional="true"/>')
    x.add(f'<geom name="floor" type="plane" size="10 10 0.1" material="grid" contype="{FLOOR}" conaffinity="{ENV}"/>')
    x.add('<camera name="chase" pos="2.6 -2.6 2.4" xyaxes="0.707 0.707 0 -0.3 0.3 0.9" fovy="50"/>')
    if scene != "free":
        assert lay.pulley_W is not None and lay.adjuster_W is not None and lay.generator_W is not None
        parent_open = False
        if scene == "crane":
            x.open(f'<body name="crane" mocap="true" pos="{_v(lay.pulley_W)}">')
            parent_open = True
            origin = lay.pulley_W
            x.add(
                '<geom type="box" size="0.6 0.12 0.06" pos="0.3 0 0.1" contype="0" conaffinity="0" '
                'rgba="0.9 0.7 0.1 1"/>'
            )
        else:
            origin = np.zeros(3)
            x.add(
                f'<geom type="box" size="0.8 0.1 0.05" pos="{_v(lay.pulley_W + [0.3, 0, 0.1])}" '
                'contype="0" conaffinity="0" rgba="0.5 0.5 0.55 1"/>'
            )
        x.add(f'<site name="pulley" pos="{_v(lay.pulley_W - origin)}" size="0.04" rgba="0.9 0.9 0.9 1"/>')
        x.add(f'<site name="adjuster" pos="{_v(lay.adjuster_W - origin)}" size="0.05" rgba="0.9 0.5 0.1 1"/>')
        if gen == "counterweight":
            m_c = robot.compensation.counterweight_kg
            x.open(f'<body name="counterweight" pos="{_v(lay.generator_W - origin)}">')
            x.add(
                f'<joint name="counterweight" type="slide" axis="0 0 1" damping="{_f(sim.world.guide_damping)}" '
                f'frictionloss="{_f(sim.world.guide_friction_n)}" '
                f'range="{_f(-sim.world.generator_travel_m)} {_f(sim.world.generator_travel_m)}" limited="true"/>'
            )
            x.add(
                f'<geom name="counterweight" type="cylinder" size="0.08 0.1" mass="{_f(m_c)}" contype="0" '
                'conaffinity="0" rgba="0.3 0.3 0.8 1"/>'
            )
            x.add('<site name="generator" pos="0 0 0.1" size="0.02"/>')
            x.close("body")
        else:
            # constant-force springs pull a light cart along a horizontal guide, away from the adjuster
            x.open(
                f'<body name="spring_cart" pos="{_v(lay.adjuster_W - origin + [sim.world.generator_drop_m, 0, 0])}">'
            )
            x.add(
                f'<joint name="spring_cart" type="slide" axis="1 0 0" damping="{_f(sim.world.guide_damping)}" '
                f'range="{_f(-sim.world.generator_travel_m)} {_f(sim.world.generator_travel_m)}" limited="true"/>'
            )
            x.add(
                f'<geom name="spring_cart" type="box" size="0.05 0.04 0.03" mass="{_f(sim.world.spring_cart_kg)}" '
                'contype="0" conaffinity="0" rgba="0.3 0.7 0.3 1"/>'
            )
            x.add('<site name="generator" pos="-0.05 0 0" size="0.02"/>')
            x.close("body")
        if parent_open:
            x.close("body")
    if scene == "rig":
        assert lay.upper_ring_W is not None
        rig = sim.rig
        rod_r = robot.rod.radius_m if robot.rod is not None else 0.02
        _ring(
            x,
            "ring_upper",
            lay.upper_ring_W,
            robot.rig.radius_m + rod_r,
            rig.ring_tube_m,
            rig.ring_segments,
            rig.contact_friction,
            faces=True,
        )
        lower = lay.body_origin_W + np.array([0.0, 0.0, rig.lower_ring_rod_height_m])
        _ring(
            x,
            "ring_lower",
            lower,
            rig.lower_ring_clearance_m + rod_r,
            rig.ring_tube_m,
            rig.ring_segments,
            rig.contact_friction,
            faces=False,
        )
        # support frame holding the rings (visual)
        for ang in (0.0, 2.1, 4.2):
            c, s = math.cos(ang), math.sin(ang)
            r = rig.lower_ring_clearance_m + 0.1
            top = np.array([r * c, r * s, sim.world.pulley_height_m])
            bot = np.array([r * c, r * s, lower[2]])
            x.add(
                f'<geom type="capsule" fromto="{_v(bot)} {_v(top)}" size="0.012" contype="0" conaffinity="0" '
                'rgba="0.5 0.5 0.55 1"/>'
            )
        x.add(f'<site name="rig_axis" pos="{_v(lay.upper_ring_W)}" size="0.01"/>')
    for line in props_xml.strip().splitlines():
        x.add(line.strip())
    x.close("worldbody")
    x.open("<equality>")
    # a bench clamp holding the airframe where it is (off unless a test or bench turns it on)
    x.add('<weld name="base_clamp" body1="world" body2="base" active="false" solref="0.005 1"/>')
    x.close("equality")
    if scene != "free":
        x.open("<tendon>")
        x.open(
            f'<spatial name="tether" limited="true" range="0 {_f(tether_rest_length(lay, robot, gen, sim))}" '
            f'solreflimit="{_v(sim.world.tether_solref)}" width="0.006" rgba="0.9 0.9 0.2 1">'
        )
        x.add('<site site="tether_attach"/>')
        x.add('<site site="pulley"/>')
        x.add('<site site="adjuster"/>')
        x.add(f'<pulley divisor="{_f(robot.compensation.adjuster_ratio)}"/>')
        x.add('<site site="adjuster"/>')
        x.add('<site site="generator"/>')
        x.close("spatial")
        x.close("tendon")
        x.open("<sensor>")
        x.add('<tendonlimitfrc name="tether_tension" tendon="tether"/>')
        x.add('<tendonpos name="tether_length" tendon="tether"/>')
        x.close("sensor")
        if gen == "springs":
            x.open("<actuator>")
            f_c = robot.compensation.n_springs * robot.compensation.spring_force_n
            x.add(
                f'<motor name="springs" joint="spring_cart" gear="1" ctrllimited="true" ctrlrange="0 {_f(2 * f_c)}"/>'
            )
            x.close("actuator")
    for line in extra_xml.strip().splitlines():
        x.add(line.strip())
    x.close("mujoco")
    return x.text()


def tether_rest_length(lay: SceneLayout, robot: RobotParams, gen: GeneratorKind, sim: SimParams = DEFAULT_SIM) -> float:
    """Tendon length with the robot at its nominal pose and the generator at its nominal place."""
    assert lay.pulley_W is not None and lay.adjuster_W is not None and lay.generator_W is not None
    attach = lay.body_origin_W + np.array([0.0, 0.0, robot.tether_attach_height_m if robot.rod else 0.1])
    if gen == "counterweight":
        gen_site = lay.generator_W + np.array([0.0, 0.0, 0.1])
    else:
        gen_site = lay.adjuster_W + np.array([sim.world.generator_drop_m - 0.05, 0.0, 0.0])
    branch1 = np.linalg.norm(lay.pulley_W - attach) + np.linalg.norm(lay.adjuster_W - lay.pulley_W)
    branch2 = np.linalg.norm(gen_site - lay.adjuster_W)
    return float(branch1 + branch2 / robot.compensation.adjuster_ratio)
