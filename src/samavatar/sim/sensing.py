"""What the simulator's sensors say and what the world truly is, read off a
:class:`samavatar.sim.core.SimulatorCore` (in one call into C where its inner loops run there):
``state`` is the onboard software's only view of the robot; ``truth`` and the log rows are the
experiments'."""

from __future__ import annotations

import math
from functools import cached_property

import numpy as np

from samavatar.geometry import Array, euler_from_rotation
from samavatar.interfaces import RobotState
from samavatar.sim.core import SimulatorCore, Truth, quat_euler, quat_rotation, small_rotation
from samavatar.sim.native import HEAD_AT as _HEAD_AT
from samavatar.sim.native import READ_AT as _AT
from samavatar.sim.native import SENSED, TRUTH_ROTORS, NativeInner
from samavatar.sim.sensors import noisy

# where Simulator.state finds each value in what samavatar.sim.native's sam_sense writes
_MOCAP_P, _MOCAP_V, _MOCAP_Q, _MOCAP_E = _AT["mocap_p"], _AT["mocap_v"], _AT["mocap_quat"], _AT["mocap_euler"]
_GYRO, _Q_LB, _DQ_LB, _AHRS = _AT["gyro"], _AT["q_lb"], _AT["dq_lb"], _AT["ahrs_euler"]
_MOTORS, _HAND = _AT["motors"], _AT["hand"]
_TENSION, _AGE = _AT["tension"].start, _AT["mocap_age"].start


class SimulatorSensing(SimulatorCore):
    """The sensors and the truth of a simulator (the base of :class:`samavatar.sim.simulator.Simulator`)."""

    _native: NativeInner | None  # the inner loops in C (samavatar.sim.native), None: the reference

    @cached_property
    def _speed_at(self) -> tuple[slice, slice]:
        """Where the rotors' speeds and commands are in sam_sense's output."""
        n_rot, speed, cmd = len(self.ids.rotor_act), _AT["rotor_speed"].start, _AT["rotor_cmd"].start
        return slice(speed, speed + n_rot), slice(cmd, cmd + n_rot)

    def _ahrs_bias(self) -> tuple[float, float]:
        """The A3's attitude error now (roll, pitch) [rad]: the world's bias and drift, and a fault's."""
        return float(self._ahrs_world[0]) + self._ahrs_bias_rad, float(self._ahrs_world[1])

    # -------------------------------------------------------------------- output

    def state(self) -> RobotState:
        """What the sensors say now (the onboard software's only view of the robot)."""
        d, ids, s = self.data, self.ids, self.sim.sensors
        now = float(d.time)
        nat = self._native
        self._sensed = None
        if nat is not None and not self._ahrs_bias_rad:  # read and made noisy in C, the same draws
            r = nat.sense(now)  # a new array: the state's are views of it
            p, q, v, euler = r[_MOCAP_P], r[_MOCAP_Q], r[_MOCAP_V], r[_MOCAP_E]
            w, q_lb, dq_lb, motors, hand, ahrs = r[_GYRO], r[_Q_LB], r[_DQ_LB], r[_MOTORS], r[_HAND], r[_AHRS]
            age, tension_meas = float(r[_AGE]), float(r[_TENSION])
            speed, cmd_frac = r[self._speed_at[0]], r[self._speed_at[1]]
            if not self.faults.faults:  # the usual case: as it is (its log row is written in C too)
                self._sensed = RobotState(
                    now, p, v, q, euler, w, q_lb, dq_lb, motors, hand, tension_meas, True, age, ahrs, speed, cmd_frac
                )
                return self._sensed
        else:  # the reference
            rotor_max = self.robot.airframe.rotor_max_thrust_n
            p, q, v = self.mocap.read(now)
            euler = None
            age = now - self.mocap.delivered_t
            gyro = d.sensordata[ids.gyro_adr : ids.gyro_adr + 3]
            q_lb, dq_lb = d.qpos[self._qlb_qpos], d.qvel[self._qlb_qvel]
            motors, hand = self.servos.q.copy(), self._hand_closure.copy()
            tension = self.tether_tension()
            b = ids.base_qpos
            bias = self._ahrs_bias()
            if bias[0] or bias[1]:
                ahrs = euler_from_rotation(quat_rotation(d.qpos[b + 3 : b + 7]) @ small_rotation(bias[0], bias[1]))
            else:
                ahrs = quat_euler(d.qpos[b + 3 : b + 7])
            speed = np.sqrt(np.minimum(np.maximum(d.actuator_force[ids.rotor_act] / rotor_max, 0.0), 1.0))
            cmd_frac = np.minimum(np.maximum(self._rotor_throttle / rotor_max, 0.0), 1.0)
            w = noisy(self.rng, gyro, s.gyro_noise_rad_s)
            if self._imp is not None:
                w += self._gyro_bias
            ahrs += self._rng_telemetry.normal(0.0, s.ahrs_attitude_noise_rad, 3)
            if s.joint_encoder_noise_rad > 0.0:
                q_lb = noisy(self.rng, q_lb, s.joint_encoder_noise_rad)
            tension_meas = float(tension + self.rng.normal(0.0, s.tether_load_cell_noise_n)) if tension else 0.0
        valid = True
        if self.faults.faults:
            t, fs = self.time, self.faults
            for (kind, target), value in self._frozen.items():
                if kind == "mocap_frozen":
                    p, q, stamp = value[0].copy(), value[1].copy(), value[2]
                    v, euler = np.zeros(3), None
                    age = self.time - stamp  # the last pose it sent, ageing
                elif kind == "gyro_stuck":
                    w = value.copy()
                elif kind == "encoder_stuck":
                    q_lb[target] = value
            if fs.any(t, "mocap_dropped"):
                valid = False
            if (jump := fs.any(t, "mocap_jump")) is not None:
                p = p + np.array([jump.value, 0.0, 0.0])
            if fs.any(t, "gyro_nan"):
                w = np.full(3, np.nan)
            for f in fs.active(t, "encoder_nan"):
                q_lb[f.target] = np.nan
        return RobotState(
            t_s=now,
            p_W=p,
            v_W=v,
            quat_WB=q,
            euler_rad=quat_euler(q) if euler is None else euler,
            w_B=w,
            q_lb=q_lb,
            dq_lb=dq_lb,
            q_motors_rad=motors,
            hand_closure=hand,
            tether_tension_n=tension_meas,
            mocap_valid=valid,
            mocap_age_s=age,
            ahrs_euler_rad=ahrs,
            rotor_speed_frac=speed,
            rotor_cmd_frac=cmd_frac,
        )

    def _load_cell(self, tension: float) -> float:
        if tension <= 0.0:
            return 0.0
        return float(tension + self.rng.normal(0.0, self.sim.sensors.tether_load_cell_noise_n))

    def tether_tension(self) -> float:
        """Rope tension at the robot [N] (zero when slack or untethered)."""
        if self.ids.tether_tension_adr < 0:
            return 0.0
        return abs(float(self.data.sensordata[self.ids.tether_tension_adr]))

    def radial_m(self) -> float:
        """Distance from the rig axis of the rod where it passes the upper ring (rig), else of O'."""
        d, ids = self.data, self.ids
        if ids.ring_point_site >= 0 and self.world.layout.upper_ring_W is not None:
            p = d.site_xpos[ids.ring_point_site]
            c = self.world.layout.upper_ring_W
        else:
            p = d.xpos[ids.base_body]
            c = (
                self.world.layout.pulley_W
                if self.world.layout.pulley_W is not None
                else self.world.layout.body_origin_W
            )
        return float(math.hypot(p[0] - c[0], p[1] - c[1]))

    def truth(self) -> Truth:
        d, ids = self.data, self.ids
        if self._native is not None:  # read in C
            r, n = self._native.read(), len(ids.rotor_act)
            quat, rotor = r[_AT["quat"]].copy(), r[_AT["rotor_thrust"]][:n].copy()
            p, euler, v, w = r[_AT["p"]].copy(), r[_AT["euler"]].copy(), r[_AT["v"]].copy(), r[_AT["w"]].copy()
            gpos, gvel = float(r[_AT["generator"]][0]), float(r[_AT["generator"]][1])
            q_lb = r[_AT["q_lb"]].copy()
        else:
            b = ids.base_qpos
            quat, rotor = d.qpos[b + 3 : b + 7].copy(), d.actuator_force[ids.rotor_act]
            p, euler = d.qpos[b : b + 3].copy(), quat_euler(quat)
            v, w = (
                d.qvel[ids.base_qvel : ids.base_qvel + 3].copy(),
                d.qvel[ids.base_qvel + 3 : ids.base_qvel + 6].copy(),
            )
            gpos = float(d.qpos[ids.generator_qpos]) if ids.generator_qpos >= 0 else 0.0
            gvel = float(d.qvel[ids.generator_qvel]) if ids.generator_qvel >= 0 else 0.0
            q_lb = d.qpos[self._qlb_qpos]
        return Truth(
            t_s=self.time,
            p_W=p,
            quat_WB=quat,
            euler_rad=euler,
            v_W=v,
            w_B=w,
            tether_tension_n=self.tether_tension(),
            thrust_n=float(rotor.sum()),
            rotor_thrust_n=rotor,
            generator_pos_m=gpos,
            generator_vel_m_s=gvel,
            radial_m=self.radial_m(),
            q_lb=q_lb,
        )

    def truth_into(self, buf: Array, i: int) -> None:
        """Row ``i`` of the log buffer ``buf`` (2-D, C-contiguous float64) gets :meth:`truth` in its
        first columns, in the order of :data:`samavatar.sim.native.TRUTH` (in C where the inner
        loops are; the same values, the radial distance to the last bit)."""
        if self._native is not None:
            self._native.truth_into(buf, i, float(self.data.time))
            return
        tr, row = self.truth(), buf[i]
        n = min(len(tr.rotor_thrust_n), TRUTH_ROTORS)
        for name, value in (
            ("t_s", tr.t_s),
            ("p_W", tr.p_W),
            ("euler_rad", tr.euler_rad),
            ("v_W", tr.v_W),
            ("w_B", tr.w_B),
            ("tether_tension_n", tr.tether_tension_n),
            ("thrust_n", tr.thrust_n),
            ("rotor_thrust_n", np.pad(tr.rotor_thrust_n[:n], (0, TRUTH_ROTORS - n))),
            ("generator_pos_m", tr.generator_pos_m),
            ("generator_vel_m_s", tr.generator_vel_m_s),
            ("radial_m", tr.radial_m),
            ("q_lb", tr.q_lb),
        ):
            row[_HEAD_AT[name]] = value

    def log_row_into(self, buf: Array, i: int, state: RobotState) -> bool:
        """Row ``i`` of the log buffer ``buf`` gets :meth:`truth_into`'s values and, after them, what
        the sensors said in ``state`` (:data:`samavatar.sim.native.SENSED`): in one call into C
        where ``state`` is the last one :meth:`state` read there. True: the command flown is in
        the row too (:data:`samavatar.sim.native.COMMANDED`: the last period ran in C and its
        command is the autopilot's)."""
        nat = self._native
        if nat is not None and state is self._sensed:
            command = self._native_last and nat.cmd_obj is self.autopilot.command
            nat.row_into(buf, i, float(self.data.time), command)
            return command
        self.truth_into(buf, i)
        row = buf[i]
        for name, value in zip(
            SENSED,
            (state.p_W, state.euler_rad, state.tether_tension_n, state.q_motors_rad, state.hand_closure),
            strict=True,
        ):
            row[_HEAD_AT[name]] = value
        return False
