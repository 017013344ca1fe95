"""Neck IK ([paper] Sec. V-A-3): a desired view direction (yaw, pitch in the body frame) to the
two neck joints. The VSA-cubes drive the joints directly, so the joints are the motor references.

The chain is a pan-tilt (Table III): q1 turns the head about the body z axis (its base z
axis points down, so body yaw = -q1), q2 tilts the camera, which looks 0.52 rad below the
head link's zero. The IK is therefore exact and closed-form:

    q1 = -yaw_d,   q2 = pitch_d - 0.52          (pitch positive down, yaw positive left)

clipped to the joint limits.
"""

from __future__ import annotations

import numpy as np

from samavatar.geometry import Array
from samavatar.params import DEFAULT_ROBOT, RobotParams


class HeadIK:
    def __init__(self, robot: RobotParams = DEFAULT_ROBOT) -> None:
        self.tilt_offset = robot.head.chain.links[1].theta_offset_rad
        self.q_min = np.array(robot.head.chain.q_min_rad)
        self.q_max = np.array(robot.head.chain.q_max_rad)

    def joints(self, yaw_rad: float, pitch_rad: float) -> Array:
        q = np.array([-float(yaw_rad), float(pitch_rad) - self.tilt_offset])
        out: Array = np.minimum(np.maximum(q, self.q_min), self.q_max)  # np.clip, cheaper on two
        return out

    def view(self, q: Array) -> tuple[float, float]:
        """(yaw, pitch) of the camera's view direction for neck joints q (the inverse map)."""
        return -float(q[0]), float(q[1]) + self.tilt_offset


def view_direction_B(yaw_rad: float, pitch_rad: float) -> Array:
    """Unit view direction in the body frame for a yaw (left +) and pitch (down +)."""
    c = np.cos(pitch_rad)
    return np.array([c * np.cos(yaw_rad), c * np.sin(yaw_rad), -np.sin(pitch_rad)])
