"""The paper's control-validation experiment (Sec. VI-B), in the simulated test rig.

Both arms follow one predetermined, slow joint-space sequence that moves the CoM mostly
along body x (the arms mirror each other, the right one 1.5 s behind, so c_y moves a
little during each transition):

    home -> reach forward and up -> home -> hang down -> raise high -> home

each move a 5 s cosine blend followed by a 3 s hold (``--fast``: 4x faster, for tests).
The run is made twice from the same state and seed: once with the DJI controller alone
(angle mode, zero roll and pitch) and once with the proposed outer loop; altitude and yaw
control are the same in both. Reported: the RMS of theta, phi, psi [deg] and p_x, p_y,
p_z [m] about the starting pose (the paper's Table IV), a figure like the paper's, a JSON
summary and the MCAP logs.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from samavatar.control.base import BaseMode, ControllerModel
from samavatar.control.planner import OperatorIntent
from samavatar.control.stack import OnboardStack
from samavatar.geometry import Array
from samavatar.kinematics import mirror_arm_q
from samavatar.mass import MassModel
from samavatar.params import DEFAULT_CONTROL, DEFAULT_ROBOT, POSES, ControlParams
from samavatar.sim.loop import RunLog, run
from samavatar.sim.simulator import Simulator

HOME = np.array(POSES["home"][:5])
WAYPOINTS: list[tuple[str, Array]] = [
    ("reach forward", np.array([0.0, 1.3, -0.4, 1.0, 0.0])),
    ("home", HOME),
    ("hang down", np.array([0.0, 0.05, -0.05, 0.1, 0.0])),
    ("raise high", np.array([0.0, 1.5, -1.2, 1.5, 0.0])),
    ("home", HOME),
]
MOVE_S, HOLD_S, LEAD_S = 5.0, 3.0, 3.0
RIGHT_LAG_S = 1.5  # the right arm runs this much behind the left: a smaller shift along c_y
SETTLE_S = 3.0  # both runs settle at home for this long before the record starts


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
                return np.array(prev + a * (wp - prev))
            t_rel -= MOVE_S
            if t_rel < HOLD_S:
                return wp.copy()
            t_rel -= HOLD_S
            prev = wp
        return prev.copy()

    def joints(self, t: float) -> Array:
        q_right = self.left(max(t - RIGHT_LAG_S * self.time_scale, 0.0))
        return np.concatenate([self.left(t), mirror_arm_q(q_right)])


METRICS = ("theta_deg", "phi_deg", "psi_deg", "px_m", "py_m", "pz_m")


def rms_metrics(log: RunLog) -> dict[str, float]:
    """RMS of the attitude [deg] and of the position about the first sample [m]."""
    eul = np.degrees(log["euler_rad"])
    p = log["p_W"] - log["p_W"][0]

    def rms(x: Array) -> float:
        return float(np.sqrt(np.mean(np.square(x))))

    return {
        "theta_deg": rms(eul[:, 1]),
        "phi_deg": rms(eul[:, 0]),
        "psi_deg": rms(eul[:, 2] - eul[0, 2]),
        "px_m": rms(p[:, 0]),
        "py_m": rms(p[:, 1]),
        "pz_m": rms(p[:, 2]),
    }


def run_controller(
    mode: BaseMode,
    sequence: Sequence,
    *,
    seed: int = 0,
    model: ControllerModel | None = None,
    control: ControlParams = DEFAULT_CONTROL,
    log_path: Path | None = None,
    progress: bool = False,
) -> tuple[RunLog, float]:
    """One validation run in the rig scene; returns the recorded log and its wall time."""
    sim = Simulator("rig", seed=seed)
    if model is None:
        model = ControllerModel.nominal(DEFAULT_ROBOT, sim.world.tether_force_n)
    stack = OnboardStack(model, mode, control)
    stack.start(sim.state())

    def controller(t0: float) -> Any:
        def f(state: Any) -> Any:
            t = state.t_s - t0
            intent = OperatorIntent(state.t_s, arm_joint_targets=sequence.joints(max(t, 0.0)))
            return stack.tick(state, intent)

        return f

    run(sim, controller(1e9), SETTLE_S)  # settle at home (the sequence holds home before t0)
    t0 = sim.time
    log, wall = run(
        sim,
        controller(t0),
        sequence.duration_s,
        log_path=log_path,
        progress=progress,
        label=f"validate {mode:8s}",
        meta={"seed": seed, "controller": mode},
    )
    log.data["t_s"] = log.t_s - t0
    return log, wall


def com_trace(log: RunLog) -> Array:
    """(N, 3) CoM c(q_lb) in {B} along a run, from the logged joints (the paper's left column)."""
    mm = MassModel(DEFAULT_ROBOT)
    return np.array([mm.evaluate(q).com_B for q in log["q_lb"]])


def plot(logs: dict[str, RunLog], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = {"dji": "tab:blue", "proposed": "tab:red"}
    labels = {"dji": "DJI only", "proposed": "proposed"}
    fig, ax = plt.subplots(3, 3, figsize=(13, 8), sharex=True)
    for name, log in logs.items():
        t = log.t_s
        c = com_trace(log) * 1000.0
        eul = np.degrees(log["euler_rad"])
        p = log["p_W"] - log["p_W"][0]
        for i, (lbl, series) in enumerate(zip(("c_x", "c_y", "c_z"), c.T, strict=True)):
            ax[i, 0].plot(t, series, color=colors[name], label=labels[name])
            ax[i, 0].set_ylabel(f"{lbl} [mm]")
        for i, (lbl, series) in enumerate(
            zip(("pitch", "roll", "yaw"), (eul[:, 1], eul[:, 0], eul[:, 2] - eul[0, 2]), strict=True)
        ):
            ax[i, 1].plot(t, series, color=colors[name], label=labels[name])
            ax[i, 1].set_ylabel(f"{lbl} [deg]")
        for i, lbl in enumerate(("p_x", "p_y", "p_z")):
            ax[i, 2].plot(t, p[:, i], color=colors[name], label=labels[name])
            ax[i, 2].set_ylabel(f"{lbl} [m]")
    for a in ax[-1]:
        a.set_xlabel("time [s]")
    for a in ax.flat:
        a.grid(True, alpha=0.3)
    ax[0, 1].legend(loc="upper right")
    ax[0, 0].set_title("CoM shift (body frame)")
    ax[0, 1].set_title("attitude")
    ax[0, 2].set_title("position of O'")
    fig.suptitle("Control validation in the simulated test rig: DJI only (blue) vs proposed (red)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def table(results: dict[str, dict[str, float]]) -> str:
    names = ("theta[deg]", "phi[deg]", "psi[deg]", "p_x[m]", "p_y[m]", "p_z[m]")
    widths = (11, 9, 9, 8, 8, 8)
    head = f"{'RMS errors':12s} " + " ".join(f"{n:>{w}s}" for n, w in zip(names, widths, strict=True))
    rows = [head, "-" * len(head)]
    for name in ("dji", "proposed", "ratio"):
        r = results[name]
        fmt = (
            "{:11.4f} {:9.4f} {:9.4f} {:8.4f} {:8.4f} {:8.4f}"
            if name != "ratio"
            else ("{:11.3f} {:9.3f} {:9.3f} {:8.3f} {:8.3f} {:8.3f}")
        )
        rows.append(f"{name:12s} " + fmt.format(*(r[k] for k in METRICS)))
    return "\n".join(rows)


def validate(
    *,
    fast: bool = False,
    seed: int = 0,
    out_dir: Path | None = Path("runs/validation"),
    progress: bool = False,
) -> dict[str, Any]:
    """Run both controllers, write the figure, JSON and logs under ``out_dir``; return the summary."""
    seq = Sequence(0.25 if fast else 1.0)
    t0 = time.perf_counter()
    logs: dict[str, RunLog] = {}
    results: dict[str, dict[str, float]] = {}
    modes: tuple[BaseMode, ...] = ("dji", "proposed")
    for mode in modes:
        path = out_dir / f"{mode}.mcap" if out_dir is not None else None
        log, _ = run_controller(mode, seq, seed=seed, log_path=path, progress=progress)
        logs[mode] = log
        results[mode] = rms_metrics(log)
    wall = time.perf_counter() - t0
    results["ratio"] = {k: results["proposed"][k] / max(results["dji"][k], 1e-12) for k in METRICS}
    summary: dict[str, Any] = {
        "dji": results["dji"],
        "proposed": results["proposed"],
        "ratio": results["ratio"],
        "sim_seconds": 2 * (seq.duration_s + SETTLE_S),
        "wall_seconds": wall,
        "real_time_factor": 2 * (seq.duration_s + SETTLE_S) / wall,
        "fast": fast,
        "seed": seed,
        "paper_real_robot": {
            "dji": {
                "theta_deg": 2.0367,
                "phi_deg": 0.6338,
                "psi_deg": 1.2343,
                "px_m": 0.0190,
                "py_m": 0.0082,
                "pz_m": 0.0800,
            },
            "proposed": {
                "theta_deg": 1.3218,
                "phi_deg": 0.4986,
                "psi_deg": 1.1114,
                "px_m": 0.0130,
                "py_m": 0.0074,
                "pz_m": 0.0799,
            },
        },
    }
    if out_dir is not None:
        plot(logs, out_dir / "validation.png")
        summary["figure"] = str(out_dir / "validation.png")
        summary["logs"] = [str(out_dir / "dji.mcap"), str(out_dir / "proposed.mcap")]
        (out_dir / "validation.json").write_text(json.dumps(summary, indent=2))
    return summary


def sweep_table(result: dict[str, Any]) -> str:
    """The model-error sweep as text, one line per case."""
    lines = [
        f"model-error sweep: controller's mass, CoM and b_Phi each off by +-{100 * result['error']:.0f} %",
        f"  DJI-only pitch RMS {result['dji']['theta_deg']:.4f} deg",
    ]
    for c in result["cases"]:
        lines.append(
            f"  mass x{c['mass_scale']:.2f}  CoM x{c['com_scale']:.2f}  b_Phi x{c['rate_gain_scale']:.2f}  "
            f"pitch RMS {c['theta_deg']:.4f} deg  ratio {c['pitch_ratio']:.3f}  "
            f"{'beats' if c['beats_baseline'] else 'DOES NOT beat'} the baseline"
        )
    lines.append(
        f"  all cases beat the baseline: {result['all_beat_baseline']}  "
        f"(worst pitch ratio {result['worst_pitch_ratio']:.3f})"
    )
    return "\n".join(lines)


def plot_sweep(result: dict[str, Any], path: Path) -> None:
    """One bar per case: the pitch RMS ratio to DJI alone (below 1: the controller still wins)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases = result["cases"]
    labels = [f"m x{c['mass_scale']:.1f}\nc x{c['com_scale']:.1f}\nb x{c['rate_gain_scale']:.1f}" for c in cases]
    ratios = [c["pitch_ratio"] for c in cases]
    fig, ax = plt.subplots(figsize=(10, 4.5))
    ax.bar(range(len(cases)), ratios, color=["tab:red" if r < 1.0 else "tab:gray" for r in ratios])
    ax.axhline(1.0, color="tab:blue", linestyle="--", label="DJI only")
    ax.set_xticks(range(len(cases)), labels, fontsize=8)
    ax.set_ylabel("pitch RMS, proposed / DJI only")
    ax.set_title(
        f"Model-error sweep: the controller's mass (m), CoM (c) and b_Phi (b) off by +-{100 * result['error']:.0f} %"
    )
    ax.legend(loc="upper right")
    ax.grid(True, axis="y", alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def sweep(
    *, fast: bool = True, seed: int = 0, error: float = 0.2, progress: bool = False, out_dir: Path | None = None
) -> dict[str, Any]:
    """Proposed controller with its mass, CoM and b_Phi wrong by +-error, against the nominal baseline.

    With ``out_dir`` the table (``sweep.txt``), the JSON (``sweep.json``) and a figure
    (``sweep.png``) are written there."""
    if not (math.isfinite(error) and 0.0 < error < 1.0):
        raise ValueError(f"--error must be in (0, 1), got {error}")
    seq = Sequence(0.25 if fast else 1.0)
    base_log, _ = run_controller("dji", seq, seed=seed, progress=progress)
    dji = rms_metrics(base_log)
    cases = []
    lo, hi = 1.0 - error, 1.0 + error
    grid = [(m, c, b) for m in (lo, hi) for c in (lo, hi) for b in (lo, hi)]
    for m, c, b in grid:
        sim_model = ControllerModel.nominal(DEFAULT_ROBOT).with_error(mass_scale=m, com_scale=c)
        base = DEFAULT_CONTROL.base
        gains = (base.rate_gain_nms_rad[0] * b, base.rate_gain_nms_rad[1] * b)
        control = replace(DEFAULT_CONTROL, base=replace(base, rate_gain_nms_rad=gains))
        log, _ = run_controller("proposed", seq, seed=seed, model=sim_model, control=control, progress=progress)
        r = rms_metrics(log)
        cases.append(
            {
                "mass_scale": m,
                "com_scale": c,
                "rate_gain_scale": b,
                **r,
                "pitch_ratio": r["theta_deg"] / dji["theta_deg"],
                "beats_baseline": r["theta_deg"] < dji["theta_deg"],
            }
        )
    result: dict[str, Any] = {
        "error": error,
        "fast": fast,
        "dji": dji,
        "cases": cases,
        "all_beat_baseline": all(c["beats_baseline"] for c in cases),
        "worst_pitch_ratio": max(c["pitch_ratio"] for c in cases),
    }
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        plot_sweep(result, out_dir / "sweep.png")
        (out_dir / "sweep.txt").write_text(sweep_table(result) + "\n")
        result["figure"] = str(out_dir / "sweep.png")
        result["table"] = str(out_dir / "sweep.txt")
        (out_dir / "sweep.json").write_text(json.dumps(result, indent=2))
    return result
