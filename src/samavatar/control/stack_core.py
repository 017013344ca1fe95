"""The onboard stack's parts and the state they share, below
:class:`samavatar.control.stack.OnboardStack`: the health monitor, supervisor, planner, base outer
loop, estimators, arms, head and hands built from one controller model, the autopilot limits the
command is held to, and the test of an operator intent's freshness."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from samavatar.control.arm import ArmClik, ArmTask
from samavatar.control.base import BaseController, BaseMode, ControllerModel
from samavatar.control.estimation import HandForceEstimator, WrenchObserver
from samavatar.control.hand import HandCommand
from samavatar.control.head import HeadIK
from samavatar.control.health import HealthMonitor
from samavatar.control.health_state import Health, number
from samavatar.control.planner import OperatorIntent, Planner
from samavatar.control.supervisor import Supervisor
from samavatar.geometry import Array
from samavatar.kinematics import mount_transform
from samavatar.params import DEFAULT_CONTROL, ControlParams

TILT_LIMIT_RAD = math.radians(35.0)  # DJI onboard SDK horizontal angle limit
YAW_RATE_LIMIT_RAD_S = math.radians(150.0)  # DJI onboard SDK yaw rate limit


class StackCore:
    """The parts of the onboard stack and what they keep between ticks."""

    def __init__(
        self,
        model: ControllerModel,
        mode: BaseMode = "proposed",
        params: ControlParams = DEFAULT_CONTROL,
        arm_task: ArmTask = "position",
        native: bool | None = None,
    ) -> None:
        """``native``: the numerics in C (samavatar.control.native) where they build (None),
        always (True: an error where they do not) or never (False: the numpy reference)."""
        robot = model.robot
        self.params = params
        self.dt = 1.0 / params.supervisor.control_rate_hz
        self.base = BaseController(model, mode, params.base, params.estimation.command_delay_s, native)
        self.observer = WrenchObserver(
            params.estimation,
            self.dt,
            model.max_thrust_n,
            params.base.rate_gain_nms_rad,
            robot.airframe.rotor_time_constant_s,
            robot.tether_attach_height_m,
            robot.g,
            native,
        )
        # the hand forces every k-th tick (at most the control rate)
        self._hand_every = max(1, round(params.supervisor.control_rate_hz / params.estimation.hand_force_rate_hz))
        self._hand_ticks = self._hand_every - 1  # the first tick reads them
        self.hand_forces = HandForceEstimator(
            robot, params.estimation, self.dt * self._hand_every, self.base.mass_model, native
        )
        self.arms = [ArmClik(robot, params.clik, self.dt, arm_task, native) for _ in range(2)]
        self.head = HeadIK(robot)
        self.hands = HandCommand(params.planner.max_closure_rate_1_s)
        self.planner = Planner(robot, params.planner)
        self.supervisor = Supervisor(params.supervisor)
        self.health = HealthMonitor(robot, model.tether_force_n, params.health, native)
        self.model = model
        self._nominal_tether_n = model.tether_force_n  # before any tare
        self.n_rotors = robot.airframe.n_rotors
        self.rotor_max_n = robot.airframe.rotor_max_thrust_n
        self.events: list[tuple[float, str]] = []  # reactions, tick errors, blocked commands
        self.errors_in_a_row = 0
        self.tick_errors = 0
        self.blocked = 0  # non-finite command fields replaced before they left the stack
        self.stale_intents = 0
        self._stale_run = 0
        self._stale_t: float | None = None
        self._last_health: Health | None = None
        self._health_later: Any = None  # what last_health is built from when it is read (the C tick's)
        self.reactions: dict[str, str] = {}  # active fault code -> what the stack does about it
        # the thrust that holds the robot still in the controller's model, and the mean of what
        # the altitude loop added to it lately (the model's error, learned slowly)
        self._hover = min(max((self.base.mass_kg * robot.g - model.tether_force_n) / model.max_thrust_n, 0.0), 1.0)
        self._hover_bias = 0.0
        self._hold_thrust = self._hover
        self._tether_ff_until = -math.inf
        self._frozen_arms: list[Array | None] = [None, None]  # motor refs of an arm no longer driven
        self._last_motors = np.zeros(12)
        self._last_closure = np.zeros(2)
        self._last_t = 0.0
        self._tether_lp: float | None = None
        self.mounts = [mount_transform(robot.left_arm_mount), mount_transform(robot.right_arm_mount)]
        self._mounts_inv = [np.linalg.inv(T) for T in self.mounts]
        self._fused: Any = (
            None  # the usual tick in one C call (samavatar.control.native.NativeStack; None: part by part)
        )
        self._fused_arrays: tuple[Array | None, Array | None] = (None, None)
        self.fused_ticks = 0  # ticks that ran whole in that call

    @property
    def last_health(self) -> Health | None:
        """The health monitor's finding of the last tick (after a C stack tick, built when read)."""
        if self._health_later is not None:  # (what the C health tick found, kept)
            self._last_health, self._health_later = self.health._c_health(self._health_later), None
        return self._last_health

    @last_health.setter
    def last_health(self, h: Health | None) -> None:
        self._last_health, self._health_later = h, None

    @property
    def native(self) -> bool:
        """Whether the numerics run in C (the CLIK, the mass model, both estimators)."""
        return all(
            [*(a.native for a in self.arms), self.base.mass_model.native, self.observer.native]
            + [self.hand_forces.native, self.health.native]
        )

    def _intent_time(self, intent: OperatorIntent, t: float) -> float | None:
        """The intent's time if it is fresh at ``t`` (not older than the watchdog's timeout, not
        from the future), else None."""
        raw = getattr(intent, "t_s", None)
        ti = raw if type(raw) is float else number(raw)
        if ti is None or t - ti > self.params.supervisor.watchdog_timeout_s or ti > t + 0.05:
            return None
        return ti
