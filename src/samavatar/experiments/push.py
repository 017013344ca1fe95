"""Push experiment: one hand pressed on a fixed wall, once per base controller.

The right hand is raised from home to a ready place in front of its shoulder (elbow bent, so
that it can push forward: at home the hanging arm is at the edge of its reach), brought against
a rigid plate in front of it, then a scripted operator presses it with a force that ramps to
``force_n`` (20 N; the paper's arm is rated 30 N), holds, and lets go. The operator closes its loop on the force
the robot reports (the onboard hand-force estimate, as a person would on the page's force bar):
the hand target moves into the wall by ``ADMITTANCE_M_S_N`` x (demand - estimate) each second.

Reported per controller (dji, proposed, whole-body): the peak tilt and the horizontal drift of
O' while the hand presses, and the force estimate against the simulator's own contact force
(the sum of MuJoCo's contact forces between the plate and the robot): the steady error over the
hold and the estimate's time constant (the first-order lag of the true force that fits the
estimate best).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from samavatar.control.base import BASE_MODES, BaseMode, ControllerModel
from samavatar.control.planner import OperatorIntent
from samavatar.control.stack import OnboardStack
from samavatar.geometry import Array
from samavatar.kinematics import mount_transform
from samavatar.sim.realism import WorldSpec, load_world
from samavatar.sim.simulator import Simulator

SETTLE_S = 2.0  # at home before anything moves
READY_S = 3.0  # home -> the ready place, then a second still
READY_FROM_SHOULDER_B = (0.22, 0.0, -0.28)  # the right palm's ready place from its shoulder [m]
PLATE_AHEAD_M = 0.10  # the plate's face ahead of the ready palm (the fingers reach ~6 cm ahead)
APPROACH_M_S = 0.04  # the hand moves forward at this speed until it feels the plate
APPROACH_MAX_M = 0.15


@dataclass(frozen=True)
class Profile:
    """The force demand's timing after the touch [s]."""

    ramp_s: float = 5.0
    hold_s: float = 5.0
    release_s: float = 2.0
    after_s: float = 2.0

    @property
    def pressing_s(self) -> float:
        return self.ramp_s + self.hold_s + self.release_s


FULL = Profile()
FAST = Profile(2.5, 3.0, 1.0, 1.0)  # for the tests: the hold still lasts 2 s after its first second
# The arm is ~1 kN/m at the palm (150 N m/rad joints on ~0.4 m levers): 2.5 mm/s per newton of
# force error closes the operator's force loop with a ~0.4 s time constant.
ADMITTANCE_M_S_N = 0.0025
MAX_PRESS_M = 0.20  # the target goes at most this far past where the hand touched


PLATE_BOTTOM_BELOW_READY_M = 0.06  # above the hanging hand's fingertips (they reach 10 cm ahead of the palm)


def plate_xml(face_W: Array) -> str:
    """A rigid plate, 2 cm thick and 24 cm square, whose face (its -x side) is at ``face_W``'s x
    and y, its bottom edge ``PLATE_BOTTOM_BELOW_READY_M`` under face_W's z."""
    zc = face_W[2] - PLATE_BOTTOM_BELOW_READY_M + 0.12
    return (
        f'<geom name="push_plate" class="prop" type="box" size="0.01 0.12 0.12" '
        f'pos="{face_W[0] + 0.01:.4f} {face_W[1]:.4f} {zc:.4f}" rgba="0.6 0.6 0.65 1"/>'
    )


def true_plate_force_W(sim: Simulator, plate: int) -> Array:
    """The force the plate exerts on the robot (world frame), from MuJoCo's contacts."""
    d, m = sim.data, sim.model
    total = np.zeros(3)
    f6 = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        if plate not in (c.geom1, c.geom2):
            continue
        mujoco.mj_contactForce(m, d, i, f6)
        f_W = c.frame.reshape(3, 3).T @ f6[:3]  # on geom2, from geom1 (the normal points 1 -> 2)
        total += f_W if c.geom1 == plate else -f_W
    return total


def demand_n(t: float, force_n: float, pr: Profile = FULL) -> float:
    """The operator's force demand at time t after the hand touched."""
    if t < 0.0:
        return 0.0
    if t < pr.ramp_s:
        return force_n * t / pr.ramp_s
    if t < pr.ramp_s + pr.hold_s:
        return force_n
    if t < pr.pressing_s:
        return force_n * (1.0 - (t - pr.ramp_s - pr.hold_s) / pr.release_s)
    return 0.0


def fit_time_constant(t: Array, truth: Array, est: Array, dt: float) -> float:
    """The lag tau of a first-order filter on the true force that fits the estimate best [s]."""
    best, best_err = 0.0, math.inf
    for tau in np.arange(0.0, 1.0001, 0.01):
        a = 1.0 - math.exp(-dt / tau) if tau > 0 else 1.0
        y = np.empty_like(truth)
        acc = truth[0]
        for i, x in enumerate(truth):
            acc += a * (x - acc)
            y[i] = acc
        err = float(np.mean((y - est) ** 2))
        if err < best_err:
            best, best_err = float(tau), err
    return best


def press(
    mode: BaseMode, *, world: WorldSpec, seed: int = 0, force_n: float = 20.0, profile: Profile = FULL
) -> dict[str, Any]:
    """One push with one base controller; its figures and its traces."""
    layout = Simulator("rig", seed=seed, spec=world)
    shoulder = mount_transform(layout.cad.right_arm_mount)[:3, 3]
    ready = shoulder + np.array(READY_FROM_SHOULDER_B)
    origin = np.array(layout.world.layout.body_origin_W)
    sim = Simulator("rig", seed=seed, spec=world, props_xml=plate_xml(origin + ready + [PLATE_AHEAD_M, 0.0, 0.0]))
    plate = int(mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_GEOM, "push_plate"))
    mujoco.mj_forward(sim.model, sim.data)
    if np.any(true_plate_force_W(sim, plate)) or any(plate in (c.geom1, c.geom2) for c in sim.data.contact):
        raise RuntimeError("the plate touches the robot at its start: move it")
    stack = OnboardStack(ControllerModel.nominal(sim.cad, sim.cad_tether_force_n), mode)
    state = sim.state()
    stack.start(state)
    home = stack.planner.ref.hand_targets_B.copy()
    target = home.copy()
    dt = sim.control_dt
    touch_x = 0.0
    rows: list[tuple[float, ...]] = []
    t_touch: float | None = None
    t0 = sim.time
    pr = profile
    total = SETTLE_S + READY_S + APPROACH_MAX_M / APPROACH_M_S + pr.pressing_s + pr.after_s
    p_start: Array | None = None
    wall0 = time.perf_counter()
    while sim.time - t0 < total:
        t = sim.time - t0
        hf = stack.hand_forces.estimate
        pressing_n = -float(hf.force_B[1][0]) if hf.valid[1] else 0.0  # what the hand does to the wall, along x
        if t < SETTLE_S:
            pass
        elif t < SETTLE_S + READY_S:
            s_ = min((t - SETTLE_S) / (READY_S - 1.0), 1.0)
            target[1] = home[1] + s_ * (ready - home[1])
        elif t_touch is None:
            target[1, 0] += APPROACH_M_S * dt
            if pressing_n > 1.0 or target[1, 0] >= ready[0] + APPROACH_MAX_M:
                t_touch, touch_x = t, float(target[1, 0])
                p_start = sim.truth().p_W.copy()
        else:
            tp = t - t_touch
            if tp < pr.pressing_s:
                err = demand_n(tp, force_n, pr) - pressing_n
                target[1, 0] = min(target[1, 0] + ADMITTANCE_M_S_N * err * dt, touch_x + MAX_PRESS_M)
            elif tp < pr.pressing_s + pr.after_s:  # let go: back to the ready place
                target[1, 0] += max(min(ready[0] - target[1, 0], 0.1 * dt), -0.1 * dt)
            else:
                break
        intent = OperatorIntent(state.t_s, hand_targets_B=target.copy())
        state = sim.step(stack.tick(state, intent))
        tr = sim.truth()
        true_f = true_plate_force_W(sim, plate)
        rows.append(
            (
                t,
                -float(true_f[0]),  # the hand's push on the wall along x [N]
                -float(stack.hand_forces.estimate.force_W[1][0]),
                demand_n(t - t_touch, force_n, pr) if t_touch is not None else 0.0,
                math.degrees(float(tr.euler_rad[1])),
                math.degrees(float(tr.euler_rad[0])),
                float(tr.p_W[0]),
                float(tr.p_W[1]),
                float(tr.p_W[2]),
            )
        )
    wall = time.perf_counter() - wall0
    a = np.array(rows)
    tt = a[:, 0]
    if t_touch is None or p_start is None:
        raise RuntimeError("the hand never reached the plate")
    pressing = (tt >= t_touch) & (tt < t_touch + pr.pressing_s)
    hold = (tt >= t_touch + pr.ramp_s + 1.0) & (tt < t_touch + pr.ramp_s + pr.hold_s)
    true_hold, est_hold = float(a[hold, 1].mean()), float(a[hold, 2].mean())
    err = est_hold - true_hold
    tilt = np.hypot(a[:, 4], a[:, 5])
    drift = np.hypot(a[:, 6] - p_start[0], a[:, 7] - p_start[1])
    window = tt >= t_touch - 0.5
    tau = fit_time_constant(tt[window], a[window, 1], a[window, 2], dt)
    return {
        "controller": mode,
        "touch_s": t_touch,
        "peak_tilt_deg": float(tilt[pressing].max()),
        "peak_pitch_deg": float(np.abs(a[pressing, 4]).max()),
        "drift_m": float(drift[pressing].max()),
        "true_force_hold_n": true_hold,
        "estimated_force_hold_n": est_hold,
        "estimate_error_n": err,
        "estimate_error_fraction": err / true_hold if true_hold else math.inf,
        "estimate_within_bound": abs(err) <= max(0.1 * abs(true_hold), 1.0),
        "estimate_time_constant_s": tau,
        "peak_true_force_n": float(a[:, 1].max()),
        "wall_s": wall,
        "sim_s": float(sim.time - t0),
        "_trace": a,
    }


def plot(results: list[dict[str, Any]], path: Path, force_n: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = {"dji": "tab:blue", "proposed": "tab:red", "whole-body": "tab:green"}
    fig, ax = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    for r in results:
        a, c = r["_trace"], colors.get(r["controller"], "k")
        ax[0].plot(a[:, 0], a[:, 1], color=c, label=f"{r['controller']}: true")
        ax[0].plot(a[:, 0], a[:, 2], color=c, ls="--", label=f"{r['controller']}: estimate")
        ax[1].plot(a[:, 0], a[:, 4], color=c, label=r["controller"])
        ax[2].plot(a[:, 0], 100.0 * (a[:, 6] - a[0, 6]), color=c, label=r["controller"])
    ax[0].plot(results[0]["_trace"][:, 0], results[0]["_trace"][:, 3], color="k", lw=0.8, label="demand")
    ax[0].set_ylabel("hand on the wall, x [N]")
    ax[0].set_title(f"push experiment: the right hand pressed on a fixed plate, ramp to {force_n:.0f} N")
    ax[1].set_ylabel("pitch [deg]")
    ax[2].set_ylabel("p_x drift [cm]")
    ax[2].set_xlabel("time [s]")
    for a_ in ax:
        a_.grid(True, alpha=0.3)
        a_.legend(loc="upper right", fontsize=7, ncol=3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def push_experiment(
    *,
    world: WorldSpec | str = "paper-rig",
    seed: int = 0,
    force_n: float = 20.0,
    controllers: tuple[BaseMode, ...] = BASE_MODES,
    fast: bool = False,
    out_dir: Path | None = Path("runs/validation"),
) -> dict[str, Any]:
    """The push once per base controller; the summary (and push.json, push.png in out_dir)."""
    if not (math.isfinite(force_n) and 0.0 < force_n <= 30.0):
        raise ValueError(f"force_n must be in (0, 30] N (the arm's rating), got {force_n}")
    spec = load_world(world) if isinstance(world, str) else world
    pr = FAST if fast else FULL
    results = [press(m, world=spec, seed=seed, force_n=force_n, profile=pr) for m in controllers]
    rows = {r["controller"].replace("-", "_"): {k: v for k, v in r.items() if k != "_trace"} for r in results}
    summary: dict[str, Any] = {
        "world": spec.name,
        "force_n": force_n,
        "seed": seed,
        "fast": fast,
        "controllers": rows,
        "sim_seconds": sum(r["sim_s"] for r in results),
        "wall_seconds": sum(r["wall_s"] for r in results),
    }
    if "proposed" in rows and "whole_body" in rows:
        summary["tilt_ratio_whole_body_proposed"] = rows["whole_body"]["peak_tilt_deg"] / max(
            rows["proposed"]["peak_tilt_deg"], 1e-9
        )
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        plot(results, out_dir / "push.png", force_n)
        summary["figure"] = str(out_dir / "push.png")
        (out_dir / "push.json").write_text(json.dumps(summary, indent=2))
    return summary


def push_table(summary: dict[str, Any]) -> str:
    lines = [
        f"push experiment (world {summary['world']}): right hand on a fixed plate, ramp to {summary['force_n']:.0f} N",
        f"{'controller':12s} {'peak tilt':>10s} {'drift':>8s} {'true F':>8s} {'est. F':>8s} {'error':>7s} {'tau':>6s}",
    ]
    for name, r in summary["controllers"].items():
        lines.append(
            f"{name:12s} {r['peak_tilt_deg']:8.2f}deg {100 * r['drift_m']:6.2f}cm {r['true_force_hold_n']:7.2f}N "
            f"{r['estimated_force_hold_n']:7.2f}N {100 * r['estimate_error_fraction']:+6.1f}% "
            f"{r['estimate_time_constant_s']:5.2f}s"
        )
    if "tilt_ratio_whole_body_proposed" in summary:
        lines.append(f"peak tilt whole-body / proposed: {summary['tilt_ratio_whole_body_proposed']:.3f}")
    return "\n".join(lines)
