"""The simulator's inner loops in C, inside the physics step (``mjcb_control``).

:class:`samavatar.sim.simulator.Simulator` runs, between two control ticks, the DJI stand-in's
inner loop and mixer (250 Hz), the motor bus (200 Hz), the world's turbulence, AHRS drift,
downwash and thrust noise, and the motion capture's sampling. Its Python methods
(``_bus_tick``, ``_autopilot_tick``, ``_world_tick``, ``_sample_mocap_between``) are the
readable reference; this module runs the same maths in C, called by MuJoCo at each physics
step, so that one control period is one ``mj_step(nstep=k)`` call. After it, ``sam_sense`` gives
:meth:`Simulator.state`'s values in one call (the motion capture's buffer and velocity filter
live in C: :meth:`MotionCapture.attach`; the sensors' noise is drawn there too) and ``sam_truth``
writes the world's truth into the run's log row (:func:`samavatar.record.log.fill_row`). The random
numbers are drawn from the simulator's own numpy generators, in the reference's order, through
numpy's C API (``libnpyrandom``): the two paths draw the same numbers, and their trajectories
differ only by the rounding of a few small matrix products (``tests/test_native.py``: within
1e-8 m, rad, and relative for forces).

The C source (``inner.c``) is compiled on first use with the system's C compiler against the
installed MuJoCo's and numpy's headers and cached (``$SAMAVATAR_CACHE`` or
``~/.cache/samavatar``); ``python -m samavatar.sim.native`` builds it (``scripts/setup.sh``
does). Where it cannot be built or loaded the simulator says so once on stderr and runs the
reference; ``SAMAVATAR_NATIVE=0`` asks for the reference.

What stays in Python (the simulator runs the reference for those control periods): scheduled
pushes while they act, faults that act inside the inner loops (rotor, ESC, AHRS bias, a caught
finger, a stalled arm motor). The SDK's rate and latency and a crane's suspension trajectory
are worked out in Python at the start of each period (they involve Python objects) and handed
to C.

``mjcb_control`` is global to the process: the callback acts only on the ``mjData`` armed on
the calling thread (the one whose period is being run); every other model steps untouched.
Another ``mjcb_control`` installed in the same process stops the native loop: the next period
raises instead of flying without its inner loops.
"""

from __future__ import annotations

import ctypes
import math
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from samavatar.cbuild import BuildError, build_main, compile_library, field_slices
from samavatar.sim.sensors import MOCAP_DEPTH

if TYPE_CHECKING:
    from samavatar.sim.core import SimulatorCore

MAX_ROTORS = 8
MAX_SWITCH = 16  # SDK releases or crane positions in one control period

# What ``sam_read`` writes (the sensors' and the world's values before any noise): name -> size.
READ: dict[str, int] = {
    "gyro": 3,
    "q_lb": 12,
    "dq_lb": 12,
    "motors": 14,
    "hand": 2,
    "tension": 1,  # |load cell|, 0 untethered
    "ahrs_euler": 3,  # the A3's roll, pitch, yaw with its bias, before its noise
    "rotor_speed": MAX_ROTORS,
    "rotor_cmd": MAX_ROTORS,
    "p": 3,
    "quat": 4,
    "euler": 3,
    "v": 3,
    "w": 3,
    "rotor_thrust": MAX_ROTORS,
    "generator": 2,  # position, velocity (0 without a counterweight)
    # sam_sense only: the motion capture's newest delivered sample (MotionCapture.read) and its age
    "mocap_p": 3,
    "mocap_quat": 4,
    "mocap_v": 3,
    "mocap_euler": 3,
    "mocap_age": 1,
}
READ_AT, READ_SIZE = field_slices(READ.items())

TRUTH_ROTORS = 6  # the log's rotor columns (samavatar.record.log.SIGNALS)
# What ``sam_truth`` writes: the world's truth of one log row, in the order of its first columns
# (samavatar.record.log.ROW); the names are the log's signals. ``sam_row`` writes the sensors'
# values after it (SENSED, from what ``sam_sense`` gave) and, asked to, the command the loop flies
# (COMMANDED: the values of the period's last command, as _command_values gives them, and whether
# the autopilot saturated).
TRUTH: dict[str, int] = {
    "t_s": 1,
    "p_W": 3,
    "euler_rad": 3,
    "v_W": 3,
    "w_B": 3,
    "tether_tension_n": 1,
    "thrust_n": 1,
    "rotor_thrust_n": TRUTH_ROTORS,
    "generator_pos_m": 1,
    "generator_vel_m_s": 1,
    "radial_m": 1,
    "q_lb": 12,
}
SENSED: dict[str, int] = {"p_meas_W": 3, "euler_meas_rad": 3, "tether_meas_n": 1, "q_motors_rad": 14, "hand_closure": 2}
COMMANDED = ("cmd_thrust_fraction", "cmd_roll", "cmd_pitch", "cmd_yaw_rate", "cmd_rate_mode", "autopilot_saturated")
HEAD_AT, ROW_HEAD = field_slices({**TRUTH, **SENSED, **dict.fromkeys(COMMANDED, 1)}.items())
TRUTH_SIZE = HEAD_AT["q_lb"].stop  # ROW_HEAD: the truth, the sensors' values and the command

D, I, L, P = ctypes.c_double, ctypes.c_int, ctypes.c_long, ctypes.c_void_p

# The state the C loop works on: one place for its layout (the C header is made from it).
FIELDS: list[tuple[str, Any, int]] = [
    ("size", I, 1),  # sizeof as Python sees it: the C side checks it
    # indices into the model
    ("nrot", I, 1),
    ("rotor_act", I, MAX_ROTORS),
    ("arm_act", I, 10),
    ("head_act", I, 2),
    ("hand_act", I, 2),
    ("base_body", I, 1),
    ("base_qpos", I, 1),
    ("gyro_adr", I, 1),
    ("palm_site", I, 2),
    ("hand_body", I, 2),
    ("nbody", I, 1),
    ("crane_mocap", I, 1),
    ("bus_every", I, 1),  # steps per tick, 0: not a whole number (samavatar.sim.core.StepClock)
    ("ap_every", I, 1),
    ("bus_period_ns", L, 1),
    ("ap_period_ns", L, 1),
    ("dt_ns", L, 1),
    ("qlb_qpos", I, 12),  # the 12 joints (left arm, right arm, head)
    ("qlb_qvel", I, 12),
    ("base_qvel", I, 1),
    ("tension_adr", I, 1),  # -1 untethered
    ("generator_qpos", I, 1),  # -1 none
    ("generator_qvel", I, 1),
    # what this world has
    ("has_world", I, 1),
    ("turb_on", I, 1),
    ("drift_on", I, 1),
    ("downwash_on", I, 1),
    ("thrust_noise_on", I, 1),
    ("ahrs_noise_on", I, 1),
    ("jitter_on", I, 1),
    ("dropout_on", I, 1),
    # motor bus and hands
    ("alpha", D, 14),
    ("max_step", D, 14),
    ("F", D, 30),  # (5, 6) tendon matrix, row-major
    ("synergy_closed", D, 1),
    ("hand_step", D, 1),
    # the DJI stand-in
    ("max_thrust", D, 1),
    ("rotor_max", D, 1),
    ("A_pinv", D, MAX_ROTORS * 4),  # (nrot, 4) row-major
    ("rate_gain", D, 3),
    ("angle_gain", D, 1),
    ("max_angle_rate", D, 1),
    ("ki", D, 1),
    ("integral_limit", D, 1),
    ("dt_ap", D, 1),
    ("moment_alpha", D, 1),
    # the world's imperfections
    ("turb_decay", D, 1),
    ("turb_sd", D, 6),
    ("drift_step", D, 1),
    ("downwash_gain", D, 1),
    ("prop_r2", D, 1),
    ("rotor_xy", D, MAX_ROTORS * 2),
    ("thrust_noise", D, 1),
    ("ahrs_att_sd", D, 1),
    ("ahrs_gyro_sd", D, 1),
    # motion capture
    ("mocap_period", D, 1),
    ("mocap_pos_sd", D, 1),
    ("mocap_att_sd", D, 1),
    ("mocap_latency", D, 1),
    ("jitter_sd", D, 1),
    ("dropout", D, 1),
    # what Simulator.state adds (sam_sense)
    ("gyro_sd", D, 1),
    ("enc_sd", D, 1),  # 0: noise-free encoders
    ("cell_sd", D, 1),
    # the truth's radial distance (sam_truth): of this site, or of the base body where -1, from (x, y)
    ("radial_site", I, 1),
    ("radial_c", D, 2),
    # the Python side's arrays (shared with the reference path)
    ("servo_q", P, 1),
    ("servo_ref", P, 1),
    ("hand_closure", P, 1),
    ("hand_target", P, 1),
    ("integral", P, 1),
    ("moment", P, 1),
    ("turb", P, 1),
    ("ext_base", P, 1),
    ("ext_hands", P, 1),
    ("ahrs_world", P, 1),
    ("gyro_bias", P, 1),
    ("build_gain", P, 1),
    ("rotor_throttle", P, 1),
    ("rng", P, 1),  # bitgen_t of the simulator's generators
    ("rng_world", P, 1),
    ("rng_telemetry", P, 1),
    # this period (set by Python before the step, read back after)
    ("ctrl_ptr", P, 1),  # d->ctrl of the mjData this state belongs to
    ("xmat_ptr", P, 1),  # its arrays the first tick of a period reads
    ("sensordata_ptr", P, 1),
    ("site_xpos_ptr", P, 1),
    ("xpos_ptr", P, 1),
    ("qpos_ptr", P, 1),  # what sam_read reads
    ("qvel_ptr", P, 1),
    ("actuator_force_ptr", P, 1),
    ("last_d", P, 1),  # the mjData seen by this period's callbacks
    ("step", L, 1),
    ("period_start", L, 1),
    ("period_end", L, 1),
    ("cmd", D, 6),  # thrust fraction, roll, pitch, yaw rate, rate mode, motors off
    ("n_switch", I, 1),
    ("switch_tick", I, MAX_SWITCH),  # inner-loop tick (0: the period's first) of each SDK release
    ("switch_cmd", D, MAX_SWITCH * 6),
    ("switch_i", I, 1),
    ("ap_i", I, 1),
    ("n_crane", I, 1),
    ("crane_pos", D, MAX_SWITCH * 3),  # the suspension point at each chunk start
    ("crane_i", I, 1),
    ("next_sample_t", D, 1),
    ("dropped", L, 1),
    ("saturated", I, 1),
    ("saturation_count", L, 1),
    ("thrust_n", D, 1),
    # the motion capture's buffer (MotionCapture._buffer: capture t, delivery t, p (3), quat (4)
    # of the newest MOCAP_DEPTH samples, a ring) and its velocity filter
    ("mocap_ring", D, MOCAP_DEPTH * 9),
    ("ring_head", I, 1),  # where the next sample goes
    ("ring_n", I, 1),
    ("m_p", D, 3),
    ("m_q", D, 4),
    ("m_v", D, 3),
    ("m_delivered", D, 1),
    ("m_have", I, 1),
    ("calls", L, 1),  # callbacks that acted this period (0 after a step: not installed)
    ("t0", D, 1),
    ("p0", D, 3),
    ("q0", D, 4),
    ("prev_R", D, 9),
    ("prev_gyro", D, 3),
    ("prev_palm", D, 6),
    ("prev_base", D, 3),
]


class InnerState(ctypes.Structure):
    _fields_ = [(name, t * n if n > 1 else t) for name, t, n in FIELDS]


def c_header() -> str:
    """The C declaration of :class:`InnerState`."""
    names = {D: "double", I: "int", L: "long"}
    lines = ["typedef struct {"]
    for name, t, n in FIELDS:
        if t is P:
            lines.append(f"  void *{name};")
        else:
            lines.append(f"  {names[t]} {name}{f'[{n}]' if n > 1 else ''};")
    lines.append("} sam_inner;")
    lines += [f"#define SAM_READ_{name.upper()} {at.start}" for name, at in READ_AT.items()]
    lines.append(f"#define SAM_READ_SIZE {READ_SIZE}")
    lines += [f"#define SAM_TRUTH_{name.upper()} {HEAD_AT[name].start}" for name in TRUTH]
    lines += [f"#define SAM_ROW_{name.upper()} {HEAD_AT[name].start}" for name in SENSED]
    lines.append(f"#define SAM_ROW_COMMAND {HEAD_AT[COMMANDED[0]].start}")
    lines.append(f"#define SAM_ROW_HEAD {ROW_HEAD}")
    lines += [f"#define SAM_TRUTH_SIZE {TRUTH_SIZE}", f"#define SAM_TRUTH_ROTORS {TRUTH_ROTORS}"]
    lines.append(f"#define SAM_MOCAP_DEPTH {MOCAP_DEPTH}")
    return "\n".join(lines) + "\n"


class NativeUnavailableError(RuntimeError):
    """The native inner loops cannot be built or loaded here (the reason is the message)."""


_LIB: ctypes.CDLL | None = None
_FAILED: str | None = None
_CALLBACK: Any = None


def build() -> Path:
    """Compile ``inner.c`` (once per source, MuJoCo and numpy version) and return the library."""
    mj_inc = Path(mujoco.__file__).parent / "include"
    np_root = Path(np.__file__).parent
    npyrandom = np_root / "random" / "lib" / "libnpyrandom.a"
    for path, what in ((mj_inc / "mujoco" / "mujoco.h", "MuJoCo's headers"), (npyrandom, "numpy's libnpyrandom")):
        if not path.exists():
            raise NativeUnavailableError(f"{what} not found at {path}")
    files = {"sam_inner.h": c_header(), "inner.c": Path(__file__).with_name("inner.c").read_text()}
    args = [f"-I{mj_inc}", f"-I{np.get_include()}", str(npyrandom), f"-L{np_root / '_core' / 'lib'}", "-lnpymath"]
    try:
        return compile_library("inner", files, "inner.c", args, [mujoco.__version__, np.__version__])
    except BuildError as exc:
        raise NativeUnavailableError(str(exc)) from None


def library() -> ctypes.CDLL:
    """The loaded library with its callback installed as MuJoCo's ``mjcb_control``."""
    global _LIB, _FAILED, _CALLBACK
    if _LIB is not None:
        return _LIB
    if _FAILED is not None:
        raise NativeUnavailableError(_FAILED)
    try:
        lib = ctypes.CDLL(str(build()))
        lib.sam_sizeof.restype = ctypes.c_int
        if lib.sam_sizeof() != ctypes.sizeof(InnerState):
            raise NativeUnavailableError(
                f"layout mismatch: C {lib.sam_sizeof()} bytes, Python {ctypes.sizeof(InnerState)}"
            )
        lib.sam_arm.argtypes = [ctypes.POINTER(InnerState), P]
        lib.sam_arm.restype = ctypes.c_int
        lib.sam_finish.argtypes = [ctypes.POINTER(InnerState), P]
        lib.sam_finish.restype = ctypes.c_int
        lib.sam_read.argtypes = [ctypes.POINTER(InnerState), P]
        lib.sam_read.restype = ctypes.c_int
        for fn in (lib.sam_sense, lib.sam_truth, lib.sam_mocap_read):
            fn.argtypes = [ctypes.POINTER(InnerState), ctypes.c_double, P]
            fn.restype = ctypes.c_int
        lib.sam_row.argtypes = [ctypes.POINTER(InnerState), ctypes.c_double, P, P, I]
        lib.sam_row.restype = ctypes.c_int
    except (OSError, NativeUnavailableError) as exc:
        _FAILED = str(exc)
        raise NativeUnavailableError(_FAILED) from None
    _CALLBACK = ctypes.cast(lib.sam_control, ctypes.CFUNCTYPE(None, P, P))
    mujoco.set_mjcb_control(_CALLBACK)
    _LIB = lib
    return lib


_SAID: set[str] = set()


def say_once(reason: str) -> None:
    """Say on stderr, once per process and reason, that the Python reference runs instead."""
    if reason not in _SAID:
        _SAID.add(reason)
        sys.stderr.write(f"samavatar: native inner loops unavailable ({reason}); running the Python reference\n")


def available(verbose: bool = True) -> bool:
    """Whether the native inner loops can run here; says why not once per process (stderr)."""
    if os.environ.get("SAMAVATAR_NATIVE", "1") == "0":
        return False
    try:
        library()
        return True
    except NativeUnavailableError as exc:
        if verbose:
            say_once(str(exc))
        return False


def _ints(dst: Any, values: Any) -> None:
    for i, v in enumerate(values):
        dst[i] = int(v)


def _doubles(dst: Any, values: Any) -> None:
    for i, v in enumerate(np.asarray(values, dtype=float).ravel()):
        dst[i] = float(v)


class NativeInner:
    """One simulator's C state: its figures set once, its arrays shared with the reference."""

    def __init__(self, sim: SimulatorCore) -> None:
        self.lib = library()
        self.st = InnerState()
        st, ids, ap = self.st, sim.ids, sim.autopilot
        st.size = ctypes.sizeof(InnerState)
        n = len(ids.rotor_act)
        if n > MAX_ROTORS:
            raise NativeUnavailableError(f"{n} rotors: the native loop takes at most {MAX_ROTORS}")
        st.nrot = n
        _ints(st.rotor_act, ids.rotor_act)
        _ints(st.arm_act, ids.arm_act)
        _ints(st.head_act, ids.head_act)
        _ints(st.hand_act, ids.hand_act)
        st.base_body, st.base_qpos, st.gyro_adr = int(ids.base_body), int(ids.base_qpos), int(ids.gyro_adr)
        _ints(st.palm_site, ids.palm_sites)
        _ints(st.hand_body, sim._hand_bodies)
        st.nbody = int(sim.model.nbody)
        st.crane_mocap = int(ids.crane_mocap)
        st.bus_every, st.ap_every = sim.bus_clock.every, sim.ap_clock.every
        st.bus_period_ns, st.ap_period_ns = sim.bus_clock.period_ns, sim.ap_clock.period_ns
        st.dt_ns = sim.bus_clock.dt_ns
        _ints(st.qlb_qpos, sim._qlb_qpos)
        _ints(st.qlb_qvel, sim._qlb_qvel)
        st.base_qvel, st.tension_adr = int(ids.base_qvel), int(ids.tether_tension_adr)
        st.generator_qpos, st.generator_qvel = int(ids.generator_qpos), int(ids.generator_qvel)
        _doubles(st.alpha, sim.servos.alpha)
        _doubles(st.max_step, sim.servos.max_step)
        _doubles(st.F, sim.F)
        st.synergy_closed = sim.sim.hand.synergy_length_closed
        st.hand_step = sim.bus_clock.period_s / sim.robot.hand.closure_time_s
        p = ap.params
        st.max_thrust, st.rotor_max = ap.max_thrust_n, ap.rotor_max_n
        _doubles(st.A_pinv, ap.A_pinv)
        _doubles(st.rate_gain, ap._b)
        st.angle_gain, st.max_angle_rate = p.angle_gain_1_s, p.max_angle_rate_rad_s
        st.ki, st.integral_limit, st.dt_ap = p.integral_gain_1_s, p.integral_limit_nm, ap._dt
        st.moment_alpha = ap._moment_alpha
        s = sim.sim.sensors
        st.ahrs_noise_on = int(s.ahrs_attitude_noise_rad > 0.0 or s.ahrs_gyro_noise_rad_s > 0.0)
        st.ahrs_att_sd, st.ahrs_gyro_sd = s.ahrs_attitude_noise_rad, s.ahrs_gyro_noise_rad_s
        st.mocap_period = sim.mocap.period
        st.mocap_pos_sd, st.mocap_att_sd = s.mocap_position_noise_m, s.mocap_attitude_noise_rad
        st.mocap_latency = s.mocap_latency_s
        st.gyro_sd, st.enc_sd, st.cell_sd = s.gyro_noise_rad_s, s.joint_encoder_noise_rad, s.tether_load_cell_noise_n
        lay = sim.world.layout
        if ids.ring_point_site >= 0 and lay.upper_ring_W is not None:
            st.radial_site, c = int(ids.ring_point_site), lay.upper_ring_W
        else:
            st.radial_site = -1
            c = lay.pulley_W if lay.pulley_W is not None else lay.body_origin_W
        _doubles(st.radial_c, np.asarray(c, dtype=float)[:2])
        imp = sim._imp
        st.has_world = int(imp is not None)
        if imp is not None:
            st.turb_on = int(sim._turb_sd is not None)
            st.turb_decay = sim._turb_decay
            if sim._turb_sd is not None:
                _doubles(st.turb_sd, sim._turb_sd)
            st.drift_on = int(imp.ahrs_drift_rad_sqrt_s > 0.0)
            st.drift_step = imp.ahrs_drift_rad_sqrt_s * math.sqrt(sim.ap_clock.period_s)
            st.downwash_on = int(imp.downwash_cda_m2 > 0.0)
            st.downwash_gain = imp.downwash_cda_m2 / (math.pi * imp.prop_radius_m**2)
            st.prop_r2 = imp.prop_radius_m**2
            _doubles(st.rotor_xy, sim._rotor_xy)
            st.thrust_noise_on = int(imp.thrust_noise_frac > 0.0)
            st.thrust_noise = imp.thrust_noise_frac
            st.jitter_on, st.jitter_sd = int(imp.mocap_jitter_s > 0.0), imp.mocap_jitter_s
            st.dropout_on, st.dropout = int(imp.mocap_dropout > 0.0), imp.mocap_dropout
        d = sim.data
        st.ctrl_ptr = d.ctrl.ctypes.data
        st.xmat_ptr, st.sensordata_ptr = d.xmat.ctypes.data, d.sensordata.ctypes.data
        st.site_xpos_ptr, st.xpos_ptr = d.site_xpos.ctypes.data, d.xpos.ctypes.data
        st.qpos_ptr, st.qvel_ptr = d.qpos.ctypes.data, d.qvel.ctypes.data
        st.actuator_force_ptr = d.actuator_force.ctypes.data
        self.read_buf = np.zeros(READ_SIZE)
        self.sense_buf = np.zeros(READ_SIZE)  # what the last sam_sense gave (sam_row reads it)
        self._read_args = (ctypes.byref(st), self.read_buf.ctypes.data)
        self.st_ref = ctypes.byref(st)
        self._row: tuple[np.ndarray, int, int] | None = None  # sam_truth's log buffer: array, address, stride
        self._data = d  # the arrays above live as long as it does
        self.switch_cmd = np.ctypeslib.as_array(st.switch_cmd).reshape(MAX_SWITCH, 6)
        self.crane_pos = np.ctypeslib.as_array(st.crane_pos).reshape(MAX_SWITCH, 3)
        self.ring = np.ctypeslib.as_array(st.mocap_ring).reshape(MOCAP_DEPTH, 9)
        self._mocap_out = np.zeros(10)
        self.finished = np.zeros(6)  # what sam_finish hands back
        # the two calls of every period through function objects without argtypes, on arguments
        # converted once (ctypes' per-call conversion is most of a call's cost)
        raw = ctypes.CDLL(self.lib._name)
        self._finish_fn, self._finish_args = raw.sam_finish, (self.st_ref, ctypes.c_void_p(self.finished.ctypes.data))
        self.arm_in = np.zeros(13)  # what sam_arm takes
        self._arm_fn, self._arm_args = raw.sam_arm, (self.st_ref, ctypes.c_void_p(self.arm_in.ctypes.data))
        self._sense_fn, self._sense_out = raw.sam_sense, ctypes.c_void_p(self.sense_buf.ctypes.data)
        self._row_fn = raw.sam_row  # (its row's address as a c_void_p: a bare int would pass as a C int)
        self._mocap_args = (self.st_ref, self._mocap_out.ctypes.data)
        self.cmd_obj: Any = None
        # the most steps one call may run: its SDK releases or crane chunks must fit the fixed
        # arrays (a longer advance is run as several calls, each ending on a tick of the bus or
        # the inner loop, where the reference's chunks end too; the motion capture's samples go
        # to its ring, which drops the oldest as the reference's deque does)
        ticks_per_s = 1.0 / sim.ap_clock.period_s + 1.0 / sim.bus_clock.period_s
        self.max_steps = int((MAX_SWITCH - 2) / (ticks_per_s * sim.dt))
        gap = max(sim.ap_clock.next_after(0), sim.bus_clock.next_after(0)) + 1  # steps between two ticks, at most
        if self.max_steps < gap:
            raise NativeUnavailableError(
                f"{self.max_steps} steps per call of the C loop, fewer than between two ticks of its clocks ({gap})"
            )
        self.bind(sim)

    def bind(self, sim: SimulatorCore) -> None:
        """Point the C state at the simulator's arrays and generators (after a reset: new generators)."""
        st = self.st
        shared = {
            "servo_q": sim.servos.q,
            "servo_ref": sim.servos.ref,
            "hand_closure": sim._hand_closure,
            "hand_target": sim._hand_target,
            "integral": sim.autopilot._integral,
            "moment": sim.autopilot._moment,
            "turb": sim._turb,
            "ext_base": sim._ext_base,
            "ext_hands": sim._ext_hands,
            "ahrs_world": sim._ahrs_world,
            "gyro_bias": sim._gyro_bias,
            "build_gain": sim._build_gain,
            "rotor_throttle": sim._rotor_throttle,
        }
        for name, arr in shared.items():
            if arr.dtype != np.float64 or not arr.flags.c_contiguous:
                raise NativeUnavailableError(f"{name}: the native loop needs a contiguous float64 array")
            setattr(st, name, arr.ctypes.data)
        self._keep = (shared, sim.rng, sim._rng_world, sim._rng_telemetry)  # alive while the C state points at them
        st.rng = sim.rng.bit_generator.ctypes.bit_generator.value
        st.rng_world = sim._rng_world.bit_generator.ctypes.bit_generator.value
        st.rng_telemetry = sim._rng_telemetry.bit_generator.ctypes.bit_generator.value
        sim.mocap.attach(self)  # its buffer and filter in C from now on
        self.cmd_obj = None

    def read(self) -> np.ndarray:
        """The sensors' and the world's values now, before any noise (:data:`READ`; overwritten
        by the next call)."""
        self.lib.sam_read(*self._read_args)
        return self.read_buf

    def sense(self, t: float) -> np.ndarray:
        """What the sensors say at time ``t`` (now): :data:`READ`'s layout, the motion capture's
        newest delivered sample read and :meth:`Simulator.state`'s noise drawn, in its order; a
        new array each call."""
        self._sense_fn(self.st_ref, ctypes.c_double(t), self._sense_out)
        return self.sense_buf.copy()

    # the motion capture's buffer and filter, in C once a simulator's MotionCapture is attached

    def mocap_load(self, samples: list[tuple[float, float, Any, Any]], filt: tuple[Any, Any, Any, float, bool]) -> None:
        """Take over a buffer (oldest first) and the velocity filter (p, quat, v, delivered t, have)."""
        st = self.st
        rows = samples[-MOCAP_DEPTH:]
        for j, (ts, td, p, q) in enumerate(rows):
            self.ring[j] = (ts, td, *p, *q)
        st.ring_n, st.ring_head = len(rows), len(rows) % MOCAP_DEPTH
        p, q, v, delivered, have = filt
        _doubles(st.m_p, p)
        _doubles(st.m_q, q)
        _doubles(st.m_v, v)
        st.m_delivered, st.m_have = float(delivered), int(have)

    def mocap_push(self, ts: float, td: float, p: Any, q: Any) -> None:
        """A sample taken in Python (a reference period's), into the ring."""
        st = self.st
        self.ring[st.ring_head] = (ts, td, *p, *q)
        st.ring_head = (st.ring_head + 1) % MOCAP_DEPTH
        st.ring_n = min(st.ring_n + 1, MOCAP_DEPTH)

    def mocap_read(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`MotionCapture.read` on the ring: (p_W, quat, v_W), new arrays."""
        self.lib.sam_mocap_read(self._mocap_args[0], t, self._mocap_args[1])
        out = self._mocap_out
        return out[0:3].copy(), out[3:7].copy(), out[7:10].copy()

    def mocap_samples(self) -> list[tuple[float, float, np.ndarray, np.ndarray]]:
        """The buffered samples, oldest first."""
        st = self.st
        rows = [self.ring[(st.ring_head - st.ring_n + j) % MOCAP_DEPTH] for j in range(st.ring_n)]
        return [(float(r[0]), float(r[1]), r[2:5].copy(), r[5:9].copy()) for r in rows]

    @property
    def mocap_delivered_t(self) -> float:
        return float(self.st.m_delivered)

    @property
    def mocap_valid(self) -> bool:
        return bool(self.st.m_have)

    def _row_address(self, buf: np.ndarray, i: int) -> int:
        row = self._row
        if row is None or row[0] is not buf:  # the address once per buffer: ctypes' .data costs microseconds
            if buf.dtype != np.float64 or buf.ndim != 2 or not buf.flags.c_contiguous or buf.shape[1] < ROW_HEAD:
                raise ValueError(
                    f"the log buffer must be a C-contiguous float64 (n, >= {ROW_HEAD}) array,"
                    f" got {buf.dtype} {buf.shape}"
                )
            row = self._row = (buf, buf.ctypes.data, buf.strides[0])
        if not 0 <= i < buf.shape[0]:
            raise IndexError(f"row {i} of a log buffer of {buf.shape[0]} rows")
        return row[1] + i * row[2]

    def truth_into(self, buf: np.ndarray, i: int, t: float) -> None:
        """Row ``i`` of ``buf`` (2-D, C-contiguous float64, at least :data:`ROW_HEAD` columns)
        gets the truth at time ``t`` in its first columns (:data:`TRUTH`)."""
        self.lib.sam_truth(self.st_ref, t, self._row_address(buf, i))

    def row_into(self, buf: np.ndarray, i: int, t: float, command: bool) -> None:
        """:meth:`truth_into`, and after it the sensors' values of the last :meth:`sense`
        (:data:`SENSED`) and, if ``command``, the command flown (:data:`COMMANDED`)."""
        at = ctypes.c_void_p(self._row_address(buf, i))
        self._row_fn(self.st_ref, ctypes.c_double(t), self._sense_out, at, 1 if command else 0)

    def arm(self, step: int, end: int, next_sample_t: float, ap: Any, c: Any) -> None:
        """Arm the loop for steps [step, end) on this thread (sam_arm), with the autopilot's state
        and, where it is not the one flown so far, the command ``c`` it starts on."""
        new = c is not self.cmd_obj
        self.arm_in[:7] = (step, end, next_sample_t, ap.saturated, ap.saturation_count, ap._thrust_n, float(new))
        if new:
            self.arm_in[7:] = _command_values(c)
            self.cmd_obj = c
        self._arm_fn(*self._arm_args)

    def finish(self) -> None:
        """Disarm after the step (sam_finish); what it hands back is in ``finished``."""
        self._finish_fn(*self._finish_args)

    def set_switch(self, i: int, tick: int, c: Any) -> None:
        """The ``i``-th SDK release of this period: command ``c`` from inner-loop tick ``tick``."""
        self.st.switch_tick[i] = tick
        self.switch_cmd[i] = _command_values(c)


def _command_values(c: Any) -> tuple[float, ...]:
    return (
        float(c.thrust_fraction),
        float(c.roll),
        float(c.pitch),
        float(c.yaw_rate),
        1.0 if c.horizontal_mode == "rate" else 0.0,
        1.0 if c.motors_off else 0.0,
    )


def main() -> int:
    """``python -m samavatar.sim.native``: build the library (or say why not)."""
    return build_main("native inner loops", build, (NativeUnavailableError,), "the simulator runs the Python reference")


if __name__ == "__main__":
    raise SystemExit(main())
