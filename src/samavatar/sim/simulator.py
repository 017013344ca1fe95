"""The simulated SAM-A: reset / step(command) -> state, the same interface a real robot offers.

Inside one control period the physics runs at a fixed step while, on their own clocks,

- the DJI stand-in's inner loop turns the latest autopilot command into rotor thrusts,
- the motor bus moves the arm and neck servos toward their references (rate-limited at
  each motor's speed, first-order lag), and the elastic joints follow F q_m,
- the hands close or open toward their commanded closure at the SoftHand's speed,
- motion capture samples the body pose (delivered with latency and noise),
- scheduled pushes are applied and the crane's suspension point follows its trajectory,
- scheduled faults (:mod:`samavatar.sim.faults`) act where the real ones would,
- a world's imperfections (:mod:`samavatar.sim.realism`) act: the robot is built with its
  build errors, turbulence and downwash push it, the rotors scatter and fluctuate, the A3's
  estimate is biased, mocap samples jitter and drop, and the SDK takes commands at its own
  rate and latency. Without a world (``spec=None``) none of this happens.

Bad commands (wrong shape, non-finite values) are rejected, counted in
:attr:`Simulator.rejections` and replaced by the last good ones: the run goes on.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from samavatar.geometry import Array, all_finite
from samavatar.interfaces import AutopilotCommand, Command, RobotState
from samavatar.params import POSES, RobotParams, SimParams
from samavatar.sim.core import Push, SuspensionTrajectory, small_rotation
from samavatar.sim.faults import LINK_KINDS, Fault
from samavatar.sim.mjcf import GeneratorKind, SceneName
from samavatar.sim.native import MAX_SWITCH, NativeInner, NativeUnavailableError
from samavatar.sim.native import available as native_available
from samavatar.sim.native import say_once as native_unavailable_once
from samavatar.sim.realism import WorldSpec
from samavatar.sim.sensing import SimulatorSensing
from samavatar.sim.sensors import MotionCapture
from samavatar.sim.world import World
from samavatar.tendons import joints_from_motors, motors_from_joints


class Simulator(SimulatorSensing):
    def __init__(
        self,
        scene: SceneName = "rig",
        *,
        robot: RobotParams | None = None,
        sim: SimParams | None = None,
        generator: GeneratorKind | None = None,
        seed: int = 0,
        suspension: SuspensionTrajectory | None = None,
        world: World | None = None,
        props_xml: str = "",
        extra_xml: str = "",
        spec: WorldSpec | None = None,
        native: bool | None = None,
    ) -> None:
        """``native``: run the inner loops in C inside the physics step (:mod:`samavatar.sim.native`);
        None: where it can be built (``SAMAVATAR_NATIVE=0`` says no), True: or raise, False: the
        Python reference. ``sim``: the simulator's figures; None: :data:`DEFAULT_SIM` at the
        scene's physics step (:func:`physics_step_s`)."""
        super().__init__(
            scene,
            robot=robot,
            sim=sim,
            generator=generator,
            suspension=suspension,
            world=world,
            props_xml=props_xml,
            extra_xml=extra_xml,
            spec=spec,
        )
        self._native = None  # the inner loops in C (below), once the first reset has set the run up
        self.reset(seed)
        if native or (native is None and native_available()):
            try:
                self._native = NativeInner(self)
            except NativeUnavailableError as exc:  # this simulator's figures do not fit the C loop
                if native:
                    raise
                native_unavailable_once(str(exc))

    # ------------------------------------------------------------------ set-up

    def reset(self, seed: int = 0) -> RobotState:
        """Back to the ``hover`` keyframe; the seed fixes every random number of the run."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self._key)
        self._native_last = False
        self.rng = np.random.default_rng(seed)
        self._rng_telemetry = np.random.default_rng([seed, 1])  # DJI telemetry: its own stream
        self._rng_world = np.random.default_rng([seed, 2])  # the world's imperfections: their own stream
        imp = self._imp
        self.mocap = MotionCapture(
            self.sim.sensors,
            self.rng,
            jitter_s=imp.mocap_jitter_s if imp else 0.0,
            dropout=imp.mocap_dropout if imp else 0.0,
            rng_world=self._rng_world,
        )
        self._sdk_queue.clear()
        self._sdk_latest = None
        self._sdk_next_t = 0.0
        self._ext_base[:] = 0.0
        self._ext_hands[:] = 0.0
        if imp is not None:  # in place: the native inner loop shares these arrays
            w = self._rng_world.standard_normal(11)
            self._turb[:] = np.concatenate([imp.turbulence_force_sd_n, imp.turbulence_torque_sd_nm]) * w[:6]
            self._ahrs_world[:] = imp.ahrs_bias_sd_rad * w[6:8]
            self._gyro_bias[:] = imp.gyro_bias_sd_rad_s * w[8:11]
        self.autopilot.reset()
        self._set_motors_for(np.array(POSES["home"]))
        self._hand_closure[:] = 0.0
        self._hand_target[:] = 0.0
        self.rejections.clear()
        self._pushes = []
        self._pushing = False
        self._step = 0
        self._restore_faults()
        self.faults.clear()
        if self.ids.crane_mocap >= 0 and self.suspension is not None:
            self.data.mocap_pos[self.ids.crane_mocap] = np.asarray(self.suspension(0.0), dtype=float)
        # hover thrust as the starting command, so that a run starts in equilibrium
        frac = self.world.hover_thrust_n / self.robot.airframe.max_thrust_n
        self.autopilot.set_command(AutopilotCommand(thrust_fraction=frac))
        mujoco.mj_forward(self.model, self.data)
        b = self.ids.base_qpos
        self.mocap.prime(self.time, self.data.qpos[b : b + 3].copy(), self.data.qpos[b + 3 : b + 7].copy())
        if self._native is not None:
            self._native.bind(self)  # the new generators
        return self.state()

    @property
    def time(self) -> float:
        return float(self.data.time)

    @property
    def native(self) -> bool:
        """Whether the inner loops run in C (:mod:`samavatar.sim.native`)."""
        return self._native is not None

    @property
    def hand_closure(self) -> Array:
        """Each hand's closure now (0 open, 1 closed)."""
        return self._hand_closure

    @hand_closure.setter
    def hand_closure(self, value: ArrayLike) -> None:
        self._hand_closure[:] = value

    @property
    def hand_target(self) -> Array:
        """Each hand's commanded closure."""
        return self._hand_target

    @hand_target.setter
    def hand_target(self, value: ArrayLike) -> None:
        self._hand_target[:] = value

    def set_joint_configuration(self, q_lb: ArrayLike) -> None:
        """Place arms and head at q_lb at rest, with the motors where they must be (for tests)."""
        q = np.asarray(q_lb, dtype=float)
        self.data.qpos[self.ids.arm_qpos] = q[:10]
        self.data.qpos[self.ids.head_qpos] = q[10:]
        self.data.qvel[self.ids.arm_qvel] = 0.0
        self.data.qvel[self.ids.head_qvel] = 0.0
        self._set_motors_for(q)
        self._apply_servos()
        mujoco.mj_forward(self.model, self.data)

    def _set_motors_for(self, q_lb: Array) -> None:
        self.servos.set(motors_from_joints(q_lb[:5], self.r), slice(0, 6))
        self.servos.set(motors_from_joints(q_lb[5:10], self.r), slice(6, 12))
        self.servos.set(q_lb[10:], slice(12, 14))

    def clamp_base(self, on: bool = True) -> None:
        """Hold the airframe fixed where it is now (a bench clamp), or release it."""
        eq = self.model.equality("base_clamp").id
        if on:
            b = self.ids.base_qpos
            # weld data: anchor (3), pose of body2 in body1 (3 + 4), torque scale
            self.model.eq_data[eq, 3:6] = self.data.qpos[b : b + 3]
            self.model.eq_data[eq, 6:10] = self.data.qpos[b + 3 : b + 7]
            self.model.eq_data[eq, 10] = 1.0
        self.data.eq_active[eq] = 1 if on else 0

    def set_adjuster_ratio(self, ratio: float) -> None:
        """Change the force adjuster's r_c / r_t while running, keeping the rope as long as it is."""
        if self.ids.pulley_wrap < 0:
            raise ValueError(f"scene {self.scene!r} has no tether to adjust")
        if not math.isfinite(ratio) or ratio <= 0.0:
            raise ValueError(f"adjuster ratio r_c / r_t must be finite and > 0, got {ratio}")
        t = self.ids.tether_tendon
        old = float(self.model.wrap_prm[self.ids.pulley_wrap])
        mujoco.mj_forward(self.model, self.data)
        length_now = float(self.data.ten_length[t])
        branch2 = self._generator_branch_length()
        branch1 = length_now - branch2 / old
        self.model.wrap_prm[self.ids.pulley_wrap] = ratio
        slack = self.model.tendon_range[t, 1] - length_now
        self.model.tendon_range[t, 1] = branch1 + branch2 / ratio + slack
        mujoco.mj_forward(self.model, self.data)

    def _generator_branch_length(self) -> float:
        m, d = self.model, self.data
        s_adj = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "adjuster")
        s_gen = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "generator")
        return float(np.linalg.norm(d.site_xpos[s_gen] - d.site_xpos[s_adj]))

    def push(
        self,
        force_W: ArrayLike,
        duration_s: float,
        *,
        body: str = "base",
        point_local: ArrayLike = (0.0, 0.0, 0.0),
        start_s: float | None = None,
    ) -> None:
        """Apply a world-frame force at a point of a body for a time, starting now (or at start_s)."""
        b = int(mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, body))
        if b < 0:
            raise ValueError(f"no body named {body!r}")
        t0 = self.time if start_s is None else start_s
        self._pushes.append(
            Push(b, np.asarray(force_W, dtype=float), np.asarray(point_local, dtype=float), t0, t0 + duration_s)
        )

    # ------------------------------------------------------------------- faults

    def inject(self, fault: Fault | str) -> Fault:
        """Schedule a fault (a :class:`Fault` or its text form, e.g. ``"rotor_out:2@1.5"``);
        its start is in simulation time. Link faults belong to the operator link, not here."""
        f = Fault.parse(fault) if isinstance(fault, str) else fault
        if f.kind in LINK_KINDS:
            raise ValueError(f"{f.kind} is a fault of the operator link: give it to LinkFaults, not the simulator")
        if f.kind in ("tether_slack", "tether_cut", "counterweight_stop") and self.ids.tether_tendon < 0:
            raise ValueError(f"{f.kind}: scene {self.scene!r} has no tether")
        if f.kind == "counterweight_stop" and self.ids.generator_qpos < 0:
            raise ValueError(f"{f.kind}: scene {self.scene!r} has no counterweight")
        self.faults.add(f)
        return f

    def _restore_faults(self) -> None:
        m, ids = self.model, self.ids
        self._rotor_gain[:] = 1.0
        self._rotor_fixed[:] = np.nan
        self._ahrs_bias_rad = 0.0
        self._frozen = {}
        self._inner_faulted = False  # a fault acts inside the inner loops this period (the reference runs it)
        rope = self.faults.saved.pop("rope", None)
        if rope is not None:
            m.tendon_range[ids.tether_tendon, 1], m.tendon_limited[ids.tether_tendon] = rope
        saved = self.faults.saved.get("generator")
        if saved is not None and ids.generator_body >= 0:
            jnt = int(m.body_jntadr[ids.generator_body])
            m.jnt_range[jnt] = saved
        self.faults.saved.pop("generator", None)

    def _update_faults(self) -> None:
        """Apply the faults active now to the world (once per control period)."""
        fs = self.faults
        if not fs.faults:
            return
        t = self.time
        m, ids = self.model, self.ids
        n = len(self._rotor_gain)
        self._rotor_gain[:] = 1.0
        self._rotor_fixed[:] = np.nan
        for k in range(n):
            if fs.any(t, "rotor_out", k):
                self._rotor_gain[k] = 0.0
            elif (f := fs.any(t, "esc_degraded", k)) is not None:
                self._rotor_gain[k] = f.value
            if fs.any(t, "rotor_stuck", k):
                self._rotor_fixed[k] = self.robot.airframe.rotor_max_thrust_n
        bias = fs.any(t, "ahrs_bias")
        self._ahrs_bias_rad = math.radians(bias.value) if bias is not None else 0.0
        if ids.tether_tendon >= 0:
            rope = [f for f in fs.faults if f.kind in ("tether_slack", "tether_cut") and f.active(t)]
            tt = ids.tether_tendon
            if rope and "rope" not in fs.saved:
                fs.saved["rope"] = (float(m.tendon_range[tt, 1]), int(m.tendon_limited[tt]))
            if "rope" in fs.saved:
                length0, limited0 = fs.saved["rope"]
                m.tendon_range[tt, 1] = length0 + sum(f.value for f in rope if f.kind == "tether_slack")
                m.tendon_limited[tt] = 0 if any(f.kind == "tether_cut" for f in rope) else limited0
                if not rope:
                    del fs.saved["rope"]
        if ids.generator_body >= 0:
            jnt = int(m.body_jntadr[ids.generator_body])
            jam = fs.any(t, "counterweight_stop")
            if jam is not None and "generator" not in fs.saved:
                fs.saved["generator"] = m.jnt_range[jnt].copy()
                q = float(self.data.qpos[ids.generator_qpos])
                m.jnt_range[jnt] = [q - 0.001, q + 0.001]  # jammed where it is: the rope is rigid
            elif jam is None and "generator" in fs.saved:
                m.jnt_range[jnt] = fs.saved.pop("generator")
        # sensor faults hold what the sensor said when they began
        for kind in ("mocap_frozen", "gyro_stuck", "encoder_stuck", "finger_caught", "arm_motor_stalled"):
            for f in fs.active(t, kind):
                if (kind, f.target) not in self._frozen:
                    self._frozen[kind, f.target] = self._sensor_value(kind, f.target)
        for kind, target in list(self._frozen):
            if fs.any(t, kind, target) is None:
                del self._frozen[kind, target]
        self._inner_faulted = bool(
            np.any(self._rotor_gain != 1.0)
            or not np.all(np.isnan(self._rotor_fixed))
            or self._ahrs_bias_rad
            or any(kind in ("finger_caught", "arm_motor_stalled") for kind, _ in self._frozen)
        )

    def _sensor_value(self, kind: str, target: int) -> Any:
        d, ids = self.data, self.ids
        if kind == "mocap_frozen":
            p, q, _ = self.mocap.read(self.time)
            return p, q, self.mocap.delivered_t
        if kind == "gyro_stuck":
            return d.sensordata[ids.gyro_adr : ids.gyro_adr + 3].copy()
        if kind == "encoder_stuck":
            q_lb = np.concatenate([d.qpos[ids.arm_qpos], d.qpos[ids.head_qpos]])
            return float(q_lb[target])
        if kind == "finger_caught":
            return float(self.hand_closure[target])
        return float(self.servos.q[target])  # arm_motor_stalled

    # ---------------------------------------------------------------- commands

    def _vector(self, name: str, value: ArrayLike | None, n: int) -> Array | None:
        if value is None:
            return None
        v = np.asarray(value, dtype=float)
        if v.shape != (n,):
            self.rejections[f"{name}: shape {v.shape} is not ({n},)"] += 1
            return None
        if not all_finite(v):
            self.rejections[f"{name}: not finite"] += 1
            return None
        return v

    def apply_command(self, cmd: Command) -> None:
        if self._sdk_direct:
            self.autopilot.set_command(cmd.autopilot)
        else:
            self._sdk_latest = cmd.autopilot
        for side, name in enumerate(("left_arm_motors_rad", "right_arm_motors_rad")):
            v = self._vector(name, getattr(cmd, name), 6)
            if v is not None:
                self.servos.ref[6 * side : 6 * side + 6] = v
        head = self._vector("head_rad", cmd.head_rad, 2)
        if head is not None:
            self.servos.ref[12:14] = np.minimum(np.maximum(head, self._head_lo), self._head_hi)  # np.clip
        hands = self._vector("hand_closure", cmd.hand_closure, 2)
        if hands is not None:
            a, b = hands.tolist()
            if min(a, b) < 0.0 or max(a, b) > 1.0:
                self.rejections["hand_closure: out of [0, 1]"] += 1
                hands = np.minimum(np.maximum(hands, 0.0), 1.0)
            self._hand_target[:] = hands

    # ------------------------------------------------------------------ physics

    def _apply_servos(self) -> None:
        ctrl = self.data.ctrl
        ids = self.ids
        q = self.servos.q
        ctrl[ids.arm_act[:5]] = self.F @ q[0:6]
        ctrl[ids.arm_act[5:]] = self.F @ q[6:12]
        ctrl[ids.head_act] = q[12:14]
        ctrl[ids.hand_act] = self.hand_closure * self.sim.hand.synergy_length_closed

    def _bus_tick(self) -> None:
        self.servos.update()
        if self.hand_closure[0] != self.hand_target[0] or self.hand_closure[1] != self.hand_target[1]:
            step = self.bus_clock.period_s / self.robot.hand.closure_time_s
            self.hand_closure += np.clip(self.hand_target - self.hand_closure, -step, step)
        if self._frozen:
            for (kind, target), value in self._frozen.items():
                if kind == "finger_caught":
                    self.hand_closure[target] = value
                elif kind == "arm_motor_stalled":
                    self.servos.q[target] = value
        self._apply_servos()

    def _sdk_tick(self, t: float | None = None) -> None:
        """The SDK takes the newest onboard command at its own rate and hands it on after its latency
        (at time ``t``, now if None)."""
        imp = self._imp
        t = self.time if t is None else t
        assert imp is not None
        if imp.sdk_rate_hz > 0.0:
            if t >= self._sdk_next_t - 1e-9:
                if self._sdk_latest is not None:
                    self._sdk_queue.append((t + imp.sdk_latency_s, self._sdk_latest))
                self._sdk_next_t = max(self._sdk_next_t + 1.0 / imp.sdk_rate_hz, t)
        elif self._sdk_latest is not None:
            self._sdk_queue.append((t + imp.sdk_latency_s, self._sdk_latest))
            self._sdk_latest = None
        while self._sdk_queue and self._sdk_queue[0][0] <= t + 1e-9:
            self.autopilot.set_command(self._sdk_queue.popleft()[1])

    def _world_tick(self, R: Array) -> None:
        """Turbulence (OU), AHRS drift and downwash, once per inner-loop tick."""
        imp = self._imp
        assert imp is not None
        dt = self.ap_clock.period_s
        if self._turb_sd is not None:
            a = self._turb_decay
            self._turb[:] = a * self._turb + self._turb_sd * math.sqrt(1.0 - a * a) * self._rng_world.standard_normal(6)
            self._ext_base[:3] = self._turb[:3]
            self._ext_base[3:] = R @ self._turb[3:]
        if imp.ahrs_drift_rad_sqrt_s > 0.0:
            self._ahrs_world += imp.ahrs_drift_rad_sqrt_s * math.sqrt(dt) * self._rng_world.standard_normal(2)
        if imp.downwash_cda_m2 > 0.0:
            d, ids = self.data, self.ids
            thrust = np.maximum(d.actuator_force[ids.rotor_act], 0.0)
            area = math.pi * imp.prop_radius_m**2
            p_B = (d.site_xpos[ids.palm_sites] - d.xpos[ids.base_body]) @ R  # both palms in {B}
            dist2 = ((self._rotor_xy[None, :, :] - p_B[:, None, :2]) ** 2).sum(axis=2)  # (palm, rotor)
            under = (dist2 < imp.prop_radius_m**2) & (p_B[:, 2:3] < 0.0)  # a palm below the disk
            # fully developed wake: dynamic pressure 2 rho v_i^2 = T / A (momentum theory)
            f = (under * thrust).sum(axis=1) * (imp.downwash_cda_m2 / area)
            self._ext_hands[:] = f[:, None] * -R[:, 2]

    def _autopilot_tick(self) -> None:
        d, ids, s = self.data, self.ids, self.sim.sensors
        R = self.data.xmat[ids.base_body].reshape(3, 3)
        w = d.sensordata[ids.gyro_adr : ids.gyro_adr + 3]
        imp = self._imp
        if imp is not None:
            if not self._sdk_direct:
                self._sdk_tick()
            self._world_tick(R)
            w = w + self._gyro_bias
        if s.ahrs_attitude_noise_rad > 0.0 or s.ahrs_gyro_noise_rad_s > 0.0:
            n = self.rng.normal(0.0, 1.0, 6)
            a = n[:3] * s.ahrs_attitude_noise_rad
            # small-angle perturbation of the estimate: R (I + S(a))
            R = R + R @ np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
            w = w + n[3:] * s.ahrs_gyro_noise_rad_s
        bias = self._ahrs_bias()
        if bias[0] or bias[1]:
            R = R @ small_rotation(bias[0], bias[1])  # it believes it rolled/pitched by the bias
        f = self.autopilot.update(R, w)
        self._rotor_throttle[:] = f
        if imp is not None:
            f = f * self._build_gain
            if imp.thrust_noise_frac > 0.0:
                f = f * (1.0 + imp.thrust_noise_frac * self._rng_world.standard_normal(len(f)))
            f = np.clip(f, 0.0, self.robot.airframe.rotor_max_thrust_n)
        if self.faults.faults:
            f = np.where(np.isnan(self._rotor_fixed), f * self._rotor_gain, self._rotor_fixed)
        d.ctrl[ids.rotor_act] = f
        if imp is not None and not self._pushing:
            self._apply_pushes()

    def _sample_mocap(self) -> None:
        d, b = self.data, self.ids.base_qpos
        self.mocap.sample(self.time, d.qpos[b : b + 3].copy(), d.qpos[b + 3 : b + 7].copy())
        self.mocap.next_sample_t = self.time + self.mocap.period

    def _apply_pushes(self) -> None:
        """External forces now: the world's (turbulence, downwash) and the scheduled pushes."""
        d = self.data
        d.xfrc_applied[:] = 0.0
        if self._imp is not None:
            d.xfrc_applied[self.ids.base_body] = self._ext_base
            d.xfrc_applied[self._hand_bodies, :3] = self._ext_hands
        self._pushing = False  # whether a push's force is in xfrc_applied now
        t = self.time
        for p in self._pushes:
            if p.t_start - 1e-9 <= t < p.t_end - 1e-9:
                self._pushing = True
                R = d.xmat[p.body].reshape(3, 3)
                point = d.xpos[p.body] + R @ p.point_local
                d.xfrc_applied[p.body, :3] += p.force_W
                d.xfrc_applied[p.body, 3:] += np.cross(point - d.xipos[p.body], p.force_W)
        self._pushes = [p for p in self._pushes if p.t_end > t + 1e-9]

    def advance(self, n_steps: int) -> None:
        """Run n physics steps with every on-board clock ticking where it should."""
        nat = self._native
        if (
            nat is not None
            and n_steps <= nat.max_steps
            and not (self._pushes or self._inner_faulted or self._pushing)
            and (self.ids.crane_mocap < 0 or self.suspension is None)
        ):  # the usual control period: one call into the C loop (the general case below)
            self._advance_native(n_steps, False)
            return
        m, d, ids = self.model, self.data, self.ids
        bus, ap = self.bus_clock, self.ap_clock
        b = ids.base_qpos
        end = self._step + n_steps
        crane = ids.crane_mocap >= 0 and self.suspension is not None
        if (
            self._native is not None
            and not (self._inner_faulted or self._pushing)
            and not any(p.t_start - 1e-9 < self.time + n_steps * self.dt for p in self._pushes)
        ):
            end, piece = self._step + n_steps, self._native.max_steps
            while self._step < end:  # in pieces that end where the reference's chunks end: on a tick
                cut = end
                if end - self._step > piece:
                    cut = self._step + piece
                    while not (bus.ticks(cut) or ap.ticks(cut)):
                        cut -= 1
                self._advance_native(cut - self._step, crane)
            return
        self._native_last = False  # the autopilot flies in Python: its state is the Python side's
        while self._step < end:
            k = self._step
            if bus.ticks(k):
                self._bus_tick()
            if ap.ticks(k):
                self._autopilot_tick()
            chunk = min(bus.next_after(k), ap.next_after(k), end) - k
            if self._pushing or (
                self._pushes and any(p.t_start - 1e-9 <= self.time + (chunk - 0.5) * self.dt for p in self._pushes)
            ):  # a push acts in this chunk: step by step, its force set at each
                self._apply_pushes()
                chunk = 1
            if crane:
                assert self.suspension is not None
                d.mocap_pos[ids.crane_mocap] = np.asarray(self.suspension(self.time), dtype=float)
            t0 = self.time
            p0 = d.qpos[b : b + 3].copy() if self.mocap.next_sample_t < t0 + (chunk + 0.5) * self.dt else None
            q0 = d.qpos[b + 3 : b + 7].copy() if p0 is not None else None
            mujoco.mj_step(m, d, nstep=chunk)
            self._step += chunk
            if p0 is not None and q0 is not None:
                self._sample_mocap_between(t0, p0, q0)

    def _advance_native(self, n: int, crane: bool) -> None:
        """:meth:`advance` with the inner loops in C: one ``mj_step`` call for the ``n`` steps."""
        nat = self._native
        assert nat is not None
        st, ap, d = nat.st, self.autopilot, self.data
        first = ap.command  # what the period starts on (the SDK's releases below may change it)
        n_switch = 0
        if crane or not self._sdk_direct:  # what involves Python objects, worked out for the period
            t, k, end, ap_i, chunk_i = float(d.time), self._step, self._step + n, 0, 0
            bus, ap_clock, dt = self.bus_clock, self.ap_clock, self.dt
            while k < end:
                if crane and chunk_i < MAX_SWITCH:
                    assert self.suspension is not None
                    nat.crane_pos[chunk_i] = np.asarray(self.suspension(t), dtype=float)
                    chunk_i += 1
                if ap_clock.ticks(k):
                    if not self._sdk_direct:
                        before = ap.command
                        self._sdk_tick(t)
                        if ap.command is not before and n_switch < MAX_SWITCH:
                            nat.set_switch(n_switch, ap_i, ap.command)
                            n_switch += 1
                    ap_i += 1
                chunk = min(bus.next_after(k), ap_clock.next_after(k), end) - k
                for _ in range(chunk):
                    t += dt  # as MuJoCo advances its clock
                k += chunk
            if crane:
                d.mocap_pos[self.ids.crane_mocap] = nat.crane_pos[0]
                st.n_crane = chunk_i
        st.n_switch = n_switch
        mocap, step = self.mocap, self._step
        nat.arm(step, step + n, mocap.next_sample_t, ap, first)
        try:
            mujoco.mj_step(self.model, d, nstep=n)
        finally:
            nat.finish()
        calls, next_t, dropped, saturated, count, thrust = nat.finished.tolist()
        if calls != n:
            raise RuntimeError(
                f"the native inner loop ran {int(calls)} of {n} steps: MuJoCo's mjcb_control was replaced"
                " (samavatar.sim.native installs it; do not set another in the same process)"
            )
        self._step = step + n
        self.native_periods += 1
        self._native_last = True
        if n_switch:
            nat.cmd_obj = ap.command  # the C side flies the last release now
        ap.saturated, ap.saturation_count, ap._thrust_n = saturated != 0.0, int(count), thrust
        mocap.next_sample_t = next_t  # its samples went to its buffer, in C (MotionCapture.attach)
        if dropped:
            mocap.dropped += int(dropped)

    def _sample_mocap_between(self, t0: float, p0: Array, q0: Array) -> None:
        """Motion-capture samples due in (t0, now], interpolated between the two physics states."""
        d, b = self.data, self.ids.base_qpos
        t1 = self.time
        p1, q1 = d.qpos[b : b + 3], d.qpos[b + 3 : b + 7]
        while self.mocap.next_sample_t <= t1 + 1e-9:
            ts = max(self.mocap.next_sample_t, t0)
            a = (ts - t0) / (t1 - t0) if t1 > t0 else 1.0
            q = (1.0 - a) * q0 + a * (q1 if float(q0 @ q1) >= 0.0 else -q1)
            self.mocap.sample(ts, (1.0 - a) * p0 + a * p1, q / np.linalg.norm(q))

    def step(self, command: Command | None = None) -> RobotState:
        """Apply a command and run one control period; returns what the sensors then say."""
        if command is not None:
            self.apply_command(command)
        self._update_faults()
        self.advance(self.k_control)
        return self.state()

    def snapshot(self) -> mujoco.MjData:
        """A copy of the physics state, to render from without holding up the simulation."""
        if self._snapshot is None:
            self._snapshot = mujoco.MjData(self.model)
        mujoco.mj_copyData(self._snapshot, self.model, self.data)
        return self._snapshot

    def render_eyes(
        self, width: int = 320, height: int = 240, *, shadows: bool = False, data: mujoco.MjData | None = None
    ) -> tuple[Array, Array]:
        """Left and right images (height, width, 3) uint8 from the head's stereo pair.

        Shadows and reflections are off unless asked for: on a CPU (OSMesa) they cost ~5x
        (140 ms instead of 28 ms for a 320 x 240 pair here).

        Needs an OpenGL backend: set MUJOCO_GL=egl where a GPU exists, MUJOCO_GL=osmesa on a
        CPU-only machine (Debian package libosmesa6), before the first import of mujoco.
        """
        if width < 1 or height < 1:
            raise ValueError(f"image size must be positive, got {width} x {height}")
        key = (width, height)
        if self._renderer is None or self._renderer_size != key:
            if self._renderer is not None:
                self._renderer.close()
            self._renderer = mujoco.Renderer(self.model, height, width)
            self._renderer_size = key
        flags = self._renderer.scene.flags
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
            flags[flag] = 1 if shadows else 0
        images = []
        for cam in self.ids.eye_cameras:
            self._renderer.update_scene(self.data if data is None else data, camera=int(cam))
            images.append(self._renderer.render().copy())
        return images[0], images[1]

    def close(self) -> None:
        """Free the renderer (if any)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def warnings(self) -> dict[str, int]:
        """MuJoCo warnings raised so far (name -> count); empty when all is well."""
        out = {}
        for i, w in enumerate(self.data.warning):
            if w.number > 0:
                out[mujoco.mjtWarning(i).name] = int(w.number)
        return out

    def arm_joints_for_motors(self, side: int) -> Array:
        """Where the joints would sit with no load: F q_m of the current motor positions."""
        return joints_from_motors(self.servos.q[6 * side : 6 * side + 6], self.r)
