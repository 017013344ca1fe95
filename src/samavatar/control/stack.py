"""The whole onboard stack in one tick: supervisor, planner, base outer loop, arms, head, hands.

``OnboardStack.tick(state, intent)`` is what the onboard computer runs every control
period: numpy only, no I/O. It returns the :class:`~samavatar.interfaces.Command` for the
autopilot, the arm motors, the neck and the hands.
"""

from __future__ import annotations

import numpy as np

from samavatar.control.arm import ArmClik, ArmTask
from samavatar.control.base import BaseController, BaseMode, BaseReferences, ControllerModel
from samavatar.control.hand import HandCommand
from samavatar.control.head import HeadIK
from samavatar.control.planner import OperatorIntent, Planner
from samavatar.control.supervisor import Supervisor
from samavatar.geometry import Array
from samavatar.interfaces import AutopilotCommand, Command, RobotState
from samavatar.kinematics import mount_transform
from samavatar.params import DEFAULT_CONTROL, ControlParams


class OnboardStack:
    def __init__(
        self,
        model: ControllerModel,
        mode: BaseMode = "proposed",
        params: ControlParams = DEFAULT_CONTROL,
        arm_task: ArmTask = "position",
    ) -> None:
        robot = model.robot
        self.params = params
        self.dt = 1.0 / params.supervisor.control_rate_hz
        self.base = BaseController(model, mode, params.base)
        self.arms = [ArmClik(robot, params.clik, self.dt, arm_task) for _ in range(2)]
        self.head = HeadIK(robot)
        self.hands = HandCommand(params.planner.max_closure_rate_1_s)
        self.planner = Planner(robot, params.planner)
        self.supervisor = Supervisor(params.supervisor)
        self.mounts = [mount_transform(robot.left_arm_mount), mount_transform(robot.right_arm_mount)]
        self._mounts_inv = [np.linalg.inv(T) for T in self.mounts]

    def start(self, state: RobotState, fly: bool = True) -> None:
        """Take the current state as the starting references (and arm, unless ``fly`` is False)."""
        self._take_references(state)
        if fly:
            self.supervisor.arm(state.t_s)

    def _take_references(self, state: RobotState) -> None:
        if not state.mocap_valid:
            raise ValueError("no motion-capture pose yet: cannot take the references")
        q = state.q_lb
        for side in range(2):
            self.arms[side].reset(q[5 * side : 5 * side + 5])
        palms = np.array([self._palm_B(side) for side in range(2)])
        self.planner.reset(float(state.p_W[2]), float(state.euler_rad[2]), palms, np.array(self.head.view(q[10:12])))

    def reset_estop(self, state: RobotState, why: str = "e-stop reset") -> bool:
        """Leave the e-stop into a disarmed hold, holding where the robot is now (not where it
        was before the stop: altitude, heading, arms and head from the measured state).
        Returns False (and changes nothing) if the robot is not in e-stop or has no valid
        motion-capture pose to hold at."""
        if self.supervisor.mode != "estop" or not state.mocap_valid:  # no pose to hold at: stay stopped
            return False
        self._take_references(state)
        return self.supervisor.reset(state.t_s, why)

    def palm_orientation_B(self, side: int) -> Array:
        """Orientation of the palm reference (the CLIK's q_ad) in the body frame."""
        return np.array(self.mounts[side][:3, :3] @ self.arms[side].chain.forward(self.arms[side].q)[:3, :3])

    def _palm_B(self, side: int) -> Array:
        T = self.mounts[side]
        return np.array(T[:3, :3] @ self.arms[side].palm() + T[:3, 3])

    def tick(self, state: RobotState, intent: OperatorIntent | None) -> Command:
        sup = self.supervisor
        if intent is not None:
            sup.intent_received(intent.t_s)
        mode = sup.update(state.t_s)
        if mode in ("idle", "estop"):
            return Command(
                AutopilotCommand(0.0, 0.0, 0.0, 0.0, "angle"),
                self.arms[0].motors(),
                self.arms[1].motors(),
                None,
                self.hands.closure.copy(),
            )
        if mode == "hold" or intent is None:
            held = OperatorIntent(state.t_s)  # rates zero, targets kept
            ref = self.planner.update(held, self.dt)
            ref.arm_joint_targets = None
            moving_arms = False
            closure_target = None  # keep the grasp
        else:
            ref = self.planner.update(intent, self.dt)
            moving_arms = True
            closure_target = intent.hand_closure
        base_ref = BaseReferences(ref.z_m, ref.psi_rad, 0.0, 0.0, ref.yaw_rate_rad_s if mode == "flying" else 0.0)
        ap = self.base(state, base_ref)
        if moving_arms:
            if ref.arm_joint_targets is not None:
                for side in range(2):
                    self.arms[side].reset(ref.arm_joint_targets[5 * side : 5 * side + 5])
            else:
                for side in range(2):
                    T_inv = self._mounts_inv[side]
                    x_d = T_inv[:3, :3] @ ref.hand_targets_B[side] + T_inv[:3, 3]
                    R_d = None
                    if self.arms[side].task == "pose":
                        R_B = ref.hand_orientations_B[side] if ref.hand_orientations_B is not None else None
                        R_d = T_inv[:3, :3] @ (R_B if R_B is not None else self.palm_orientation_B(side))
                    self.arms[side].step(x_d, R_d)
        head_q = self.head.joints(float(ref.head_yaw_pitch_rad[0]), float(ref.head_yaw_pitch_rad[1]))
        closure = self.hands.step(closure_target, self.dt)
        return Command(ap, self.arms[0].motors(), self.arms[1].motors(), head_q, closure)
