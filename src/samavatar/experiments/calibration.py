"""Calibrate a simulated world against the real rig, the way a team would with the real robot.

Only the DJI baseline flies (it is what the paper measured without the proposed law), in
the experiments a team would run on the rig:

1. **hover, arms still** (noise floor): attitude and position spread about their means;
2. **static tilt test** (true CoM): the mean pitch held at two still poses; the CAD's CoM
   shift between them gives the tilt stiffness, the tilt at home then the CoM error;
3. **load cell against m_c g** (compensation mismatch): the rope's mean force at hover;
4. **inner-loop step response**: a 2 deg pitch step in angle mode; rise time, overshoot and
   whether the steady error shrinks (an integrator);
5. **the validation sequence** (Table IV): the RMS figures of the DJI row, over
   ``flights`` independent flights.

The world's free parameters are fitted so that 5. reproduces the paper's DJI row; each has
one figure it mostly decides (the roll noise torque the roll RMS, the CoM error the pitch
RMS, the yaw torque the yaw RMS, the horizontal force noise p_x and p_y, the counterweight
error p_z). The fit is a per-parameter secant iteration on a fixed set of flight seeds
(common random numbers): deterministic, so a clean run reproduces the shipped world. The
other figures of the world are priors with their reasons (in the file's provenance).
Experiments 1-4 then run in the fitted world and are reported beside what they should find.
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from samavatar.control.base import BaseController, BaseReferences, ControllerModel
from samavatar.experiments.validation import (
    METRICS,
    PAPER,
    Flight,
    com_error_B,
    default_jobs,
    flight_seeds,
    fly_all,
    statistics,
)
from samavatar.interfaces import Command
from samavatar.kinematics import mirror_arm_q
from samavatar.mass import MassModel
from samavatar.params import DEFAULT_ROBOT, POSES
from samavatar.sim.realism import WORLDS_DIR, Imperfections, WorldSpec, load_world
from samavatar.sim.simulator import Simulator
from samavatar.tendons import motors_from_joints

# parameter -> the DJI figure it mostly decides, and how the figure grows with it
FIT: dict[str, str] = {
    "turbulence_torque_roll_nm": "phi_deg",
    "com_offset_x_m": "theta_deg",
    "turbulence_torque_yaw_nm": "psi_deg",
    "turbulence_force_x_n": "px_m",
    "counterweight_error_kg": "pz_m",
}
# Tied figures: the hexacopter is near-symmetric in roll and pitch, and the room's flow has no
# preferred horizontal direction. p_y is then a prediction: it follows the roll (the body pivots
# about the rope's attachment, 0.8 m above O'), which leaves the y force too weak a handle to fit.
TIED = {"turbulence_torque_pitch_nm": "turbulence_torque_roll_nm", "turbulence_force_y_n": "turbulence_force_x_n"}
PREDICTED = tuple(k for k in METRICS if k not in FIT.values())
TOLERANCE = 0.03  # every fitted figure within 3 % of its target
MAX_ITERATIONS = 10

# The priors: figures the DJI row cannot fit, each a defensible value with its reason.
PRIORS: dict[str, tuple[Any, str]] = {
    "build_seed": (1, "one robot: the build errors below are drawn once"),
    "airframe_mass_sd_kg": (0.1, "an M600 Pro with cabling weighs within ~1 % of its CAD mass"),
    "com_offset_y_m": (0.0, "the airframe is built symmetric about its x-z plane; the scatter below covers y"),
    "com_sd_m": (0.003, "batteries and cabling sit within a few millimetres of their CAD places"),
    "inertia_sd_frac": (0.05, "the airframe inertia is a CAD estimate: +-5 %"),
    "rotor_gain_sd_frac": (0.02, "propeller and ESC tolerances: rotors of one type differ by ~2 % in thrust"),
    "rotor_time_constant_s": (0.05, "21-inch props on 6010 motors: the slow end of 0.0125-0.05 s in other simulators"),
    "guide_friction_n": (2.0, "a counterweight on a linear guide with two pulley bearings: ~1 % of its weight"),
    "tether_timeconst_s": (0.004, "Dyneema rope: stiff; the pulleys' give dominates"),
    "thrust_noise_frac": (0.02, "blade-passage and inflow fluctuation of a few percent, white before the motor lag"),
    "turbulence_force_z_n": (0.3, "a tenth of the horizontal: the rope and counterweight damp the vertical"),
    "turbulence_tau_s": (1.0, "room-scale recirculation: eddies of a few metres at a few metres per second"),
    "downwash_cda_m2": (0.01, "a hand (9 x 8 cm palm with fingers) and its wrist, drag coefficient ~1"),
    "ahrs_bias_sd_rad": (math.radians(0.2), "A3 attitude estimate: a few tenths of a degree after calibration"),
    "ahrs_drift_rad_sqrt_s": (math.radians(0.01), "slow drift of that bias over a flight"),
    "gyro_bias_sd_rad_s": (0.002, "MEMS gyro bias left after the start-up calibration: ~0.1 deg/s"),
    "mocap_jitter_s": (0.001, "Optitrack over Ethernet to the onboard computer: about a millisecond of jitter"),
    "mocap_dropout": (0.005, "markers occluded by the arms now and then: 0.5 % of samples lost"),
    "inner_loop": ("p", "the paper's law assumes the A3's rate loop is M = b_Phi (dPhi_d - dPhi)"),
    "inner_moment_time_constant_s": (0.0, "no separate moment lag: the 50 ms motor lag is the bandwidth"),
    "inner_max_rate_rad_s": (2.6, "DJI SDK limit of 150 deg/s on the rate demand"),
    "sdk_rate_hz": (50.0, "the authors send setpoints at 50 Hz (flight_control_setpoint_generic)"),
    "sdk_latency_s": (0.02, "serial link to the A3 and its scheduling: ~20 ms"),
}
START: dict[str, float] = {  # where the fit starts (a clean run always starts here): near an earlier fit
    "turbulence_torque_roll_nm": 2.3,
    "com_offset_x_m": 0.033,
    "turbulence_torque_yaw_nm": 0.31,
    "turbulence_force_x_n": 3.0,
    "counterweight_error_kg": 1.1,
}
LIMITS: dict[str, tuple[float, float]] = {
    "turbulence_torque_roll_nm": (0.0, 20.0),
    "com_offset_x_m": (-0.1, 0.1),
    "turbulence_torque_yaw_nm": (0.0, 10.0),
    "turbulence_force_x_n": (0.0, 10.0),
    "counterweight_error_kg": (-3.0, 3.0),
}


@dataclass(frozen=True)
class Settings:
    fast: bool = False
    flights: int = 6
    seed: int = 1000  # the fit's fixed flight seeds (kept apart from validate's)
    max_iterations: int = MAX_ITERATIONS
    tolerance: float = TOLERANCE

    @property
    def time_scale(self) -> float:
        return 0.25 if self.fast else 1.0


def prior_world(name: str = "paper-rig", version: int = 1) -> WorldSpec:
    """The world before the fit: priors plus the fit's starting values."""
    kwargs: dict[str, Any] = {k: v for k, (v, _) in PRIORS.items()}
    kwargs.update(START)
    for tied, src in TIED.items():
        kwargs[tied] = kwargs[src]
    return WorldSpec(name=name, version=version, imperfections=Imperfections(**kwargs))


def _with(world: WorldSpec, values: dict[str, float]) -> WorldSpec:
    v = dict(values)
    for tied, src in TIED.items():
        v[tied] = v[src]
    return world.with_imperfections(**v)


def dji_row(world: WorldSpec, s: Settings, jobs: int, progress: bool, label: str) -> dict[str, float]:
    """Mean DJI figures of the validation sequence over the fit's flights."""
    plan = [Flight("dji", sd, s.time_scale, world) for sd in flight_seeds(s.seed, "dji", s.flights)]
    rows = fly_all(plan, jobs=jobs, progress=progress, label=label)
    mean, _ = statistics(rows, METRICS)
    return mean


def fit(
    s: Settings, *, start: WorldSpec | None = None, jobs: int = 1, progress: bool = False
) -> tuple[WorldSpec, list[dict[str, Any]]]:
    """Broyden's method on the relative residuals of the DJI row; returns the world and the history.

    The figures are coupled (a roll torque also moves p_y, the CoM error also p_x), so the
    Jacobian starts diagonal (each figure proportional to its parameter) and learns the
    couplings from every step (rank-one updates), in parameters scaled by their starting size."""
    world = start or prior_world()
    target = PAPER["dji"]
    keys = list(FIT)
    scale = np.array([abs(START[k]) for k in keys])
    u = np.array([float(getattr(world.imperfections, k)) for k in keys]) / scale
    lo = np.array([LIMITS[k][0] for k in keys]) / scale
    hi = np.array([LIMITS[k][1] for k in keys]) / scale

    def evaluate(u: np.ndarray, it: int) -> tuple[dict[str, float], np.ndarray]:
        x = {k: float(v) for k, v in zip(keys, u * scale, strict=True)}
        y = dji_row(_with(world, x), s, jobs, progress, f"calibrate: fit {it + 1}")
        return y, np.array([y[FIT[k]] / target[FIT[k]] - 1.0 for k in keys])

    history: list[dict[str, Any]] = []
    J = np.zeros((len(keys), len(keys)))
    r_prev: np.ndarray | None = None
    du: np.ndarray | None = None
    for it in range(s.max_iterations):
        y, r = evaluate(u, it)
        res = {k: y[k] / target[k] - 1.0 for k in METRICS}
        history.append(
            {
                "iteration": it + 1,
                "parameters": dict(zip(keys, (u * scale).tolist(), strict=True)),
                "dji": y,
                "residual": res,
            }
        )
        if progress:
            sys.stderr.write(
                f"calibrate: fit {it + 1}: " + ", ".join(f"{k} {100 * v:+.1f} %" for k, v in res.items()) + "\n"
            )
        if all(abs(res[FIT[k]]) <= s.tolerance for k in keys):
            break
        if r_prev is None or du is None:
            # each figure proportional to its parameter: d r_k / d u_k = (1 + r_k) / u_k
            J = np.diag([(1.0 + rk) / uk if uk != 0.0 else 1.0 for rk, uk in zip(r, u, strict=True)])
        else:
            dr = r - r_prev
            J = J + np.outer(dr - J @ du, du) / float(du @ du)
        try:
            step = -np.linalg.solve(J, r)
        except np.linalg.LinAlgError:
            step = -r
        # at most a doubling (or halving) of each parameter per step: the figures are noisy and coupled
        cap = np.maximum(np.abs(u), 0.5)
        step = np.clip(step, -cap, cap)
        u_new = np.clip(u + step, lo, hi)
        du = u_new - u
        r_prev = r
        u = u_new
    x = {k: float(v) for k, v in zip(keys, u * scale, strict=True)}
    return _with(world, x), history


# ------------------------------------------------------------------ experiments 1-4


def _motors_for(q_left: np.ndarray) -> Command:
    r = DEFAULT_ROBOT.arm.tendons.ratio
    q_right = mirror_arm_q(q_left)
    return Command(
        left_arm_motors_rad=motors_from_joints(q_left, r), right_arm_motors_rad=motors_from_joints(q_right, r)
    )


def _hold(
    world: WorldSpec, seed: int, segments: list[tuple[float, np.ndarray, float]]
) -> tuple[Simulator, list[dict[str, np.ndarray]]]:
    """DJI angle mode with altitude and yaw held; each segment (seconds, left-arm joints, pitch
    reference [rad]) is recorded (the first second of each is left to settle)."""
    sim = Simulator("rig", seed=seed, spec=world)
    model = ControllerModel.nominal(sim.cad, sim.cad_tether_force_n)
    base = BaseController(model, "dji")
    state = sim.state()
    z0 = float(state.p_W[2])
    out = []
    for duration, q_left, pitch in segments:
        arms = _motors_for(q_left)
        rec: dict[str, list[Any]] = {"t": [], "euler": [], "p": [], "tension": []}
        for _ in range(round(duration / sim.control_dt)):
            cmd = base(state, BaseReferences(z_m=z0, psi_rad=0.0, pitch_rad=pitch))
            state = sim.step(replace(arms, autopilot=cmd))
            rec["t"].append(state.t_s)
            rec["euler"].append(state.euler_rad)
            rec["p"].append(state.p_W)
            rec["tension"].append(state.tether_tension_n)
        out.append({k: np.array(v) for k, v in rec.items()})
    return sim, out


def experiments(world: WorldSpec, s: Settings, seed: int = 2000) -> dict[str, Any]:
    """Experiments 1-4 in ``world``, with what each should find (the world's truth) beside it."""
    scale = 0.25 if s.fast else 1.0
    home = np.array(POSES["home"][:5])
    reach = np.array([0.0, 1.3, -0.4, 1.0, 0.0])
    # long holds: the tilt of a millimetre of CoM (~0.07 deg) must stand out of ~1 deg of noise
    hover_s, pose_s = 40.0 * scale, 40.0 * scale
    _, (hover, pose_a, pose_b) = _hold(world, seed, [(hover_s, home, 0.0), (pose_s, home, 0.0), (pose_s, reach, 0.0)])
    settle = 100  # first second of each segment
    h = hover["euler"][settle:]
    hp = hover["p"][settle:]
    noise = {
        "phi_deg": float(np.degrees(np.std(h[:, 0]))),
        "theta_deg": float(np.degrees(np.std(h[:, 1]))),
        "psi_deg": float(np.degrees(np.std(h[:, 2]))),
        "px_m": float(np.std(hp[:, 0])),
        "py_m": float(np.std(hp[:, 1])),
        "pz_m": float(np.std(hp[:, 2])),
    }
    # static tilt: kappa = m g dc_x(CAD) / d theta; CoM error = kappa theta_home / (m g) - c_x(CAD)
    mm = MassModel(DEFAULT_ROBOT)
    q_home = np.array(POSES["home"])
    q_reach = np.concatenate([reach, mirror_arm_q(reach), [0.0, 0.0]])
    c_a, c_b = mm.evaluate(q_home).com_B, mm.evaluate(q_reach).com_B
    th_a = float(np.mean(pose_a["euler"][settle:, 1]))
    th_b = float(np.mean(pose_b["euler"][settle:, 1]))
    mg = mm.mass_kg * DEFAULT_ROBOT.g
    # a CoM at +x pitches the nose down, positive pitch in FLU: theta = m g c_x / kappa
    kappa = mg * (c_b[0] - c_a[0]) / (th_b - th_a) if th_b != th_a else math.nan
    com_x_est = kappa * th_a / mg - c_a[0]
    truth_c = com_error_B(world)
    # load cell
    m_c = DEFAULT_ROBOT.compensation.counterweight_kg
    cw_est = (
        float(np.mean(hover["tension"][settle:])) / DEFAULT_ROBOT.g / DEFAULT_ROBOT.compensation.adjuster_ratio - m_c
    )
    # step response: +5 deg pitch for 3 s, back for 3 s, repeated; the ensemble average
    step = math.radians(5.0)
    repeats = 2 if s.fast else 6
    segs: list[tuple[float, np.ndarray, float]] = [(2.0, home, 0.0)]
    for _ in range(repeats):
        segs += [(3.0, home, step), (3.0, home, 0.0)]
    _, recs = _hold(world, seed + 1, segs)
    fracs = []
    for k in range(repeats):
        before, up = recs[2 * k], recs[2 * k + 1]
        base_th = float(np.mean(before["euler"][-100:, 1]))
        fracs.append((up["euler"][:, 1] - base_th) / step)
    frac = np.mean(fracs, axis=0)
    t = recs[1]["t"] - recs[1]["t"][0]

    def first(cond: np.ndarray) -> float:
        idx = np.flatnonzero(cond)
        return float(t[idx[0]]) if len(idx) else math.nan

    err_1s = 1.0 - float(np.mean(frac[(t > 0.8) & (t < 1.2)]))
    err_3s = 1.0 - float(np.mean(frac[t > 2.6]))
    return {
        "hover_noise_floor": noise,
        "static_tilt": {
            "pitch_home_deg": math.degrees(th_a),
            "pitch_reach_deg": math.degrees(th_b),
            "tilt_stiffness_nm_rad": kappa,
            "com_error_x_m": com_x_est,
            "truth_com_error_x_m": float(truth_c[0]),
        },
        "load_cell": {
            "mean_force_n": float(np.mean(hover["tension"][settle:])),
            "counterweight_error_kg": cw_est,
            "truth_counterweight_error_kg": world.imperfections.counterweight_error_kg,
        },
        "step_response": {
            "step_deg": 5.0,
            "repeats": repeats,
            "rise_10_90_s": first(frac >= 0.9) - first(frac >= 0.1),
            "overshoot": max(0.0, float(np.max(frac)) - 1.0),
            "steady_error_1s": err_1s,
            "steady_error_3s": err_3s,
            "integrates": bool(err_3s < 0.5 * err_1s) if err_1s > 0.02 else False,
            "truth_inner_loop": world.imperfections.inner_loop,
        },
    }


# ------------------------------------------------------------------------ the run


def calibrate(
    *,
    fast: bool = False,
    flights: int | None = None,
    jobs: int | None = None,
    out: Path | None = Path("runs/calibration"),
    write: Path | None = None,
    progress: bool = False,
) -> dict[str, Any]:
    """Fit the ``paper-rig`` world from its priors; report the fit and experiments 1-4.

    The fitted world goes to ``out/paper-rig.toml`` (and to ``write`` if given, e.g. the
    shipped ``sim/worlds/paper-rig.toml``)."""
    s = Settings(fast=fast, flights=flights if flights is not None else (2 if fast else 6))
    if fast:
        s = replace(s, max_iterations=3)
    j = jobs if jobs is not None else default_jobs()
    t0 = time.perf_counter()
    fitted, history = fit(s, jobs=j, progress=progress)
    last = history[-1]
    converged = all(abs(last["residual"][f]) <= s.tolerance for f in FIT.values())
    cmd = "samavatar calibrate" + (" --fast" if fast else "") + (f" --flights {flights}" if flights else "")
    provenance = [
        ("made_by", cmd),
        (
            "method",
            f"DJI baseline only; {s.flights} flights of the validation sequence per iteration on fixed seeds "
            f"(from {s.seed}); per-parameter secant on the paper's Table IV DJI row, "
            f"tolerance {100 * s.tolerance:.0f} %",
        ),
        ("fitted", ", ".join(f"{k} <- {v}" for k, v in FIT.items())),
        ("tied", ", ".join(f"{k} = {v}" for k, v in TIED.items())),
        ("predicted", ", ".join(PREDICTED) + " (not fitted: it follows the roll)"),
        ("converged", f"{converged} after {len(history)} iterations"),
        ("residuals", ", ".join(f"{k} {100 * r:+.1f} %" for k, r in last["residual"].items())),
    ]
    provenance += [(f"prior.{k}", f"{v}: {why}") for k, (v, why) in PRIORS.items()]
    fitted = replace(
        fitted,
        description=(
            "The simulated rig calibrated to the real one: build errors, compensation mismatch, friction, "
            "turbulence, downwash, sensor biases, the SDK's command path; fitted to the DJI row of the paper's "
            "Table IV (samavatar calibrate)."
        ),
        provenance=tuple(provenance),
    )
    if progress:
        sys.stderr.write("calibrate: identification experiments in the fitted world\n")
    exps = experiments(fitted, s)
    wall = time.perf_counter() - t0
    shipped = load_world("paper-rig") if (WORLDS_DIR / "paper-rig.toml").is_file() else None
    fitted_values = {k: float(getattr(fitted.imperfections, k)) for k in FIT}
    report: dict[str, Any] = {
        "world": fitted.name,
        "fast": fast,
        "flights": s.flights,
        "iterations": len(history),
        "converged": converged,
        "tolerance": s.tolerance,
        "target": PAPER["dji"],
        "fitted_figures": last["dji"],
        "residual": last["residual"],
        "parameters": fitted_values,
        "priors": {k: v for k, (v, _) in PRIORS.items()},
        "history": history,
        "experiments": exps,
        "wall_seconds": wall,
    }
    if shipped is not None:
        ship = {k: float(getattr(shipped.imperfections, k)) for k in FIT}
        rel = {k: _rel(fitted_values[k], ship[k]) for k in FIT}
        report["shipped"] = ship
        report["shipped_difference"] = rel
        report["reproduces_shipped"] = all(abs(v) <= s.tolerance for v in rel.values()) and all(
            getattr(shipped.imperfections, f.name) == getattr(fitted.imperfections, f.name)
            for f in fields(Imperfections)
            if f.name not in FIT and f.name not in TIED
        )
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        fitted.save(out / "paper-rig.toml")
        (out / "calibration.json").write_text(json.dumps(report, indent=2))
        plot_fit(report, out / "calibration.png")
        report["world_file"] = str(out / "paper-rig.toml")
        report["figure"] = str(out / "calibration.png")
    if write is not None:
        fitted.save(write)
        report["written"] = str(write)
    return report


def _rel(a: float, b: float) -> float:
    scale = max(abs(a), abs(b))
    return 0.0 if scale == 0.0 else (a - b) / scale


def report_text(r: dict[str, Any]) -> str:
    lines = [
        f"calibration of world {r['world']}{' (fast mode)' if r['fast'] else ''}: {r['iterations']} iterations of "
        f"{r['flights']} DJI flights, {'converged' if r['converged'] else 'NOT converged'} "
        f"(tolerance {100 * r['tolerance']:.0f} %), {r['wall_seconds']:.0f} s",
        f"{'figure':12s} {'paper DJI':>10s} {'fitted':>10s} {'residual':>9s}   parameter",
    ]
    inv = {v: k for k, v in FIT.items()}
    for k in METRICS:
        what = f"{inv[k]} = {r['parameters'][inv[k]]:.4g}" if k in inv else "predicted (not fitted)"
        lines.append(
            f"{k:12s} {r['target'][k]:10.4f} {r['fitted_figures'][k]:10.4f} {100 * r['residual'][k]:+8.1f}%   {what}"
        )
    e = r["experiments"]
    st, lc, sr, nf = e["static_tilt"], e["load_cell"], e["step_response"], e["hover_noise_floor"]
    lines += [
        "identification experiments in the fitted world (DJI baseline, arms still):",
        f"  hover noise floor: roll {nf['phi_deg']:.3f} deg, pitch {nf['theta_deg']:.3f} deg, yaw {nf['psi_deg']:.3f} "
        f"deg, x/y/z {1000 * nf['px_m']:.1f}/{1000 * nf['py_m']:.1f}/{1000 * nf['pz_m']:.1f} mm (sd about the mean)",
        f"  static tilt: pitch {st['pitch_home_deg']:+.3f} deg at home, {st['pitch_reach_deg']:+.3f} deg reaching; "
        f"stiffness {st['tilt_stiffness_nm_rad']:.0f} N m/rad; CoM error x {1000 * st['com_error_x_m']:+.1f} mm "
        f"(truth {1000 * st['truth_com_error_x_m']:+.1f} mm)",
        f"  load cell: {lc['mean_force_n']:.2f} N, counterweight error {lc['counterweight_error_kg']:+.3f} kg "
        f"(truth {lc['truth_counterweight_error_kg']:+.3f} kg)",
        f"  pitch step 5 deg (x{sr['repeats']}): rise {sr['rise_10_90_s']:.3f} s, "
        f"overshoot {100 * sr['overshoot']:.0f} %, "
        f"steady error {100 * sr['steady_error_1s']:.0f} % at 1 s, {100 * sr['steady_error_3s']:.0f} % at 3 s: "
        f"{'integrates' if sr['integrates'] else 'no integrator'} (truth: {sr['truth_inner_loop']})",
    ]
    if "reproduces_shipped" in r:
        lines.append(f"reproduces the shipped world (within {100 * r['tolerance']:.0f} %): {r['reproduces_shipped']}")
    return "\n".join(lines)


def plot_fit(r: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(12, 4.2))
    its = [h["iteration"] for h in r["history"]]
    for k in METRICS:
        ax[0].plot(its, [100 * h["residual"][k] for h in r["history"]], marker="o", label=k)
    ax[0].axhspan(-100 * r["tolerance"], 100 * r["tolerance"], color="0.9")
    ax[0].set_xlabel("iteration")
    ax[0].set_ylabel("DJI figure vs paper [%]")
    ax[0].set_title("fit of the DJI row")
    ax[0].legend(fontsize=8)
    ax[0].grid(True, alpha=0.3)
    x = np.arange(len(METRICS))
    ax[1].bar(x - 0.2, [1.0] * len(METRICS), 0.4, label="paper DJI (= 1)")
    ax[1].bar(x + 0.2, [r["fitted_figures"][k] / r["target"][k] for k in METRICS], 0.4, label="fitted world")
    ax[1].set_xticks(x, list(METRICS), fontsize=8)
    ax[1].set_ylabel("relative to the paper")
    ax[1].set_title("DJI row, fitted world")
    ax[1].legend(fontsize=8)
    ax[1].grid(True, axis="y", alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
