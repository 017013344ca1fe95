"""Sensor models: motion capture (rate, latency, noise), gyro, encoders, tether load cell.

All randomness comes from one seeded generator, so a run is repeatable for a seed.
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np

from samavatar.geometry import Array
from samavatar.params import SensorParams

MOCAP_DEPTH = 64  # samples kept in the delivery buffer


class MotionCapture:
    """Optitrack-like pose of the body: sampled at ``rate``, delivered ``latency`` later, with noise.

    A world may add delivery jitter (each sample ``latency + |N(0, jitter)|`` late) and
    dropouts (a sample lost with probability ``dropout``), drawn from their own generator.

    A simulator with its inner loops in C (:mod:`samavatar.sim.native`) hands the buffer and the
    velocity filter to C (:meth:`attach`); this class's Python code stays their reference.
    """

    def __init__(
        self,
        params: SensorParams,
        rng: np.random.Generator,
        *,
        jitter_s: float = 0.0,
        dropout: float = 0.0,
        rng_world: np.random.Generator | None = None,
    ) -> None:
        self.params = params
        self.rng = rng
        self.period = 1.0 / params.mocap_rate_hz
        self.jitter_s = jitter_s
        self.dropout = dropout
        self.rng_world = rng_world if rng_world is not None else np.random.default_rng(0)
        self.dropped = 0
        self.reset()

    def reset(self) -> None:
        # (capture time, delivery time, position, attitude)
        self._buffer: deque[tuple[float, float, Array, Array]] = deque(maxlen=MOCAP_DEPTH)
        self._native: Any = None
        self.next_sample_t = 0.0
        self._delivered_t = -1.0
        self._p = np.zeros(3)
        self._q = np.array([1.0, 0.0, 0.0, 0.0])
        self._v = np.zeros(3)
        self._have = False

    def attach(self, native: Any) -> None:
        """Hand the buffer and the filter to a :class:`samavatar.sim.native.NativeInner`: from now on
        samples go to its ring and :meth:`read` reads it there (the same arithmetic)."""
        native.mocap_load(list(self._buffer), (self._p, self._q, self._v, self._delivered_t, self._have))
        self._native = native
        self._buffer.clear()

    def samples(self) -> list[tuple[float, float, Array, Array]]:
        """The buffered samples, oldest first: (capture time, delivery time, position, attitude)."""
        if self._native is not None:
            out: list[tuple[float, float, Array, Array]] = self._native.mocap_samples()
            return out
        return list(self._buffer)

    def prime(self, t: float, p_W: Array, quat: Array) -> None:
        """Fill the pipeline as if the body had rested at this pose before t (used at reset)."""
        if self._native is not None:
            raise RuntimeError("prime the motion capture before attaching it")
        lag = self.params.mocap_latency_s
        k = int(lag / self.period) + 2
        for i in range(k, 0, -1):
            ts = t - i * self.period
            self._buffer.append((ts, ts + lag, np.array(p_W, dtype=float), np.array(quat, dtype=float)))
        self.read(t)
        self._v = np.zeros(3)
        self.next_sample_t = t

    @property
    def delivered_t(self) -> float:
        """Capture time of the newest delivered sample."""
        return self._native.mocap_delivered_t if self._native is not None else self._delivered_t

    @property
    def valid(self) -> bool:
        """Whether at least one sample has been delivered."""
        return self._native.mocap_valid if self._native is not None else self._have

    def sample(self, t: float, p_W: Array, quat: Array) -> None:
        """Take a (noisy) sample of the true pose at time t."""
        self.next_sample_t += self.period
        if self.dropout > 0.0 and self.rng_world.random() < self.dropout:
            self.dropped += 1
            return
        p = p_W + self.rng.normal(0.0, self.params.mocap_position_noise_m, 3)
        dtheta = self.rng.normal(0.0, self.params.mocap_attitude_noise_rad, 3)
        dq = np.array([1.0, *(0.5 * dtheta)])
        w1, x1, y1, z1 = quat
        w2, x2, y2, z2 = dq
        q = np.array(
            [
                w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
            ]
        )
        late = self.params.mocap_latency_s
        if self.jitter_s > 0.0:
            late += abs(float(self.rng_world.normal(0.0, self.jitter_s)))
        if self._native is not None:
            self._native.mocap_push(t, t + late, p, q / np.linalg.norm(q))
        else:
            self._buffer.append((t, t + late, p, q / np.linalg.norm(q)))

    def read(self, t: float) -> tuple[Array, Array, Array]:
        """Newest sample older than the latency: (p_W, quat, v_W). v_W is low-pass filtered."""
        if self._native is not None:
            out: tuple[Array, Array, Array] = self._native.mocap_read(t)
            return out
        # the newest capture delivered by t: samples are buffered in capture order, so it is the
        # last one delivered (with jitter a later capture may arrive before an earlier one)
        newest = None
        for sample in reversed(self._buffer):
            if sample[1] <= t + 1e-12:
                newest = sample
                break
        if newest is not None:
            ts, _, p, q = newest
            if ts > self._delivered_t:
                if self._have and ts > self._delivered_t:
                    v_raw = (p - self._p) / (ts - self._delivered_t)
                    alpha = min(1.0, (ts - self._delivered_t) / 0.03)
                    self._v = self._v + alpha * (v_raw - self._v)
                self._p, self._q, self._delivered_t, self._have = p, q, ts, True
        return self._p.copy(), self._q.copy(), self._v.copy()


def noisy(rng: np.random.Generator, value: Array, sigma: float) -> Array:
    if sigma <= 0.0:
        return np.array(value, dtype=float)
    out: Array = np.asarray(value, dtype=float) + rng.normal(0.0, sigma, np.shape(value))
    return out
