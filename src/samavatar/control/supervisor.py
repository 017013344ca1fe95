"""Modes and the watchdog.

    idle    -> flying   arm()
    flying  -> hold     no fresh operator intent for ``watchdog_timeout_s`` (or a dropped link)
    flying  -> hold     a fault the health monitor reports (``inhibit``)
    hold    -> flying   a fresh intent arrives, if the robot is armed and no fault inhibits it
    any     -> estop    estop(); latched until reset()
    estop   -> hold     reset(): disarmed, references taken from where the robot is now
    hold    -> flying   arm() after a reset, then a fresh intent (intents from before are stale)

In hold the arms stop where their references are, the hands keep their grasp, the
altitude and heading references freeze (yaw rate zero). In idle and estop the thrust
command is zero. Leaving an e-stop never flies the robot by itself: ``reset`` lands in
hold, and only a deliberate ``arm`` lets operator intent drive it again.

Every change of mode is kept in :attr:`Supervisor.events` as ``(t, "from -> to: cause")``.
"""

from __future__ import annotations

from typing import Literal

from samavatar.params import DEFAULT_CONTROL, SupervisorParams

Mode = Literal["idle", "flying", "hold", "estop"]


class Supervisor:
    def __init__(self, params: SupervisorParams = DEFAULT_CONTROL.supervisor, mode: Mode = "idle") -> None:
        self.p = params
        self.mode: Mode = mode
        self.armed = mode == "flying"
        self.last_intent_t: float | None = None
        self.stale_before: float | None = None  # intents from before a lost link or a reset are stale for good
        self.events: list[tuple[float, str]] = []
        self.inhibited: tuple[str, ...] = ()  # faults that keep the robot in hold

    def _to(self, mode: Mode, t: float, why: str) -> None:
        if mode != self.mode:
            self.events.append((t, f"{self.mode} -> {mode}: {why}"))
            self.mode = mode

    def _note(self, t: float, what: str) -> None:
        self.events.append((t, f"{self.mode}: {what}"))

    def arm(self, t: float, why: str = "armed") -> bool:
        """Let operator intent fly the robot. From idle it flies at once; from a disarmed
        hold (after an e-stop reset) it flies on the next fresh intent. Returns whether it
        did anything (arming in estop, or when already armed, does nothing)."""
        if self.mode == "idle":
            self.armed = True
            self.last_intent_t = t
            self._to("flying", t, why)
            return True
        if self.mode == "hold" and not self.armed:
            self.armed = True
            self.stale_before = t
            self.last_intent_t = None
            self._note(t, f"{why}: the next operator input flies")
            return True
        return False

    def estop(self, t: float, why: str = "emergency stop") -> None:
        self.armed = False
        self._to("estop", t, why)

    def reset(self, t: float, why: str = "e-stop reset") -> bool:
        """Leave the e-stop into a disarmed hold (arm again to fly). Returns whether it did."""
        if self.mode != "estop":
            return False
        self.armed = False
        self.stale_before = t
        self.last_intent_t = None
        self._to("hold", t, f"{why} (disarmed: arm to fly)")
        return True

    def intent_received(self, t_intent: float) -> None:
        if self.stale_before is not None and t_intent <= self.stale_before:
            return
        if self.last_intent_t is None or t_intent > self.last_intent_t:
            self.last_intent_t = t_intent

    def link_lost(self, t: float) -> None:
        self.stale_before = t
        self.last_intent_t = None
        if self.mode == "flying":
            self._to("hold", t, "link lost")

    def inhibit(self, t: float, reasons: tuple[str, ...]) -> None:
        """Faults that keep the robot in hold while they last (empty: none). Flying drops to
        hold at once; hold returns to flying only when they have cleared (and input is fresh)."""
        if reasons and self.mode == "flying":
            self._to("hold", t, "fault: " + ", ".join(reasons))
        elif reasons and self.mode == "hold" and set(reasons) - set(self.inhibited):
            self._note(t, "fault: " + ", ".join(reasons))
        elif not reasons and self.inhibited and self.mode == "hold":
            self._note(t, "faults cleared: " + ", ".join(self.inhibited))
        self.inhibited = reasons

    def update(self, t: float) -> Mode:
        fresh = self.last_intent_t is not None and t - self.last_intent_t <= self.p.watchdog_timeout_s
        if self.mode == "flying" and not fresh:
            self._to("hold", t, f"no operator intent for {self.p.watchdog_timeout_s:.2f} s")
        elif self.mode == "hold" and fresh and self.armed and not self.inhibited:
            self._to("flying", t, "operator intent resumed")
        return self.mode
