"""What the operator sees at the neutral head pose: both hands, in both eyes, at home and at the work.

The head cameras are a ZED Mini at HD720 (16:9, 85 x 54 deg); the operator's headset at
its neutral pose drives the neck, through the protocol and the onboard stack, to the
neutral view. A segmentation render of each eye then tells which bodies cover which pixels.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from samavatar.params import DEFAULT_ROBOT
from samavatar.teleop.local import LocalOperator
from samavatar.teleop.side import RobotSide

W, H = 320, 180  # 16:9, as the operator's stream
MIN_PIXELS = 150  # a hand covers at least this much of an eye (0.26 % of the image)


def _segmentation(robot: RobotSide) -> list[np.ndarray]:
    """For each eye, the body id behind every pixel (-1: nothing)."""
    sim = robot.sim
    r = mujoco.Renderer(sim.model, H, W)
    r.enable_segmentation_rendering()
    out = []
    try:
        for cam in sim.ids.eye_cameras:
            r.update_scene(sim.data, camera=int(cam))
            seg = r.render()
            geom = np.where(seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM), seg[..., 0], -1)
            body = np.where(geom >= 0, sim.model.geom_bodyid[np.maximum(geom, 0)], -1)
            out.append(body)
    finally:
        r.close()
    return out


def _hand(robot: RobotSide, side: str) -> list[int]:
    """The SoftHand: the palm (the arm's last link) and the finger links."""
    names = [f"{side}_link5"] + [f"{side}_{f}_{k}" for f in ("thumb", "index", "ring") for k in (1, 2)]
    return [robot.sim.model.body(n).id for n in names]


def _neutral(robot: RobotSide) -> None:
    op = LocalOperator(robot)
    op.wait(1.5)  # the headset at its neutral pose: the neck turns to the neutral view


def test_the_eye_cameras_are_a_zed_mini() -> None:
    robot = RobotSide("rig")
    m = robot.sim.model
    cam = DEFAULT_ROBOT.head.camera
    assert cam.width_px / cam.height_px == pytest.approx(16 / 9)
    for c in robot.sim.ids.eye_cameras:
        fovy = math.radians(m.cam_fovy[c])
        fovx = 2.0 * math.atan(math.tan(fovy / 2.0) * 16 / 9)
        assert math.degrees(fovy) == pytest.approx(54.0, abs=1.0)  # Stereolabs: HD720 54 deg vertical
        assert math.degrees(fovx) == pytest.approx(85.0, abs=2.0)  # ... and 85 deg horizontal


def test_the_neutral_view_sees_both_hands_at_home_in_both_eyes() -> None:
    robot = RobotSide("rig")
    _neutral(robot)
    view = robot.stack.head.view(robot.state.q_lb[10:12])[1]
    # the compliant neck sags a degree or two under the camera's weight
    assert view == pytest.approx(robot.stack.params.planner.neutral_view_pitch_rad, abs=0.05)
    left, right = _hand(robot, "left"), _hand(robot, "right")
    for eye, seg in zip(("left", "right"), _segmentation(robot), strict=True):
        for side, ids in (("left", left), ("right", right)):
            n = int(np.isin(seg, ids).sum())
            assert n >= MIN_PIXELS, f"the {side} hand shows in {n} pixels of the {eye} eye"
    # and with the camera's built-in tilt alone (the old neutral view) the hands are out of sight
    sim = robot.sim
    sim.data.qpos[sim.ids.head_qpos] = 0.0
    mujoco.mj_forward(sim.model, sim.data)
    seg = _segmentation(robot)[0]
    assert int(np.isin(seg, left + right).sum()) < MIN_PIXELS


@pytest.mark.parametrize("task", ["debris", "retrieval", "reconnection", "securing"])
def test_the_neutral_view_sees_the_work_on_the_table(task: str) -> None:
    from samavatar.cli.teleop import robot_side_for
    from samavatar.tasks.scenes import build

    robot = robot_side_for(task, seed=0)
    _neutral(robot)
    layout = build(task, 0)
    # the debris covers the connectors: what shows there is the bricks over them
    names = layout.bricks if task == "debris" else list(layout.objects.values())
    objects = [robot.sim.model.body(name).id for name in names]
    for eye, seg in zip(("left", "right"), _segmentation(robot), strict=True):
        for body in objects:
            n = int((seg == body).sum())
            assert n >= 20, f"{robot.sim.model.body(body).name} shows in {n} pixels of the {eye} eye"
