"""Shared test helpers."""

from __future__ import annotations

import os

# offscreen rendering without a GPU (Debian: libosmesa6); must be set before mujoco loads
os.environ.setdefault("MUJOCO_GL", "osmesa")
# pytest-xdist runs one test process per CPU: a study's own process pool (validate, calibrate,
# the sweeps, the CLI runs of the README) would oversubscribe the CPUs, so each flies in-process
if os.environ.get("PYTEST_XDIST_WORKER"):
    os.environ.setdefault("SAMAVATAR_JOBS", "1")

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


# the longest modules first, so the two processes do not wait on one long test at the end
FIRST = ("test_readme.py", "test_calibration.py", "test_tasks.py", "test_validation.py", "test_browser.py")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    def rank(item: pytest.Item) -> int:
        name = item.path.name
        return FIRST.index(name) if name in FIRST else len(FIRST)

    items.sort(key=rank)  # stable: the order within a module stays
