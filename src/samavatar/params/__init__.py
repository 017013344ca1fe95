"""Every number of the SAM-A robot, in one place.

SI units throughout (kg, m, s, N, rad). Each figure is either the paper's
("A Suspended Aerial Manipulation Avatar for Physical Interaction in Unstructured
Environments", cited below as [paper]), a figure from the authors' published onboard
code (cited as [onboard]), or a value chosen here because neither gives one; a chosen
value carries its reason on the line next to it.

Frames: body frame {B} at the geometric centre O' of the rotor plane, x forward,
y left, z up (FLU). Each kinematic chain (arm, head) has a base frame {0} given by a
mount transform in {B}; link i of a chain is rigidly attached to standard-DH frame {i}.

All dataclasses are frozen and validate themselves: a bad value raises
:class:`ParameterError` naming the field and what is allowed.

The figures live in four modules, each below the next: ``base`` (checks and building blocks),
``robot`` (the robot as built), ``sim`` (the simulated world's figures) and ``control`` (the
onboard software's); this package gathers them, so ``from samavatar.params import X`` finds any.
"""

from __future__ import annotations

from samavatar.params.base import (
    ChainParams,
    DHLink,
    G,
    GearMotor,
    Inertial,
    Mat3,
    Mount,
    ParameterError,
    Vec3,
    box_inertia,
    cylinder_inertia,
)
from samavatar.params.control import (
    DEFAULT_CONTROL,
    BaseControlParams,
    ClikParams,
    ControlParams,
    EstimationParams,
    HealthParams,
    PlannerParams,
    SupervisorParams,
)
from samavatar.params.robot import (
    ARM_INERTIALS,
    ARM_LINKS,
    DEFAULT_ROBOT,
    HOME_ARM_Q,
    POSES,
    AirframeParams,
    ArmParams,
    CameraParams,
    CompensationKind,
    CompensationParams,
    HandParams,
    HeadParams,
    RigParams,
    RobotParams,
    RodParams,
    TendonParams,
)
from samavatar.params.sim import (
    DEFAULT_SIM,
    ArmCompliance,
    AutopilotParams,
    HandModel,
    HeadActuation,
    RigGeometry,
    SensorParams,
    SimParams,
    WorldLayout,
)

__all__ = [
    "ARM_INERTIALS",
    "ARM_LINKS",
    "DEFAULT_CONTROL",
    "DEFAULT_ROBOT",
    "DEFAULT_SIM",
    "HOME_ARM_Q",
    "POSES",
    "AirframeParams",
    "ArmCompliance",
    "ArmParams",
    "AutopilotParams",
    "BaseControlParams",
    "CameraParams",
    "ChainParams",
    "ClikParams",
    "CompensationKind",
    "CompensationParams",
    "ControlParams",
    "DHLink",
    "EstimationParams",
    "G",
    "GearMotor",
    "HandModel",
    "HandParams",
    "HeadActuation",
    "HeadParams",
    "HealthParams",
    "Inertial",
    "Mat3",
    "Mount",
    "ParameterError",
    "PlannerParams",
    "RigGeometry",
    "RigParams",
    "RobotParams",
    "RodParams",
    "SensorParams",
    "SimParams",
    "SupervisorParams",
    "TendonParams",
    "Vec3",
    "WorldLayout",
    "box_inertia",
    "cylinder_inertia",
]
