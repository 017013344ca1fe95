"""Scripted operators: each task done the way a person at the station would do it.

A script only has what the operator has (:class:`~samavatar.teleop.local.LocalOperator`):
it drags the virtual controllers with the grip held, turns them, pulls the triggers and
pushes the sticks, and it looks at where the hands and the objects are. It never writes
simulator state; the referee (:class:`~samavatar.tasks.monitor.TaskMonitor`) judges.

Two grasps, both "from above": sinking the whole robot on the climb stick moves the hands
straight down without moving the arms, where the arms themselves could not (at a fixed hand
orientation their 0.22 m hands and 90 deg elbows leave them only a few centimetres of travel).

- An upright connector (retrieval): the wrist turned a quarter turn so that thumb and fingers
  face each other across it, the grasp point 7.5 cm over it, sink 7 cm, close, climb.
- Something lying along y (plugs, the securing cable end): the hand tipped down so that the
  thumb passes behind it and the fingers in front, sink 7 cm, close; it ends across the palm.
  Held like that, it lies along the hand's y5 axis, which a 5-DoF arm keeps level only with the
  hand pointing straight down (:func:`level_hand_B`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import partial

import numpy as np

from samavatar.geometry import Array, rot_y, rotation_from_axis_angle
from samavatar.tasks.monitor import TaskMonitor
from samavatar.tasks.scenes import GRIP_S, TaskLayout
from samavatar.teleop.local import LocalOperator

Script = Callable[[LocalOperator, TaskLayout, TaskMonitor], None]

SINK_M = 0.07  # how far the robot sinks to bring the hands round the objects
ABOVE_M = 0.075  # grasp point this far above an object's centre before sinking
AHEAD_M = 0.01  # ... and this far ahead of it (the fingers reach further forward than the thumb)
TIP_DOWN = rot_y(math.radians(37.0))  # home's hand axis 38 deg below horizontal -> 75 deg: fingertips lower


def turn_wrist_sideways(op: LocalOperator, side: str) -> bool:
    """A quarter turn about the hand's axis (mirrored for the right hand): lift the hand clear of
    what is under it first, then turn it there (turning on the way up, the fingers can sweep a
    connector standing just in front of them off its stand)."""
    R0 = op.palm_orientation_B(side)
    sign = 1.0 if side == "left" else -1.0
    goal = rotation_from_axis_angle(R0[:, 2], sign * math.pi / 2) @ R0
    clear = op.grasp_point_B(side) + np.array([-0.03, 0.0, 0.05])
    op.move_palm_to(side, clear, point="grasp", speed_m_s=0.2)
    return op.move_palm_to(side, clear, point="grasp", R_goal_B=goal)


def over(op: LocalOperator, side: str, obj_B: Array) -> bool:
    """Grasp point above the object, ready to sink onto it; the hand is then held over it."""
    return op.move_palm_to(
        side,
        np.asarray(obj_B) + np.array([AHEAD_M, 0.0, ABOVE_M]),
        speed_m_s=0.1,
        point="grasp",
        anchored=True,
        hold=True,
    )


def retrieval(op: LocalOperator, layout: TaskLayout, monitor: TaskMonitor) -> None:
    pairs = (("left", layout.objects["connector_a"]), ("right", layout.objects["connector_b"]))
    for side, _ in pairs:
        turn_wrist_sideways(op, side)
    for side, body in pairs:
        over(op, side, op.see(body))
    op.climb(-SINK_M)
    for side, _ in pairs:
        op.hand(side, 1.0, seconds=0.0)
    op.wait(2.0)
    for side, _ in pairs:
        op.release(side)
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
        op.move_palm_to(
            side, target, speed_m_s=0.2, R_goal_B=TIP_DOWN @ op.palm_orientation_B(side), anchored=True, hold=True
        )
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


# ------------------------------------------------------------------ reconnection

PLUG_IN_MOUTH_B = np.array([0.02, 0.0, -0.01])  # a lying plug's axis relative to the grasp point, hand tipped down
MATE_AT_B = np.array([0.17, 0.0, -0.64])  # where the hands hold the plugs to mate them (y: where they are)
LEVEL_TILT = math.radians(9.0)  # hand axis this far off straight down (toward +x)


def level_hand_B() -> Array:
    """The hand pointing (nearly) straight down, y5 along -y: a hand's width in from its shoulder's
    line this is the pose in which the 5-DoF arm keeps a plug lying across its palm level (tipped
    back 40 deg as for grasping, it tilts the plug ~8 deg up toward the middle)."""
    y5 = np.array([0.0, -1.0, 0.0])
    z5 = np.array([math.sin(LEVEL_TILT), 0.0, -math.cos(LEVEL_TILT)])
    return np.column_stack([np.cross(y5, z5), y5, z5])


def seen_direction(op: LocalOperator, from_site: str, to_site: str) -> Array:
    """The unit vector from one marked point to another, as the operator sees them."""
    a = op.see_site(to_site) - op.see_site(from_site)
    return np.asarray(a / np.linalg.norm(a))


def seen_axis(op: LocalOperator, name: str) -> Array:
    """A plug's axis (back to face) as the operator sees it."""
    return seen_direction(op, f"{name}_back", f"{name}_face")


def grip_point(op: LocalOperator, name: str) -> Array:
    """Where on a lying plug the hand closes: on its boot, 12.5 cm behind the face."""
    f, b = op.see_site(f"{name}_face"), op.see_site(f"{name}_back")
    return np.asarray(0.5 * (f + b) + GRIP_S * seen_axis(op, name))


def point_held(op: LocalOperator, side: str, name: str, want: Array) -> None:
    """Turn the hand by the rotation that takes the held plug's axis onto ``want`` (the arm follows
    as far as it can; the grasp point stays where it is)."""
    a = seen_axis(op, name)
    axis = np.cross(a, want)
    s = float(np.linalg.norm(axis))
    if s < 1e-4:
        return
    turn = rotation_from_axis_angle(axis / s, math.atan2(s, float(a @ want)))
    op.move_palm_to(
        side,
        op.grasp_point_B(side),
        point="grasp",
        R_goal_B=turn @ op.palm_orientation_B(side),
        tol_m=0.002,
        timeout_s=3.0,
    )


def take_lying(op: LocalOperator, grips: dict[str, Callable[[], Array]], climb_m: float) -> None:
    """Take things lying along y from above, across the open mouth of each hand: hands tipped down
    (thumb behind, fingers in front), each aimed over its grip point (seen again before each of three
    tries), the robot sunk, the hands closed, the robot climbed by ``climb_m``."""
    for side in grips:
        op.move_palm_to(side, op.palm_B(side), speed_m_s=0.2, R_goal_B=TIP_DOWN @ op.palm_orientation_B(side))
    for side, grip in grips.items():
        in_mouth = op.palm_orientation_B(side).T @ PLUG_IN_MOUTH_B  # in the hand's own frame
        for _ in range(3):  # aim, look again, correct
            above = grip() - op.palm_orientation_B(side) @ in_mouth + np.array([0.0, 0.0, SINK_M])
            op.move_palm_to(side, above, speed_m_s=0.1, point="grasp", tol_m=0.002)
    op.climb(-SINK_M)
    for side in grips:
        op.hand(side, 1.0, seconds=0.0)
    op.wait(2.0)
    for side in grips:
        op.release(side)
    op.climb(climb_m, timeout_s=6.0)


def reconnection(op: LocalOperator, layout: TaskLayout, monitor: TaskMonitor) -> None:
    """Pick up both plugs by their boots, level them, line the female's mouth up with the male's pin
    and push it on."""
    pairs = (("left", "male"), ("right", "female"))
    take_lying(op, {side: partial(grip_point, op, name) for side, name in pairs}, 2 * SINK_M)
    for side, _ in pairs:  # hands down, plugs level
        at = MATE_AT_B + np.array([0.0, op.grasp_point_B(side)[1], 0.0])
        op.move_palm_to(side, at, point="grasp", R_goal_B=level_hand_B(), tol_m=0.002, timeout_s=4.0, speed_m_s=0.08)
    for _ in range(3):  # what is left of the tilt: turn each hand until its plug lies along y
        point_held(op, "left", "male", np.array([0.0, -1.0, 0.0]))
        point_held(op, "right", "female", np.array([0.0, 1.0, 0.0]))
    for ahead in (0.01, 0.01, 0.01, -0.011, -0.011, -0.011, -0.011):  # line up 1 cm short, then push on
        u = seen_axis(op, "male")
        err = op.see_site("male_tip") + ahead * u - op.see_site("female_face")
        op.move_palm_to(
            "right", op.grasp_point_B("right") + err, speed_m_s=0.03, point="grasp", tol_m=0.001, timeout_s=3.0
        )
        op.wait(0.5)
        gap = float((op.see_site("female_face") - op.see_site("male_face")) @ u)
        if ahead < 0.0 and gap < 0.003:  # the faces meet: the pin is home
            break


# ---------------------------------------------------------------------- securing

HAND_OVER_AT_B = np.array([0.20, 0.0, -0.68])  # the left hand holds the cable end here, low (y: where it is)
SHANK_IN_LEVEL_MOUTH_B = np.array([0.0, 0.0, 0.01])  # the shank relative to a level hand's grasp point
SLIDE_ON_M = 0.10  # the right hand starts this far out along the shank and slides on
ONTO_BAR_M = 0.03  # how far onto the bar's end the loop goes
LEFT_CLEAR_B = np.array([0.12, 0.24, -0.52])  # where the left palm waits once it has let go


def securing(op: LocalOperator, layout: TaskLayout, monitor: TaskMonitor) -> None:
    """Left hand takes the cable end by the boot; right hand slides onto the hook's shank and takes it;
    left lets go; climb to the crossbar's height and put the hook's loop onto its end."""
    op.move_palm_to(  # the right hand out of the way while the left picks it up
        "right",
        op.palm_B("right") + np.array([0.0, -0.04, 0.0]),
        speed_m_s=0.2,
        R_goal_B=TIP_DOWN @ op.palm_orientation_B("right"),
    )
    take_lying(op, {"left": partial(op.see_site, "connector_grip_left")}, SINK_M)
    at = HAND_OVER_AT_B + np.array([0.0, op.grasp_point_B("left")[1], 0.0])  # level and low, for the right hand
    op.move_palm_to("left", at, point="grasp", R_goal_B=level_hand_B(), tol_m=0.003, timeout_s=4.0, speed_m_s=0.05)
    op.wait(1.0)
    for out in (SLIDE_ON_M, SLIDE_ON_M, 0.04, 0.0, 0.0):  # beside the shank's end, then on along it
        along = seen_direction(op, "connector_grip_left", "connector_grip_right")
        target = op.see_site("connector_grip_right") - SHANK_IN_LEVEL_MOUTH_B + out * along
        op.move_palm_to(
            "right", target, speed_m_s=0.05, point="grasp", tol_m=0.003, timeout_s=3.0, R_goal_B=level_hand_B()
        )
    op.hand("right", 1.0, seconds=2.0)
    op.hand("left", 0.0, seconds=1.5)
    op.move_palm_to("left", op.grasp_point_B("left") + np.array([0.0, 0.08, 0.0]), speed_m_s=0.08, point="grasp")
    op.move_palm_to("left", LEFT_CLEAR_B, speed_m_s=0.15, timeout_s=2.0)  # out of the way, up by the shoulder
    for _ in range(8):  # up to the bar's height, in line with it, then back onto its end
        if op.showing("hook_gate"):
            break  # the gate has snapped shut round the bar
        loop, end = op.see_site("hook"), op.see("bar_anchor")
        dz = float(end[2] - loop[2])
        room = op.climb_room()
        if dz > 0.004 and room > 0.003:  # up with the climb stick; down (or the last bit up) with the arm
            op.climb(min(dz, room))
            dz = float(op.see("bar_anchor")[2] - op.see_site("hook")[2])
        loop, end = op.see_site("hook"), op.see("bar_anchor")
        back = min(0.0, end[0] - ONTO_BAR_M - loop[0]) if abs(dz) < 0.006 else 0.0  # only once level with it
        step = np.array([back, end[1] - loop[1], dz])
        op.move_palm_to(  # then look again
            "right", op.grasp_point_B("right") + step, speed_m_s=0.04, point="grasp", tol_m=0.003, timeout_s=2.0
        )


SCRIPTS: dict[str, Script] = {
    "debris": debris,
    "retrieval": retrieval,
    "reconnection": reconnection,
    "securing": securing,
    "power": power,
}
