"""The onboard stack's numerics in C: the arm's CLIK, the whole-body mass properties, the
attitude law, the hands' forces, the wrench observer, the health monitor's usual tick, and the
stack's whole usual tick (sam_stack_tick: one call for health, planner, base, arms, neck, hands,
guard and observation; OnboardStack packs its state in and takes it back out each tick).

``onboard.c`` does, on fixed-size arrays, what :meth:`samavatar.control.arm.ArmClik.velocity`
and :class:`samavatar.mass.MassModel` (``frames``, ``evaluate``) and the others do in numpy:
those stay the readable reference, and ``tests/test_onboard_native.py`` holds the two equal
(within 1e-12: the solves are the same LU with partial pivoting, the smallest singular value a
Jacobi iteration instead of LAPACK's SVD). Where the reference would take its rare SVD path (a
closed-form solve that is singular, fewer free joints than task rows), or the health monitor
has a fault to name, the C function says so and the reference runs for that call.

The library is compiled on first use (plain C and libm; :mod:`samavatar.cbuild`) and cached;
``python -m samavatar.control.native`` builds it. Without a compiler the stack says so once on
stderr and runs the numpy reference; ``SAMAVATAR_NATIVE=0`` asks for the reference.
"""

from __future__ import annotations

import ctypes
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np

from samavatar.cbuild import BuildError, build_main, compile_library, field_slices
from samavatar.mass import MassModel
from samavatar.params import RobotParams

P = ctypes.c_void_p
CLIK_CONSTS = 264

_LIB: ctypes.CDLL | None = None
_FAILED: str | None = None
_SAID = False


# The health monitor's numbers (onboard.c's sam_health_check): its constants, the inputs of one
# tick, its state between ticks and the safe state it gives back, each a float64 array of named
# fields (name, size) that onboard.c reads through the #defines of health_header().
HEALTH_CONSTS = (
    ("mocap_max_age", 1),
    ("max_speed", 1),
    ("jump_floor", 1),
    ("max_turn", 1),
    ("ws_lo", 3),
    ("ws_hi", 3),
    ("gyro_max", 1),
    ("gyro_ticks", 1),
    ("hand_error", 1),
    ("hand_ticks", 1),
    ("stall_ticks", 1),
    ("rotor_out_ratio", 1),
    ("rotor_stuck_speed", 1),
    ("rotor_stuck_margin", 1),
    ("rotor_min_median", 1),
    ("rotor_ticks", 1),
    ("n_rotors", 1),
    ("rotor_tau", 1),
    ("slack_fraction", 1),
    ("overload_n", 1),
    ("tether_ticks", 1),
    ("rigid_window", 1),
    ("rigid_ref", 1),
    ("rigid_motion", 1),
    ("rigid_force", 1),
    ("rigid_recent_s", 1),
    ("rigid_recent_m", 1),
    ("ahrs_max", 1),
    ("ahrs_ticks", 1),
    ("joints", 57),  # sam_joints_new's constants
)
MAX_ROTORS = 8
# A safe state's arrays as the C tick gives them back and keeps the last good one (RobotState's
# fields of the same names, in this order)
SAFE = (
    ("p_W", 3),
    ("v_W", 3),
    ("quat_WB", 4),
    ("euler_rad", 3),
    ("w_B", 3),
    ("q_lb", 12),
    ("dq_lb", 12),
    ("q_motors_rad", 14),
    ("hand_closure", 2),
)
SAFE_AT, SAFE_SIZE = field_slices(SAFE)
# the state's arrays the C tick takes (attribute, input field of HEALTH_IN, whose size is the
# array's; "": the motor references)
STATE_ARRAYS = (
    ("p_W", "p"),
    ("quat_WB", "quat"),
    ("v_W", "v"),
    ("w_B", "w"),
    ("q_lb", "q"),
    ("dq_lb", "dq"),
    ("q_motors_rad", "qm"),
    ("hand_closure", "closure"),
    ("", "refs"),
)
HEALTH_IN = (
    ("t", 1),
    ("age", 1),
    ("p", 3),
    ("quat", 4),
    ("v", 3),
    ("w", 3),
    ("q", 12),
    ("dq", 12),
    ("qm", 14),
    ("closure", 2),
    ("refs", 12),
    ("cmd_c", 2),
    ("have_cmd", 1),
    ("speed", MAX_ROTORS),
    ("rcmd", MAX_ROTORS),
    ("have_rotors", 1),
    ("tension", 1),
    ("f_t", 1),
    ("z_ref", 1),
    ("have_z_ref", 1),
    ("ahrs", 3),
    ("have_ahrs", 1),
)
HEALTH_STATE = (
    ("have_good", 1),
    ("good_t", 1),
    ("good", SAFE_SIZE),  # the last good state's arrays (SAFE)
    ("good_tension", 1),
    ("have_last_w", 1),
    ("last_w", 3),
    ("gyro_run", 1),
    ("joints", 60),  # sam_joints_check's state (NativeJoints.st)
    ("have_joints", 1),
    ("stall_run", 2),
    ("have_last_closure", 1),
    ("last_closure", 2),
    ("hand_run", 2),
    ("have_lag", 1),
    ("rotor_t", 1),
    ("lag", MAX_ROTORS),
    ("out_run", 1),
    ("stuck_run", 1),
    ("weak_run", 1),
    ("slack_run", 1),
    ("overload_run", 1),
    ("ahrs_run", 1),
    ("ahrs_offset", 2),
    ("zh_head", 1),  # the rigid-rope window: a ring of (t, z_ref, z, rope force) in its own array
    ("zh_n", 1),
)
HEALTH_OUT = (("safe", SAFE_SIZE), ("tension", 1), ("age", 1), ("tether_n", 1))
ZH_CAP = 1024  # the rigid-rope window's ring (1 s at 100 Hz takes 101); fuller: the reference


# The whole stack's usual tick (onboard.c's sam_stack_tick; OnboardStack._fused_tick packs and
# unpacks it): its constants, one tick's inputs (the operator's intent and the state the Python
# objects keep between ticks: C keeps none of it) and its outputs, each a float64 array of named
# fields as above. The parts' own arrays (the health monitor's, the attitude law's, the hand-force
# estimate's, the observer's) are reached through the pointer table TICK_PTRS.
TICK_CONSTS = (
    ("dt", 1),
    ("max_climb", 1),
    ("band", 1),
    ("max_yaw_rate", 1),
    ("max_hand_speed", 1),
    ("max_head_rate", 1),
    ("reach", 1),
    ("shoulders", 6),  # each arm's shoulder in {B} (the planner's workspace spheres)
    ("mass", 1),
    ("g", 1),
    ("max_thrust", 1),
    ("b1", 1),
    ("k1", 1),
    ("k_yaw", 1),
    ("mounts_inv", 24),  # each arm's {B} -> arm base frame: R (9, row major), p (3)
    ("mounts_R", 18),  # each arm's mount rotation (the palm's orientation in {B})
    ("tilt_offset", 1),
    ("head_lo", 2),
    ("head_hi", 2),
    ("hand_rate", 1),
    ("F_pinv", 30),  # joint references to motor references (6 x 5, row major)
    ("arm_lo", 5),
    ("arm_hi", 5),
    ("pose", 1),  # the arms' task: 1 pose, 0 position
    ("mode", 1),  # the base law: 0 dji (angle mode), 1 proposed, 2 whole-body
    ("tilt_lim", 1),  # the guard's limits: angle mode, rate mode, yaw rate
    ("rate_lim", 1),
    ("yaw_lim", 1),
    ("hand_every", 1),
)
TICK_IN = (
    ("climb", 1),
    ("yaw_rate", 1),
    ("has_targets", 1),
    ("targets", 6),
    ("has_head", 1),
    ("head", 2),
    ("has_closure", 1),
    ("closure", 2),
    ("has_joints", 1),
    ("joints", 10),
    ("has_orient", 1),
    ("orient", 18),
    ("z_ref", 1),
    ("psi_ref", 1),
    ("hands_ref", 6),
    ("head_ref", 2),
    ("z0", 1),
    ("q_arms", 10),
    ("hand_cmd", 2),
    ("f_t", 1),
    ("hover", 1),
    ("hover_bias", 1),
    ("hold_thrust", 1),
    ("hand_ticks", 1),
    ("has_flown", 1),
    ("flown", 3),
    ("hand_torque", 3),
    ("hand_force", 3),
    ("cancel", 2),  # whole-body: the observer's roll and pitch torque taken off (else zero)
    ("hand_back", 1),  # 2 or 3: hand the tick back where C would with that code (the tests' lever)
)
TICK_OUT = (
    ("z", 1),
    ("psi", 1),
    ("yaw_rate", 1),
    ("hands", 6),
    ("targets_ok", 1),
    ("clamped", 2),
    ("head", 2),
    ("joints_ok", 1),
    ("orient_ok", 1),
    ("ap", 4),  # thrust fraction, roll rate, pitch rate, yaw rate (guarded)
    ("saturated", 1),
    ("q_arms", 10),
    ("clik", 1),  # the arms stepped on the CLIK (1) or were set to joint targets (0)
    ("diag", 6),  # each arm's sigma_min, w1, damping
    ("motors", 12),
    ("head_q", 2),
    ("hand_cmd", 2),
    ("closure", 2),
    ("hover_bias", 1),
    ("hold_thrust", 1),
    ("ff", 3),
    ("com", 3),
    ("inertia", 9),
    ("hand_ticks", 1),
    ("hands_read", 1),
    ("obs_code", 1),  # the observer's step: -1 none (its line not yet full), -2 not ok (angle mode), else its code
)
TICK_PTRS = (
    "consts",
    "in",
    "out",
    "health",
    "health_in",
    "health_st",
    "health_zh",
    "health_out",
    "mass",
    "att_in",
    "att_out",
    "frames",
    "clik_left",
    "clik_right",
    "hands",
    "hands_in",
    "hands_st",
    "hands_out",
    "obs_in",
    "obs_st",
    "obs_out",
)


def health_header() -> str:
    """The #defines through which onboard.c reads the health and the stack tick's arrays."""
    lines = []
    tables: tuple[tuple[str, tuple[tuple[str, int], ...]], ...] = (
        ("HC", HEALTH_CONSTS),
        ("HI", HEALTH_IN),
        ("HS", HEALTH_STATE),
        ("HO", HEALTH_OUT),
        ("HX", SAFE),
        ("TC", TICK_CONSTS),
        ("TI", TICK_IN),
        ("TO", TICK_OUT),
    )
    for prefix, fields in tables:
        at, n = field_slices(fields)
        lines += [f"#define {prefix}_{name.upper()} {sl.start}" for name, sl in at.items()]
        lines.append(f"#define {prefix}_SIZE {n}")
    lines += [f"#define H_MAX_ROTORS {MAX_ROTORS}", f"#define H_ZH_CAP {ZH_CAP}"]
    lines += [f"#define TP_{name.upper()} {k}" for k, name in enumerate(TICK_PTRS)]
    lines.append(f"#define TP_SIZE {len(TICK_PTRS)}")
    return "\n".join(lines) + "\n"


def build() -> Path:
    """Compile ``onboard.c`` (once per source) and return the library's path."""
    src = Path(__file__).with_name("onboard.c").read_text()
    files = {"onboard.c": src, "health_layout.h": health_header()}
    return compile_library("onboard", files, "onboard.c", [], [])


def library() -> ctypes.CDLL:
    """The loaded library (BuildError with the reason where it cannot be built or loaded)."""
    global _LIB, _FAILED
    if _LIB is not None:
        return _LIB
    if _FAILED is not None:
        raise BuildError(_FAILED)
    try:
        lib = ctypes.CDLL(str(build()))
    except (OSError, BuildError) as exc:
        _FAILED = str(exc)
        raise BuildError(_FAILED) from None
    lib.sam_clik_new.argtypes = [P]
    lib.sam_clik_new.restype = P
    lib.sam_mass_new.argtypes = [P, P]
    lib.sam_mass_new.restype = P
    lib.sam_free.argtypes = [P]
    lib.sam_free.restype = None
    lib.sam_clik_velocity.argtypes = [P, P, P, P, ctypes.c_int, P, P]
    lib.sam_clik_velocity.restype = ctypes.c_int
    lib.sam_clik_pose.argtypes = [P, P, P]
    lib.sam_clik_pose.restype = None
    lib.sam_mass_frame_count.argtypes = [P]
    lib.sam_mass_frame_count.restype = ctypes.c_int
    lib.sam_mass_frames.argtypes = [P, P, P]
    lib.sam_mass_frames.restype = None
    lib.sam_mass_evaluate.argtypes = [P, P, P]
    lib.sam_mass_evaluate.restype = None
    lib.sam_hands_new.argtypes = [P, P]
    lib.sam_hands_new.restype = P
    lib.sam_hands_static.argtypes = [P, P, P, P, P, P, ctypes.c_int, P]
    lib.sam_hands_static.restype = ctypes.c_int
    lib.sam_joints_new.argtypes = [P]
    lib.sam_joints_new.restype = P
    lib.sam_joints_check.argtypes = [P, P, P, P, P, P]
    lib.sam_joints_check.restype = ctypes.c_int
    lib.sam_attitude.argtypes = [P, P, P, P]
    lib.sam_attitude.restype = None
    lib.sam_observer_step.argtypes = [P, P, P]
    lib.sam_observer_step.restype = ctypes.c_int
    lib.sam_health_new.argtypes = [P]
    lib.sam_health_new.restype = P
    _LIB = lib
    return lib


def available(verbose: bool = True) -> bool:
    """Whether the C numerics can run here; says why not once per process (stderr)."""
    global _SAID
    if os.environ.get("SAMAVATAR_NATIVE", "1") == "0":
        return False
    try:
        library()
        return True
    except BuildError as exc:
        if verbose and not _SAID:
            _SAID = True
            sys.stderr.write(f"samavatar: native onboard numerics unavailable ({exc}); running the numpy reference\n")
        return False


def wanted(native: bool | None, what: str) -> bool:
    """Whether a part runs in C: ``native`` False never; None where the library builds (said once
    otherwise); True, or a BuildError naming ``what``."""
    if native is False:
        return False
    if available():
        return True
    if native:
        raise BuildError(f"the native {what} is not available here")
    return False


class _Handle:
    """A C object made once (its constants copied in), freed with its owner."""

    def __init__(self, lib: ctypes.CDLL, ptr: int | None) -> None:
        if not ptr:
            raise BuildError("the native library refused the model's sizes")
        self._lib, self.ptr = lib, ptr

    def __del__(self) -> None:
        lib = getattr(self, "_lib", None)
        if lib is not None:
            lib.sam_free(self.ptr)


def _addr(a: np.ndarray) -> int:
    return int(a.ctypes.data)


class NativeClik:
    """One arm's CLIK velocity in C. Inputs and outputs live in preallocated arrays (their
    addresses taken once): a call copies q, x_d, R_d in and reads dq and the diagnostics out."""

    def __init__(self, consts: np.ndarray) -> None:
        lib = library()
        c = np.ascontiguousarray(consts, dtype=np.float64)
        if c.shape != (CLIK_CONSTS,):
            raise ValueError(f"CLIK constants must have shape ({CLIK_CONSTS},), got {c.shape}")
        self._h = _Handle(lib, lib.sam_clik_new(_addr(c)))
        self._fn = lib.sam_clik_velocity
        self.q, self.x_d, self.R_d = np.zeros(5), np.zeros(3), np.zeros((3, 3))
        self.dq, self.diag = np.zeros(5), np.zeros(3)
        self._args = (self._h.ptr, *(_addr(a) for a in (self.q, self.x_d, self.R_d)))
        self._out = (_addr(self.dq), _addr(self.diag))
        self._pose_fn, self.T = lib.sam_clik_pose, np.zeros((4, 4))
        self._pose_args = (self._h.ptr, self._args[1], _addr(self.T))

    def pose(self, q: np.ndarray) -> np.ndarray:
        """The last frame's pose at q (DHChain.forward): a new (4, 4) array."""
        self.q[:] = q
        self._pose_fn(*self._pose_args)
        return self.T.copy()

    def velocity(self, q: np.ndarray, x_d: np.ndarray, R_d: Any, pose: bool) -> bool:
        """Fill ``dq`` and ``diag`` (sigma_min, w1, damping); False: run the reference."""
        self.q[:] = q
        self.x_d[:] = x_d
        if pose:
            self.R_d[:] = R_d
        h, a, b, c = self._args
        return bool(self._fn(h, a, b, c, 1 if pose else 0, *self._out) == 0)


class NativeMass:
    """A mass model's frames and mass properties in C (constants from the Python model)."""

    def __init__(self, ints: np.ndarray, doubles: np.ndarray) -> None:
        lib = library()
        i = np.ascontiguousarray(ints, dtype=np.intc)
        d = np.ascontiguousarray(doubles, dtype=np.float64)
        self._h = _Handle(lib, lib.sam_mass_new(_addr(i), _addr(d)))
        self.n_frames = int(lib.sam_mass_frame_count(self._h.ptr))
        self._frames_fn, self._eval_fn = lib.sam_mass_frames, lib.sam_mass_evaluate
        self.q = np.zeros(int(i[1]))
        self.out = np.zeros(21)
        self._q_addr, self._out_addr = _addr(self.q), _addr(self.out)

    def frames(self, q: np.ndarray) -> np.ndarray:
        """A new (n_frames, 4, 4) array of the frames at q."""
        self.q[:] = q
        F = np.empty((self.n_frames, 4, 4))
        self._frames_fn(self._h.ptr, self._q_addr, _addr(F))
        return F

    def evaluate(self, F: np.ndarray) -> np.ndarray:
        """(21,): CoM (3), inertia about O' (9), about the CoM (9), row major, on frames F."""
        self._eval_fn(self._h.ptr, _addr(F), self._out_addr)
        return self.out


def mass_model(robot: RobotParams, native: bool | None) -> MassModel:
    """A mass model whose frames and properties run in C: ``native`` None where the library builds
    (numpy otherwise), True or a BuildError, False never."""
    model = MassModel(robot)
    if wanted(native, "mass model") and not model.use_native(NativeMass(*model.native_constants())) and native:
        raise BuildError("the native mass model does not fit this robot")
    return model


class NativeAttitude:
    """BaseController.attitude_rates in C on a mass model's handle: ``inp`` (47) in, ``out`` (18)
    and the frames at q_lb (a new read-only array, the mass model's memo) back."""

    def __init__(self, mass: NativeMass) -> None:
        lib = library()
        self._fn, self._mass = lib.sam_attitude, mass
        self.inp, self.out = np.zeros(47), np.zeros(18)
        self._addrs = (_addr(self.inp), _addr(self.out))

    def run(self) -> np.ndarray:
        F = np.empty((self._mass.n_frames, 4, 4))
        self._fn(self._mass._h.ptr, self._addrs[0], _addr(F), self._addrs[1])
        return F


class NativeHands:
    """HandForceEstimator.static_forces in C, on the mass model's frames."""

    def __init__(self, slots: np.ndarray, doubles: np.ndarray) -> None:
        lib = library()
        i = np.ascontiguousarray(slots, dtype=np.intc)
        d = np.ascontiguousarray(doubles, dtype=np.float64)
        if i.shape != (2, 6) or d.shape != (71,):
            raise ValueError(f"hand-force constants must be (2, 6) ints and 71 doubles, got {i.shape}, {d.shape}")
        self._h = _Handle(lib, lib.sam_hands_new(_addr(i), _addr(d)))
        self._fn = lib.sam_hands_static
        self.q, self.qm, self.g = np.zeros(12), np.zeros(14), np.zeros(3)
        self.local = np.zeros((2, 4, 3))
        self.out = np.zeros(14)
        self._addrs = (_addr(self.q), _addr(self.qm), _addr(self.g), _addr(self.local))
        self._out = _addr(self.out)
        # update: its inputs (R, q_lb, q_m, closure, has_closure, arms_ok), the filter's state
        # (the estimator's own: it and the reference share it), its outputs
        self.up_in, self.up_out = np.zeros(38), np.zeros(28)
        self.up_st = np.zeros(8)
        self.R, self.q_lb, self.q_m = self.up_in[0:9], self.up_in[9:21], self.up_in[21:33]
        self.closure = self.up_in[33:35]
        o = self.up_out  # its fields, shaped as the estimate's
        self.force_B, self.force_W, self.palm_B = o[0:6].reshape(2, 3), o[6:12].reshape(2, 3), o[12:18].reshape(2, 3)
        self.valid = o[18:20]
        self._up_fn = ctypes.CDLL(lib._name).sam_hands_update
        self._up_args = (P(self._h.ptr), *(P(_addr(a)) for a in (self.up_in, self.up_st, self.up_out)))

    def static_forces(self, F: np.ndarray, q: np.ndarray, qm: np.ndarray, g: np.ndarray, local: np.ndarray) -> bool:
        """Fill ``out``: f (2 x 3), sigma (2), points (2 x 3); False: run the reference."""
        nk = local.shape[1]
        self.q[:] = q
        self.qm[: qm.shape[0]] = qm
        self.g[:] = g
        self.local.reshape(-1)[: 2 * nk * 3] = local.reshape(-1)  # (2, nk, 3), packed
        return bool(self._fn(self._h.ptr, _addr(F), *self._addrs, nk, self._out) == 0)

    def update(self, F: np.ndarray, has_closure: bool, arms_ok: tuple[bool, bool]) -> bool:
        """HandForceEstimator.update on frames F, its readings already in ``R``, ``q_lb``,
        ``q_m``, ``closure`` (finite): True, ``up_out`` and ``up_st`` updated; False, the
        reference decides it (nothing changed)."""
        x = self.up_in
        x[35] = 1.0 if has_closure else 0.0
        x[36] = 1.0 if arms_ok[0] else 0.0
        x[37] = 1.0 if arms_ok[1] else 0.0
        h, a, b, c = self._up_args
        return bool(self._up_fn(h, P(_addr(F)), a, b, c) == 0)


class NativeJoints:
    """HealthMonitor._check_joints' numbers in C. The monitor's joint state (last readings, stuck
    runs, last motors) lives in ``st`` (60: a new array, or a view of the health state's); the
    monitor's attributes are views of it after a call (its Python path may rebind them: the next
    call copies them back in)."""

    NAMES = ("_last_qlb", "_last_motor_side", "_enc_runs", "_enc_motion", "_last_motors")

    def __init__(self, consts: np.ndarray, st: np.ndarray | None = None) -> None:
        lib = library()
        c = np.ascontiguousarray(consts, dtype=np.float64)
        if c.shape != (57,):
            raise ValueError(f"joint-check constants must have shape (57,), got {c.shape}")
        self._h = _Handle(lib, lib.sam_joints_new(_addr(c)))
        self._fn = lib.sam_joints_check
        self.q, self.qm, self.refs = np.zeros(12), np.zeros(14), np.zeros(12)
        self.st, self.out = (np.zeros(60) if st is None else st), np.zeros(36)
        self.views = [self.st[12 * k : 12 * k + 12] for k in range(5)]
        self._addrs = tuple(_addr(a) for a in (self.q, self.qm, self.refs, self.st, self.out))

    def check(self, monitor: Any, q: np.ndarray, qm: np.ndarray, refs: np.ndarray) -> bool:
        """One tick's numbers; True: a joint is bad (``out``: bad, motor side, stalled)."""
        for name, view in zip(self.NAMES, self.views, strict=True):
            cur = getattr(monitor, name)
            if cur is not view:
                view[:] = cur
                setattr(monitor, name, view)
        self.q[:] = q
        self.qm[:] = qm
        self.refs[:] = refs
        return bool(self._fn(self._h.ptr, *self._addrs))


class NativeHealth:
    """HealthMonitor._check's usual tick in C (sam_health_check): the constants (HEALTH_CONSTS),
    the tick's inputs ``inp``, the state between ticks ``st`` and the rigid-rope window's ring
    ``zh``, the safe state ``out``; ``at_*`` name each field's slice."""

    def __init__(self, consts: np.ndarray) -> None:
        lib = library()
        self.at_c, n_c = field_slices(HEALTH_CONSTS)
        self.at_in, n_in = field_slices(HEALTH_IN)
        self.at_st, n_st = field_slices(HEALTH_STATE)
        self.at_out, n_out = field_slices(HEALTH_OUT)
        c = np.ascontiguousarray(consts, dtype=np.float64)
        if c.shape != (n_c,):
            raise ValueError(f"health constants must have shape ({n_c},), got {c.shape}")
        self.rotor_shape = (int(c[self.at_c["n_rotors"]][0]),)  # the ESC readings' shape
        self._h = _Handle(lib, lib.sam_health_new(_addr(c)))
        self.inp, self.st, self.out = np.zeros(n_in), np.zeros(n_st), np.zeros(n_out)
        self.zh = np.zeros((ZH_CAP, 4))
        self.views = {name: self.inp[sl] for name, sl in self.at_in.items()}
        # the state's arrays (attribute, input view, shape; "" for the motor references)
        self.arrays = tuple((attr, self.views[key], self.views[key].shape) for attr, key in STATE_ARRAYS)
        if self.at_out["safe"].start != 0:
            raise ValueError("the safe state must lead the health output (health._state_from reads it so)")
        self.o_tension, self.o_tether_n = self.at_out["tension"].start, self.at_out["tether_n"].start
        ix = {name: sl.start for name, sl in self.at_in.items()}
        self.t, self.age, self.tension, self.f_t, self.z_ref = ix["t"], ix["age"], ix["tension"], ix["f_t"], ix["z_ref"]
        self.have_cmd, self.have_rotors = ix["have_cmd"], ix["have_rotors"]
        self.have_ahrs, self.have_z_ref = ix["have_ahrs"], ix["have_z_ref"]
        # through a function object without argtypes (ctypes' per-call conversion is half a call's
        # cost), on the addresses as c_void_p (a bare int would pass as a C int)
        self._fn = ctypes.CDLL(lib._name).sam_health_check
        self._args = (P(self._h.ptr), *(P(_addr(a)) for a in (self.inp, self.st, self.zh, self.out)))

    def run(self) -> bool:
        """One tick on ``inp``: True, ``st``, ``zh`` and ``out`` updated; False, the reference
        decides it (nothing changed)."""
        return bool(self._fn(*self._args) == 0)


class NativeObserver:
    """WrenchObserver's tick in C: ``inp`` (59) in, ``state`` (77) kept, ``out`` (28) back."""

    def __init__(self) -> None:
        lib = library()
        self._fn = ctypes.CDLL(lib._name).sam_observer_step  # (see NativeHealth)
        self.inp, self.state, self.out = np.zeros(59), np.zeros(77), np.zeros(28)
        self._addrs = tuple(P(_addr(a)) for a in (self.inp, self.state, self.out))

    def reset(self) -> None:
        self.state[:] = 0.0

    def step(self) -> int:
        """One tick on ``inp``: 0, ``out`` holds the estimate; 1, the first tick; 2, not finite."""
        return int(self._fn(*self._addrs))


class NativeStack:
    """OnboardStack's usual tick in C (sam_stack_tick) on the parts' own C objects: ``consts``
    (TICK_CONSTS, filled by the caller), ``inp`` (TICK_IN) and ``out`` (TICK_OUT), with named
    views of the first two (``c``, ``i``) and the starts of the last two (``ii``, ``oi``), and
    ``frames``: where the attitude law leaves the mass model's frames at the tick's joints.
    ``parts``: the pointers of TICK_PTRS after the first three and ``frames``, by name (handles
    and arrays)."""

    def __init__(self, parts: dict[str, Any], n_frames: int) -> None:
        lib = library()
        at_c, n_c = field_slices(TICK_CONSTS)
        at_i, n_i = field_slices(TICK_IN)
        at_o, n_o = field_slices(TICK_OUT)
        self.consts, self.inp, self.out = np.zeros(n_c), np.zeros(n_i), np.zeros(n_o)
        self.c = {k: self.consts[sl] for k, sl in at_c.items()}
        self.i = {k: self.inp[sl] for k, sl in at_i.items()}
        for key, shape in (("targets", (2, 3)), ("orient", (2, 3, 3)), ("hands_ref", (2, 3))):
            self.i[key] = self.i[key].reshape(shape)  # (a view: shaped as what is copied in)
        self.ii = {k: sl.start for k, sl in at_i.items()}  # where each input and output starts
        for key in ("targets", "head", "joints", "orient", "closure"):  # (the stack's pack reads them so)
            if self.ii["has_" + key] != self.ii[key] - 1:
                raise ValueError(f"has_{key} must lie just before {key} in TICK_IN")
        self.oi = {k: sl.start for k, sl in at_o.items()}  # (out is copied before it is read)
        self.frames = np.zeros((n_frames, 4, 4))
        arrays = {"consts": self.consts, "in": self.inp, "out": self.out, "frames": self.frames}
        addrs = []
        for name in TICK_PTRS:
            x = arrays.get(name, parts.get(name))
            if x is None:
                raise ValueError(f"the stack tick needs {name!r}")
            addrs.append(_addr(x) if isinstance(x, np.ndarray) else int(x))
        self._keep = parts  # the arrays and handles the table points into live as long as it
        self._ptrs = (ctypes.c_void_p * len(TICK_PTRS))(*addrs)
        self._fn = ctypes.CDLL(lib._name).sam_stack_tick  # (see NativeHealth)

    def run(self) -> int:
        """One tick on ``inp``: sam_stack_tick's code (0 all in ``out``; 1, 2, 3 see onboard.c)."""
        return int(self._fn(self._ptrs))


def main() -> int:
    """``python -m samavatar.control.native``: build the library (or say why not)."""
    return build_main("native onboard numerics", build, (BuildError,), "the stack runs the numpy reference")


if __name__ == "__main__":
    raise SystemExit(main())
