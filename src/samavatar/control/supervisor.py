"""Modes and the watchdog.

    idle    -> flying   arm()
    flying  -> hold     no fresh operator intent for ``watchdog_timeout_s`` (or a dropped link)
    hold    -> flying   a fresh intent arrives
    any     -> estop    estop(); latched until reset()

In hold the arms stop where their references are, the hands keep their grasp, the
altitude and heading references freeze (yaw rate zero). In idle and estop the thrust
command is zero.
"""

from __future__ import annotations

from typing import Literal

from samavatar.params import DEFAULT_CONTROL, SupervisorParams

Mode = Literal["idle", "flying", "hold", "estop"]


class Supervisor:
    def __init__(self, params: SupervisorParams = DEFAULT_CONTROL.supervisor, mode: Mode = "idle") -> None:
        self.p = params
        self.mode: Mode = mode
        self.last_intent_t: float | None = None
        self.lost_at: float | None = None  # intents from before a lost link are stale for good
        self.events: list[tuple[float, str]] = []

    def _to(self, mode: Mode, t: float, why: str) -> None:
        if mode != self.mode:
            self.events.append((t, f"{self.mode} -> {mode}: {why}"))
            self.mode = mode

    def arm(self, t: float) -> None:
        if self.mode == "idle":
            self.last_intent_t = t
            self._to("flying", t, "armed")

    def estop(self, t: float) -> None:
        self._to("estop", t, "emergency stop")

    def reset(self, t: float) -> None:
        """Leave the e-stop (back to idle; arm again to fly)."""
        if self.mode == "estop":
            self._to("idle", t, "e-stop reset")

    def intent_received(self, t_intent: float) -> None:
        if self.lost_at is not None and t_intent <= self.lost_at:
            return
        if self.last_intent_t is None or t_intent > self.last_intent_t:
            self.last_intent_t = t_intent

    def link_lost(self, t: float) -> None:
        self.lost_at = t
        self.last_intent_t = None
        if self.mode == "flying":
            self._to("hold", t, "link lost")

    def update(self, t: float) -> Mode:
        fresh = self.last_intent_t is not None and t - self.last_intent_t <= self.p.watchdog_timeout_s
        if self.mode == "flying" and not fresh:
            self._to("hold", t, f"no operator intent for {self.p.watchdog_timeout_s:.2f} s")
        elif self.mode == "hold" and fresh:
            self._to("flying", t, "operator intent resumed")
        return self.mode
