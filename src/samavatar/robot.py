"""The composition root: a robot, simulated or real, and the onboard software that flies it.

A :class:`Robot` is what the onboard stack sees of a robot: :meth:`Robot.state` (its sensors as a
:class:`~samavatar.interfaces.RobotState`), :meth:`Robot.send` (a
:class:`~samavatar.interfaces.Command` for its actuators) and its clock (:meth:`Robot.now`,
:meth:`Robot.wait` for the next control period). Two robots implement it:

- :class:`SimRobot`: the MuJoCo simulator (:class:`samavatar.sim.simulator.Simulator`), whose
  clock is the simulation's: :meth:`~Robot.wait` runs one control period;
- :class:`samavatar.ros2.onboard.Ros2Robot`: any robot that offers the ROS 2 topics of the real one
  (``samavatar ros2 sim`` or the real robot's drivers), whose clock is ``/clock`` or the wall.

The operator's side of a robot (a robot, the onboard stack and the operator's mapping run in real
time) is :class:`samavatar.teleop.side.RobotSide`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

from samavatar.control.base import ControllerModel
from samavatar.interfaces import Command, RobotState
from samavatar.sim.mjcf import SceneName
from samavatar.sim.simulator import Simulator


class Robot(ABC):
    """A robot the onboard stack can fly: its sensors, its actuators and its clock."""

    name: str = "robot"
    control_dt: float = 0.01  # the onboard stack's period [s]

    @abstractmethod
    def state(self) -> RobotState:
        """What the sensors said last."""

    @abstractmethod
    def send(self, cmd: Command) -> None:
        """Command the actuators (the autopilot's setpoint, the motors' references, the hands)."""

    @abstractmethod
    def now(self) -> float:
        """The robot's clock [s]."""

    @abstractmethod
    def wait(self) -> RobotState:
        """Until the next control period; what the sensors say then."""

    @abstractmethod
    def controller_model(self) -> ControllerModel:
        """The model the onboard software flies this robot with: its design (CAD) figures and the
        compensation it was built with, never the plant's true ones."""

    def close(self) -> None:  # noqa: B027 - a robot with nothing to let go of need not say so
        """Let go of the robot (its connections, its control authority)."""


def design_model(scene: SceneName = "rig") -> ControllerModel:
    """The onboard model of the robot as designed for ``scene`` (with its rod on the rig), with
    the compensation it was designed with: what a robot that is not simulated is flown with."""
    from samavatar.sim.world import design_robot, generator_force_n, scene_generator

    cad = design_robot(scene)
    return ControllerModel.nominal(cad, generator_force_n(cad, scene_generator(scene, cad)))


class SimRobot(Robot):
    """The simulator as a robot: its clock is the simulation's, :meth:`wait` runs one control
    period with the command last sent (the actuators hold theirs when none was)."""

    name = "the simulated robot"

    def __init__(self, sim: Simulator) -> None:
        self.sim = sim
        self.control_dt = sim.control_dt
        self._state = sim.state()
        self._pending: Command | None = None

    def state(self) -> RobotState:
        return self._state

    def send(self, cmd: Command) -> None:
        self._pending = cmd

    def now(self) -> float:
        return self.sim.time

    def wait(self) -> RobotState:
        cmd, self._pending = self._pending, None
        self._state = self.sim.step(cmd)
        return self._state

    def controller_model(self) -> ControllerModel:
        return ControllerModel.nominal(self.sim.cad, self.sim.cad_tether_force_n)

    def close(self) -> None:
        self.sim.close()
