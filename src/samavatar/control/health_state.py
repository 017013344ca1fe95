"""The health monitor's pieces, below :class:`samavatar.control.health.HealthMonitor`: the sample
validators (a field of any type in, a finite array of its shape or None out), what a tick may trust
(:class:`Health`), a condition held for n ticks, and :class:`HealthState`: the monitor's figures
and the state it keeps between ticks."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from samavatar.control.native import SAFE_AT
from samavatar.geometry import Array
from samavatar.interfaces import RobotState
from samavatar.params import DEFAULT_CONTROL, HealthParams, RobotParams
from samavatar.tendons import tendon_matrix

PARTS = ("left", "right", "head")


def vector(value: object, n: int) -> Array | None:
    """``value`` as a finite float vector of length n, or None."""
    if value is None:
        return None
    # the usual case, fast: a finite sum (of Python floats: numpy's sum costs more on a few
    # entries) means every entry is finite (an overflowing sum of finite entries falls through
    # to the full check)
    if (
        type(value) is np.ndarray
        and value.shape == (n,)
        and value.dtype == np.float64
        and math.isfinite(sum(value.tolist()))
    ):
        return value
    try:
        v = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        return None
    if v.shape != (n,) or not np.all(np.isfinite(v)):
        return None
    return v


def _euler_zyx(q: Array) -> Array:
    """Roll, pitch, yaw (ZYX) of a unit quaternion w x y z, in scalar maths (this runs every tick)."""
    w, x, y, z = q.tolist()
    return np.array(
        [
            math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)),
            math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x)))),
            math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)),
        ]
    )


def _raw(value: object, n: int) -> Array | None:
    """``value`` as a float vector of length n (entries may be non-finite), or None."""
    if value is None:
        return None
    try:
        v = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        return None
    return v if v.shape == (n,) else None


def number(value: object) -> float | None:
    """``value`` as a finite float, or None (bools are not numbers here)."""
    if isinstance(value, bool):
        return None
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


@dataclass
class Health:
    """What may be trusted this tick, and a state that is safe to compute with."""

    state: RobotState
    mocap_ok: bool = True
    gyro_ok: bool = True
    arms_ok: list[bool] = field(default_factory=lambda: [True, True])
    head_ok: bool = True
    hands_ok: list[bool] = field(default_factory=lambda: [True, True])
    rotors_out: int = 0
    rotors_stuck: int = 0
    tether: str = "ok"  # ok, slack, cut, overload, invalid, none (untethered)
    tether_n: float = 0.0  # the load cell's reading if valid, else the model's force
    ahrs_offset_rad: Array = field(default_factory=lambda: np.zeros(2))
    mocap_recovered: bool = False  # the pose is good again after a fault: re-take the references
    active: dict[str, float] = field(default_factory=dict)

    @property
    def attitude_ok(self) -> bool:
        return self.mocap_ok and self.gyro_ok


class _Run:
    """A condition that must hold ``n`` ticks in a row."""

    __slots__ = ("count", "n")

    def __init__(self, n: int) -> None:
        self.n, self.count = n, 0

    def __call__(self, cond: bool) -> bool:
        self.count = self.count + 1 if cond else 0
        return self.count >= self.n


def _state_from(a: Array, t_s: float, tension: float, **rest: Any) -> RobotState:
    """A RobotState whose arrays are views of ``a``, laid out as the C tick's safe state (SAFE_AT),
    from ``a``'s start (or from a health output's: HEALTH_OUT's safe state leads it)."""
    p, v, q, e, w, j, dj, m, c = _SAFE_SLICES
    return RobotState(t_s, a[p], a[v], a[q], a[e], a[w], a[j], a[dj], a[m], a[c], tension, **rest)


_SAFE_SLICES = tuple(SAFE_AT.values())  # (SAFE lists RobotState's arrays in its own order)


class HealthState:
    """The monitor's figures (limits, the tendon map, the lab's volume) and its state between ticks."""

    def __init__(
        self,
        robot: RobotParams,
        tether_force_n: float,
        params: HealthParams = DEFAULT_CONTROL.health,
    ) -> None:
        self.p = params
        self.robot = robot
        self.tether_force_n = float(tether_force_n)
        self.F = tendon_matrix(robot.arm.tendons.ratio)
        arm = robot.arm.chain
        m = params.encoder_margin_rad
        lo = np.array(list(arm.q_min_rad) * 2 + list(robot.head.chain.q_min_rad)) - m
        hi = np.array(list(arm.q_max_rad) * 2 + list(robot.head.chain.q_max_rad)) + m
        self.q_lo, self.q_hi = lo, hi
        self.ws_lo = np.array(params.workspace_min_W)
        self.ws_hi = np.array(params.workspace_max_W)
        self.active: dict[str, float] = {}
        self.first_seen: dict[str, float] = {}
        self.events: list[tuple[float, str]] = []
        self._native: Any = None  # the joints' numbers in C (samavatar.control.native.NativeJoints)
        self.reset()

    def reset(self) -> None:
        p = self.p
        self._c_owns = False
        self._good: RobotState | None = None
        self._good_t = -math.inf
        self._last_w: Array | None = None
        self._gyro_stuck = _Run(p.gyro_stuck_ticks)
        self._last_qlb: Array | None = None
        self._last_motor_side: Array | None = None
        self._enc_runs = np.zeros(12, dtype=int)
        self._enc_motion = np.zeros(12)
        self._last_motors: Array | None = None
        self._stall = [_Run(p.motor_stall_ticks) for _ in range(2)]
        self._last_closure: Array | None = None
        self._hand_stuck = [_Run(p.hand_stuck_ticks) for _ in range(2)]
        self._hand_stuck_at: list[float | None] = [None, None]
        self._rotor_out = _Run(p.rotor_ticks)
        self._rotor_stuck = _Run(p.rotor_ticks)
        self._rotor_weak = _Run(2 * p.rotor_ticks)
        # each rotor's throttle through the motor's lag: what its thrust should be by now
        self._rotor_cmd_lag: list[float] | None = None
        self._rotor_t: float | None = None
        self._slack = _Run(p.tether_ticks)
        self._overload = _Run(p.tether_ticks)
        self._slack_since: float | None = None
        self._ahrs = _Run(p.ahrs_ticks)
        self._z_hist: deque[tuple[float, float, float, float]] = deque()
        self._rigid_until = -math.inf
        self.z_ref: float | None = None  # the stack's altitude reference, set before each check
        self._ahrs_offset = np.zeros(2)
        self._mocap_was_ok = True
        self._latched: set[str] = set()  # faults that stay until reset (a cut rope does not heal)

    # --------------------------------------------------------------- reporting

    def _raise(self, t: float, code: str, detail: str, now: dict[str, float]) -> None:
        if code not in self.active:
            self.events.append((t, f"{code}: {detail}"))
            self.first_seen.setdefault(code, t)
        now[code] = self.active.get(code, t)
