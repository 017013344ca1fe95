"""SoftHand command: closure in [0, 1] (one synergy motor), rate-limited.

The hand's own electronics limit the motor current, hence the grip force (about 20 N
holding force [paper]); the onboard side only keeps the closure in range and moving at a
bounded rate, and holds it when told to (a grasp is never released by a fault).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from samavatar.geometry import Array


class HandCommand:
    def __init__(self, max_rate_1_s: float = 1.0) -> None:
        if not max_rate_1_s > 0.0:
            raise ValueError(f"max_rate_1_s must be > 0, got {max_rate_1_s}")
        self.max_rate = max_rate_1_s
        self.closure = np.zeros(2)

    def step(self, target: ArrayLike | None, dt_s: float) -> Array:
        """Move the two closures toward ``target`` (None: keep); non-finite entries keep their hand."""
        if target is not None:
            t = np.asarray(target, dtype=float).reshape(-1)
            if t.shape == (2,):
                for i in range(2):
                    if math.isfinite(t[i]):
                        goal = min(max(t[i], 0.0), 1.0)
                        step = self.max_rate * dt_s
                        self.closure[i] += min(max(goal - self.closure[i], -step), step)
        return self.closure.copy()
