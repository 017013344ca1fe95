"""Helpers shared by the simulator tests."""

from __future__ import annotations

import numpy as np

from samavatar.cli.sim import hold_controller_for
from samavatar.control.hold import HoldController
from samavatar.interfaces import Command
from samavatar.record.log import RunLog
from samavatar.record.loop import run
from samavatar.sim.simulator import Simulator


def hold(sim: Simulator, *, hold_xy: bool = False) -> HoldController:
    c = hold_controller_for(sim)
    assert isinstance(c, HoldController)
    if not hold_xy:
        c.hold_xy_W = None
    return c


def run_for(sim: Simulator, controller: object, seconds: float, **kw: object) -> RunLog:
    log, _ = run(sim, controller, seconds, **kw)  # type: ignore[arg-type]
    return log


def settle(sim: Simulator, seconds: float = 2.0) -> HoldController:
    c = hold(sim)
    run_for(sim, c, seconds)
    return c


def with_arms(
    controller: HoldController,
    left: np.ndarray | None,
    right: np.ndarray | None,
    hands: np.ndarray | None = None,
) -> object:
    def f(state: object) -> Command:
        cmd = controller(state)  # type: ignore[arg-type]
        cmd.left_arm_motors_rad = left
        cmd.right_arm_motors_rad = right
        cmd.hand_closure = hands
        return cmd

    return f


GRASP_Q = np.array([0.0, 0.5, -0.5, 0.0, 0.0])
"""Left-arm pose with the hand pointing straight down, in front of the shoulder."""


def grasp_bench(kind: str) -> tuple[Simulator, int]:
    """The rig with a table under the left hand (held at GRASP_Q) and an object between its fingers.

    kind: "brick" (5 x 5 x 10 cm, 150 g) or "connector" (an upright cylinder 25 mm x 60 mm, 100 g).
    Returns the simulator and the object's body id.
    """
    import mujoco

    from samavatar.kinematics import ARM_DH, mount_transform
    from samavatar.params import DEFAULT_ROBOT, POSES

    T = mount_transform(DEFAULT_ROBOT.left_arm_mount) @ ARM_DH.forward(GRASP_Q)
    origin = np.array([0.0, 0.0, 1.5])
    if kind == "brick":
        depth, half_h = 0.056, 0.05
        geom = 'type="box" size="0.025 0.025 0.05" mass="0.15"'
    elif kind == "connector":
        depth, half_h = 0.075, 0.03
        geom = 'type="cylinder" size="0.0125 0.03" mass="0.1"'
    else:
        raise ValueError(kind)
    p = origin + T[:3, :3] @ [0.0, 0.0, depth] + T[:3, 3]
    top = p[2] - half_h
    props = (
        f'<geom name="table" class="prop" type="box" size="0.15 0.15 0.02" pos="{p[0]} {p[1]} {top - 0.02}"/>'
        f'\n<body name="object" pos="{p[0]} {p[1]} {p[2]}"><freejoint/><geom class="prop" {geom}/></body>'
    )
    sim = Simulator("rig", props_xml=props)
    q = np.array(POSES["home"])
    q[:5] = GRASP_Q
    sim.set_joint_configuration(q)
    return sim, int(mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_BODY, "object"))
