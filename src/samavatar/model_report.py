"""`samavatar model`: the robot at a glance, as a dict (for --json) and as text."""

from __future__ import annotations

from typing import Any

import numpy as np

from samavatar.compensation import nominal_tether_force
from samavatar.dynamics import RigidBody, hover_equilibrium
from samavatar.kinematics import hand_poses_B
from samavatar.mass import mass_properties
from samavatar.params import DEFAULT_ROBOT, POSES, RobotParams


def _r(x: Any, nd: int = 6) -> Any:
    return np.round(np.asarray(x, dtype=float), nd).tolist()


def model_summary(robot: RobotParams = DEFAULT_ROBOT, pose: str = "home", tethered: bool = True) -> dict[str, Any]:
    """Masses, CoM and inertia at ``pose``, reach, tether force and hover thrust."""
    if pose not in POSES:
        raise ValueError(f"pose must be one of {sorted(POSES)}, got {pose!r}")
    q = np.array(POSES[pose])
    mp = mass_properties(q, robot)
    body = RigidBody.from_robot(q, robot)
    f_t = nominal_tether_force(robot.compensation, robot.g) if tethered else 0.0
    thrust, moment = hover_equilibrium(body, f_t)
    left, right = hand_poses_B(q, robot)
    no_rod = robot.without_rod()
    mp_no_rod = mass_properties(q, no_rod)
    return {
        "robot": "SAM-A" + (" on the test rig (with rod)" if robot.rod is not None else " (no rod)"),
        "pose": pose,
        "q_lb_rad": _r(q),
        "airframe_mass_kg": robot.airframe.mass_kg,
        "arm_mass_kg": round(robot.arm.mass_kg, 4),
        "head_mass_kg": round(robot.head.mass_kg, 4),
        "rod_mass_kg": robot.rod.mass_kg if robot.rod is not None else 0.0,
        "mass_without_rod_kg": round(robot.mass_without_rod_kg, 4),
        "total_mass_kg": round(robot.total_mass_kg, 4),
        "com_home_B": _r(mp.com_B),
        "com_without_rod_B": _r(mp_no_rod.com_B),
        "inertia_O_B_kgm2": _r(mp.inertia_O_B),
        "arm_reach_m": round(robot.arm.reach_m, 4),
        "hand_left_B": _r(left[:3, 3]),
        "hand_right_B": _r(right[:3, 3]),
        "tether_attach_height_m": robot.tether_attach_height_m,
        "compensation": {
            "kind": robot.compensation.kind if tethered else "none",
            "counterweight_kg": robot.compensation.counterweight_kg,
            "adjuster_ratio": robot.compensation.adjuster_ratio,
        },
        "tether_force_n": round(f_t, 6),
        "hover_thrust_n": round(thrust, 6),
        "hover_moment_B_nm": _r(moment),
        "max_thrust_n": round(robot.airframe.max_thrust_n, 3),
        "hover_thrust_fraction": round(thrust / robot.airframe.max_thrust_n, 6),
    }


def format_summary(s: dict[str, Any]) -> str:
    def vec(v: list[float], unit: str) -> str:
        return "(" + ", ".join(f"{x:+.4f}" for x in v) + f") {unit}"

    inertia = s["inertia_O_B_kgm2"]
    comp = s["compensation"]
    lines = [
        f"{s['robot']}, pose '{s['pose']}'",
        "",
        "Masses",
        f"  airframe (M600 Pro)        {s['airframe_mass_kg']:7.3f} kg",
        f"  each arm (incl. SoftHand)  {s['arm_mass_kg']:7.3f} kg",
        f"  head                       {s['head_mass_kg']:7.3f} kg",
        f"  rig rod                    {s['rod_mass_kg']:7.3f} kg",
        f"  total without rod          {s['mass_without_rod_kg']:7.3f} kg",
        f"  total                      {s['total_mass_kg']:7.3f} kg",
        "",
        "Mass properties in the body frame {B} (x fwd, y left, z up, origin O')",
        f"  CoM c                      {vec(s['com_home_B'], 'm')}",
        f"  CoM c without rod          {vec(s['com_without_rod_B'], 'm')}",
        "  inertia I_O' [kg m^2]      "
        + "\n                             ".join("[" + "  ".join(f"{x:+.4f}" for x in row) + "]" for row in inertia),
        "",
        "Arms",
        f"  reach (straight arm)       {s['arm_reach_m']:.3f} m",
        f"  left palm                  {vec(s['hand_left_B'], 'm')}",
        f"  right palm                 {vec(s['hand_right_B'], 'm')}",
        "",
        "Tether and hover",
        f"  compensation               {comp['kind']}, "
        f"{comp['counterweight_kg']:.1f} kg, adjuster {comp['adjuster_ratio']:.2f}:1",
        f"  tether force F_t           {s['tether_force_n']:8.2f} N at l = {s['tether_attach_height_m']:.2f} m",
        f"  hover thrust T_s           {s['hover_thrust_n']:8.2f} N "
        f"({100 * s['hover_thrust_fraction']:.1f} % of {s['max_thrust_n']:.1f} N max)",
        f"  hover moment M             {vec(s['hover_moment_B_nm'], 'N m')}",
    ]
    return "\n".join(lines)
