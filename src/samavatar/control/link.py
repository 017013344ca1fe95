"""What the robot accepts from the operator link: a rate limit and a staleness bound.

:class:`InputGate` sits between a link (a WebSocket, a ROS topic, a scripted operator) and
the onboard stack, one per sender. It admits an input message only if

- the sender is within its rate (a token bucket: ``rate_hz`` sustained, ``burst`` at once),
- the message is fresh: its age - estimated from the sender's own time stamps against
  the arrival times, so that no clock synchronisation is needed - is at most ``max_age_s``.

The age estimate takes the smallest (arrival - sent) difference seen as the link's
fixed offset, and lets it drift up slowly (``drift``, 100 ppm: crystal clocks keep within
~50) so that a sender's clock running slow is forgiven; a message that arrives later than
that offset plus ``max_age_s`` waited somewhere (a queue, a congested link) and is dropped.
Dropped messages are counted by cause; ``flooded`` and ``delayed`` say whether either
happened within the last second.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass
class InputGate:
    rate_hz: float = 120.0  # the page sends at 50-90 Hz (a headset's frame rate)
    burst: float = 20.0
    max_age_s: float = 0.1
    drift: float = 1e-4  # s of offset forgiven per s: a sender's clock may run 100 ppm slow
    dropped: dict[str, int] = field(default_factory=dict)
    admitted: int = 0
    last_drop: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("rate_hz", "burst", "max_age_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"InputGate.{name} must be finite and > 0, got {v}")
        self._tokens = self.burst
        self._t_last: float | None = None
        self._offset: float | None = None
        self._offset_t = 0.0

    def _drop(self, why: str, now: float) -> bool:
        self.dropped[why] = self.dropped.get(why, 0) + 1
        self.last_drop[why] = now
        return False

    def admit(self, now_s: float, sent_s: float | None = None) -> bool:
        """Whether to pass on a message arriving at ``now_s`` (receiver's clock), sent at
        ``sent_s`` (sender's clock; None: no staleness check)."""
        return self.fresh(now_s, sent_s) and self.take(now_s)

    def take(self, now_s: float) -> bool:
        """The rate limit alone (a token, if there is one): cheap enough to run before a
        message is even parsed, so that a flood is shed faster than it can arrive."""
        if self._t_last is not None:
            self._tokens = min(self.burst, self._tokens + (now_s - self._t_last) * self.rate_hz)
        self._t_last = now_s
        if self._tokens < 1.0:
            return self._drop("rate_limited", now_s)
        self._tokens -= 1.0
        self.admitted += 1
        return True

    def fresh(self, now_s: float, sent_s: float | None) -> bool:
        """The staleness bound alone."""
        if sent_s is not None:
            if not math.isfinite(sent_s):
                return self._drop("stale", now_s)
            diff = now_s - sent_s
            if self._offset is None or diff < self._offset:
                self._offset, self._offset_t = diff, now_s
            else:
                self._offset += self.drift * max(0.0, now_s - self._offset_t)
                self._offset = min(self._offset, diff)
                self._offset_t = now_s
            if diff - self._offset > self.max_age_s:
                return self._drop("stale", now_s)
        return True

    def recent(self, why: str, now_s: float, window_s: float = 1.0) -> bool:
        t = self.last_drop.get(why)
        return t is not None and now_s - t <= window_s

    def flooded(self, now_s: float) -> bool:
        return self.recent("rate_limited", now_s)

    def delayed(self, now_s: float) -> bool:
        return self.recent("stale", now_s)
