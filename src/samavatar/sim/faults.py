"""Faults of the simulated world: scheduled, injectable, named.

A :class:`Fault` is a kind, a start time, a duration (``inf``: for good), a target (which
rotor, joint, hand...) and a magnitude where the kind has one. The :class:`Simulator` holds
a :class:`FaultSet` and applies each active fault where the real one would act: in the
rotors, the tether and counterweight, the motion-capture stream, the gyro, the encoders,
the autopilot's AHRS, the hands and the arm motors. Link faults (lost, delayed, flooded)
act on the operator's messages, in :class:`LinkFaults`.

Text form (CLI, task scenes): ``KIND[:TARGET][@START[+DURATION]][=MAGNITUDE]``, e.g.
``rotor_out:2@1.5``, ``tether_slack@2+0.5=0.05``, ``mocap_jump@3+0.3``.
"""

from __future__ import annotations

import math
import re
from collections import deque
from dataclasses import dataclass
from typing import Any

# kind -> (what it is, what its target means, its default magnitude and unit)
FAULT_KINDS: dict[str, tuple[str, str, float, str]] = {
    "rotor_out": ("the rotor stops (motor or propeller lost)", "rotor 0-5", math.nan, ""),
    "rotor_stuck": ("the rotor runs at full thrust whatever it is told", "rotor 0-5", math.nan, ""),
    "esc_degraded": ("the ESC gives only a fraction of the thrust it is asked", "rotor 0-5", 0.5, "fraction"),
    "tether_slack": (
        "the rope slips by this much (a knot or clamp gives): the counterweight drops and catches",
        "-",
        0.05,
        "m",
    ),
    "tether_cut": ("the rope parts", "-", math.nan, ""),
    "counterweight_stop": ("the counterweight jams at an end stop: the rope is rigid", "-", math.nan, ""),
    "mocap_frozen": ("the tracker's stream freezes: its last pose, ageing", "-", math.nan, ""),
    "mocap_dropped": ("the tracker loses the body (its valid flag drops)", "-", math.nan, ""),
    "mocap_jump": ("the pose jumps by this much along x (a marker swap)", "-", 0.10, "m"),
    "gyro_nan": ("the gyro reads NaN", "-", math.nan, ""),
    "gyro_stuck": ("the gyro repeats its last reading", "-", math.nan, ""),
    "encoder_nan": ("a joint encoder reads NaN", "joint 0-11 (left 0-4, right 5-9, head 10-11)", math.nan, ""),
    "encoder_stuck": ("a joint encoder repeats its last reading", "joint 0-11", math.nan, ""),
    "ahrs_bias": ("the autopilot's roll estimate jumps by this much", "-", 3.0, "deg"),
    "finger_caught": (
        "a SoftHand's fingers are caught: its closure cannot change",
        "hand 0 left, 1 right",
        math.nan,
        "",
    ),
    "arm_motor_stalled": ("an arm motor stops where it is", "motor 0-11 (left 0-5, right 6-11)", math.nan, ""),
    "link_lost": ("no operator message arrives", "-", math.nan, ""),
    "link_delayed": ("every operator message arrives this late", "-", 0.3, "s"),
    "link_flooded": ("the operator's messages arrive this many times over", "-", 50.0, "copies"),
}
LINK_KINDS = ("link_lost", "link_delayed", "link_flooded")
FAULT_NAMES = tuple(FAULT_KINDS)  # what `samavatar faults run all` flies, one at a time

_SPEC = re.compile(
    r"^(?P<kind>[a-z_]+)(?::(?P<target>\d+))?(?:@(?P<start>[0-9.eE+-]+?)(?:\+(?P<dur>[0-9.eE+-]+|inf))?)?"
    r"(?:=(?P<mag>[0-9.eE+-]+))?$"
)


class FaultError(ValueError):
    pass


@dataclass(frozen=True)
class Fault:
    kind: str
    start_s: float = 0.0
    duration_s: float = math.inf
    target: int = 0
    magnitude: float = math.nan  # nan: the kind's default

    def __post_init__(self) -> None:
        if self.kind not in FAULT_KINDS:
            raise FaultError(f"fault kind must be one of {', '.join(FAULT_KINDS)}; got {self.kind!r}")
        if not math.isfinite(self.start_s) or self.start_s < 0.0:
            raise FaultError(f"fault {self.kind}: start must be a finite time >= 0 s, got {self.start_s}")
        if not self.duration_s > 0.0:
            raise FaultError(f"fault {self.kind}: duration must be > 0 s (inf: for good), got {self.duration_s}")
        hi = {
            "rotor_out": 5,
            "rotor_stuck": 5,
            "esc_degraded": 5,
            "encoder_nan": 11,
            "encoder_stuck": 11,
            "finger_caught": 1,
            "arm_motor_stalled": 11,
        }.get(self.kind, 0)
        if not 0 <= self.target <= hi:
            raise FaultError(f"fault {self.kind}: target must be in 0..{hi}, got {self.target}")
        m = self.value
        if not math.isnan(m) and (not math.isfinite(m) or m < 0.0 or (self.kind == "esc_degraded" and m > 1.0)):
            raise FaultError(f"fault {self.kind}: magnitude must be finite and >= 0 (<= 1 for a fraction), got {m}")

    @property
    def value(self) -> float:
        return FAULT_KINDS[self.kind][2] if math.isnan(self.magnitude) else self.magnitude

    @property
    def end_s(self) -> float:
        return self.start_s + self.duration_s

    def active(self, t: float) -> bool:
        return self.start_s - 1e-9 <= t < self.end_s - 1e-9

    @classmethod
    def parse(cls, text: str) -> Fault:
        m = _SPEC.match(text.strip())
        if m is None:
            raise FaultError(
                f"fault {text!r}: expected KIND[:TARGET][@START[+DURATION]][=MAGNITUDE], e.g. rotor_out:2@1.5"
            )
        try:
            return cls(
                m["kind"],
                float(m["start"]) if m["start"] else 0.0,
                float(m["dur"]) if m["dur"] else math.inf,
                int(m["target"]) if m["target"] else 0,
                float(m["mag"]) if m["mag"] else math.nan,
            )
        except ValueError as exc:
            raise FaultError(f"fault {text!r}: {exc}") from None

    def describe(self) -> str:
        what, target, _, unit = FAULT_KINDS[self.kind]
        tgt = f" (target {self.target})" if target != "-" else ""
        mag = f", {self.value:g} {unit}" if not math.isnan(self.value) else ""
        dur = "for good" if math.isinf(self.duration_s) else f"for {self.duration_s:g} s"
        return f"{self.kind}{tgt} at {self.start_s:g} s {dur}{mag}: {what}"


class FaultSet:
    """The faults of one run, and what each leaves behind while active."""

    def __init__(self) -> None:
        self.faults: list[Fault] = []
        # what a fault replaced in the model, to put back when it ends: "rope" (tether length
        # limit and whether it is limited), "generator" (the counterweight joint's range)
        self.saved: dict[str, Any] = {}

    def add(self, fault: Fault) -> None:
        self.faults.append(fault)

    def clear(self) -> None:
        self.faults, self.saved = [], {}

    def active(self, t: float, kind: str) -> list[Fault]:
        return [f for f in self.faults if f.kind == kind and f.active(t)]

    def any(self, t: float, kind: str, target: int | None = None) -> Fault | None:
        for f in self.faults:
            if f.kind == kind and f.active(t) and (target is None or f.target == target):
                return f
        return None


class LinkFaults:
    """The operator link between a message source and the robot: lost, delayed, flooded.

    ``send(t, msg)`` hands in what the operator sends at t; ``deliver(t)`` returns what
    arrives by t, in order."""

    def __init__(self, faults: list[Fault]) -> None:
        self.faults = [f for f in faults if f.kind in LINK_KINDS]
        self._queue: deque[tuple[float, Any]] = deque()

    def send(self, t: float, msg: Any) -> None:
        for f in self.faults:
            if f.active(t):
                if f.kind == "link_lost":
                    return
                if f.kind == "link_delayed":
                    self._queue.append((t + f.value, msg))
                    return
                if f.kind == "link_flooded":
                    for _ in range(max(1, round(f.value))):
                        self._queue.append((t, msg))
                    return
        self._queue.append((t, msg))

    def deliver(self, t: float) -> list[Any]:
        out = []
        while self._queue and self._queue[0][0] <= t + 1e-9:
            out.append(self._queue.popleft()[1])
        return out
