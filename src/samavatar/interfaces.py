"""What passes between the robot (simulated or real) and the onboard software.

A backend - the MuJoCo simulator or a real-robot driver - produces a :class:`RobotState`
from its sensors and accepts a :class:`Command`. The control code in
:mod:`samavatar.control` sees nothing else.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from samavatar.geometry import Array

HorizontalMode = Literal["angle", "rate"]


@dataclass
class AutopilotCommand:
    """What the DJI onboard SDK accepts in the modes the paper uses.

    thrust_fraction: collective thrust along body z, as a fraction of the maximum (VERTICAL_THRUST).
    roll, pitch: horizontal angles [rad] (HORIZONTAL_ANGLE) or body angular rates [rad/s]
      (HORIZONTAL_ANGULAR_RATE), as ``horizontal_mode`` says.
    yaw_rate: body yaw rate [rad/s] (YAW_RATE).
    motors_off: the rotors stop whatever the rest says.
    """

    thrust_fraction: float = 0.0
    roll: float = 0.0
    pitch: float = 0.0
    yaw_rate: float = 0.0
    horizontal_mode: HorizontalMode = "angle"
    motors_off: bool = False  # stop the rotors (the SDK's kill switch): e-stop and idle


@dataclass
class Command:
    """One control period's output of the onboard software."""

    autopilot: AutopilotCommand = field(default_factory=AutopilotCommand)
    left_arm_motors_rad: Array | None = None  # (6,) motor position references, None = hold
    right_arm_motors_rad: Array | None = None
    head_rad: Array | None = None  # (2,) neck joint references (the VSA-cubes drive them directly)
    hand_closure: Array | None = None  # (2,) left, right in [0, 1]


@dataclass
class RobotState:
    """What the onboard computer knows at one instant (all from sensors)."""

    t_s: float
    p_W: Array  # (3,) body origin O', motion capture
    v_W: Array  # (3,) finite difference of motion capture
    quat_WB: Array  # (4,) w x y z, motion capture
    euler_rad: Array  # (3,) roll, pitch, yaw (ZYX)
    w_B: Array  # (3,) gyro
    q_lb: Array  # (12,) joint encoders: left arm, right arm, head
    dq_lb: Array  # (12,)
    q_motors_rad: Array  # (14,) left arm motors (6), right arm motors (6), neck motors (2)
    hand_closure: Array  # (2,)
    tether_tension_n: float  # load cell on the tether
    mocap_valid: bool = True  # the motion-capture system's own tracking flag
    mocap_age_s: float = 0.0  # how old the pose sample is (now - its capture time)
    # DJI telemetry (not every backend has it: None = not available)
    ahrs_euler_rad: Array | None = None  # (3,) the autopilot's own attitude estimate
    rotor_speed_frac: Array | None = None  # (n,) ESC: rotor speed / its maximum
    rotor_cmd_frac: Array | None = None  # (n,) ESC: the throttle the autopilot asks of each rotor

    @property
    def R_WB(self) -> Array:
        """The rotation of ``quat_WB`` (a new array each call; computed once per quaternion value:
        the onboard tick asks for it several times)."""
        from samavatar.geometry import rotation_from_quat

        q = self.quat_WB
        key = q.tobytes() if type(q) is np.ndarray else None
        cached = self.__dict__.get("_R_WB")
        if key is not None and cached is not None and cached[0] == key:
            out: Array = cached[1].copy()
            return out
        R = rotation_from_quat(q)
        if key is not None:
            self.__dict__["_R_WB"] = (key, R.copy())
        return R


def zeros_state(t_s: float = 0.0) -> RobotState:
    return RobotState(
        t_s,
        np.zeros(3),
        np.zeros(3),
        np.array([1.0, 0.0, 0.0, 0.0]),
        np.zeros(3),
        np.zeros(3),
        np.zeros(12),
        np.zeros(12),
        np.zeros(14),
        np.zeros(2),
        0.0,
    )
