"""The post-disaster tasks of [paper] Sec. VI-C as simulated scenes, randomised by a seed.

Each builder returns the MJCF props (inserted into the ``rig`` scene) and a
:class:`TaskLayout` naming what the success criterion looks at. The robot starts at
``hover`` (O' at (0, 0, 1.5) m facing +x, palms 0.59 m below O'); the rig lets it climb or
sink 8.5 cm and turn freely, so the work surfaces sit within reach of that.

    debris        wooden bricks of several sizes scattered over two aviation connectors
    retrieval     the two connectors (joined by a cable) uncovered on the table
    reconnection  male and female connectors on a stand, one in reach of each hand
    securing      a cable end with a spring hook, in reach of both hands; a crossbar above
    power         an electric box behind the robot: a lever switch and a bulb
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

TaskName = Literal["debris", "retrieval", "reconnection", "securing", "power"]
TASKS: tuple[TaskName, ...] = ("debris", "retrieval", "reconnection", "securing", "power")

TABLE_TOP_Z = 0.72  # m: the palms reach it with the body sunk a few centimetres
CONNECTOR_R = 0.0125  # aviation connector: 25 mm diameter
CONNECTOR_HALF_LEN = 0.03  # 60 mm long
STAND_R = 0.011  # cable stand: a post a little narrower than a connector
STAND_TOP_Z = 0.766  # a connector on it stands where a hand sunk 7 cm closes round it


@dataclass
class TaskLayout:
    task: TaskName
    seed: int
    props_xml: str  # inside the worldbody
    extra_xml: str = ""  # top-level elements (tendons, equalities)
    objects: dict[str, str] = field(default_factory=dict)  # role -> body name
    bricks: list[str] = field(default_factory=list)
    brick_half_sizes: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    params: dict[str, float] = field(default_factory=dict)


def _f(x: float) -> str:
    return f"{x:.5g}"


def _table(x: float, y: float, half: tuple[float, float], name: str = "table", top_z: float = TABLE_TOP_Z) -> str:
    return (
        f'<geom name="{name}" class="prop" type="box" size="{_f(half[0])} {_f(half[1])} 0.02" '
        f'pos="{_f(x)} {_f(y)} {_f(top_z - 0.02)}" rgba="0.55 0.45 0.35 1"/>'
    )


def _connector(name: str, pos: tuple[float, float, float], axis: str = "y", rgba: str = "0.2 0.2 0.25 1") -> str:
    quat = {"y": "0.70711 0.70711 0 0", "x": "0.70711 0 0.70711 0", "z": "1 0 0 0"}[axis]
    return (
        f'<body name="{name}" pos="{_f(pos[0])} {_f(pos[1])} {_f(pos[2])}" quat="{quat}"><freejoint/>'
        f'<geom class="prop" type="cylinder" size="{CONNECTOR_R} {CONNECTOR_HALF_LEN}" mass="0.1" rgba="{rgba}"/>'
        f'<site name="{name}_face" pos="0 0 {CONNECTOR_HALF_LEN}" size="0.004"/>'
        f'<site name="{name}_back" pos="0 0 {-CONNECTOR_HALF_LEN}" size="0.004"/></body>'
    )


def _cable(a: str, b: str, length: float) -> str:
    """A cable between two connectors: a rope (spatial tendon) that only pulls."""
    return (
        f'<tendon><spatial name="cable" limited="true" range="0 {_f(length)}" width="0.004" '
        f'rgba="0.1 0.1 0.1 1"><site site="{a}_back"/><site site="{b}_back"/></spatial></tendon>'
    )


def debris(seed: int) -> TaskLayout:
    rng = np.random.default_rng(seed)
    x0 = 0.22
    xml = [_table(x0 + 0.04, 0.0, (0.16, 0.34))]
    z = TABLE_TOP_Z + CONNECTOR_R
    ca = (x0 + rng.uniform(-0.02, 0.02), 0.16 + rng.uniform(-0.02, 0.02), z)
    cb = (x0 + rng.uniform(-0.02, 0.02), -0.16 + rng.uniform(-0.02, 0.02), z)
    xml += [_connector("connector_a", ca), _connector("connector_b", cb, rgba="0.6 0.5 0.1 1")]
    bricks, halves = [], {}
    # one brick over each connector (bridging it), one or two loose ones around
    sizes = [(0.05, 0.03, 0.02), (0.04, 0.04, 0.025), (0.06, 0.025, 0.02), (0.03, 0.03, 0.03)]
    spots = [(ca[0], ca[1]), (cb[0], cb[1])]
    for k in range(int(rng.integers(1, 3))):  # in front of and behind the cable's middle
        spots.append((x0 + (0.12 if k == 0 else -0.12) + rng.uniform(-0.02, 0.02), rng.uniform(-0.06, 0.06)))
    for i, (bx, by) in enumerate(spots):
        hx, hy, hz = sizes[int(rng.integers(0, len(sizes)))]
        covering = i < 2
        bz = TABLE_TOP_Z + (2 * CONNECTOR_R if covering else 0.0) + hz + 0.001
        yaw = rng.uniform(-0.4, 0.4)
        name = f"brick_{i}"
        xml.append(
            f'<body name="{name}" pos="{_f(bx)} {_f(by)} {_f(bz)}" euler="0 0 {_f(yaw)}"><freejoint/>'
            f'<geom class="prop" type="box" size="{_f(hx)} {_f(hy)} {_f(hz)}" mass="{_f(600 * 8 * hx * hy * hz)}" '
            f'rgba="0.8 0.6 0.35 1"/></body>'
        )
        bricks.append(name)
        halves[name] = (hx, hy, hz)
    return TaskLayout(
        "debris",
        seed,
        "\n".join(xml),
        _cable("connector_a", "connector_b", 0.45),
        {"connector_a": "connector_a", "connector_b": "connector_b"},
        bricks,
        halves,
    )


def _stand(x: float, y: float, top_z: float) -> str:
    """A cable stand: a post narrower than a connector, so the fingers close round what stands on it."""
    half = (top_z - TABLE_TOP_Z) / 2
    return (
        f'<geom class="prop" type="cylinder" size="{_f(STAND_R)} {_f(half)}" pos="{_f(x)} {_f(y)} '
        f'{_f(TABLE_TOP_Z + half)}" rgba="0.4 0.4 0.42 1"/>'
    )


def retrieval(seed: int) -> TaskLayout:
    """The two connectors stand on end on cable stands, one in front of each hand."""
    rng = np.random.default_rng(seed)
    x0 = 0.24 + rng.uniform(-0.01, 0.01)  # behind the open fingertips of the hands at home
    top = STAND_TOP_Z
    z = top + CONNECTOR_HALF_LEN
    ca = (x0 + rng.uniform(-0.01, 0.01), 0.18 + rng.uniform(-0.015, 0.015), z)
    cb = (x0 + rng.uniform(-0.01, 0.01), -0.18 + rng.uniform(-0.015, 0.015), z)
    xml = [
        _table(x0, 0.0, (0.12, 0.34)),
        _stand(ca[0], ca[1], top),
        _stand(cb[0], cb[1], top),
        _connector("connector_a", ca, "z"),
        _connector("connector_b", cb, "z", rgba="0.6 0.5 0.1 1"),
    ]
    return TaskLayout(
        "retrieval",
        seed,
        "\n".join(xml),
        _cable("connector_a", "connector_b", 0.5),
        {"connector_a": "connector_a", "connector_b": "connector_b"},
        params={"start_z_a": ca[2], "start_z_b": cb[2]},
    )


PLUG_HALF_LEN = 0.09  # a reconnection plug: 6 cm shell with the face, 12 cm strain-relief boot behind it
BOOT_R, BOOT_END_S = 0.011, 0.03  # the boot (where a hand holds it) runs from the back to s = +3 cm
GRIP_S = -0.035  # where on its axis a plug is held: 12.5 cm behind its face, on the boot
PIN_R, PIN_LEN = 0.005, 0.012  # the male's contact pin
SOCKET_R, SOCKET_DEPTH = 0.0085, 0.016  # the female's sleeve: 3.5 mm of play round the pin
CRADLE_S = (-0.085, 0.08)  # a lying plug's cradle posts: under its back end and under its shell


def _cradle(x: float, y: float, z: float, supports: list[tuple[float, float]]) -> str:
    """Pairs of thin posts that something lying along y (axis at height ``z``) nests between, one
    pair at each ``(y offset, radius there)``: the hands close round it between them."""
    out = []
    for dy, r in supports:
        half = (z - r - TABLE_TOP_Z) / 2
        for k in (-0.006, 0.006):
            out.append(
                f'<geom class="prop" type="cylinder" size="0.003 {_f(half)}" pos="{_f(x + k)} {_f(y + dy)} '
                f'{_f(TABLE_TOP_Z + half)}" rgba="0.4 0.4 0.42 1"/>'
            )
    return "\n".join(out)


def _plug(name: str, pos: tuple[float, float, float], face: float, male: bool, rgba: str) -> str:
    """A plug lying along y, its face toward ``face`` (+1: +y, -1: -y): boot, shell, and on the male's
    face a pin; the female's front is a sleeve (eight staves round a bore) that the pin slides into."""
    quat = "0.70711 -0.70711 0 0" if face > 0 else "0.70711 0.70711 0 0"  # body z -> +y or -y
    L, b = PLUG_HALF_LEN, BOOT_END_S
    front = L - (0.0 if male else SOCKET_DEPTH)  # where the solid shell ends
    parts = [
        f'<body name="{name}" pos="{_f(pos[0])} {_f(pos[1])} {_f(pos[2])}" quat="{quat}"><freejoint/>',
        # 150 g, balanced where it is held (the cable in the boot weighs its back end down)
        f'<inertial pos="0 0 {_f(GRIP_S)}" mass="0.15" diaginertia="3.2e-4 3.2e-4 1e-5"/>',
        f'<geom class="prop" type="cylinder" size="{BOOT_R} {_f((L + b) / 2)}" pos="0 0 {_f((b - L) / 2)}" '
        'rgba="0.12 0.12 0.12 1"/>',
        f'<geom class="prop" type="cylinder" size="{CONNECTOR_R} {_f((front - b) / 2)}" '
        f'pos="0 0 {_f((front + b) / 2)}" rgba="{rgba}"/>',
    ]
    if male:
        parts.append(
            f'<geom class="prop" type="cylinder" size="{PIN_R} {PIN_LEN / 2}" pos="0 0 {_f(L + PIN_LEN / 2)}" '
            'rgba="0.8 0.7 0.3 1"/>'
            f'<site name="{name}_tip" pos="0 0 {_f(L + PIN_LEN)}" size="0.003"/>'
        )
    else:
        wall = (CONNECTOR_R - SOCKET_R) / 2
        r_mid = SOCKET_R + wall
        half_w = r_mid * math.tan(math.pi / 8) + 0.0005
        for k in range(8):
            a = k * math.pi / 4
            parts.append(
                f'<geom class="prop" type="box" size="{_f(wall)} {_f(half_w)} {_f(SOCKET_DEPTH / 2)}" '
                f'pos="{_f(r_mid * math.cos(a))} {_f(r_mid * math.sin(a))} {_f(L - SOCKET_DEPTH / 2)}" '
                f'euler="0 0 {_f(a)}" rgba="{rgba}"/>'
            )
    parts.append(
        f'<site name="{name}_face" pos="0 0 {_f(L)}" size="0.004"/><site name="{name}_back" pos="0 0 {_f(-L)}" '
        'size="0.004"/></body>'
    )
    return "".join(parts)


def reconnection(seed: int) -> TaskLayout:
    """Male and female plugs lying along y in cradles, faces toward each other across the middle,
    each held where a hand reaches it by the boot.

    They mate when the male's pin is in the female's sleeve: axes within 15 deg and the pin at
    least 8 mm past the sleeve's mouth (the bore leaves it 3.5 mm of play). The hands have to
    come in from their shoulders' lines to bring the faces together, and a 5-DoF arm then cannot
    keep its hand level: each plug tips a few degrees, which the operator works against."""
    rng = np.random.default_rng(seed)
    x0 = 0.26 + rng.uniform(-0.01, 0.01)
    z = STAND_TOP_Z + CONNECTOR_HALF_LEN  # a plug's axis where a hand sunk 7 cm closes round it
    grip_m, grip_f = 0.138 + rng.uniform(0.0, 0.012), -0.138 - rng.uniform(0.0, 0.012)  # faces 2.6-5 cm apart
    ym, yf = grip_m + GRIP_S, grip_f - GRIP_S  # plug centres
    xm, xf = x0 + rng.uniform(-0.008, 0.008), x0 + rng.uniform(-0.008, 0.008)
    xml = [
        _table(x0, 0.0, (0.12, 0.34)),
        # under a plug's back end and under its shell
        _cradle(xm, ym, z, [(-s, r) for s, r in zip(CRADLE_S, (BOOT_R, CONNECTOR_R), strict=True)]),
        _cradle(xf, yf, z, [(s, r) for s, r in zip(CRADLE_S, (BOOT_R, CONNECTOR_R), strict=True)]),
        _plug("male", (xm, ym, z), -1.0, True, "0.2 0.2 0.25 1"),
        _plug("female", (xf, yf, z), +1.0, False, "0.6 0.5 0.1 1"),
    ]
    # the mating joint: off until the pin is in the sleeve (see TaskMonitor), then it holds them
    extra = (
        _cable("male", "female", 0.6) + '<equality><weld name="mated" body1="male" body2="female" '
        'active="false"/></equality>'
    )
    return TaskLayout(
        "reconnection",
        seed,
        "\n".join(xml),
        extra,
        {"male": "male", "female": "female"},
    )


HOOK_Y = -0.045  # the spring hook's swivel, along the securing cable end (from the connector's centre)
HOOK_HALF_W, HOOK_DEPTH = 0.025, 0.05  # its loop hangs from the swivel: 5 cm wide (along the cable), 5 cm deep
HOOK_OPENING = 0.029  # the middle of the loop's opening, below the cable's axis: the bar goes through there
SECURE_GRIPS = (0.08, -0.11)  # where the left hand (boot) and the right hand (hook's shank) hold it


def securing(seed: int) -> TaskLayout:
    """A cable end lying along y in a cradle: boot and connector (for the left hand), the spring hook
    hanging from a swivel by the connector's face, and the hook's shank (for the right). A crossbar
    comes fore and aft from behind, between the hands, 13 cm up, and ends short of the work: the
    cable has to be raised and the loop put onto the bar's end.

    The body's frame is the world's (it lies along y); its origin is the connector's centre."""
    rng = np.random.default_rng(seed)
    x0 = 0.26 + rng.uniform(-0.01, 0.01)
    yc = 0.02 + rng.uniform(-0.01, 0.01)
    z = STAND_TOP_Z + CONNECTOR_HALF_LEN
    bar_y = yc + HOOK_Y + rng.uniform(-0.01, 0.01)
    bar_x0, bar_x1 = -0.05, 0.12 + rng.uniform(-0.01, 0.01)
    bar_z = z + 0.13 - HOOK_OPENING + rng.uniform(-0.01, 0.01)  # the cable 12-14 cm up, the bar in the loop
    g_left, g_right = SECURE_GRIPS
    xml = [
        _table(x0, 0.0, (0.12, 0.34)),
        _cradle(x0, yc, z, [(0.125, BOOT_R), (-0.165, 0.008)]),  # under the boot's end and the shank's
        "".join(
            [
                f'<body name="connector" pos="{_f(x0)} {_f(yc)} {_f(z)}"><freejoint/>',
                # 100 g, balanced where the left hand takes it (the cable in the boot)
                f'<inertial pos="0 {_f(g_left)} 0" mass="0.1" diaginertia="7.5e-4 1e-5 7.5e-4"/>',
                f'<geom class="prop" type="cylinder" fromto="0 0.03 0 0 0.13 0" size="{BOOT_R}" '
                'rgba="0.12 0.12 0.12 1"/>',
                f'<geom class="prop" type="cylinder" fromto="0 -0.03 0 0 0.03 0" size="{CONNECTOR_R}" '
                'rgba="0.2 0.2 0.25 1"/>',
                '<geom class="prop" type="cylinder" fromto="0 -0.17 0 0 -0.03 0" size="0.008" rgba="0.7 0.7 0.75 1"/>',
                # the spring hook hangs from a swivel round the cable, whichever way the hands roll it;
                # its gate gives way to a bar pushed into the loop, so the loop does not collide
                f'<body name="hook" pos="0 {_f(HOOK_Y)} 0"><joint name="swivel" type="hinge" axis="0 1 0" '
                'damping="0.003"/><inertial pos="0 0 -0.03" mass="0.02" diaginertia="4e-6 4e-6 4e-6"/>',
                *(
                    f'<geom type="capsule" fromto="0 {_f(a)} {_f(-za)} 0 {_f(b)} {_f(-zb)}" size="0.003" '
                    'contype="0" conaffinity="0" group="1" mass="0" rgba="0.85 0.7 0.1 1"/>'
                    for a, za, b, zb in (
                        (-HOOK_HALF_W, 0.004, -HOOK_HALF_W, HOOK_DEPTH),
                        (HOOK_HALF_W, 0.004, HOOK_HALF_W, HOOK_DEPTH),
                        (-HOOK_HALF_W, HOOK_DEPTH, HOOK_HALF_W, HOOK_DEPTH),
                        (-HOOK_HALF_W, 0.004, HOOK_HALF_W, 0.004),
                    )
                ),
                # the gate: it shows once it has snapped shut round the bar (TaskMonitor)
                f'<geom name="hook_gate" type="capsule" fromto="0 {_f(-HOOK_HALF_W)} {_f(-HOOK_OPENING - 0.014)} 0 '
                f'{_f(HOOK_HALF_W)} {_f(-HOOK_OPENING - 0.014)}" size="0.0025" contype="0" conaffinity="0" '
                'group="1" mass="0" rgba="0.3 0.8 0.3 0"/>',
                f'<site name="hook" pos="0 0 {_f(-HOOK_OPENING)}" size="0.004" rgba="1 0.8 0 1"/></body>',
                f'<site name="connector_grip_left" pos="0 {_f(g_left)} 0" size="0.004"/>',
                f'<site name="connector_grip_right" pos="0 {_f(g_right)} 0" size="0.004"/></body>',
            ]
        ),
        # the crossbar comes from behind the work (fore and aft, between the hands) and ends short of
        # where the cable is lifted: the loop goes onto its end
        f'<geom name="crossbar" class="prop" type="capsule" fromto="{_f(bar_x0)} {_f(bar_y)} {_f(bar_z)} '
        f'{_f(bar_x1)} {_f(bar_y)} {_f(bar_z)}" size="0.01" rgba="0.5 0.5 0.55 1"/>',
        f'<body name="bar_anchor" pos="{_f(bar_x1)} {_f(bar_y)} {_f(bar_z)}"/>',
    ]
    extra = (
        f'<equality><connect name="hooked" body1="hook" body2="bar_anchor" anchor="0 0 {_f(-HOOK_OPENING)}" '
        'active="false"/></equality>'
    )
    return TaskLayout(
        "securing",
        seed,
        "\n".join(xml),
        extra,
        {"connector": "connector"},
        params={"bar_y": bar_y, "bar_z": bar_z, "bar_x0": bar_x0, "bar_x1": bar_x1, "start_z": z},
    )


def power(seed: int) -> TaskLayout:
    """The box stands behind the robot, offset to what will be its right once it has turned.

    The lever hangs 52 deg below horizontal, held there by a light spring (q = 0); turning it
    about +y by a negative angle lifts its tip, which points toward the robot. The switch is
    on when the tip is 2 cm above the pivot.
    """
    rng = np.random.default_rng(seed)
    x0 = -0.25 + rng.uniform(-0.01, 0.01)  # the lever tip's x at rest: behind the robot
    y0 = 0.15 + rng.uniform(-0.02, 0.02)
    zc = 0.98
    lever_len, rest = 0.08, 0.9
    tip = (lever_len * math.cos(rest), -lever_len * math.sin(rest))
    pivot_x = x0 - tip[0]
    xml = [
        f'<geom name="box" class="prop" type="box" size="0.05 0.12 0.12" pos="{_f(pivot_x - 0.06)} {_f(y0)} {_f(zc)}" '
        'rgba="0.35 0.4 0.45 1"/>',
        f'<body name="lever" pos="{_f(pivot_x)} {_f(y0)} {_f(zc - 0.02)}">'
        '<joint name="switch" type="hinge" axis="0 1 0" range="-1.8 0.1" limited="true" stiffness="0.15" '
        'springref="0" damping="0.02"/>'
        f'<geom class="prop" type="capsule" fromto="0 0 0 {_f(tip[0])} 0 {_f(tip[1])}" size="0.008" mass="0.03" '
        'rgba="0.8 0.1 0.1 1"/>'
        f'<site name="lever_tip" pos="{_f(tip[0])} 0 {_f(tip[1])}" size="0.006"/></body>',
        f'<geom name="bulb" type="sphere" size="0.025" pos="{_f(pivot_x - 0.06)} {_f(y0)} {_f(zc + 0.16)}" '
        'contype="0" conaffinity="0" rgba="0.3 0.3 0.3 1"/>',
    ]
    return TaskLayout("power", seed, "\n".join(xml), "", {"lever": "lever"}, params={"on_height": 0.02})


BUILDERS = {
    "debris": debris,
    "retrieval": retrieval,
    "reconnection": reconnection,
    "securing": securing,
    "power": power,
}


def build(task: str, seed: int = 0) -> TaskLayout:
    if task not in BUILDERS:
        raise ValueError(f"task must be one of {', '.join(TASKS)}; got {task!r}")
    return BUILDERS[task](seed)
