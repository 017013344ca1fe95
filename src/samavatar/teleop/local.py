"""A scripted operator on an in-process link: the protocol without the network or the wall clock.

Every action becomes the same protocol text a person's devices send (an ``input`` message
with a headset and two controllers), parsed and validated like any other, handed to the
robot's mapper, and the robot steps in simulated time (as fast as the CPU allows). The
operator never writes simulator state: it moves virtual controllers with the grip held,
pulls triggers and sticks, and looks at what a person would see - where its hands are,
where the body is, where the objects are.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from samavatar.geometry import Array, quat_from_rotation, rotation_from_axis_angle
from samavatar.teleop.mapping import R_BX
from samavatar.teleop.protocol import ControllerState, InputMessage, Pose, input_json, parse_operator_message
from samavatar.teleop.side import RobotSide

SIDES = {"left": 0, "right": 1}
MAX_LEAD_M = 0.04  # how far ahead of a hand that has stopped following the operator drags its controller
# A held hand (:meth:`LocalOperator.move_palm_to` with ``hold``): the operator keeps correcting what
# they see, the hand's drift from its place over the room, with a reaction of a few tenths of a
# second (gain 5 /s: 63 % of an error gone in 0.2 s) and at most 0.3 m/s of controller motion.
# It leads the hand by at most HOLD_MAX_LEAD_M: a held hand that touches something gives way to it
# instead of pressing it aside.
HOLD_GAIN_1_S = 5.0
HOLD_MAX_SPEED_M_S = 0.3
HOLD_MAX_LEAD_M = 0.01


@dataclass
class _Device:
    """A virtual controller in the operator's OpenXR space."""

    p: Array
    R: Array = field(default_factory=lambda: np.eye(3))
    grip: float = 0.0
    trigger: float = 0.0
    stick: list[float] = field(default_factory=lambda: [0.0, 0.0])


@dataclass
class _Hold:
    """A hand kept over a place in the room while the body drifts and tilts under it: its point's
    horizontal position in the room, and its height over the body (it sinks and climbs with the
    robot, as an operator keeps a hand over an object while lowering the robot onto it)."""

    point: str
    x_W: float
    y_W: float
    dz_m: float  # the point's height over the body origin (world vertical)
    start_B: Array  # where the point was, in {B}, when the hold began
    led: Array = field(default_factory=lambda: np.zeros(3))  # controller motion since then, in {B}


class LocalOperator:
    def __init__(self, robot: RobotSide, input_hz: float = 50.0) -> None:
        self.robot = robot
        self.sim = robot.simulator("the scripted operator (it sees the scene)")
        self.ticks_per_input = max(1, round(1.0 / (input_hz * robot.robot.control_dt)))
        self.dt = self.ticks_per_input * robot.robot.control_dt
        self.ctrl = {"left": _Device(np.array([-0.2, 1.0, -0.3])), "right": _Device(np.array([0.2, 1.0, -0.3]))}
        self.seq = 0
        self.on_step: Callable[[], None] | None = None
        self.holds: dict[str, _Hold] = {}

    # --------------------------------------------------------------- sending

    def _controller(self, side: str) -> ControllerState:
        c = self.ctrl[side]
        q = quat_from_rotation(c.R)
        pose = Pose((float(c.p[0]), float(c.p[1]), float(c.p[2])), (float(q[0]), float(q[1]), float(q[2]), float(q[3])))
        return ControllerState(pose, c.grip, c.trigger, (c.stick[0], c.stick[1]))

    def send(self) -> None:
        """One input message through the full protocol path, then one input period of robot time."""
        self._servo_holds()
        text = input_json(
            InputMessage(
                self.seq,
                1000.0 * self.sim.time,
                Pose((0.0, 1.6, 0.0), (1, 0, 0, 0)),
                self._controller("left"),
                self._controller("right"),
            )
        )
        self.seq += 1
        msg = parse_operator_message(text)
        assert msg.input is not None
        self.robot.on_input(msg.input)
        for _ in range(self.ticks_per_input):
            self.robot.tick()
            if self.on_step is not None:
                self.on_step()

    def wait(self, seconds: float) -> None:
        for _ in range(max(1, round(seconds / self.dt))):
            self.send()

    def _servo_holds(self) -> None:
        """Each held hand: move its controller (grip held) toward the hand's place in the room."""
        if not self.holds:
            return
        z_body = float(self.robot.state.p_W[2])
        for side, h in self.holds.items():
            where = self.palm_B if h.point == "palm" else self.grasp_point_B
            now = where(side)
            goal = self.to_body(np.array([h.x_W, h.y_W, z_body + h.dz_m]))
            step = (goal - now) * min(1.0, HOLD_GAIN_1_S * self.dt)
            n, cap = float(np.linalg.norm(step)), HOLD_MAX_SPEED_M_S * self.dt
            if n > cap:
                step *= cap / n
            h.led = self._drag(side, step, now - h.start_B, h.led, HOLD_MAX_LEAD_M)

    def _drag(self, side: str, step_B: Array, moved_B: Array, led_B: Array, max_lead_m: float) -> Array:
        """Move a controller by ``step_B`` (in {B}) unless that takes it more than ``max_lead_m``
        ahead of its hand (``led_B``: how far it has been moved, ``moved_B``: how far the hand has);
        returns the new ``led_B``."""
        if float(np.linalg.norm(led_B + step_B - moved_B)) > max_lead_m:
            return led_B
        self.ctrl[side].p = self.ctrl[side].p + R_BX.T @ step_B / self.robot.mapper.scale
        return led_B + step_B

    def release(self, side: str) -> None:
        """Let go of a held hand's grip: the hand stays where it is on the body."""
        if self.holds.pop(side, None) is not None:
            self.ctrl[side].grip = 0.0
            self.send()

    # ------------------------------------------------------------ what it sees

    def palm_B(self, side: str) -> Array:
        """Where the operator sees that palm (the real hand, through the cameras), in the body frame."""
        sim = self.sim
        return self.to_body(sim.data.site_xpos[sim.ids.palm_sites[SIDES[side]]])

    def grasp_point_B(self, side: str) -> Array:
        """Where that hand holds what it grasps (between the fingers), seen from the body."""
        sim = self.sim
        return self.to_body(sim.data.site_xpos[sim.ids.grasp_sites[SIDES[side]]])

    def palm_orientation_B(self, side: str) -> Array:
        return self.robot.stack.palm_orientation_B(SIDES[side])

    def see(self, body: str) -> Array:
        """Where an object in the scene is, seen from the body (a person sees it through the cameras)."""
        return self.to_body(self.sim.data.xpos[self.sim.model.body(body).id])

    def see_site(self, site: str) -> Array:
        """A marked point on an object (a connector's face, a lever's tip), seen from the body."""
        return self.to_body(self.sim.data.site_xpos[self.sim.model.site(site).id])

    def showing(self, geom: str) -> bool:
        """Whether a part of the scene shows (is drawn opaque): a hook's gate shut, say."""
        m = self.sim.model
        return bool(m.geom_rgba[m.geom(geom).id, 3] > 0.5)

    def to_body(self, p_W: Array) -> Array:
        """A world point as seen from the robot's body (motion-capture pose of the body)."""
        st = self.robot.state
        return np.array(st.R_WB.T @ (np.asarray(p_W, dtype=float) - st.p_W))

    # ---------------------------------------------------------------- actions

    def move_palm_to(
        self,
        side: str,
        target_B: Array,
        speed_m_s: float = 0.15,
        tol_m: float = 0.003,
        timeout_s: float = 6.0,
        point: str = "palm",
        R_goal_B: Array | None = None,
        anchored: bool = False,
        hold: bool = False,
    ) -> bool:
        """Drag the controller (grip held) until the hand's ``point`` sits at ``target_B``; then let go.

        With ``anchored`` the target is a place in the room, as seen from the body now (an object,
        a point above it): it is held there while the body drifts and tilts under it, the way a
        person aims at the object and not at a point fixed to the robot.

        ``point`` is ``"palm"`` or ``"grasp"`` (the point between the fingers where a grasped
        object sits). With ``R_goal_B`` the controller also turns, as the hand moves, by the
        rotation that takes the palm there (the pose task follows it as far as it can).
        With ``hold`` the grip stays held afterwards and the hand is kept over the place it reached
        in the room (horizontally; its height stays with the body) until :meth:`release` or the
        next move of that hand: the operator watching a hand over an object while the robot sinks.

        Returns whether the point got within ``tol_m`` before ``timeout_s``.
        """
        if point not in ("palm", "grasp"):
            raise ValueError(f"point must be 'palm' or 'grasp', got {point!r}")
        self.release(side)
        where = self.palm_B if point == "palm" else self.grasp_point_B
        c = self.ctrl[side]
        c.grip = 1.0
        self.send()  # close the clutch where the controller is
        R0, axis, angle = c.R.copy(), np.zeros(3), 0.0
        if R_goal_B is not None:
            axis, angle = self._turn(side, R_goal_B)
        goal = np.asarray(target_B, dtype=float)
        st = self.robot.state
        goal_W = st.p_W + st.R_WB @ goal
        d0 = float(np.linalg.norm(goal - where(side)))
        ok, turned = False, 0.0 if angle > 0.0 else 1.0
        start, led = where(side).copy(), np.zeros(3)  # led: how far the controller has been moved (body frame)
        for _ in range(round(timeout_s / self.dt)):
            if anchored:
                goal = self.to_body(goal_W)
            err = goal - where(side)
            n = float(np.linalg.norm(err))
            if angle > 0.0:  # turn in step with the distance covered (all of it by the last 2 cm)
                turned = max(turned, min(1.0, 1.0 - (n - 0.02) / max(d0, 0.02)))
                c.R = rotation_from_axis_angle(axis, angle * turned) @ R0
            if n < tol_m and turned >= 1.0 - 1e-9:
                ok = True
                break
            # a person closes the loop on what they see: move toward it, slower when close, and
            # no further ahead of the hand than MAX_LEAD_M when it stops following (out of reach)
            step = err * min(2.0 * self.dt, speed_m_s * self.dt / max(n, 1e-9))
            led = self._drag(side, step, where(side) - start, led, MAX_LEAD_M)
            self.send()
        if hold:
            st = self.robot.state
            goal_W = st.p_W + st.R_WB @ goal
            self.holds[side] = _Hold(
                point, float(goal_W[0]), float(goal_W[1]), float(goal_W[2] - st.p_W[2]), where(side).copy()
            )
        if R_goal_B is not None:
            self.wait(0.3)
        if not hold:
            c.grip = 0.0
            self.send()
        return ok

    def _turn(self, side: str, R_goal_B: Array) -> tuple[Array, float]:
        """Axis (operator space) and angle of the controller turn that takes the palm to R_goal_B."""
        dR_B = np.asarray(R_goal_B) @ self.palm_orientation_B(side).T
        q = quat_from_rotation(R_BX.T @ dR_B @ R_BX)
        if q[0] < 0.0:
            q = -q
        angle = 2.0 * math.acos(max(-1.0, min(1.0, float(q[0]))))
        axis = q[1:] / (np.linalg.norm(q[1:]) or 1.0)
        return axis, angle

    def orient_palm(self, side: str, R_goal_B: Array, seconds: float = 1.5) -> None:
        """Turn the controller (grip held) by the rotation that takes the palm to ``R_goal_B``."""
        self.release(side)
        c = self.ctrl[side]
        c.grip = 1.0
        self.send()
        R0 = c.R.copy()
        axis, angle = self._turn(side, R_goal_B)
        n = max(1, round(seconds / self.dt))
        for i in range(1, n + 1):  # turn gradually about the rotation's axis
            c.R = rotation_from_axis_angle(axis, angle * i / n) @ R0
            self.send()
        self.wait(0.5)
        c.grip = 0.0
        self.send()

    def hand(self, side: str, closure: float, seconds: float = 1.2) -> None:
        self.ctrl[side].trigger = min(max(closure, 0.0), 1.0)
        self.wait(seconds)

    def turn(self, dpsi_rad: float, timeout_s: float = 20.0) -> None:
        """Right stick sideways until the heading reference has turned by dpsi (left positive)."""
        planner = self.robot.stack.planner
        last, turned = planner.ref.psi_rad, 0.0
        stick = self.ctrl["right"].stick
        rate = self.robot.stack.params.planner.max_yaw_rate_rad_s
        for _ in range(round(timeout_s / self.dt)):
            remaining = dpsi_rad - turned
            if abs(remaining) < 0.005:
                break
            stick[0] = -max(-1.0, min(1.0, remaining / (rate * self.dt)))
            self.send()
            turned += math.remainder(planner.ref.psi_rad - last, 2.0 * math.pi)
            last = planner.ref.psi_rad
        stick[0] = 0.0
        self.wait(1.0)

    def climb_room(self) -> float:
        """How much higher the climb stick can still take the robot (the altitude band's top)."""
        planner = self.robot.stack.planner
        return float(planner.z0 + self.robot.stack.params.planner.altitude_band_m - planner.ref.z_m)

    def tare_compensation(self, seconds: float = 2.0) -> float:
        """Hover still for ``seconds`` and give the stack the load cell's mean as its F_t (what the
        team does before work: a counterweight that does not match the robot floats it onto the
        rig's stop). Returns the change of F_t [N]; raises ValueError if no valid reading came."""
        readings = []
        for _ in range(max(1, round(seconds / self.dt))):
            self.send()
            h = self.robot.stack.last_health
            if h is not None and h.tether not in ("none", "invalid", "slack", "cut"):
                readings.append(h.tether_n)
        if not readings:
            raise ValueError("tare: no valid load-cell reading while hovering")
        return self.robot.stack.tare_tether(float(np.mean(readings)))

    def trim_altitude(self, z_W: float, tol_m: float = 0.01, tries: int = 4) -> float:
        """Climb stick until the robot's measured height is ``z_W`` (what an operator does when
        the compensation does not match the robot and it floats off its working height); returns
        the height error left."""
        err = z_W - float(self.robot.state.p_W[2])
        for _ in range(tries):
            if abs(err) < tol_m:
                break
            self.climb(err, timeout_s=abs(err) / self.robot.stack.params.planner.max_climb_rate_m_s + 1.0)
            self.wait(1.5)  # the altitude loop settles
            err = z_W - float(self.robot.state.p_W[2])
        return err

    def climb(self, dz_m: float, timeout_s: float = 4.0) -> None:
        """Left stick until the altitude reference has moved by dz (the planner caps the rate)."""
        z0 = self.robot.stack.planner.ref.z_m
        stick = self.ctrl["left"].stick
        for _ in range(round(timeout_s / self.dt)):
            remaining = z0 + dz_m - self.robot.stack.planner.ref.z_m
            if abs(remaining) < 0.002:
                break
            stick[1] = max(-1.0, min(1.0, remaining / (self.robot.stack.params.planner.max_climb_rate_m_s * self.dt)))
            self.send()
        stick[1] = 0.0
        self.settle()

    def settle(self, min_s: float = 1.0, max_s: float = 4.0, still_m: float = 0.003, window_s: float = 0.5) -> None:
        """Wait until the robot's measured height has stopped moving (by less than ``still_m`` over
        ``window_s``): the altitude loop is slow and the counterweight's guide can stick, so after a
        climb the robot arrives a while after its reference. At least ``min_s``, at most ``max_s``."""
        zs: list[float] = []
        n_win = max(1, round(window_s / self.dt))
        for i in range(max(1, round(max_s / self.dt))):
            self.send()
            zs.append(float(self.robot.state.p_W[2]))
            if (i + 1) * self.dt >= min_s and len(zs) > n_win and abs(zs[-1] - zs[-1 - n_win]) < still_m:
                break
