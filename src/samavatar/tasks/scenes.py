"""The post-disaster tasks of [paper] Sec. VI-C as simulated scenes, randomised by a seed.

Each builder returns the MJCF props (inserted into the ``rig`` scene) and a
:class:`TaskLayout` naming what the success criterion looks at. The robot starts at
``hover`` (O' at (0, 0, 1.5) m facing +x, palms 0.59 m below O'); the rig lets it climb or
sink 8.5 cm and turn freely, so the work surfaces sit within reach of that.

    debris        wooden bricks of several sizes scattered over two aviation connectors
    retrieval     the two connectors (joined by a cable) uncovered on the table
    reconnection  male and female connectors on a stand, one in reach of each hand
    securing      a connector with a spring hook near the left hand, a crossbar above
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


def reconnection(seed: int) -> TaskLayout:
    rng = np.random.default_rng(seed)
    x0 = 0.22 + rng.uniform(-0.02, 0.02)
    z = TABLE_TOP_Z + CONNECTOR_HALF_LEN
    xml = [
        f'<geom name="stand" class="prop" type="box" size="0.1 0.3 0.05" pos="{_f(x0)} 0 {_f(TABLE_TOP_Z - 0.05)}"/>',
        _connector("male", (x0, 0.18, z), "z"),
        _connector("female", (x0, -0.18, z), "z", rgba="0.6 0.5 0.1 1"),
    ]
    # the mating joint: off until the plugs are aligned and inserted (see criteria)
    extra = (
        _cable("male", "female", 0.6) + '<equality><weld name="mated" body1="male" body2="female" '
        'active="false"/></equality>'
    )
    return TaskLayout("reconnection", seed, "\n".join(xml), extra, {"male": "male", "female": "female"})


def securing(seed: int) -> TaskLayout:
    rng = np.random.default_rng(seed)
    x0 = 0.22 + rng.uniform(-0.02, 0.02)
    z = TABLE_TOP_Z + CONNECTOR_HALF_LEN
    bar_z = 1.5 - 0.40 + rng.uniform(-0.02, 0.02)
    xml = [
        f'<geom name="stand" class="prop" type="box" size="0.1 0.3 0.05" pos="{_f(x0)} 0 {_f(TABLE_TOP_Z - 0.05)}"/>',
        f'<body name="connector" pos="{_f(x0)} 0.18 {_f(z)}"><freejoint/>'
        f'<geom class="prop" type="cylinder" size="{CONNECTOR_R} {CONNECTOR_HALF_LEN}" mass="0.1" '
        'rgba="0.2 0.2 0.25 1"/>'
        f'<geom class="prop" type="capsule" fromto="0 0 {CONNECTOR_HALF_LEN} 0 0 {CONNECTOR_HALF_LEN + 0.03}" '
        'size="0.004" mass="0.02" rgba="0.7 0.7 0.75 1"/>'
        f'<site name="hook" pos="0 0 {CONNECTOR_HALF_LEN + 0.035}" size="0.008" rgba="1 0.8 0 1"/></body>',
        f'<geom name="crossbar" class="prop" type="capsule" fromto="{_f(x0 + 0.05)} -0.35 {_f(bar_z)} '
        f'{_f(x0 + 0.05)} 0.35 {_f(bar_z)}" size="0.01" rgba="0.5 0.5 0.55 1"/>',
        f'<body name="bar_anchor" pos="{_f(x0 + 0.05)} 0 {_f(bar_z)}"/>',
    ]
    extra = (
        '<equality><connect name="hooked" body1="connector" body2="bar_anchor" anchor="0 0 0.065" '
        'active="false"/></equality>'
    )
    return TaskLayout(
        "securing",
        seed,
        "\n".join(xml),
        extra,
        {"connector": "connector"},
        params={"bar_x": x0 + 0.05, "bar_z": bar_z, "start_z": z},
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
