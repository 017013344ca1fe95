"""The paper's control-validation experiment (Sec. VI-B), in the simulated test rig.

Both arms follow one predetermined, slow joint-space sequence that moves the CoM mostly
along body x, and a little along y (the arms mirror each other with the shoulder twist q1
in two of the waypoints, the right one 1.5 s behind, so c_y swings during each transition):

    home -> reach forward and in -> home -> hang down -> raise high and out -> home

each move a 5 s cosine blend followed by a 3 s hold (``--fast``: 4x faster, for tests).

The paper flew each controller once; one run's ratio scatters widely with the noise
realisation, so here each controller flies ``flights`` independent flights (its own noise
seed each, like separate flights of one robot: the build is the world's) in one world
(:mod:`samavatar.sim.realism`; default ``paper-rig``). Reported per axis: the mean and the
standard deviation over the flights of the RMS of theta, phi, psi [deg] (about the zero
reference) and of p_x, p_y, p_z [m] about the position reference (the rig axis and the
altitude reference), the static offset (mean error) separately, the ratio proposed / DJI of
the means with its spread, max |a_c| of the counterweight, and the paper's Table IV rows.
The DJI row is what ``samavatar calibrate`` fits the world to; the proposed row is a
prediction of the physics, not a fit. :func:`samavatar.experiments.studies.sensitivity` reports
how that prediction moves with what the DJI row cannot identify.

Beyond the paper, a third row flies the ``whole-body`` base controller (the paper's law plus the
onboard momentum observer's estimate of the torque its model misses, see
:mod:`samavatar.control.estimation`), with its ratio to DJI.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Iterable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from samavatar.control.base import BaseMode, ControllerModel
from samavatar.control.planner import OperatorIntent
from samavatar.control.stack import OnboardStack
from samavatar.geometry import Array
from samavatar.kinematics import MIRROR_SIGNS
from samavatar.mass import MassModel
from samavatar.params import DEFAULT_CONTROL, DEFAULT_ROBOT, DEFAULT_SIM, POSES, ControlParams
from samavatar.record.log import RunLog
from samavatar.record.loop import run
from samavatar.sim.mjcf import SceneName
from samavatar.sim.realism import WorldSpec, load_world
from samavatar.sim.simulator import Simulator

HOME = np.array(POSES["home"][:5])
WAYPOINTS: list[tuple[str, Array]] = [
    ("reach forward and in", np.array([0.3, 1.3, -0.4, 1.0, 0.0])),
    ("home", HOME),
    ("hang down", np.array([0.0, 0.05, -0.05, 0.1, 0.0])),
    ("raise high and out", np.array([-0.25, 1.5, -1.2, 1.5, 0.0])),
    ("home", HOME),
]
MOVE_S, HOLD_S, LEAD_S = 5.0, 3.0, 3.0
RIGHT_LAG_S = 1.5  # the right arm runs this much behind the left: c_y swings during each move
SETTLE_S = 8.0  # each flight settles at home for this long before the record starts: a mismatched
# compensation floats the robot onto the rig's upper stop within ~4-5 s, and that arrival is no part of the test
SETTLE_FAST_S = 8.0  # the fast mode's settle (the tests'): the same. A 4 s settle (its first evidence: 2 seeds
# on the stop 1.5 s after the start) let 3 of the 90 flights of validate --fast --flights 30 record the
# arrival: a climb that turns back short of the stop and reaches it 4.4 s in, |a_c| 1.1-1.7 m/s^2 against
# the paper's 0.7 (flown with this set to 4 s; at a 1 ms step: proposed 7 and 23, whole-body 11; at 2 ms:
# proposed 0, 7, 23, whole-body 27). With 8 s: max |a_c| 0.591 over the 90 (validate --fast --flights 30)


def settle_s(time_scale: float) -> float:
    """How long a flight of this time scale settles at home before its record starts [s]."""
    return SETTLE_S if time_scale >= 1.0 else SETTLE_FAST_S


DEFAULT_WORLD = "paper-rig"
PAPER: dict[str, dict[str, float]] = {  # [paper] Table IV, the real robot
    "dji": {"theta_deg": 2.0367, "phi_deg": 0.6338, "psi_deg": 1.2343, "px_m": 0.0190, "py_m": 0.0082, "pz_m": 0.0800},
    "proposed": {
        "theta_deg": 1.3218,
        "phi_deg": 0.4986,
        "psi_deg": 1.1114,
        "px_m": 0.0130,
        "py_m": 0.0074,
        "pz_m": 0.0799,
    },
}


@dataclass(frozen=True)
class Sequence:
    """Left-arm joint targets over time (the right arm mirrors them)."""

    time_scale: float = 1.0

    @property
    def duration_s(self) -> float:
        return (LEAD_S + len(WAYPOINTS) * (MOVE_S + HOLD_S)) * self.time_scale

    def left(self, t: float) -> Array:
        s = self.time_scale
        t_rel = t / s - LEAD_S
        if t_rel <= 0.0:
            return HOME.copy()
        prev = HOME
        for _, wp in WAYPOINTS:
            if t_rel < MOVE_S:
                a = 0.5 - 0.5 * math.cos(math.pi * t_rel / MOVE_S)
                q: Array = prev + a * (wp - prev)
                return q
            t_rel -= MOVE_S
            if t_rel < HOLD_S:
                return wp.copy()
            t_rel -= HOLD_S
            prev = wp
        return prev.copy()

    def joints(self, t: float) -> Array:
        """Both arms' targets (10,): the left arm's, then the right's (mirror_arm_q of the left's
        RIGHT_LAG_S earlier)."""
        q = np.empty(10)
        q[:5] = self.left(t)
        q[5:] = self.left(max(t - RIGHT_LAG_S * self.time_scale, 0.0))
        q[5:] *= MIRROR_SIGNS
        return q


METRICS = ("theta_deg", "phi_deg", "psi_deg", "px_m", "py_m", "pz_m")
OFFSETS = ("px_offset_m", "py_offset_m", "pz_offset_m")


def rms_metrics(log: RunLog, ref_W: Array | None = None, psi_ref: float = 0.0) -> dict[str, float]:
    """RMS of the attitude [deg] about zero (yaw about its reference) and of the position about
    the reference ``ref_W`` [m] (default: the first sample), and the static offsets (mean errors)."""
    eul = np.degrees(log["euler_rad"])
    ref = np.asarray(log["p_W"][0] if ref_W is None else ref_W, dtype=float)
    p = log["p_W"] - ref
    psi = np.degrees(np.remainder(log["euler_rad"][:, 2] - psi_ref + math.pi, 2.0 * math.pi) - math.pi)

    def rms(x: Array) -> float:
        return float(np.sqrt(np.mean(np.square(x))))

    return {
        "theta_deg": rms(eul[:, 1]),
        "phi_deg": rms(eul[:, 0]),
        "psi_deg": rms(psi),
        "px_m": rms(p[:, 0]),
        "py_m": rms(p[:, 1]),
        "pz_m": rms(p[:, 2]),
        "px_offset_m": float(np.mean(p[:, 0])),
        "py_offset_m": float(np.mean(p[:, 1])),
        "pz_offset_m": float(np.mean(p[:, 2])),
    }


# A_C_FILTER_S: the counterweight's acceleration is read like an accelerometer on it would be,
# through a 50 ms moving average (20 Hz): the rope's stiff vibration above that is not "the
# counterweight accelerating" in the paper's sense of F_c = m_c g + m_c a_c.
A_C_FILTER_S = 0.05


def counterweight_accel(log: RunLog, filter_s: float = A_C_FILTER_S) -> Array:
    """a_c(t) [m/s^2] of the counterweight from its logged velocity (zeros without one), through a
    ``filter_s`` moving average; 0: the raw finite difference at the log's rate (100 Hz)."""
    v = np.asarray(log["generator_vel_m_s"], dtype=float)
    t = log.t_s
    if len(v) < 3:
        return np.zeros(len(v))
    a = np.gradient(v, t)
    k = max(1, round(filter_s / float(t[1] - t[0])))
    return a if k == 1 else np.convolve(a, np.ones(k) / k, mode="same")


@dataclass(frozen=True)
class Flight:
    """One flight of one controller: everything a worker process needs (picklable)."""

    mode: BaseMode
    seed: int
    time_scale: float
    world: WorldSpec
    known_com_fraction: float = 0.0  # how much of the world's CoM error the controller knows
    rate_gain_scale: float = 1.0  # the controller's b_Phi is this times the autopilot's
    mass_scale: float = 1.0  # model-error sweep: the controller's mass and inertia
    com_scale: float = 1.0  # model-error sweep: its c(q)
    log_path: Path | None = None
    keep_log: bool = False
    # the simulator's step [s]; None: the rig's (samavatar.sim.core.SCENE_STEP_S: 2 ms, and
    # why; benchmarks/bench_step.py compares 1 and 2 ms)
    physics_dt_s: float | None = None


def com_error_B(world: WorldSpec) -> Array:
    """Whole-body CoM of the robot as built minus the CAD's, at home [m] (the experimenter's
    knowledge of the world, for the sensitivity study; the controller never reads it)."""
    built, _ = world.build_robot(DEFAULT_ROBOT)
    q = np.array(POSES["home"])
    return MassModel(built).evaluate(q).com_B - MassModel(DEFAULT_ROBOT).evaluate(q).com_B


def run_controller(
    mode: BaseMode,
    sequence: Sequence,
    *,
    seed: int = 0,
    world: WorldSpec | None = None,
    model: ControllerModel | None = None,
    control: ControlParams = DEFAULT_CONTROL,
    log_path: Path | None = None,
    progress: bool = False,
    live: Any = None,
    physics_dt_s: float | None = None,
    scene: SceneName = "rig",
) -> tuple[RunLog, float, Array]:
    """One validation flight in the rig scene (or in ``scene``: :func:`scene_flight`); returns its
    log, its wall time and the position reference (the rig axis at the nominal height; z: the
    altitude reference). ``live``: a live view (:class:`samavatar.record.live.FoxgloveLive`) that
    follows the flight in real time."""
    params = None if physics_dt_s is None else replace(DEFAULT_SIM, physics_dt_s=physics_dt_s)
    sim = Simulator(scene, seed=seed, spec=world, sim=params)  # None: the scene's step
    if model is None:
        model = ControllerModel.nominal(sim.cad, sim.cad_tether_force_n)
    stack = OnboardStack(model, mode, control)
    stack.start(sim.state())
    ref = np.array([*sim.world.layout.body_origin_W[:2], stack.planner.ref.z_m])

    def controller(t0: float) -> Any:
        def f(state: Any) -> Any:
            t = state.t_s - t0
            intent = OperatorIntent(state.t_s, arm_joint_targets=sequence.joints(max(t, 0.0)))
            return stack.tick(state, intent)

        return f

    if live is not None:
        live.event(0.0, f"validation flight: {mode}, seed {seed}")
    run(sim, controller(1e9), settle_s(sequence.time_scale), live=live)  # at home (the sequence holds home first)
    t0 = sim.time
    log, wall = run(
        sim,
        controller(t0),
        sequence.duration_s,
        log_path=log_path,
        progress=progress,
        label=f"validate {mode:8s}",
        stack=stack,
        meta={"seed": seed, "controller": mode, "world": world.label if world else "none"},
        live=live,
    )
    log.data["t_s"] = log.t_s - t0
    return log, wall, ref


def scene_flight(
    scene: SceneName,
    mode: BaseMode,
    seed: int,
    world: WorldSpec | None,
    physics_dt_s: float | None = None,
    time_scale: float = 0.25,
) -> dict[str, float]:
    """The validation's arm motions flown in any scene by the stack with that scene's design model
    (the evidence for a scene's physics step, SCENE_STEP_S): after the settle, the RMS of roll and
    pitch about zero, of yaw and of the position about where the record starts, the largest tilt
    [deg], and the flight's wall time."""
    seq = Sequence(time_scale)
    log, wall, _ = run_controller(mode, seq, seed=seed, world=world, physics_dt_s=physics_dt_s, scene=scene)
    eul = log["euler_rad"]
    out = rms_metrics(log, None, psi_ref=float(eul[0, 2]))
    out["max_tilt_deg"] = float(np.degrees(np.max(np.abs(eul[:, :2]))))
    out["wall_s"] = wall
    return out


def fly(f: Flight, live: Any = None) -> dict[str, Any]:
    """Fly one :class:`Flight`; its metrics, max |a_c| and (if asked) its log (``live``: in real
    time, followed by that live view)."""
    base = DEFAULT_CONTROL.base
    gains = (base.rate_gain_nms_rad[0] * f.rate_gain_scale, base.rate_gain_nms_rad[1] * f.rate_gain_scale)
    control = replace(DEFAULT_CONTROL, base=replace(base, rate_gain_nms_rad=gains))
    known = f.known_com_fraction * com_error_B(f.world) if f.known_com_fraction else np.zeros(3)
    model = ControllerModel.nominal(DEFAULT_ROBOT).with_error(
        mass_scale=f.mass_scale, com_scale=f.com_scale, com_offset_B=(float(known[0]), float(known[1]), float(known[2]))
    )
    log, wall, ref = run_controller(
        f.mode,
        Sequence(f.time_scale),
        seed=f.seed,
        world=f.world,
        model=model,
        control=control,
        log_path=f.log_path,
        live=live,
        physics_dt_s=f.physics_dt_s,
    )
    out: dict[str, Any] = {
        **rms_metrics(log, ref),
        "max_counterweight_accel_m_s2": float(np.max(np.abs(counterweight_accel(log)))),
        "max_counterweight_accel_raw_m_s2": float(np.max(np.abs(counterweight_accel(log, 0.0)))),
        "wall_s": wall,
        "sim_s": Sequence(f.time_scale).duration_s + settle_s(f.time_scale),
        "seed": f.seed,
    }
    if f.keep_log:
        out["log"] = log
        out["ref_W"] = ref
    return out


def fly_all(
    flights: list[Flight],
    *,
    jobs: int = 1,
    progress: bool = False,
    label: str = "flights",
    allow_failed: bool = False,
) -> list[Any]:
    """Fly every flight (``jobs`` at a time, on the engine of :mod:`samavatar.parallel`), results in
    order; a progress line on stderr. A flight that did not come back is a
    :class:`~samavatar.parallel.RunFailed` in its place with ``allow_failed``; otherwise, once
    every other flight is done, a RuntimeError names each one that failed."""
    from samavatar.parallel import failures, run_many

    t0 = time.perf_counter()

    def show(done: int, total: int, *_: Any) -> None:
        if progress:
            sys.stderr.write(f"\r{label} [{done}/{total}] {time.perf_counter() - t0:6.1f} s")
            sys.stderr.flush()

    show(0, len(flights))
    results = run_many(fly, flights, jobs=jobs, on_done=show)
    if progress:
        sys.stderr.write("\n")
    bad = failures(results)
    if bad and not allow_failed:
        raise RuntimeError(
            f"{len(bad)} of {len(flights)} flights did not come back: "
            + "; ".join(f"{flights[f.index].mode} seed {flights[f.index].seed}: {f.error}" for f in bad)
        )
    return results


JOBS_ENV = "SAMAVATAR_JOBS"


def default_jobs(cap: int = 8) -> int:
    """Processes a study runs in parallel unless told: ``$SAMAVATAR_JOBS`` where it is set (a test
    runner that already runs one process per CPU sets 1), else the CPUs this process may run on
    (its affinity, which a container or ``taskset`` narrows), at most ``cap``."""
    import os

    env = os.environ.get(JOBS_ENV, "").strip()
    if env:
        if not env.isdigit() or int(env) < 1:
            raise ValueError(f"{JOBS_ENV} must be a whole number >= 1, got {env!r}")
        return int(env)
    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cpus = os.cpu_count() or 1
    return max(1, min(cap, cpus))


def flight_seeds(seed: int, mode: str, n: int) -> list[int]:
    """Independent noise seeds of the n flights of one controller (different per controller)."""
    ss = np.random.SeedSequence([seed, {"dji": 1, "proposed": 2}.get(mode, 3)])
    return [int(x) for x in ss.generate_state(n)]


def statistics(
    rows: Iterable[dict[str, Any]], keys: tuple[str, ...] = METRICS + OFFSETS
) -> tuple[dict[str, float], dict[str, float]]:
    """Means and standard deviations (ddof 1; 0 for one flight) of ``keys`` over flights."""
    rows = list(rows)
    mean = {k: float(np.mean([r[k] for r in rows])) for k in keys}
    sd = {k: float(np.std([r[k] for r in rows], ddof=1)) if len(rows) > 1 else 0.0 for k in keys}
    return mean, sd


def ratio_stats(
    prop: dict[str, float], prop_sd: dict[str, float], dji: dict[str, float], dji_sd: dict[str, float]
) -> tuple[dict[str, float], dict[str, float]]:
    """Ratio of the means and the spread of one flight's ratio (first-order propagation of the
    two flight-to-flight spreads: what a single pair of flights, like the paper's, scatters by)."""
    ratio, spread = {}, {}
    for k in METRICS:
        d = max(dji[k], 1e-12)
        r = prop[k] / d
        ratio[k] = r
        spread[k] = r * math.hypot(prop_sd[k] / max(prop[k], 1e-12), dji_sd[k] / d)
    return ratio, spread


def com_trace(log: RunLog) -> Array:
    """(N, 3) CoM c(q_lb) in {B} along a run, from the logged joints (the paper's left column)."""
    mm = MassModel(DEFAULT_ROBOT)
    return np.array([mm.evaluate(q).com_B for q in log["q_lb"]])


def plot(logs: dict[str, RunLog], path: Path, refs: dict[str, Array] | None = None, title: str = "") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = {"dji": "tab:blue", "proposed": "tab:red", "whole-body": "tab:green"}
    labels = {"dji": "DJI only", "proposed": "proposed", "whole-body": "whole-body"}
    fig, ax = plt.subplots(3, 3, figsize=(13, 8), sharex=True)
    for name, log in logs.items():
        t = log.t_s
        c = com_trace(log) * 1000.0
        eul = np.degrees(log["euler_rad"])
        p = log["p_W"] - (refs[name] if refs is not None else log["p_W"][0])
        for i, (lbl, series) in enumerate(zip(("c_x", "c_y", "c_z"), c.T, strict=True)):
            ax[i, 0].plot(t, series, color=colors[name], label=labels[name])
            ax[i, 0].set_ylabel(f"{lbl} [mm]")
        for i, (lbl, series) in enumerate(
            zip(("pitch", "roll", "yaw"), (eul[:, 1], eul[:, 0], eul[:, 2]), strict=True)
        ):
            ax[i, 1].plot(t, series, color=colors[name], label=labels[name])
            ax[i, 1].set_ylabel(f"{lbl} [deg]")  # about the zero reference, as the RMS
        for i, lbl in enumerate(("p_x", "p_y", "p_z")):
            ax[i, 2].plot(t, p[:, i], color=colors[name], label=labels[name])
            ax[i, 2].set_ylabel(f"{lbl} - ref [m]")
    for a in ax[-1]:
        a.set_xlabel("time [s]")
    for a in ax.flat:
        a.grid(True, alpha=0.3)
    ax[0, 1].legend(loc="upper right")
    ax[0, 0].set_title("CoM shift (body frame)")
    ax[0, 1].set_title("attitude")
    ax[0, 2].set_title("position of O'")
    fig.suptitle(
        f"Control validation in the simulated test rig{title}: DJI only (blue), proposed (red), whole-body (green); "
        "first flight each"
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def table(summary: dict[str, Any]) -> str:
    """Table IV as text: mean +- sd over the flights, the ratio, and the paper's rows beside them."""
    names = ("theta[deg]", "phi[deg]", "psi[deg]", "p_x[m]", "p_y[m]", "p_z[m]")
    head = f"{'RMS errors':16s} " + " ".join(f"{n:>15s}" for n in names)
    rows = [head, "-" * len(head)]

    def line(label: str, r: dict[str, float], sd: dict[str, float] | None, digits: int = 4) -> str:
        cells = []
        for k in METRICS:
            v = f"{r[k]:.{digits}f}"
            cells.append(f"{v} +-{sd[k]:.{digits}f}" if sd is not None else v)
        return f"{label:16s} " + " ".join(f"{c:>15s}" for c in cells)

    n = summary["flights"]
    rows.append(line(f"dji (n={n})", summary["dji"], summary["dji_sd"]))
    rows.append(line(f"proposed (n={n})", summary["proposed"], summary["proposed_sd"]))
    rows.append(line("ratio", summary["ratio"], summary["ratio_sd"], 3))
    if "whole_body" in summary:
        rows.append(line(f"whole-body (n={n})", summary["whole_body"], summary["whole_body_sd"]))
        rows.append(line("ratio whole-body", summary["ratio_whole_body"], summary["ratio_whole_body_sd"], 3))
    rows.append(line("paper dji", summary["paper"]["dji"], None))
    rows.append(line("paper proposed", summary["paper"]["proposed"], None))
    paper_ratio = {k: summary["paper"]["proposed"][k] / summary["paper"]["dji"][k] for k in METRICS}
    rows.append(line("paper ratio", paper_ratio, None, 3))
    off = summary["offsets"]
    rows.append(
        "static offsets [m] (mean error, part of the RMS above): "
        + "; ".join(f"{c} " + " ".join(f"{off[c][k]:+.4f}" for k in OFFSETS) for c in off)
    )
    return "\n".join(rows)


def validate(
    *,
    fast: bool = False,
    seed: int = 0,
    world: WorldSpec | str = DEFAULT_WORLD,
    flights: int | None = None,
    jobs: int | None = None,
    out_dir: Path | None = Path("runs/validation"),
    progress: bool = False,
    live: Any = None,
) -> dict[str, Any]:
    """Fly both controllers ``flights`` times each in ``world``; write the figure, JSON and the
    first flight's logs under ``out_dir``; return the summary. ``live``: a live view
    (:class:`samavatar.record.live.FoxgloveLive`) that follows the first flight of each controller,
    flown here in real time one after the other (the rest fly as before)."""
    spec = load_world(world) if isinstance(world, str) else world
    n = flights if flights is not None else (3 if fast else 10)
    if n < 1:
        raise ValueError(f"flights must be >= 1, got {n}")
    scale = 0.25 if fast else 1.0
    t0 = time.perf_counter()
    plan: list[Flight] = []
    modes: tuple[BaseMode, ...] = ("dji", "proposed", "whole-body")
    for mode in modes:
        for i, s in enumerate(flight_seeds(seed, mode, n)):
            path = out_dir / f"{mode.replace('-', '_')}.mcap" if out_dir is not None and i == 0 else None
            plan.append(Flight(mode, s, scale, spec, log_path=path, keep_log=i == 0))
    n_jobs = jobs if jobs is not None else default_jobs()
    if live is None:
        rows = fly_all(plan, jobs=n_jobs, progress=progress, label="validate", allow_failed=True)
    else:
        shown = [i for i, f in enumerate(plan) if f.keep_log]
        rest = [f for i, f in enumerate(plan) if i not in shown]
        done = dict(zip(shown, (fly(plan[i], live=live) for i in shown), strict=True))
        others = iter(fly_all(rest, jobs=n_jobs, progress=progress, label="validate", allow_failed=True))
        rows = [done[i] if i in done else next(others) for i in range(len(plan))]
    wall = time.perf_counter() - t0
    # a flight whose worker died is named and left out; the statistics are over the rest
    from samavatar.parallel import RunFailed

    failed = [
        {"controller": f.mode, "seed": f.seed, "error": r.error}
        for f, r in zip(plan, rows, strict=True)
        if isinstance(r, RunFailed)
    ]
    if failed and progress:
        sys.stderr.write(f"validate: {len(failed)} flights did not come back: {failed}\n")
    by_mode = {
        m: [r for f, r in zip(plan, rows, strict=True) if f.mode == m and not isinstance(r, RunFailed)] for m in modes
    }
    for m in modes:
        if not by_mode[m] or (out_dir is not None and "log" not in by_mode[m][0]):
            raise RuntimeError(f"validate: the {m} flights did not come back (the first one or all): {failed}")
    rows = [r for r in rows if not isinstance(r, RunFailed)]
    stats = {m: statistics(by_mode[m]) for m in modes}
    dji, dji_sd = stats["dji"]
    prop, prop_sd = stats["proposed"]
    ratio, ratio_sd = ratio_stats(prop, prop_sd, dji, dji_sd)
    wb, wb_sd = stats["whole-body"]
    ratio_wb, ratio_wb_sd = ratio_stats(wb, wb_sd, dji, dji_sd)
    sim_s = sum(r["sim_s"] for r in rows)
    summary: dict[str, Any] = {
        "world": spec.name,
        "world_version": spec.version,
        "flights": n,
        "dji": {k: dji[k] for k in METRICS},
        "proposed": {k: prop[k] for k in METRICS},
        "dji_sd": {k: dji_sd[k] for k in METRICS},
        "proposed_sd": {k: prop_sd[k] for k in METRICS},
        "ratio": ratio,
        "ratio_sd": ratio_sd,
        # beyond the paper: its law plus the onboard estimate of what its model misses
        "whole_body": {k: wb[k] for k in METRICS},
        "whole_body_sd": {k: wb_sd[k] for k in METRICS},
        "ratio_whole_body": ratio_wb,
        "ratio_whole_body_sd": ratio_wb_sd,
        "offsets": {m.replace("-", "_"): {k: stats[m][0][k] for k in OFFSETS} for m in modes},
        "paper": PAPER,
        "dji_vs_paper": {k: dji[k] / PAPER["dji"][k] - 1.0 for k in METRICS},
        "proposed_vs_paper": {k: prop[k] / PAPER["proposed"][k] - 1.0 for k in METRICS},
        "max_counterweight_accel_m_s2": max(r["max_counterweight_accel_m_s2"] for r in rows),
        "max_counterweight_accel_by_controller": {
            m.replace("-", "_"): max(r["max_counterweight_accel_m_s2"] for r in by_mode[m]) for m in modes
        },
        # the same from the raw 100 Hz finite difference (the rope's vibration in it: not the
        # paper's a_c, but what an accelerometer read without a filter would show)
        "max_counterweight_accel_raw_m_s2": max(r["max_counterweight_accel_raw_m_s2"] for r in rows),
        "max_counterweight_accel_raw_by_controller": {
            m.replace("-", "_"): max(r["max_counterweight_accel_raw_m_s2"] for r in by_mode[m]) for m in modes
        },
        "per_flight": {
            m.replace("-", "_"): [
                {
                    k: r[k]
                    for k in (*METRICS, "max_counterweight_accel_m_s2", "max_counterweight_accel_raw_m_s2", "seed")
                }
                for r in by_mode[m]
            ]
            for m in modes
        },
        "sim_seconds": sim_s,
        "failed_flights": failed,
        "wall_seconds": wall,
        "real_time_factor": sim_s / wall,
        "fast": fast,
        "seed": seed,
        "note": (
            "the DJI row is what the world was calibrated to (samavatar calibrate); the proposed row is a "
            "prediction of the physics, not a fit (see samavatar validate --sensitivity)"
        ),
    }
    if out_dir is not None:
        logs: dict[str, RunLog] = {str(m): by_mode[m][0]["log"] for m in modes}
        refs: dict[str, Array] = {str(m): by_mode[m][0]["ref_W"] for m in modes}
        plot(logs, out_dir / "validation.png", refs, f" (world {spec.label})")
        summary["figure"] = str(out_dir / "validation.png")
        summary["logs"] = [str(out_dir / f"{m.replace('-', '_')}.mcap") for m in modes]
        (out_dir / "validation.json").write_text(json.dumps(summary, indent=2))
        (out_dir / "table.txt").write_text(table(summary) + "\n")
    return summary
