"""Scripted operators: each task done the way a person at the station would do it.

A script only has what the operator has (:class:`~samavatar.teleop.local.LocalOperator`):
it drags the virtual controllers with the grip held, turns them, pulls the triggers and
pushes the sticks, and it looks at where the hands and the objects are. It never writes
simulator state; the referee (:class:`~samavatar.tasks.monitor.TaskMonitor`) judges.

The grasp all scripts share ("from above, through the fingers"): turn the wrist a
quarter turn so that the thumb and the fingers face each other across the object, bring
the grasp point 7.5 cm above the object (the open fingers then pass either side of it),
sink the whole robot 7 cm with the climb stick, close the hand and climb again. Sinking
moves the hand straight down without moving the arm, where the arm itself could not: at
a fixed hand orientation its 0.22 m hand and 90 deg elbow leave it only a few centimetres
of travel.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from samavatar.geometry import Array, rot_y, rotation_from_axis_angle
from samavatar.tasks.monitor import TaskMonitor
from samavatar.tasks.scenes import TaskLayout
from samavatar.teleop.local import LocalOperator

Script = Callable[[LocalOperator, TaskLayout, TaskMonitor], None]

SINK_M = 0.07  # how far the robot sinks to bring the hands round the objects
ABOVE_M = 0.075  # grasp point this far above an object's centre before sinking
AHEAD_M = 0.01  # ... and this far ahead of it (the fingers reach further forward than the thumb)
TIP_DOWN = rot_y(math.radians(37.0))  # home's hand axis 38 deg below horizontal -> 75 deg: fingertips lower


def turn_wrist_sideways(op: LocalOperator, side: str) -> bool:
    """A quarter turn about the hand's axis (mirrored for the right hand), lifting it clear as it turns."""
    R0 = op.palm_orientation_B(side)
    sign = 1.0 if side == "left" else -1.0
    goal = rotation_from_axis_angle(R0[:, 2], sign * math.pi / 2) @ R0
    return op.move_palm_to(side, op.grasp_point_B(side) + np.array([-0.03, 0.0, 0.05]), point="grasp", R_goal_B=goal)


def over(op: LocalOperator, side: str, obj_B: Array) -> bool:
    """Grasp point above the object, ready to sink onto it."""
    return op.move_palm_to(side, np.asarray(obj_B) + np.array([AHEAD_M, 0.0, ABOVE_M]), speed_m_s=0.1, point="grasp")


def retrieval(op: LocalOperator, layout: TaskLayout, monitor: TaskMonitor) -> None:
    pairs = (("left", layout.objects["connector_a"]), ("right", layout.objects["connector_b"]))
    for side, _ in pairs:
        turn_wrist_sideways(op, side)
    for side, body in pairs:
        over(op, side, op.see(body))
    op.climb(-SINK_M)
    op.wait(1.0)
    for side, _ in pairs:
        op.hand(side, 1.0, seconds=0.0)
    op.wait(2.0)
    op.climb(2 * SINK_M, timeout_s=6.0)


def debris(op: LocalOperator, layout: TaskLayout, monitor: TaskMonitor) -> None:
    """Sweep the bricks off the two connectors outward, the open hands as rakes."""
    covering = {}  # side -> the brick on that side's connector (none if nothing is on it)
    for side, role in (("left", "connector_a"), ("right", "connector_b")):
        c = op.see(layout.objects[role])
        near = [b for b in layout.bricks if op.see(b)[2] > c[2]]
        if near:
            covering[side] = min(near, key=lambda b: float(np.linalg.norm((op.see(b) - c)[:2])))
    inward = {"left": -1.0, "right": 1.0}
    for side, brick in covering.items():  # the hand beside the brick, on the inner side, above it, tipped down
        b = op.see(brick)
        target = np.array([b[0] - 0.02, b[1] + inward[side] * 0.10, op.palm_B(side)[2]])
        op.move_palm_to(side, target, speed_m_s=0.2, R_goal_B=TIP_DOWN @ op.palm_orientation_B(side))
    op.climb(-0.065)
    op.wait(0.5)
    for side in covering:  # push it out sideways, past the connector's end
        op.move_palm_to(side, op.palm_B(side) - np.array([0.0, inward[side] * 0.28, 0.0]), speed_m_s=0.08)
    op.climb(0.065)


def power(op: LocalOperator, layout: TaskLayout, monitor: TaskMonitor) -> None:
    """Hands in close, turn about, sink, put the right palm under the lever's tip and lift it."""
    for side, y in (("left", 0.18), ("right", -0.18)):  # tipped down, near the body: clear of the box
        op.move_palm_to(
            side, np.array([0.15, y, -0.57]), speed_m_s=0.2, R_goal_B=TIP_DOWN @ op.palm_orientation_B(side)
        )
    op.turn(math.pi)
    op.climb(-SINK_M)
    op.wait(2.0)  # let the heading settle before aiming
    for _ in range(2):  # aim, look again, correct
        op.move_palm_to("right", op.see_site("lever_tip") + np.array([-0.02, 0.0, -0.045]), speed_m_s=0.1)
    op.climb(2 * SINK_M, timeout_s=6.0)
    op.move_palm_to("right", op.palm_B("right") + np.array([-0.04, 0.0, 0.04]), speed_m_s=0.05)


SCRIPTS: dict[str, Script] = {"debris": debris, "retrieval": retrieval, "power": power}
