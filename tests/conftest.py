"""Shared test helpers."""

from __future__ import annotations

import os

# offscreen rendering without a GPU (Debian: libosmesa6); must be set before mujoco loads
os.environ.setdefault("MUJOCO_GL", "osmesa")

import numpy as np
import pytest

from samavatar.params import DEFAULT_ROBOT, RobotParams


def random_q_lb(rng: np.random.Generator, robot: RobotParams = DEFAULT_ROBOT) -> np.ndarray:
    """A random 12-joint configuration inside the joint limits."""
    arm_lo, arm_hi = np.array(robot.arm.chain.q_min_rad), np.array(robot.arm.chain.q_max_rad)
    head_lo, head_hi = np.array(robot.head.chain.q_min_rad), np.array(robot.head.chain.q_max_rad)
    return np.concatenate([rng.uniform(arm_lo, arm_hi), rng.uniform(arm_lo, arm_hi), rng.uniform(head_lo, head_hi)])


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20240613)
