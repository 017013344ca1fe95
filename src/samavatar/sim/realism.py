"""The simulated world's imperfections, and worlds: named, versioned sets of them in files.

A real SAM-A is not its CAD model flying in still air. :class:`Imperfections` holds what
separates the two, each figure with its reason (and, where the literature gives one, its
source) in the field's ``why``:

- **build**: the robot as built against its CAD model (airframe mass, CoM, inertia; per-rotor
  thrust scatter; the motors' time constant), drawn once per ``build_seed``;
- **compensation**: the counterweight's real mass, Coulomb friction of its guide and pulleys,
  the rope's elasticity;
- **aerodynamics**: per-rotor thrust noise, slowly varying force and torque of the
  recirculating indoor flow (Ornstein-Uhlenbeck), rotor downwash on the hands;
- **sensors**: the A3's attitude-estimate bias and drift, gyro bias, motion-capture jitter
  and dropouts (white noise levels live in :class:`~samavatar.params.SensorParams`);
- **autopilot**: the structure of DJI's closed inner loop (P as the paper assumes, or PI;
  a moment bandwidth; a rate limit);
- **command path**: the onboard SDK's 50 Hz command sampling and its latency.

The controller never sees these: it keeps flying its CAD model (``Simulator.cad``).

A world file (TOML) is ``[world]`` (name, version, description), ``[provenance]`` (how its
figures were obtained) and one table per group above plus ``[sensors]``. The shipped worlds
are in ``sim/worlds/``: ``ideal`` (the paper's idealised model) and ``paper-rig`` (the output of
``samavatar calibrate``). ``load_world(name_or_path)`` reads either; a bad value is an error
naming the table, the field and what is allowed.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from samavatar.params import (
    DEFAULT_SIM,
    AirframeParams,
    ParameterError,
    RobotParams,
    SensorParams,
    SimParams,
)

WORLDS_DIR = Path(__file__).parent / "worlds"
InnerLoop = Literal["p", "pi"]


def _why(text: str, group: str) -> dict[str, str]:
    return {"why": text, "group": group}


@dataclass(frozen=True)
class Imperfections:
    """What the real rig has and the paper's model does not. Defaults: none (the ideal world)."""

    # ---------------------------------------------------------------- build
    build_seed: int = field(
        default=0, metadata=_why("which robot was built: the random build errors below are drawn once from it", "build")
    )
    airframe_mass_error_kg: float = field(
        default=0.0,
        metadata=_why("systematic: airframe as weighed minus its CAD mass (cables, connectors, glue)", "build"),
    )
    airframe_mass_sd_kg: float = field(default=0.0, metadata=_why("random build scatter of the airframe mass", "build"))
    com_offset_x_m: float = field(
        default=0.0,
        metadata=_why(
            "systematic CoM error of the airframe (batteries, cabling) along body x, the one the "
            "static tilt test measures; the controller does not know it",
            "build",
        ),
    )
    com_offset_y_m: float = field(default=0.0, metadata=_why("the same along body y", "build"))
    com_sd_m: float = field(default=0.0, metadata=_why("random CoM scatter per axis and build", "build"))
    inertia_sd_frac: float = field(
        default=0.0, metadata=_why("random error of each principal moment of the airframe, fraction", "build")
    )
    rotor_gain_sd_frac: float = field(
        default=0.0,
        metadata=_why("per-rotor thrust scatter at equal throttle (propeller and ESC tolerances), fraction", "build"),
    )
    rotor_time_constant_s: float = field(
        default=AirframeParams().rotor_time_constant_s,
        metadata=_why(
            "first-order motor lag; other simulators use 0.0125-0.025 s (RotorS, PX4 x500), 0.04 s "
            "(Aerial Gym), 0.05 s (Flightmare); 21-inch props are at the slow end",
            "build",
        ),
    )
    # --------------------------------------------------------- compensation
    counterweight_error_kg: float = field(
        default=0.0,
        metadata=_why(
            "real counterweight (with rope, clamps and pulley losses) minus the nominal m_c that the "
            "controller cancels; the load-cell test measures it",
            "compensation",
        ),
    )
    guide_friction_n: float = field(
        default=0.0,
        metadata=_why(
            "Coulomb friction (and stiction) of the counterweight guide and the pulley bearings", "compensation"
        ),
    )
    tether_timeconst_s: float = field(
        default=0.004,
        metadata=_why("MuJoCo solref time constant of the rope: its elasticity with the pulleys", "compensation"),
    )
    # --------------------------------------------------------- aerodynamics
    thrust_noise_frac: float = field(
        default=0.0,
        metadata=_why(
            "per-rotor thrust fluctuation (blade passage, inflow), white at the inner-loop rate "
            "before the motor lag, fraction of the rotor's thrust",
            "aero",
        ),
    )
    turbulence_force_x_n: float = field(
        default=0.0, metadata=_why("OU force on the airframe along world x, standard deviation", "aero")
    )
    turbulence_force_y_n: float = field(default=0.0, metadata=_why("the same along world y", "aero"))
    turbulence_force_z_n: float = field(default=0.0, metadata=_why("the same along world z", "aero"))
    turbulence_torque_roll_nm: float = field(
        default=0.0,
        metadata=_why(
            "OU torque about body x, standard deviation: the rotor wake recirculating off the floor, "
            "walls and the rig's frame in a closed room hits the six disks unevenly",
            "aero",
        ),
    )
    turbulence_torque_pitch_nm: float = field(default=0.0, metadata=_why("the same about body y", "aero"))
    turbulence_torque_yaw_nm: float = field(default=0.0, metadata=_why("the same about body z", "aero"))
    turbulence_tau_s: float = field(
        default=1.0,
        metadata=_why(
            "correlation time of the recirculating flow (room-scale eddies of a few metres at ~2-5 m/s)", "aero"
        ),
    )
    downwash_cda_m2: float = field(
        default=0.0,
        metadata=_why(
            "drag area of a hand with its forearm in a rotor's wake: the force is the disk loading T/A "
            "times it (momentum theory, fully developed wake at 2 v_i; Leishman, Principles of Helicopter "
            "Aerodynamics, ch. 2)",
            "aero",
        ),
    )
    prop_radius_m: float = field(
        default=0.2667, metadata=_why("DJI 2170R propellers of the M600 Pro: 21 inch diameter", "aero")
    )
    # -------------------------------------------------------------- sensors
    ahrs_bias_sd_rad: float = field(
        default=0.0,
        metadata=_why("A3 attitude-estimate bias (roll, pitch) per flight: IMU mounting and calibration", "sensing"),
    )
    ahrs_drift_rad_sqrt_s: float = field(
        default=0.0,
        metadata=_why("random walk of that bias (gyro bias instability seen by the estimator)", "sensing"),
    )
    gyro_bias_sd_rad_s: float = field(
        default=0.0,
        metadata=_why("gyro bias per flight and axis, left after the A3's start-up calibration", "sensing"),
    )
    mocap_jitter_s: float = field(
        default=0.0,
        metadata=_why("motion-capture delivery jitter on top of its latency (network, host)", "sensing"),
    )
    mocap_dropout: float = field(
        default=0.0,
        metadata=_why("probability that a motion-capture sample is lost (markers occluded)", "sensing"),
    )
    # ------------------------------------------------------------ autopilot
    inner_loop: InnerLoop = field(
        default="p",
        metadata=_why(
            "structure of the A3's rate loop: 'p' as the paper assumes, 'pi' with an integrator", "autopilot"
        ),
    )
    inner_integral_gain_1_s: float = field(
        default=0.0, metadata=_why("integral gain of the 'pi' rate loop [1/s] (M = b (e + ki int e))", "autopilot")
    )
    inner_moment_time_constant_s: float = field(
        default=0.0,
        metadata=_why("first-order lag of the commanded moment (the loop's bandwidth); 0: none", "autopilot"),
    )
    inner_max_rate_rad_s: float = field(
        default=5.0,
        metadata=_why("limit of the angle loop's rate demand [rad/s] (DJI SDK: 150 deg/s ~ 2.6)", "autopilot"),
    )
    # -------------------------------------------------------- command path
    sdk_rate_hz: float = field(
        default=0.0,
        metadata=_why(
            "rate at which the SDK takes the onboard computer's commands; the authors send at 50 Hz "
            "(Onboard-SDK-ROS flight_control_setpoint_generic); 0: every control tick",
            "command",
        ),
    )
    sdk_latency_s: float = field(
        default=0.0, metadata=_why("serial link and A3 scheduling from command to the inner loop", "command")
    )

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            where = f"{f.metadata['group']}.{f.name}"
            if f.name == "inner_loop":
                if v not in ("p", "pi"):
                    raise ParameterError(f"{where} must be 'p' or 'pi', got {v!r}")
                continue
            if f.name == "build_seed":
                if not isinstance(v, int) or isinstance(v, bool) or not 0 <= v < 2**32:
                    raise ParameterError(f"{where} must be an integer in [0, 2^32), got {v!r}")
                continue
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
                raise ParameterError(f"{where} must be a finite number, got {v!r}")
            signed = f.name in ("airframe_mass_error_kg", "com_offset_x_m", "com_offset_y_m", "counterweight_error_kg")
            if not signed and v < 0.0:
                raise ParameterError(f"{where} must be >= 0, got {v}")
        for name in ("rotor_time_constant_s", "tether_timeconst_s", "turbulence_tau_s", "prop_radius_m"):
            if getattr(self, name) <= 0.0:
                raise ParameterError(f"{_group(name)}.{name} must be > 0, got {getattr(self, name)}")
        if self.mocap_dropout >= 1.0:
            raise ParameterError(f"sensing.mocap_dropout must be in [0, 1), got {self.mocap_dropout}")
        if self.inner_loop == "p" and self.inner_integral_gain_1_s != 0.0:
            raise ParameterError("autopilot.inner_integral_gain_1_s must be 0 with inner_loop = 'p' (use 'pi')")
        if self.inner_max_rate_rad_s <= 0.0:
            raise ParameterError(f"autopilot.inner_max_rate_rad_s must be > 0, got {self.inner_max_rate_rad_s}")

    # --------------------------------------------------------------- views
    @property
    def turbulence_force_sd_n(self) -> np.ndarray:
        return np.array([self.turbulence_force_x_n, self.turbulence_force_y_n, self.turbulence_force_z_n])

    @property
    def turbulence_torque_sd_nm(self) -> np.ndarray:
        return np.array(
            [self.turbulence_torque_roll_nm, self.turbulence_torque_pitch_nm, self.turbulence_torque_yaw_nm]
        )

    @property
    def has_turbulence(self) -> bool:
        return bool(np.any(self.turbulence_force_sd_n > 0.0) or np.any(self.turbulence_torque_sd_nm > 0.0))

    @property
    def integral_gain_1_s(self) -> float:
        return self.inner_integral_gain_1_s if self.inner_loop == "pi" else 0.0


def _group(name: str) -> str:
    for f in fields(Imperfections):
        if f.name == name:
            return str(f.metadata["group"])
    raise KeyError(name)


GROUPS = ("build", "compensation", "aero", "sensing", "autopilot", "command")


@dataclass(frozen=True)
class WorldSpec:
    """A named, versioned world: imperfections, sensor noise levels and where they came from."""

    name: str = "ideal"
    version: int = 1
    description: str = ""
    imperfections: Imperfections = field(default_factory=Imperfections)
    sensors: SensorParams = field(default_factory=SensorParams)
    provenance: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        if not self.name or not all(c.isalnum() or c in "-_." for c in self.name):
            raise ParameterError(f"world.name must be a non-empty word of letters, digits, '-', '_', got {self.name!r}")
        if not isinstance(self.version, int) or self.version < 1:
            raise ParameterError(f"world.version must be an integer >= 1, got {self.version!r}")

    @property
    def label(self) -> str:
        return f"{self.name} v{self.version}"

    def with_imperfections(self, **changes: Any) -> WorldSpec:
        """A copy with some imperfections changed (name unchanged: say so in its provenance)."""
        return replace(self, imperfections=replace(self.imperfections, **changes))

    # ---------------------------------------------------------- the plant
    def build_robot(self, cad: RobotParams) -> tuple[RobotParams, np.ndarray]:
        """The robot as built from its CAD model, and the per-rotor thrust gains (n,)."""
        imp = self.imperfections
        rng = np.random.default_rng([imp.build_seed, 7])
        n = rng.standard_normal(8)
        af = cad.airframe
        mass = af.mass_kg + imp.airframe_mass_error_kg + imp.airframe_mass_sd_kg * n[0]
        com = (
            af.com_B[0] + imp.com_offset_x_m + imp.com_sd_m * n[1],
            af.com_B[1] + imp.com_offset_y_m + imp.com_sd_m * n[2],
            af.com_B[2] + imp.com_sd_m * n[3],
        )
        inertia = tuple(
            float(i * max(0.5, 1.0 + imp.inertia_sd_frac * k)) for i, k in zip(af.inertia_kgm2, n[4:7], strict=True)
        )
        airframe = replace(
            af,
            mass_kg=float(mass),
            com_B=(float(com[0]), float(com[1]), float(com[2])),
            inertia_kgm2=(inertia[0], inertia[1], inertia[2]),
            rotor_time_constant_s=imp.rotor_time_constant_s,
        )
        comp = replace(
            cad.compensation, counterweight_kg=cad.compensation.counterweight_kg + imp.counterweight_error_kg
        )
        gains = 1.0 + imp.rotor_gain_sd_frac * rng.standard_normal(af.n_rotors)
        return replace(cad, airframe=airframe, compensation=comp), np.clip(gains, 0.5, 1.5)

    def build_sim(self, sim: SimParams = DEFAULT_SIM) -> SimParams:
        """The simulation figures of this world: sensors, rope, guide friction, autopilot structure."""
        imp = self.imperfections
        world = replace(
            sim.world,
            tether_solref=(imp.tether_timeconst_s, sim.world.tether_solref[1]),
            guide_friction_n=imp.guide_friction_n,
        )
        ap = replace(
            sim.autopilot,
            integral_gain_1_s=imp.integral_gain_1_s,
            moment_time_constant_s=imp.inner_moment_time_constant_s,
            max_angle_rate_rad_s=imp.inner_max_rate_rad_s,
        )
        return replace(sim, sensors=self.sensors, world=world, autopilot=ap)

    # ------------------------------------------------------------ the file
    def to_toml(self) -> str:
        """The world as a TOML file, every figure with its reason as a comment."""
        lines = [
            "# A samavatar world: the imperfections of a simulated SAM-A rig (samavatar.sim.realism).",
            "[world]",
            f"name = {_toml(self.name)}",
            f"version = {self.version}",
            f"description = {_toml(self.description)}",
            "",
            "[provenance]",
        ]
        lines += [f"{_toml(k)} = {_toml(v)}" for k, v in self.provenance]  # quoted: keys hold dots
        for group in GROUPS:
            lines += ["", f"[{group}]"]
            for f in fields(Imperfections):
                if f.metadata["group"] == group:
                    lines.append(f"{f.name} = {_toml(getattr(self.imperfections, f.name))}  # {f.metadata['why']}")
        lines += ["", "[sensors]  # white noise, rate and latency of each sensor (samavatar.params.SensorParams)"]
        lines += [f"{f.name} = {_toml(getattr(self.sensors, f.name))}" for f in fields(SensorParams)]
        return "\n".join(lines) + "\n"

    def save(self, path: str | Path) -> Path:
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(self.to_toml())
        return p

    def summary(self) -> dict[str, Any]:
        """Name, version, provenance and every figure (for JSON reports)."""
        return {
            "name": self.name,
            "version": self.version,
            "provenance": dict(self.provenance),
            "imperfections": {f.name: getattr(self.imperfections, f.name) for f in fields(Imperfections)},
            "sensors": {f.name: getattr(self.sensors, f.name) for f in fields(SensorParams)},
        }


def _toml(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(float(f"{v:.6g}")) if math.isfinite(v) else ("inf" if v > 0 else "-inf")
    s = str(v).replace("\\", "\\\\").replace('"', '\\"').replace("\n", " ")
    return f'"{s}"'


def world_names() -> list[str]:
    """Names of the shipped worlds."""
    return sorted(p.stem for p in WORLDS_DIR.glob("*.toml"))


def parse_world(data: dict[str, Any], source: str = "<world>") -> WorldSpec:
    """A world from parsed TOML; unknown tables or fields and bad values are errors naming them."""
    known = {"world", "provenance", "sensors", *GROUPS}
    for key in data:
        if key not in known:
            raise ParameterError(f"{source}: unknown table [{key}] (allowed: {', '.join(sorted(known))})")
    head = data.get("world")
    if not isinstance(head, dict) or "name" not in head:
        raise ParameterError(f"{source}: needs a [world] table with a name")
    imp_kwargs: dict[str, Any] = {}
    by_group = {g: {f.name for f in fields(Imperfections) if f.metadata["group"] == g} for g in GROUPS}
    for group in GROUPS:
        table = data.get(group, {})
        if not isinstance(table, dict):
            raise ParameterError(f"{source}: [{group}] must be a table")
        for k, v in table.items():
            if k not in by_group[group]:
                raise ParameterError(
                    f"{source}: unknown field {group}.{k} (allowed: {', '.join(sorted(by_group[group]))})"
                )
            imp_kwargs[k] = float(v) if isinstance(v, int) and not isinstance(v, bool) and k != "build_seed" else v
    sensors = data.get("sensors", {})
    sensor_names = {f.name for f in fields(SensorParams)}
    for k in sensors:
        if k not in sensor_names:
            raise ParameterError(f"{source}: unknown field sensors.{k} (allowed: {', '.join(sorted(sensor_names))})")
    prov = data.get("provenance", {})
    if not isinstance(prov, dict) or not all(isinstance(v, str) for v in prov.values()):
        raise ParameterError(f"{source}: [provenance] must map names to strings (quote keys that hold dots)")
    try:
        return WorldSpec(
            name=str(head["name"]),
            version=head.get("version", 1),
            description=str(head.get("description", "")),
            imperfections=Imperfections(**imp_kwargs),
            sensors=SensorParams(**{k: float(v) for k, v in sensors.items()}),
            provenance=tuple((str(k), str(v)) for k, v in prov.items()),
        )
    except ParameterError as e:
        raise ParameterError(f"{source}: {e}") from None
    except (TypeError, ValueError) as e:
        raise ParameterError(f"{source}: {e}") from None


def load_world(name_or_path: str | Path) -> WorldSpec:
    """A shipped world by name (``ideal``, ``paper-rig``) or a world file by path."""
    text = str(name_or_path)
    path = Path(text)
    if not text.endswith(".toml") and (WORLDS_DIR / f"{text}.toml").is_file():
        path = WORLDS_DIR / f"{text}.toml"
    if not path.is_file():
        raise ParameterError(f"world {text!r}: no such world (shipped: {', '.join(world_names())}) and no such file")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as e:
        raise ParameterError(f"{path}: not valid TOML: {e}") from None
    return parse_world(data, str(path))


IDEAL = WorldSpec()
"""The paper's idealised world (the simulator's default)."""


def ideal_world() -> WorldSpec:
    """The ``ideal`` world's file contents: every imperfection off, the default sensor noise."""
    return WorldSpec(
        name="ideal",
        version=1,
        description=(
            "The paper's idealised model: the robot exactly as designed, still air, the DJI inner loop "
            "exactly the P law of the paper, commands taken at once; only white sensor noise."
        ),
        provenance=(
            ("made_by", "python -m samavatar.sim.realism"),
            ("source", "the defaults of samavatar.params and of Imperfections: no imperfection"),
        ),
    )


if __name__ == "__main__":
    print(ideal_world().save(WORLDS_DIR / "ideal.toml"))
