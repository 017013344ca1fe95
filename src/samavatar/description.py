"""The robot's description below both of its model files: what the MJCF (:mod:`samavatar.sim.mjcf`)
and the URDF (:mod:`samavatar.urdf`) are written from beside :mod:`samavatar.params`: the names of
its parts (arm sides, finger groups) and the layout of its rotors."""

from __future__ import annotations

import math

from samavatar.params import DEFAULT_ROBOT, RobotParams

ARM_SIDES = ("left", "right")
FINGERS = ("thumb", "index", "ring")  # three finger groups of the SoftHand model


def rotor_layout(robot: RobotParams = DEFAULT_ROBOT) -> list[tuple[float, float]]:
    """(azimuth from body x, spin sign) of each rotor: hex-X, rotors at 30 + 60 k deg.

    Spin sign +1 turns counter-clockwise seen from above, so its reaction torque on the
    body is clockwise: M_z = -k_m * spin * thrust. Neighbours alternate.
    """
    n = robot.airframe.n_rotors
    return [(math.radians(30.0) + 2.0 * math.pi * k / n, 1.0 if k % 2 == 0 else -1.0) for k in range(n)]
