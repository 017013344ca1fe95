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
RMS, the yaw torque the yaw RMS, the horizontal force noise p_x and p_y); p_z is predicted
(see ``TIED``). The fit is Newton's method with a Jacobian measured by finite differences,
on a fixed set of flight seeds (common random numbers): deterministic, so a clean run
reproduces the shipped world. The other figures of the world are priors with their reasons
(in the file's provenance). Experiments 1-4 then run in the fitted world and are reported beside what they should find.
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
from samavatar.params import DEFAULT_CONTROL, DEFAULT_ROBOT, POSES, ParameterError
from samavatar.sim.realism import WORLDS_DIR, Imperfections, WorldSpec, load_world
from samavatar.sim.simulator import Simulator
from samavatar.tendons import motors_from_joints

# parameter -> the DJI figure it mostly decides, and how the figure grows with it
FIT: dict[str, str] = {
    "turbulence_torque_roll_nm": "phi_deg",
    "com_offset_x_m": "theta_deg",
    "turbulence_torque_yaw_nm": "psi_deg",
    "turbulence_force_x_n": "px_m",
    "turbulence_force_y_n": "py_m",
}
# Tied figures: the hexacopter is near-symmetric in roll and pitch. The room's flow need not be
# (walls, the rig's frame on one side): the y force is fitted to p_y on its own. p_z is a
# prediction: the paper's 8.00 and 7.99 cm in two flights are the rig's upper stop (8.5 cm of
# travel, less the stop's contact), where a compensation mismatch of more than ~0.9 kg pins the
# robot. The mismatch is a prior (its load-cell test measures it).
TIED = {"turbulence_torque_pitch_nm": "turbulence_torque_roll_nm"}
PREDICTED = tuple(k for k in METRICS if k not in FIT.values())
# Every fitted figure within 15 % of its target: the standard error of a 4-flight mean is 5-10 %,
# and the Newton steps are unstable closer in (the stop's contact makes the figures jump; see START).
TOLERANCE = 0.15
MAX_ITERATIONS = 6
FD_STEP = 0.15  # the Jacobian's nudge, a fraction of each parameter

# The priors: figures the DJI row cannot fit, each a defensible value with its reason.
PRIORS: dict[str, tuple[Any, str]] = {
    "build_seed": (1, "one robot: the build errors below are drawn once"),
    "counterweight_error_kg": (
        1.405,
        "pins the robot against the rig's upper stop, as the paper's p_z of 8.00 / 7.99 cm in two flights "
        "says the real one was (an earlier fit of it to p_z; the load-cell test measures it)",
    ),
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
START: dict[str, float] = {
    # where the fit starts, so that a clean run reproduces the shipped world: the end of a search
    # by hand (8 pairs of 4-flight evaluations on the fit's seeds, one or two parameters moved at
    # a time) after the rig's stops became discs; from the previous world (ball stops, whose
    # cup-like seat on the ring held the robot sideways) the figures were 60-300 % off and the
    # Newton steps unstable: the stop's contact makes the figures jump between nearby parameters.
    "turbulence_torque_roll_nm": 2.8,
    "com_offset_x_m": 0.038,
    "turbulence_torque_yaw_nm": 0.32,
    "turbulence_force_x_n": 2.0,
    "turbulence_force_y_n": 0.8,
}
LIMITS: dict[str, tuple[float, float]] = {
    "turbulence_torque_roll_nm": (0.0, 20.0),
    "com_offset_x_m": (-0.1, 0.1),
    "turbulence_torque_yaw_nm": (0.0, 10.0),
    "turbulence_force_x_n": (0.0, 10.0),
    "turbulence_force_y_n": (0.0, 15.0),
}


@dataclass(frozen=True)
class Settings:
    fast: bool = False
    flights: int = 4
    seed: int = 1000  # the fit's fixed flight seeds (kept apart from validate's)
    max_iterations: int = MAX_ITERATIONS
    tolerance: float = TOLERANCE

    @property
    def time_scale(self) -> float:
        return 0.25 if self.fast else 1.0


# paper-rig's version: 2 since the rig's stops are discs and the y force is fitted
WORLD_VERSION = 2


def prior_world(name: str = "paper-rig", version: int = WORLD_VERSION) -> WorldSpec:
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


def fit(
    s: Settings, *, start: WorldSpec | None = None, jobs: int = 1, progress: bool = False
) -> tuple[WorldSpec, list[dict[str, Any]]]:
    """Newton's method with a finite-difference Jacobian (the chord method) on the relative
    residuals of the fitted figures; returns the world and the history of every evaluation.

    The figures are coupled (the horizontal force noise also rolls the body, the CoM error also
    moves p_x), so the Jacobian is measured once at the start, each parameter nudged by
    ``FD_STEP`` of its size, and every Newton step is capped at half a parameter's size."""
    world = start or prior_world()
    target = PAPER["dji"]
    keys = list(FIT)
    # scaled parameters: u = x / |start|
    scale = np.array([abs(START[k]) for k in keys])
    u = np.array([float(getattr(world.imperfections, k)) for k in keys]) / scale
    lo = np.array([LIMITS[k][0] for k in keys]) / scale
    hi = np.array([LIMITS[k][1] for k in keys]) / scale
    history: list[dict[str, Any]] = []

    def evaluate(us: list[np.ndarray], labels: list[str]) -> list[np.ndarray]:
        """The DJI row at each parameter vector, all flights in one parallel batch."""
        xs = [{k: float(v) for k, v in zip(keys, u * scale, strict=True)} for u in us]
        seeds = flight_seeds(s.seed, "dji", s.flights)
        plan = [Flight("dji", sd, s.time_scale, _with(world, x)) for x in xs for sd in seeds]
        rows = fly_all(plan, jobs=jobs, progress=progress, label=f"calibrate: {labels[0]}")
        out = []
        for i, (x, label) in enumerate(zip(xs, labels, strict=True)):
            y, _ = statistics(rows[i * s.flights : (i + 1) * s.flights], METRICS)
            res = {k: y[k] / target[k] - 1.0 for k in METRICS}
            history.append({"evaluation": label, "parameters": x, "dji": y, "residual": res})
            if progress:
                sys.stderr.write(
                    f"calibrate: {label}: " + ", ".join(f"{k} {100 * v:+.1f} %" for k, v in res.items()) + "\n"
                )
            out.append(np.array([res[FIT[k]] for k in keys]))
        return out

    r = evaluate([u], ["start"])[0]
    best_u, best_r, best_i = u.copy(), r.copy(), 0
    if np.all(np.abs(r) <= s.tolerance):
        history[0]["chosen"] = True
        return _with(world, {k: float(v) for k, v in zip(keys, u * scale, strict=True)}), history
    # the Jacobian's probes (one parameter nudged each), in one batch
    steps = [FD_STEP * (abs(u[j]) if u[j] != 0.0 else 1.0) for j in range(len(keys))]
    probes = []
    for j in range(len(keys)):
        p = u.copy()
        p[j] += steps[j]
        probes.append(p)
    rs = evaluate(probes, [f"Jacobian {k}" for k in keys])
    J = np.column_stack([(rs[j] - r) / steps[j] for j in range(len(keys))])
    for it in range(s.max_iterations):
        if np.all(np.abs(r) <= s.tolerance):
            break
        try:
            step = -np.linalg.solve(J, r)
        except np.linalg.LinAlgError:
            step = -np.linalg.lstsq(J, r, rcond=None)[0]
        cap = np.maximum(0.5 * np.abs(u), 0.1)
        u = np.clip(u + np.clip(step, -cap, cap), lo, hi)
        r = evaluate([u], [f"step {it + 1}"])[0]
        if np.max(np.abs(r)) < np.max(np.abs(best_r)):
            best_u, best_r, best_i = u.copy(), r.copy(), len(history) - 1
    history[best_i]["chosen"] = True
    x = {k: float(v) for k, v in zip(keys, best_u * scale, strict=True)}
    return _with(world, x), history


# ------------------------------------------------------------------ experiments 1-4


def _motors_for(q_left: np.ndarray) -> Command:
    r = DEFAULT_ROBOT.arm.tendons.ratio
    q_right = mirror_arm_q(q_left)
    return Command(
        left_arm_motors_rad=motors_from_joints(q_left, r), right_arm_motors_rad=motors_from_joints(q_right, r)
    )


def _hold(
    world: WorldSpec, seed: int, segments: list[tuple[float, np.ndarray, float]], dz_ref_m: float = 0.0
) -> tuple[Simulator, list[dict[str, np.ndarray]]]:
    """DJI angle mode with altitude and yaw held (the altitude reference ``dz_ref_m`` off the
    start); each segment (seconds, left-arm joints, pitch reference [rad]) is recorded."""
    sim = Simulator("rig", seed=seed, spec=world)
    model = ControllerModel.nominal(sim.cad, sim.cad_tether_force_n)
    base = BaseController(model, "dji")
    state = sim.state()
    z0 = float(state.p_W[2]) + dz_ref_m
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
    settle = 100  # first second of each segment
    # (3) first: the load cell against m_c g, hovering at the reference
    _, (cell,) = _hold(world, seed, [(hover_s, home, 0.0)])
    m_c = DEFAULT_ROBOT.compensation.counterweight_kg
    f_meas = float(np.mean(cell["tension"][settle:]))
    cw_est = f_meas / DEFAULT_ROBOT.g / DEFAULT_ROBOT.compensation.adjuster_ratio - m_c
    rise = float(np.mean(cell["p"][settle:, 2]) - cell["p"][0, 2])
    # the altitude law has no integrator: the mismatch floats the robot dF / (m k1) off its
    # reference (onto a stop if that is further than the rig allows); the team lowers the
    # reference by as much, so that (1), (2) and (4) fly free in the rig's middle
    mm = MassModel(DEFAULT_ROBOT)
    dz = -(f_meas - m_c * DEFAULT_ROBOT.g * DEFAULT_ROBOT.compensation.adjuster_ratio) / (
        mm.mass_kg * DEFAULT_CONTROL.base.k1
    )
    _, (hover, pose_a, pose_b) = _hold(
        world, seed + 1, [(hover_s, home, 0.0), (pose_s, home, 0.0), (pose_s, reach, 0.0)], dz_ref_m=dz
    )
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
    steps = step_response(world, s, seed + 2, dz)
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
            "mean_force_n": f_meas,
            "rise_off_reference_m": rise,
            "reference_lowered_m": -dz,
            "counterweight_error_kg": cw_est,
            "truth_counterweight_error_kg": world.imperfections.counterweight_error_kg,
        },
        "step_response": steps,
    }


def step_response(world: WorldSpec, s: Settings, seed: int = 2002, dz: float = 0.0) -> dict[str, Any]:
    """(4): 5 deg pitch steps in angle mode (3 s up, 3 s back), averaged: rise, overshoot, and
    whether the steady error shrinks between 1 s and 3 s (an integrating inner loop)."""
    home = np.array(POSES["home"][:5])
    # step response: +5 deg pitch for 3 s, back for 3 s, repeated; the ensemble average
    step = math.radians(5.0)
    repeats = 2 if s.fast else 6
    segs: list[tuple[float, np.ndarray, float]] = [(2.0, home, 0.0)]
    for _ in range(repeats):
        segs += [(3.0, home, step), (3.0, home, 0.0)]
    _, recs = _hold(world, seed, segs, dz_ref_m=dz)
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
        "step_deg": 5.0,
        "repeats": repeats,
        "rise_10_90_s": first(frac >= 0.9) - first(frac >= 0.1),
        "overshoot": max(0.0, float(np.max(frac)) - 1.0),
        "steady_error_1s": err_1s,
        "steady_error_3s": err_3s,
        "integrates": bool(err_3s < 0.5 * err_1s) if err_1s > 0.02 else False,
        "truth_inner_loop": world.imperfections.inner_loop,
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
    s = Settings(fast=fast, flights=flights if flights is not None else (1 if fast else 4))
    if fast:
        s = replace(s, max_iterations=1)
    j = jobs if jobs is not None else default_jobs()
    t0 = time.perf_counter()
    shipped: WorldSpec | None = None  # what a clean run should reproduce (read before anything is written)
    shipped_error = ""
    if (WORLDS_DIR / "paper-rig.toml").is_file():
        try:
            shipped = load_world("paper-rig")
        except ParameterError as e:
            shipped_error = str(e)
    fitted, history = fit(s, jobs=j, progress=progress)
    last = next(h for h in history if h.get("chosen"))
    n_steps = sum(1 for h in history if h["evaluation"].startswith("step"))
    converged = all(abs(last["residual"][f]) <= s.tolerance for f in FIT.values())
    cmd = "samavatar calibrate" + (" --fast" if fast else "") + (f" --flights {flights}" if flights else "")
    provenance = [
        ("made_by", cmd),
        (
            "method",
            f"DJI baseline only; {s.flights} flights of the validation sequence per evaluation on fixed seeds "
            f"(from {s.seed}); Newton steps with a finite-difference Jacobian on the paper's Table IV DJI row "
            f"(p_z predicted), "
            f"tolerance {100 * s.tolerance:.0f} %",
        ),
        ("fitted", ", ".join(f"{k} <- {v}" for k, v in FIT.items())),
        ("tied", ", ".join(f"{k} = {v}" for k, v in TIED.items())),
        ("predicted", ", ".join(PREDICTED) + " (not fitted: p_z is the rig's stop)"),
        ("converged", f"{converged} after {n_steps} Newton steps ({len(history)} evaluations)"),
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
    if out is not None:  # the fit's product first: nothing below can lose it
        fitted.save(out / "paper-rig.toml")
    if write is not None:
        fitted.save(write)
    if progress:
        sys.stderr.write("calibrate: identification experiments in the fitted world\n")
    exps = experiments(fitted, s)
    wall = time.perf_counter() - t0

    fitted_values = {k: float(getattr(fitted.imperfections, k)) for k in FIT}
    report: dict[str, Any] = {
        "world": fitted.name,
        "fast": fast,
        "flights": s.flights,
        "iterations": n_steps,
        "evaluations": len(history),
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
    if shipped_error:
        report["shipped_error"] = shipped_error
    if shipped is not None:
        ship = {k: float(getattr(shipped.imperfections, k)) for k in FIT}
        rel = {k: _rel(fitted_values[k], ship[k]) for k in FIT}
        report["shipped"] = ship
        report["shipped_difference"] = rel
        report["reproduces_shipped"] = all(abs(v) <= s.tolerance for v in rel.values()) and all(
            _same(getattr(shipped.imperfections, f.name), getattr(fitted.imperfections, f.name))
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
        report["written"] = str(write)
    return report


def _same(a: Any, b: Any) -> bool:
    """Equal as a world file stores them (floats to 6 significant digits)."""
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-5, abs_tol=1e-12)
    return bool(a == b)


def _rel(a: float, b: float) -> float:
    scale = max(abs(a), abs(b))
    return 0.0 if scale == 0.0 else (a - b) / scale


def report_text(r: dict[str, Any]) -> str:
    lines = [
        f"calibration of world {r['world']}{' (fast mode)' if r['fast'] else ''}: {r['evaluations']} evaluations "
        f"of {r['flights']} DJI flights ({r['iterations']} Newton steps), "
        f"{'converged' if r['converged'] else 'NOT converged'} "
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
        f"(truth {lc['truth_counterweight_error_kg']:+.3f} kg); the robot sat "
        f"{100 * lc['rise_off_reference_m']:+.1f} cm off its reference: lowered "
        f"{100 * lc['reference_lowered_m']:.1f} cm for the tests below",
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
    its = list(range(1, len(r["history"]) + 1))
    for k in METRICS:
        ax[0].plot(its, [100 * h["residual"][k] for h in r["history"]], marker="o", label=k)
    ax[0].axhspan(-100 * r["tolerance"], 100 * r["tolerance"], color="0.9")
    ax[0].set_xlabel("evaluation (start, Jacobian probes, Newton steps)")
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
