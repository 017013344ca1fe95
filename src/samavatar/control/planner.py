"""Operator intent -> references, with rate and workspace limits.

Intent (from a teleoperation device or a script): climb rate, yaw rate, palm targets in
the body frame, head view direction, hand closures, or joint targets for the arms (a
scripted joint-space sequence, as in the paper's validation experiment). The planner
integrates the rates into altitude and heading references (altitude kept in a band around
where it started), moves the palm targets at a bounded speed and keeps them inside the
reach of each arm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from samavatar.geometry import Array, all_finite
from samavatar.kinematics import mount_transform
from samavatar.params import DEFAULT_CONTROL, DEFAULT_ROBOT, PlannerParams, RobotParams


@dataclass
class OperatorIntent:
    t_s: float  # when the intent was produced (the watchdog uses it)
    climb_rate_m_s: float = 0.0
    yaw_rate_rad_s: float = 0.0
    hand_targets_B: Array | None = None  # (2, 3) left, right palm positions in {B}
    head_yaw_pitch_rad: Array | None = None  # (2,)
    hand_closure: Array | None = None  # (2,)
    arm_joint_targets: Array | None = None  # (10,) left q1..q5, right q1..q5
    hand_orientations_B: Array | None = None  # (2, 3, 3) palm orientations in {B} (pose task)


@dataclass
class References:
    z_m: float
    psi_rad: float
    yaw_rate_rad_s: float
    hand_targets_B: Array  # (2, 3) after limits
    arm_joint_targets: Array | None
    head_yaw_pitch_rad: Array
    hand_closure: Array | None
    hand_orientations_B: Array | None = None


def _finite(x: float, default: float = 0.0) -> float:
    return float(x) if math.isfinite(float(x)) else default


class Planner:
    def __init__(self, robot: RobotParams = DEFAULT_ROBOT, params: PlannerParams = DEFAULT_CONTROL.planner) -> None:
        self.p = params
        self.robot = robot
        self.mounts = [mount_transform(robot.left_arm_mount), mount_transform(robot.right_arm_mount)]
        self.reach = robot.arm.reach_m - params.hand_reach_margin_m
        self.z0 = 0.0
        self.ref = References(0.0, 0.0, 0.0, np.zeros((2, 3)), None, np.zeros(2), None)
        self.clamped = np.zeros(2, dtype=bool)  # a palm target was pulled back into the arm's reach

    def reset(self, z_m: float, psi_rad: float, hand_targets_B: Array, head_yaw_pitch: Array | None = None) -> None:
        self.z0 = z_m
        self.ref = References(
            z_m,
            psi_rad,
            0.0,
            np.array(hand_targets_B, dtype=float),
            None,
            np.zeros(2) if head_yaw_pitch is None else np.array(head_yaw_pitch, dtype=float),
            None,
        )

    def clip_to_workspace(self, side: int, target_B: Array) -> Array:
        """Keep a palm target inside the arm's reach (a sphere about its shoulder)."""
        shoulder = self.mounts[side][:3, 3]
        d = target_B - shoulder
        n = math.sqrt(float(d @ d))
        if n > self.reach:
            d *= self.reach / n
        return shoulder + d

    def update(self, intent: OperatorIntent, dt_s: float) -> References:
        p, r = self.p, self.ref
        climb = min(max(_finite(intent.climb_rate_m_s), -p.max_climb_rate_m_s), p.max_climb_rate_m_s)
        z = min(max(r.z_m + climb * dt_s, self.z0 - p.altitude_band_m), self.z0 + p.altitude_band_m)
        yaw_rate = min(max(_finite(intent.yaw_rate_rad_s), -p.max_yaw_rate_rad_s), p.max_yaw_rate_rad_s)
        psi = math.remainder(r.psi_rad + yaw_rate * dt_s, 2.0 * math.pi)
        hands = r.hand_targets_B.copy()
        if intent.hand_targets_B is not None:
            tgt = np.asarray(intent.hand_targets_B, dtype=float)
            if tgt.shape == (2, 3) and all_finite(tgt):
                step = p.max_hand_speed_m_s * dt_s
                for side in range(2):
                    goal = self.clip_to_workspace(side, tgt[side])
                    off = goal - tgt[side]
                    self.clamped[side] = math.sqrt(float(off @ off)) > 1e-6
                    d = goal - hands[side]
                    n = math.sqrt(float(d @ d))
                    hands[side] = goal if n <= step else hands[side] + d * (step / n)
        head = r.head_yaw_pitch_rad.copy()
        if intent.head_yaw_pitch_rad is not None:
            h = np.asarray(intent.head_yaw_pitch_rad, dtype=float)
            if h.shape == (2,) and all_finite(h):
                step = p.max_head_rate_rad_s * dt_s
                head += np.minimum(np.maximum(h - head, -step), step)
        joints = None
        if intent.arm_joint_targets is not None:
            j = np.asarray(intent.arm_joint_targets, dtype=float)
            if j.shape == (10,) and all_finite(j):
                joints = j
        orient = None
        if intent.hand_orientations_B is not None:
            o = np.asarray(intent.hand_orientations_B, dtype=float)
            if o.shape == (2, 3, 3) and all_finite(o):
                orient = o
        self.ref = References(z, psi, yaw_rate, hands, joints, head, intent.hand_closure, orient)
        return self.ref
