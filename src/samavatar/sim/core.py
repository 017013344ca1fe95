"""The simulator's build and its parts, below :class:`samavatar.sim.simulator.Simulator`: the world
built from its figures, the clocks of its inner loops, the motor bus's servos, a scheduled push,
the record of the world's truth, and :class:`SimulatorCore`, the state every part of the
simulator shares (what :mod:`samavatar.sim.native` packs into C and the sensors read)."""

from __future__ import annotations

import math
from collections import Counter, deque
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from samavatar.description import rotor_layout
from samavatar.geometry import Array
from samavatar.interfaces import AutopilotCommand, RobotState
from samavatar.params import DEFAULT_SIM, RobotParams, SimParams
from samavatar.sim.autopilot import DJIAutopilot
from samavatar.sim.faults import FaultSet
from samavatar.sim.mjcf import GeneratorKind, SceneName
from samavatar.sim.realism import WorldSpec
from samavatar.sim.sensors import MotionCapture
from samavatar.sim.world import World, build_world, design_robot, generator_force_n
from samavatar.tendons import tendon_matrix

SuspensionTrajectory = Callable[[float], ArrayLike]
"""t [s] -> (3,) world position of the suspension point (crane scene)."""


def small_rotation(roll: float, pitch: float) -> Array:
    """Rx(roll) Ry(pitch): an attitude estimate's error."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    return np.asarray(rx @ ry, dtype=float)


def quat_rotation(q: Array) -> Array:
    """:func:`rotation_from_quat` of a quaternion the simulator made (finite, non-zero): the same
    arithmetic without the checks (this runs every control period)."""
    w, x, y, z = q.tolist()
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def quat_euler(q: Array) -> Array:
    """``euler_from_rotation(rotation_from_quat(q))`` for the simulator's own quaternions, with the
    same arithmetic on the five entries it needs."""
    w, x, y, z = q.tolist()
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    r00, r10, r20 = 1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)
    r21, r22 = 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    return np.array([math.atan2(r21, r22), math.asin(min(max(-r20, -1.0), 1.0)), math.atan2(r10, r00)])


class StepClock:
    """An on-board clock of ``rate_hz`` on the physics step ``dt``: it ticks at the first step at or
    after each of its times (j / rate_hz). Where its period is a whole number of steps that is
    every ``every`` steps; otherwise the ticks fall ``floor`` or ``ceil`` steps apart (a 200 Hz
    bus on 2 ms steps: 0, 6, 10, 16, 20 ms), as a clock of its own seen at the step's times."""

    def __init__(self, rate_hz: float, dt: float) -> None:
        self.period_ns = round(1e9 / rate_hz)
        self.dt_ns = round(dt * 1e9)
        whole = self.period_ns % self.dt_ns == 0
        self.every = self.period_ns // self.dt_ns if whole else 0  # steps per tick, 0: not a whole number
        self.period_s = self.every * dt if whole else 1.0 / rate_hz
        """Its period [s] (as the steps give it where they can)."""

    def ticks(self, k: int) -> bool:
        """Whether it ticks at step ``k`` (a time j / rate in ((k - 1) dt, k dt])."""
        if self.every:
            return k % self.every == 0
        return k == 0 or (k * self.dt_ns) // self.period_ns != ((k - 1) * self.dt_ns) // self.period_ns

    def next_after(self, k: int) -> int:
        """The first step after ``k`` at which it ticks."""
        if self.every:
            return k + self.every - k % self.every
        j = (k * self.dt_ns) // self.period_ns + 1
        return -(-j * self.period_ns // self.dt_ns)


class ServoBank:
    """Position servos: first-order lag toward the reference, capped at each motor's speed."""

    def __init__(self, max_speed_rad_s: Array, time_constant_s: Array, period_s: float) -> None:
        self.max_step = np.asarray(max_speed_rad_s, dtype=float) * period_s
        self.alpha = 1.0 - np.exp(-period_s / np.asarray(time_constant_s, dtype=float))
        self.q = np.zeros(len(self.max_step))
        self.ref = np.zeros(len(self.max_step))
        self._dq = np.zeros(len(self.max_step))

    def set(self, q: Array, index: slice = slice(None)) -> None:
        self.q[index] = q
        self.ref[index] = q

    def update(self) -> None:
        dq = self._dq
        np.subtract(self.ref, self.q, out=dq)
        dq *= self.alpha
        np.minimum(dq, self.max_step, out=dq)
        np.maximum(dq, -self.max_step, out=dq)
        self.q += dq


@dataclass
class Push:
    body: int
    force_W: Array
    point_local: Array  # point of application in the body frame
    t_start: float
    t_end: float


@dataclass
class Truth:
    """Ground truth the onboard software does not see (for logs, tests and plots)."""

    t_s: float
    p_W: Array
    quat_WB: Array
    euler_rad: Array
    v_W: Array
    w_B: Array
    tether_tension_n: float
    thrust_n: float
    rotor_thrust_n: Array
    generator_pos_m: float
    generator_vel_m_s: float
    radial_m: float
    q_lb: Array


# The physics step each scene is simulated at, chosen from evidence (issue 16, item 3).
# - rig: 2 ms. The validation's 30 flights (samavatar validate: 10 per controller, the full
#   sequence) at 1 and 2 ms: every mean of the table within 0.3 %, every spread within 2 % (dji
#   theta 1.9164 +-0.1356 against 1.9166 +-0.1357 deg, proposed 1.2122 +-0.1007 against 1.2122
#   +-0.1005, whole-body 0.3653 against 0.3663; p_z the same to 0.1 mm), max |a_c| 0.640 / 0.530 /
#   0.537 against 0.623 / 0.524 / 0.583 m/s^2 (all 60 flights under the paper's 0.7). The fast
#   sequence (benchmarks/bench_step.py --seeds 30: 90 flights at each step): every RMS mean within
#   0.3 %, no flight over 0.7 at either step (tests/test_sim_scenes.py keeps a sample).
#   The calibrated rope's 4 ms time constant is MuJoCo's floor at 2 ms (twice the step), where its
#   damping takes the rope's stretch rate out in one step (B dt = 1; 0.5 at 1 ms). That picks,
#   flight by flight, whether a climb rests on the rig's upper stop at once or turns back and
#   reaches it seconds later, and so do an 8 ms rope at 1 ms or other rope figures (validate
#   --fast's first proposed flight flips with each): the arrival was in the record of 2-3 % of
#   fast flights at either step while the fast settle was 4 s
#   (experiments.validation.SETTLE_FAST_S, now 8 s as the full mode's).
# - crane: 2 ms. The validation's arm motions flown there (benchmarks/bench_step.py --scene crane:
#   experiments.validation.scene_flight, 4 seeds, proposed and dji, worlds paper-rig and ideal):
#   roll, pitch and yaw RMS within 1 % seed for seed, horizontal within 0.5 % but for one dji
#   flight (p_x +4.7 %, p_y -1.5 %), the largest tilt within 0.3 %, p_z (1-16 mm) within 5.4 %.
#   No contact in the scene.
# - free: 1 ms. A free robot that holds its attitude flies the same at 2 ms (ideal world, the
#   paper's controller: within 1 %, p_y and p_z, a few mm, 5 %), but one that tilts away
#   accelerates off (the DJI baseline under the arms' CoM shift in ideal, 33 m RMS in the record;
#   both controllers in paper-rig, tilted by the build's CoM error on an autopilot without an
#   integrator, 57-77 m), and such flights go another way at 2 ms (ideal, dji: a largest tilt
#   +64 % in one flight; paper-rig, proposed seed 0: 10.2 -> 19.4 deg).
# - the rig with a task's props: 1 ms. The five tasks, seeds 0-29 at both steps (benchmarks/
#   bench_step.py --tasks --seeds 30 [--world ideal]; MuJoCo 4.2, the lock's): in the ideal world
#   (the tasks' own) debris, retrieval and securing 30/30 at either step, reconnection 29/30 at
#   1 ms and 27/30 at 2 ms (seeds 13, 24, 28 lost, none gained), power 17/30 and 21/30; in
#   paper-rig (the default) power 7/30 at 1 ms and 4/30 at 2 ms, debris 30/30, retrieval 0/30,
#   reconnection and securing 0/30 at 1 ms and 1/30 at 2 ms. The scripted operators close their
#   loops on what they see, and at 2 ms a grasp goes another way (reconnection seed 13 in the
#   ideal world mates at 1 ms only: tests/test_sim_scenes.py). Under MuJoCo 4.1 the same sweep
#   gave reconnection 29 against 25 and paper-rig power 8 against 3. 2 ms would run the power
#   task 1.4-1.5x faster. The figures of the other scenes above were measured under MuJoCo 4.1.
SCENE_STEP_S: dict[str, float] = {"rig": 0.002, "crane": 0.002, "free": 0.001}


def physics_step_s(scene: str, props_xml: str = "", extra_xml: str = "") -> float:
    """The physics step a scene is simulated at by default [s] (see SCENE_STEP_S's reasons)."""
    step = SCENE_STEP_S.get(scene, DEFAULT_SIM.physics_dt_s)
    if props_xml.strip() or extra_xml.strip():  # contact with props: never coarser than the default
        step = min(step, DEFAULT_SIM.physics_dt_s)
    return step


class SimulatorCore:
    """A simulator's world and state, set up once (:class:`samavatar.sim.simulator.Simulator` adds
    the stepping, the commands and the faults; its ``reset`` sets what a run starts from)."""

    # set by each reset (samavatar.sim.simulator.Simulator.reset)
    rng: np.random.Generator
    _rng_telemetry: np.random.Generator
    _rng_world: np.random.Generator
    mocap: MotionCapture
    _pushing: bool
    _step: int

    def __init__(
        self,
        scene: SceneName = "rig",
        *,
        robot: RobotParams | None = None,
        sim: SimParams | None = None,
        generator: GeneratorKind | None = None,
        suspension: SuspensionTrajectory | None = None,
        world: World | None = None,
        props_xml: str = "",
        extra_xml: str = "",
        spec: WorldSpec | None = None,
    ) -> None:
        """``sim``: the simulator's figures; None: :data:`DEFAULT_SIM` at the
        scene's physics step (:func:`physics_step_s`)."""
        if sim is None:
            step = physics_step_s(scene, props_xml, extra_xml)
            sim = DEFAULT_SIM if step == DEFAULT_SIM.physics_dt_s else replace(DEFAULT_SIM, physics_dt_s=step)
        self.spec = spec
        cad = robot if robot is not None else design_robot(scene)
        n_rotors = cad.airframe.n_rotors
        self._build_gain = np.ones(n_rotors)  # per-rotor thrust at equal throttle (build scatter)
        if world is None:
            if spec is not None:
                plant, self._build_gain = spec.build_robot(cad)
                world = build_world(scene, plant, spec.build_sim(sim), generator, props_xml, extra_xml)
            else:
                world = build_world(scene, cad, sim, generator, props_xml, extra_xml)
        else:
            cad = world.robot
        self.world = world
        self.cad = cad
        """The robot as designed: what the onboard software's model is made from."""
        self.cad_tether_force_n = generator_force_n(cad, world.generator)
        """The tether force the design gives (the controller's F_t); the plant's may differ."""
        self.scene = self.world.scene
        self.robot = self.world.robot
        self._head_lo = np.array(self.robot.head.chain.q_min_rad, dtype=float)
        self._head_hi = np.array(self.robot.head.chain.q_max_rad, dtype=float)
        self.sim = self.world.sim
        self.model = self.world.model
        self.data = mujoco.MjData(self.model)
        self.ids = self.world.ids
        self.dt = float(self.model.opt.timestep)
        self.k_control = self.sim.steps_per(self.sim.control_rate_hz)
        self.ap_clock = StepClock(self.sim.autopilot.inner_rate_hz, self.dt)  # the A3's inner loop
        self.bus_clock = StepClock(self.sim.arm.motor_bus_rate_hz, self.dt)  # the motor bus
        self.k_ap = self.sim.steps_per(self.sim.autopilot.inner_rate_hz)  # steps per tick (about, where not whole)
        self.k_bus = self.sim.steps_per(self.sim.arm.motor_bus_rate_hz)
        self.control_dt = self.k_control * self.dt
        self.autopilot = DJIAutopilot(self.sim.autopilot, self.robot, rotor_layout(self.robot))
        bus_dt = self.bus_clock.period_s
        arm_speeds = [m.max_output_speed_rad_s for m in self.robot.arm.motors]
        hd = self.sim.head
        # one bank for all 14 motors: left arm 0-5, right arm 6-11, neck 12-13
        self.servos = ServoBank(
            np.array(arm_speeds + arm_speeds + [hd.max_speed_rad_s] * 2),
            np.array([self.sim.arm.servo_time_constant_s] * 12 + [hd.servo_time_constant_s] * 2),
            bus_dt,
        )
        self.r = self.robot.arm.tendons.ratio
        self.F = tendon_matrix(self.r)
        self.suspension = suspension
        self.rejections: Counter[str] = Counter()
        self._pushes: list[Push] = []
        self._key = int(mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY, "hover"))
        self._renderer: mujoco.Renderer | None = None
        self._renderer_size = (0, 0)
        self._snapshot: mujoco.MjData | None = None
        self.faults = FaultSet()
        n = self.robot.airframe.n_rotors
        self._rotor_throttle = np.zeros(n)  # what the autopilot asked of each rotor [N]
        self._rotor_gain = np.ones(n)
        self._rotor_fixed = np.full(n, np.nan)  # a stuck rotor's thrust [N], nan: free
        self._ahrs_bias_rad = 0.0
        self._frozen: dict[tuple[str, int], Any] = {}  # (kind, target) -> what the part said when it stuck
        imp = spec.imperfections if spec is not None else None
        self._imp = imp
        self._sdk_queue: deque[tuple[float, AutopilotCommand]] = deque()
        self._sdk_latest: AutopilotCommand | None = None
        self._sdk_next_t = 0.0
        self._sdk_direct = imp is None or (imp.sdk_rate_hz == 0.0 and imp.sdk_latency_s == 0.0)
        self._turb = np.zeros(6)  # OU state: force (world) and torque (body)
        self._ext_base = np.zeros(6)  # world wrench on the base at its CoM (turbulence)
        self._ext_hands = np.zeros((2, 3))  # world force on each hand (downwash)
        self._ahrs_world = np.zeros(2)  # the A3's own roll/pitch bias this flight [rad]
        self._gyro_bias = np.zeros(3)
        # the OU process's figures, once (None: still air)
        self._turb_sd = (
            np.concatenate([imp.turbulence_force_sd_n, imp.turbulence_torque_sd_nm])
            if imp is not None and imp.has_turbulence
            else None
        )
        self._turb_decay = math.exp(-self.ap_clock.period_s / imp.turbulence_tau_s) if imp is not None else 0.0
        lay = rotor_layout(self.robot)
        r = self.robot.airframe.rotor_radius_m
        self._rotor_xy = np.array([[r * math.cos(a), r * math.sin(a)] for a, _ in lay])
        self._hand_bodies = np.array([int(self.model.site_bodyid[s]) for s in self.ids.palm_sites])
        self._hand_closure = np.zeros(2)
        self._hand_target = np.zeros(2)
        self._qlb_qpos = np.concatenate([self.ids.arm_qpos, self.ids.head_qpos])  # the 12 joints' qpos
        self._qlb_qvel = np.concatenate([self.ids.arm_qvel, self.ids.head_qvel])
        self._sensed: RobotState | None = None  # the last state read whole in C (its log row is written there)
        self._native_last = False  # the last control period ran in C (its autopilot state is C's)
        self.native_periods = 0
        """Calls into the C loop so far (a control period is one; the periods not counted ran the reference)."""

    @property
    def time(self) -> float:
        return float(self.data.time)
