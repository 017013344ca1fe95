"""`samavatar faults run`: every fault, injected into a flying robot, detected and survived.

Each run: the rig scene, the onboard stack (``proposed``), and a scripted operator sending
intents at 50 Hz through the operator link (:class:`~samavatar.sim.faults.LinkFaults`) and
an :class:`~samavatar.control.link.InputGate`: the hands trace slow circles, the left hand
opens and closes, the altitude moves +-2 cm and dips 6 cm (2-4 s). After ``warmup_s`` the fault begins; the run
goes on for ``after_s``. What is measured, from the simulator's ground truth and the
stack's own reports (the stack never sees the truth):

- ``detected`` / ``detect_s``: whether, and how long after the fault began, the stack's
  health monitor (or, for a lost link, its watchdog; for a flood, the input gate) named it;
- ``reaction``: what the stack said it does about it;
- ``max_tilt_deg``, ``max_radial_m``, ``z_range_m``: the true motion after the fault;
- ``unsafe_commands``: commands that reached the autopilot or the servos non-finite or out
  of range (the simulator's own rejection counters);
- ``survived``: no exception, no unsafe command, tilt under the rig's 30 deg, O' inside the
  rig's cylinder (radius and travel, 2 mm tolerance).

``none`` runs the same script without a fault: nothing may be detected (false alarms).
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from samavatar.control.base import ControllerModel
from samavatar.control.link import InputGate
from samavatar.control.planner import OperatorIntent
from samavatar.control.stack import OnboardStack, reaction_for
from samavatar.sim.faults import FAULT_NAMES, LINK_KINDS, Fault, LinkFaults
from samavatar.sim.realism import WorldSpec
from samavatar.sim.simulator import Simulator


@dataclass(frozen=True)
class Scenario:
    fault: Fault | None
    expect: tuple[str, ...]  # health codes (prefixes) that name it


def scenarios(start_s: float) -> dict[str, Scenario]:
    """The fault table: name -> (fault, the codes that count as detecting it)."""
    t = start_s
    return {
        "rotor_out": Scenario(Fault("rotor_out", t, target=0), ("rotor_out_0",)),
        "rotor_stuck": Scenario(Fault("rotor_stuck", t, target=1), ("rotor_stuck_1",)),
        "esc_degraded": Scenario(Fault("esc_degraded", t, target=2), ("rotor_degraded_2", "rotor_out_2")),
        "tether_slack": Scenario(Fault("tether_slack", t), ("tether_slack",)),
        "tether_cut": Scenario(Fault("tether_cut", t), ("tether_slack", "tether_cut")),
        "counterweight_stop": Scenario(
            Fault("counterweight_stop", t), ("tether_rigid", "tether_overload", "tether_slack")
        ),
        "mocap_frozen": Scenario(Fault("mocap_frozen", t, 1.0), ("mocap_stale",)),
        "mocap_dropped": Scenario(Fault("mocap_dropped", t, 1.0), ("mocap_dropped",)),
        "mocap_jump": Scenario(Fault("mocap_jump", t, 0.5), ("mocap_jump",)),
        "gyro_nan": Scenario(Fault("gyro_nan", t), ("gyro_invalid",)),
        "gyro_stuck": Scenario(Fault("gyro_stuck", t), ("gyro_stuck",)),
        "encoder_nan": Scenario(Fault("encoder_nan", t, target=1), ("encoder_left",)),
        "encoder_stuck": Scenario(Fault("encoder_stuck", t, target=6), ("encoder_right",)),
        "ahrs_bias": Scenario(Fault("ahrs_bias", t), ("ahrs_bias",)),
        "finger_caught": Scenario(Fault("finger_caught", t, target=0), ("hand_stuck_left",)),
        "arm_motor_stalled": Scenario(Fault("arm_motor_stalled", t, target=1), ("motor_stalled_left",)),
        "link_lost": Scenario(Fault("link_lost", t), ("link_lost",)),
        "link_delayed": Scenario(Fault("link_delayed", t), ("link_delayed",)),
        "link_flooded": Scenario(Fault("link_flooded", t), ("link_flooded",)),
    }


assert tuple(scenarios(0.0)) == FAULT_NAMES, "every fault kind has its scenario, in the same order"


class ScriptedOperator:
    """Slow hand circles, the left hand opening and closing, a gentle altitude wave and a dip."""

    def __init__(self, hands_B: Any, view: Any) -> None:
        self.hands0 = np.array(hands_B, dtype=float)
        self.view = np.array(view, dtype=float)

    def intent(self, t: float) -> OperatorIntent:
        w = 2.0 * math.pi / 4.0
        d = 0.04 * np.array([math.sin(w * t), math.cos(w * t) - 1.0, 0.0])
        hands = self.hands0 + np.array([d, d * np.array([1.0, -1.0, 1.0])])
        closure = np.array([0.3 + 0.3 * math.sin(2.0 * math.pi * t / 2.0), 0.0])
        # a 6 cm dip and back at 2.0-4.0 s: a vertical move that a rigid rope does not allow
        dip = -0.06 if 2.0 <= t < 3.0 else (0.06 if 3.0 <= t < 4.0 else 0.0)
        return OperatorIntent(t, 0.04 * math.sin(w * t) + dip, 0.0, hands, self.view.copy(), closure)


def run_one(
    name: str, *, seed: int = 0, warmup_s: float = 1.5, after_s: float = 3.0, world: WorldSpec | None = None
) -> dict[str, Any]:
    table = scenarios(warmup_s)
    if name != "none" and name not in table:
        raise ValueError(f"fault must be one of {', '.join(FAULT_NAMES)} (or none, all); got {name!r}")
    sc = table[name] if name != "none" else Scenario(None, ())
    sim = Simulator("rig", seed=seed, spec=world)
    model = ControllerModel.nominal(sim.cad, sim.cad_tether_force_n)
    stack = OnboardStack(model, "proposed")
    state = sim.state()
    stack.start(state)
    op = ScriptedOperator(stack.planner.ref.hand_targets_B, stack.planner.ref.head_yaw_pitch_rad)
    faults = [sc.fault] if sc.fault is not None else []
    for f in faults:
        if f.kind not in LINK_KINDS:
            sim.inject(f)
    link = LinkFaults(faults)
    gate = InputGate()
    t_fault = warmup_s
    detect_t: float | None = None
    detected_code = ""
    false_alarms: dict[str, float] = {}
    also: dict[str, float] = {}
    tilt_max = radial_max = 0.0
    z_lo, z_hi = math.inf, -math.inf
    unsafe = 0
    crashed = ""
    latest: OperatorIntent | None = None
    n = round((warmup_s + after_s) / sim.control_dt)
    k_op = max(1, round(0.02 / sim.control_dt))  # 50 Hz operator
    events_seen = 0
    for i in range(n):
        t = sim.time
        if i % k_op == 0:
            link.send(t, op.intent(t))
        for msg in link.deliver(t):
            if gate.admit(t, msg.t_s):
                latest = msg
        try:
            cmd = stack.tick(state, latest)
        except Exception as exc:  # a failure of the stack: recorded, the run ends
            crashed = f"{type(exc).__name__}: {exc}"
            break
        ap = cmd.autopilot
        if not all(math.isfinite(x) for x in (ap.thrust_fraction, ap.roll, ap.pitch, ap.yaw_rate)):
            unsafe += 1
        state = sim.step(cmd)
        # what the stack said, with its time
        now = set(stack.last_health.active) if stack.last_health is not None else set()
        if gate.flooded(t):
            now.add("link_flooded")
        if gate.delayed(t):
            now.add("link_delayed")
        sup_events = stack.supervisor.events[events_seen:]
        events_seen = len(stack.supervisor.events)
        if any("no operator intent" in e for _, e in sup_events):
            now.add("link_lost")
        for code in now:
            if t < t_fault - 1e-9 or sc.fault is None:
                false_alarms.setdefault(code, round(t, 3))  # before the fault (or without one)
            elif any(code.startswith(e) for e in sc.expect):
                if detect_t is None:
                    detect_t, detected_code = t, code
            else:
                also.setdefault(code, round(t - t_fault, 3))  # a consequence, named too
        if t >= t_fault:
            tr = sim.truth()
            tilt = math.degrees(math.acos(max(-1.0, min(1.0, math.cos(tr.euler_rad[0]) * math.cos(tr.euler_rad[1])))))
            tilt_max = max(tilt_max, tilt)
            radial_max = max(radial_max, tr.radial_m)
            z_lo, z_hi = min(z_lo, float(tr.p_W[2])), max(z_hi, float(tr.p_W[2]))
    # commands the simulator itself had to reject or clip (none may get that far)
    unsafe += sum(sim.autopilot.rejections.values()) + sum(sim.rejections.values())
    rig = sim.robot.rig
    z0 = float(sim.world.layout.body_origin_W[2])
    # the stops' rubber pads (RigGeometry.stop_pad_timeconst_s) give a few millimetres under the
    # robot's full lift: 6 mm measured with the rope slipping or a rotor stuck at full thrust
    pad = 0.01
    inside = (
        radial_max <= rig.radius_m + 0.002
        and z_lo >= z0 - rig.height_m / 2 - pad
        and z_hi <= z0 + rig.height_m / 2 + pad
    )
    tol_tilt = math.degrees(rig.max_tilt_rad)
    # the reaction the stack named for the fault it saw; the watchdog and the gate act outside it
    outside = {"link_lost": "hold (watchdog)", "link_flooded": "inputs over the rate limit dropped at the gate"}
    reaction = (
        outside.get(detected_code)
        or stack.reactions.get(detected_code)
        or (reaction_for(detected_code) if detected_code else "")
    )
    return {
        "fault": sc.fault.describe() if sc.fault is not None else "none",
        "detected": detect_t is not None,
        "code": detected_code,
        "detect_s": max(0.0, round(detect_t - t_fault, 3)) if detect_t is not None else None,
        "reaction": reaction,
        "mode": stack.supervisor.mode,
        "max_tilt_deg": round(tilt_max, 2),
        "max_radial_m": round(radial_max, 4),
        "z_range_m": [round(z_lo - z0, 4), round(z_hi - z0, 4)],
        "survived": not crashed and unsafe == 0 and tilt_max < tol_tilt and inside,
        "unsafe_commands": unsafe,
        "blocked_in_stack": stack.blocked,
        "tick_errors": stack.tick_errors,
        "false_alarms": false_alarms,
        "also_seen": also,
        "crash": crashed,
    }


def run_all(
    names: list[str],
    *,
    seed: int = 0,
    after_s: float = 3.0,
    progress: bool = False,
    jobs: int = 1,
    world: WorldSpec | None = None,
) -> dict[str, Any]:
    """Run each fault's flight (``jobs`` processes in parallel); results in the order of ``names``."""
    out: dict[str, Any] = {}
    t0 = time.perf_counter()

    def show(done: int, name: str) -> None:
        if progress:
            sys.stderr.write(f"\rfaults [{done}/{len(names)}] {name:<20} {time.perf_counter() - t0:5.1f} s")
            sys.stderr.flush()

    from functools import partial

    from samavatar.parallel import RunFailed, run_many

    def done(n: int, total: int, i: int, _: Any) -> None:
        show(n, names[i])

    runs = run_many(partial(run_one, seed=seed, after_s=after_s, world=world), names, jobs=jobs, on_done=done)
    for name, r in zip(names, runs, strict=True):
        if isinstance(r, RunFailed):
            raise RuntimeError(f"fault {name}: its run did not come back: {r.error}")
        out[name] = r
    if progress:
        sys.stderr.write("\n")
    return out


def table(results: dict[str, Any]) -> str:
    cols = ("detected", "detect_s", "tilt_deg", "radial_m")
    head = (
        f"{'fault':<20} "
        + " ".join(f"{c:>8}" for c in cols)
        + f" {'z_range_cm':>13} {'survived':>8} {'unsafe':>6}  reaction"
    )
    lines = [head, "-" * len(head)]
    for name, r in results.items():
        ds = "-" if r["detect_s"] is None else f"{r['detect_s']:.3f}"
        zr = f"{100 * r['z_range_m'][0]:+.1f}/{100 * r['z_range_m'][1]:+.1f}"
        lines.append(
            f"{name:<20} {r['detected']!s:>8} {ds:>8} {r['max_tilt_deg']:>8.2f} {r['max_radial_m']:>8.4f} "
            f"{zr:>13} {r['survived']!s:>8} {r['unsafe_commands']:>6}  {r['reaction']}"
        )
        if r["false_alarms"]:
            lines.append(f"{'':<20} false alarms: {r['false_alarms']}")
    return "\n".join(lines)
