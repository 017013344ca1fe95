"""The validation's two studies beyond its table: the model-error sweep (:func:`sweep`: the
controller's mass, CoM and b_Phi off by up to 20 %: does it still beat DJI?) and the sensitivity
of the model-based rows to what the DJI row cannot identify (:func:`sensitivity`), each with its
table and figure."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from samavatar.control.base import BASE_MODES, BaseMode
from samavatar.experiments.validation import (
    DEFAULT_WORLD,
    METRICS,
    PAPER,
    Flight,
    com_error_B,
    default_jobs,
    flight_seeds,
    fly_all,
    ratio_stats,
    statistics,
)
from samavatar.sim.realism import WorldSpec, load_world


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
    *,
    fast: bool = True,
    seed: int = 0,
    error: float = 0.2,
    world: WorldSpec | str = DEFAULT_WORLD,
    flights: int = 1,
    jobs: int | None = None,
    progress: bool = False,
    out_dir: Path | None = None,
) -> dict[str, Any]:
    """Proposed controller with its mass, CoM and b_Phi wrong by +-error, against the nominal
    DJI baseline; each case (and the baseline) flies ``flights`` flights.

    With ``out_dir`` the table (``sweep.txt``), the JSON (``sweep.json``) and a figure
    (``sweep.png``) are written there."""
    if not (math.isfinite(error) and 0.0 < error < 1.0):
        raise ValueError(f"--error must be in (0, 1), got {error}")
    spec = load_world(world) if isinstance(world, str) else world
    scale = 0.25 if fast else 1.0
    lo, hi = 1.0 - error, 1.0 + error
    grid = [(m, c, b) for m in (lo, hi) for c in (lo, hi) for b in (lo, hi)]
    plan = [Flight("dji", sd, scale, spec) for sd in flight_seeds(seed, "dji", flights)]
    for m, c, b in grid:
        plan += [
            Flight("proposed", sd, scale, spec, mass_scale=m, com_scale=c, rate_gain_scale=b)
            for sd in flight_seeds(seed, "proposed", flights)
        ]
    rows = fly_all(plan, jobs=jobs if jobs is not None else default_jobs(), progress=progress, label="sweep")
    dji, _ = statistics(rows[:flights])
    cases = []
    for i, (m, c, b) in enumerate(grid):
        r, _ = statistics(rows[flights * (i + 1) : flights * (i + 2)])
        cases.append(
            {
                "mass_scale": m,
                "com_scale": c,
                "rate_gain_scale": b,
                **{k: r[k] for k in METRICS},
                "pitch_ratio": r["theta_deg"] / dji["theta_deg"],
                "beats_baseline": r["theta_deg"] < dji["theta_deg"],
            }
        )
    result: dict[str, Any] = {
        "world": spec.name,
        "error": error,
        "fast": fast,
        "flights": flights,
        "dji": {k: dji[k] for k in METRICS},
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


@dataclass(frozen=True)
class Case:
    """One variant of the sensitivity study: what the DJI row cannot tell."""

    name: str
    what: str
    known_com_fraction: float = 0.0
    rate_gain_scale: float = 1.0
    world_changes: dict[str, Any] = field(default_factory=dict)


SENSITIVITY_CASES = (
    Case("as calibrated", "the world as calibrated; the controller flies its CAD model"),
    Case("knows half the CoM error", "the controller's CoM model corrected by half the build error", 0.5),
    Case("knows the CoM error", "the controller's CoM model corrected by the whole build error", 1.0),
    Case("b_Phi model -50 %", "the controller's copy of the A3's rate gain is half the true one", rate_gain_scale=0.5),
    Case("b_Phi model +50 %", "the controller's copy of the A3's rate gain is 1.5 x the true one", rate_gain_scale=1.5),
    Case(
        "A3 inner loop PI (1 /s)",
        "the A3's rate loop integrates (ki = 1 /s): the DJI baseline changes too",
        world_changes={"inner_loop": "pi", "inner_integral_gain_1_s": 1.0},
    ),
)


def sensitivity(
    *,
    fast: bool = False,
    seed: int = 0,
    world: WorldSpec | str = DEFAULT_WORLD,
    flights: int | None = None,
    jobs: int | None = None,
    cases: tuple[Case, ...] = SENSITIVITY_CASES,
    modes: tuple[BaseMode, ...] = ("proposed", "whole-body"),
    progress: bool = False,
    out_dir: Path | None = None,
) -> dict[str, Any]:
    """How the model-based rows move with what the DJI row cannot identify: pitch (and every
    axis) ratio controller / DJI per case and per controller in ``modes``, mean and spread over
    ``flights`` flights each. Per case, ``ratios`` holds every mode's ratio under its name and
    ``ratio`` is the first mode's (the proposed law's)."""
    spec = load_world(world) if isinstance(world, str) else world
    n = flights if flights is not None else (2 if fast else 6)
    scale = 0.25 if fast else 1.0
    if not modes or any(m not in BASE_MODES or m == "dji" for m in modes):
        raise ValueError(f"modes must be model-based controllers (proposed, whole-body), got {modes!r}")
    plan: list[Flight] = []
    index: list[tuple[int, str, str]] = []
    worlds: dict[str, WorldSpec] = {}
    for ci, c in enumerate(cases):
        w = spec.with_imperfections(**c.world_changes) if c.world_changes else spec
        key = repr(sorted(c.world_changes.items()))
        if key not in worlds:  # one DJI baseline per distinct world
            worlds[key] = w
            plan += [Flight("dji", sd, scale, w) for sd in flight_seeds(seed, "dji", n)]
            index += [(-1, key, "dji")] * n
        for mode in modes:
            plan += [
                Flight(mode, sd, scale, w, known_com_fraction=c.known_com_fraction, rate_gain_scale=c.rate_gain_scale)
                for sd in flight_seeds(seed, mode, n)
            ]
            index += [(ci, key, mode)] * n
    rows = fly_all(plan, jobs=jobs if jobs is not None else default_jobs(), progress=progress, label="sensitivity")
    baselines = {
        key: statistics([r for (ci, k, _), r in zip(index, rows, strict=True) if ci == -1 and k == key])
        for key in worlds
    }
    out_cases = []
    for ci, c in enumerate(cases):
        key = repr(sorted(c.world_changes.items()))
        dji, dji_sd = baselines[key]
        entry: dict[str, Any] = {"case": c.name, "what": c.what, "dji": {k: dji[k] for k in METRICS}, "ratios": {}}
        for mode in modes:
            m, m_sd = statistics([r for (i, _, md), r in zip(index, rows, strict=True) if i == ci and md == mode])
            ratio, ratio_sd = ratio_stats(m, m_sd, dji, dji_sd)
            name = mode.replace("-", "_")
            entry[name] = {k: m[k] for k in METRICS}
            entry["ratios"][name] = {"ratio": ratio, "ratio_sd": ratio_sd}
        first = entry["ratios"][modes[0].replace("-", "_")]
        entry["ratio"], entry["ratio_sd"] = first["ratio"], first["ratio_sd"]
        out_cases.append(entry)
    result: dict[str, Any] = {
        "world": spec.name,
        "flights": n,
        "fast": fast,
        "modes": [m.replace("-", "_") for m in modes],
        "com_error_B_m": [float(x) for x in com_error_B(spec)],
        "cases": out_cases,
        "paper_pitch_ratio": PAPER["proposed"]["theta_deg"] / PAPER["dji"]["theta_deg"],
    }
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "sensitivity.json").write_text(json.dumps(result, indent=2))
        (out_dir / "sensitivity.txt").write_text(sensitivity_table(result) + "\n")
        plot_sensitivity(result, out_dir / "sensitivity.png")
        result["figure"] = str(out_dir / "sensitivity.png")
    return result


def sensitivity_table(result: dict[str, Any]) -> str:
    c = result["com_error_B_m"]
    lines = [
        f"sensitivity of the model-based rows (world {result['world']}, {result['flights']} flights per row; "
        f"build CoM error {1000 * c[0]:+.1f} / {1000 * c[1]:+.1f} / {1000 * c[2]:+.1f} mm)",
        f"{'case':28s} {'controller':11s} {'DJI theta':>10s} {'theta':>7s} "
        f"{'pitch ratio':>16s} {'roll ratio':>16s} {'yaw ratio':>16s}",
    ]
    for r in result["cases"]:
        for m in result["modes"]:
            rr = r["ratios"][m]
            cells = [f"{rr['ratio'][k]:.3f} +-{rr['ratio_sd'][k]:.3f}" for k in ("theta_deg", "phi_deg", "psi_deg")]
            lines.append(
                f"{r['case']:28s} {m.replace('_', '-'):11s} {r['dji']['theta_deg']:10.3f} {r[m]['theta_deg']:7.3f} "
                + " ".join(f"{x:>16s}" for x in cells)
            )
    lines.append(f"paper (real robot): pitch ratio {result['paper_pitch_ratio']:.3f}")
    return "\n".join(lines)


def plot_sensitivity(result: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases, modes = result["cases"], result["modes"]
    fig, axes = plt.subplots(len(modes), 1, figsize=(10, 3.6 * len(modes)), sharex=True, squeeze=False)
    x = np.arange(len(cases))
    for ax, m in zip(axes[:, 0], modes, strict=True):
        for j, (k, lbl) in enumerate((("theta_deg", "pitch"), ("phi_deg", "roll"), ("psi_deg", "yaw"))):
            ax.bar(
                x + (j - 1) * 0.27,
                [c["ratios"][m]["ratio"][k] for c in cases],
                0.27,
                yerr=[c["ratios"][m]["ratio_sd"][k] for c in cases],
                label=lbl,
                capsize=3,
            )
        ax.axhline(1.0, color="k", linestyle="--", linewidth=1, label="DJI only")
        ax.axhline(result["paper_pitch_ratio"], color="tab:red", linestyle=":", label="paper's pitch ratio")
        ax.set_ylabel(f"RMS ratio, {m.replace('_', '-')} / DJI")
        ax.legend(fontsize=8, ncol=5)
        ax.grid(True, axis="y", alpha=0.3)
    axes[-1, 0].set_xticks(x, [c["case"] for c in cases], fontsize=8, rotation=15)
    n = result["flights"]
    axes[0, 0].set_title(f"What the DJI row cannot identify (world {result['world']}, {n} flights per bar)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
