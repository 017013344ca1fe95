"""Judging a task: success criteria, scene events and metrics, from the simulator's state.

The monitor is the referee, not the operator: it reads the true state every control tick,
fires the scene's events (a pin pushed far enough into its sleeve, aligned, mates the plugs
and they stay mated; a hook brought onto the crossbar snaps on; the lever raised flips the
switch, which then stays up, and lights the bulb) and keeps the peaks that the report needs
(attitude deviation, contact force on the hands, tether tension).
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from samavatar.description import FINGERS
from samavatar.geometry import Array
from samavatar.sim.simulator import Simulator
from samavatar.tasks.scenes import CONNECTOR_HALF_LEN, CONNECTOR_R, SOCKET_R, TaskLayout

HELD_RADIUS_M = 0.08  # an object in a hand touches it and lies this close to its grasp point
MATE_ANGLE_RAD = math.radians(15.0)
MATE_DEPTH_M = 0.008  # the pin this far into the sleeve (of its 12 mm) latches the plugs
HOOK_CAPTURE_M = 0.01  # the bar this close to the middle of the hook's opening (in y and z): inside it
HOOK_ON_BAR_M = 0.01  # ... and the loop at least this far onto the bar from its end
SWITCH_UP_RAD = -1.4  # where a flipped switch's lever comes to rest


Rect = tuple[Array, Array, tuple[float, float]]  # centre (2,), axes (2, 2) as rows, half sizes


def _overlap(a: Rect, b: Rect) -> bool:
    """Two rectangles in the plane overlap (separating-axis test; a tilted brick's outline, roughly)."""
    d = b[0] - a[0]
    for axis in (*a[1], *b[1]):
        norm = float(np.linalg.norm(axis))
        if norm < 1e-9:
            continue
        k = axis / norm
        ra = sum(h * abs(float(k @ e)) for h, e in zip(a[2], a[1], strict=True))
        rb = sum(h * abs(float(k @ e)) for h, e in zip(b[2], b[1], strict=True))
        if abs(float(k @ d)) > ra + rb:
            return False
    return True


class TaskMonitor:
    def __init__(self, sim: Simulator, layout: TaskLayout) -> None:
        self.sim, self.layout = sim, layout
        m = sim.model
        self.body = {role: m.body(name).id for role, name in layout.objects.items()}
        self.bricks = [m.body(b).id for b in layout.bricks]
        self.start = {role: sim.data.xpos[b].copy() for role, b in self.body.items()}
        self.side_geoms: list[set[int]] = []
        for s in ("left", "right"):
            bodies = {m.body(f"{s}_link5").id} | {m.body(f"{s}_{f}_{k}").id for f in FINGERS for k in (1, 2)}
            self.side_geoms.append({g for g in range(m.ngeom) if m.geom_bodyid[g] in bodies})
        self.hand_geoms = self.side_geoms[0] | self.side_geoms[1]
        self._is_hand = np.zeros(m.ngeom, dtype=bool)  # the same set, indexed by geom
        self._is_hand[list(self.hand_geoms)] = True
        self._hold_sites = {
            role: [k for k in range(m.nsite) if m.site(k).name.startswith(f"{name}_grip")]
            for role, name in layout.objects.items()
        }
        self.peak_tilt_deg = 0.0
        self.peak_hand_force_n = 0.0
        self.tension_range = [math.inf, -math.inf]
        self.events: list[tuple[float, str]] = []
        self.success_since: float | None = None
        self.flags: dict[str, bool] = {"held_left": False, "handed_over": False, "switch_on": False}
        self._eq = {name: int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, name)) for name in ("mated", "hooked")}
        self._bulb = int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "bulb"))
        self._switch = int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "switch"))

    # ------------------------------------------------------------- helpers

    def _grasp(self, side: int) -> Array:
        return np.array(self.sim.data.site_xpos[self.sim.ids.grasp_sites[side]])

    def touching(self, role: str, side: int) -> int:
        """How many geoms of that hand (palm, phalanges) touch the object."""
        d, m, body = self.sim.data, self.sim.model, self.body[role]
        hand = self.side_geoms[side]
        touching = set()
        if not d.ncon:
            return 0
        geom = d.contact.geom
        on = m.geom_bodyid[geom] == body  # (ncon, 2): which side of each contact is the object's
        for g1, g2, on1, on2 in zip(
            geom[:, 0].tolist(), geom[:, 1].tolist(), on[:, 0].tolist(), on[:, 1].tolist(), strict=True
        ):
            if on1 and g2 in hand:
                touching.add(g2)
            elif on2 and g1 in hand:
                touching.add(g1)
        return len(touching)

    def in_hand(self, role: str, side: int) -> bool:
        """Held by that hand: gripped (touched by two or more of its parts) and close to its grasp point
        (the object's origin, or one of the places marked on it for holding, ``<body>_grip*`` sites)."""
        d, grasp = self.sim.data, self._grasp(side)
        points = [d.xpos[self.body[role]], *(d.site_xpos[s] for s in self._hold_sites[role])]
        near = min(float(np.linalg.norm(p - grasp)) for p in points) < HELD_RADIUS_M
        return near and self.touching(role, side) >= 2

    def _axis(self, body: int) -> Array:
        return np.array(self.sim.data.xmat[body].reshape(3, 3)[:, 2])

    def covered(self, role: str) -> bool:
        """Whether any brick lies on that connector: its underside above the connector's axis, and their
        outlines seen from above overlapping."""
        d = self.sim.data
        c = d.xpos[self.body[role]]
        axis = self._axis(self.body[role])[:2]  # a lying connector's axis, seen from above
        n = float(np.linalg.norm(axis))
        u = axis / n if n > 1e-6 else np.array([1.0, 0.0])
        half_c = (CONNECTOR_HALF_LEN * n + CONNECTOR_R * math.sqrt(max(0.0, 1.0 - n * n)), CONNECTOR_R)
        conn = (c[:2], np.array([u, [-u[1], u[0]]]), half_c)
        for b, name in zip(self.bricks, self.layout.bricks, strict=True):
            hx, hy, hz = self.layout.brick_half_sizes[name]
            R = d.xmat[b].reshape(3, 3)
            if d.xpos[b][2] - float(np.abs(R[2]) @ (hx, hy, hz)) < c[2]:
                continue  # its underside is below the connector's axis: it lies beside it, not on it
            brick = (d.xpos[b][:2], np.array([R[:2, 0], R[:2, 1]]), (hx, hy))
            if _overlap(conn, brick):
                return True
        return False

    # --------------------------------------------------------------- events

    def _activate(self, name: str, data_update: Any = None) -> None:
        eq = self._eq[name]
        if eq < 0 or self.sim.data.eq_active[eq]:
            return
        if data_update is not None:
            data_update(eq)
        self.sim.data.eq_active[eq] = 1
        self.events.append((self.sim.time, name))

    def insertion(self) -> tuple[float, float, float]:
        """The male's pin in the female's sleeve: (depth of its tip past the sleeve's mouth, its
        distance off the sleeve's axis, the angle between the plugs' axes) in m, m, rad."""
        d, m = self.sim.data, self.sim.model
        a_m, a_f = self._axis(self.body["male"]), self._axis(self.body["female"])
        rel = d.site_xpos[m.site("male_tip").id] - d.site_xpos[m.site("female_face").id]
        depth = -float(rel @ a_f)  # the female's axis points out of its mouth
        radial = float(np.linalg.norm(rel + depth * a_f))
        angle = math.acos(max(-1.0, min(1.0, -float(a_m @ a_f))))
        return depth, radial, angle

    def _mate(self) -> None:
        d, m = self.sim.data, self.sim.model
        male, female = self.body["male"], self.body["female"]
        depth, radial, angle = self.insertion()
        if depth >= MATE_DEPTH_M and radial < SOCKET_R and angle < MATE_ANGLE_RAD:

            def relpose(eq: int) -> None:  # weld as they are now: no jump
                R1, R2 = d.xmat[male].reshape(3, 3), d.xmat[female].reshape(3, 3)
                rel_R = R1.T @ R2
                from samavatar.geometry import quat_from_rotation

                m.eq_data[eq, 3:6] = R1.T @ (d.xpos[female] - d.xpos[male])
                m.eq_data[eq, 6:10] = quat_from_rotation(rel_R)
                m.eq_data[eq, 10] = 1.0

            self._activate("mated", relpose)

    def _hook(self) -> None:
        """The crossbar through the hook's loop - its axis within 1 cm of the middle of the 5 cm
        opening (so the bar, 1 cm in radius, lies inside it) and the loop 1 cm or more onto the bar:
        its spring gate has given way - snaps it on; the loop then hangs from the bar where it is."""
        d, m, p = self.sim.data, self.sim.model, self.layout.params
        loop = d.site_xpos[m.site("hook").id]
        inside = abs(p["bar_y"] - loop[1]) < HOOK_CAPTURE_M and abs(p["bar_z"] - loop[2]) < HOOK_CAPTURE_M
        if self.flags["handed_over"] and inside and p["bar_x0"] <= loop[0] <= p["bar_x1"] - HOOK_ON_BAR_M:
            anchor = m.body("bar_anchor").id

            def at_hook(eq: int) -> None:
                m.eq_data[eq, 3:6] = loop - d.xpos[anchor]
                m.geom_rgba[m.geom("hook_gate").id, 3] = 1.0  # the gate is seen shut

            self._activate("hooked", at_hook)

    # ---------------------------------------------------------------- judge

    def step(self) -> None:
        d, sim, task = self.sim.data, self.sim, self.layout.task
        tr = sim.truth()
        self.peak_tilt_deg = max(self.peak_tilt_deg, math.degrees(max(abs(tr.euler_rad[0]), abs(tr.euler_rad[1]))))
        t = tr.tether_tension_n
        self.tension_range = [min(self.tension_range[0], t), max(self.tension_range[1], t)]
        force = 0.0
        if d.ncon:
            geom = d.contact.geom  # (ncon, 2): the hands' contacts picked out at once
            f = np.zeros(6)
            for i in np.flatnonzero(self._is_hand[geom[:, 0]] | self._is_hand[geom[:, 1]]).tolist():
                mujoco.mj_contactForce(sim.model, d, i, f)
                force += abs(f[0])
        self.peak_hand_force_n = max(self.peak_hand_force_n, force)
        if task == "reconnection":
            self._mate()
        elif task == "securing":
            if self.in_hand("connector", 0):
                self.flags["held_left"] = True
            if self.flags["held_left"] and self.in_hand("connector", 1) and not self.in_hand("connector", 0):
                self.flags["handed_over"] = True
            self._hook()
        elif task == "power" and self._switch >= 0 and self._bulb >= 0:
            on = self.switch_on()
            if on and not self.flags["switch_on"]:
                # an over-centre switch: once flipped up it stays up (its spring now holds it there)
                self.flags["switch_on"] = True
                self.sim.model.qpos_spring[self.sim.model.jnt_qposadr[self._switch]] = SWITCH_UP_RAD
                self.events.append((sim.time, "switch_on"))
            self.sim.model.geom_rgba[self._bulb] = (1.0, 0.95, 0.4, 1.0) if on else (0.3, 0.3, 0.3, 1.0)
        ok = self.satisfied(float(tr.euler_rad[2]))
        if ok and self.success_since is None:
            self.success_since = sim.time
            self.events.append((sim.time, "success"))
        elif not ok:
            self.success_since = None

    def lever_angle(self) -> float:
        return float(self.sim.data.qpos[self.sim.model.jnt_qposadr[self._switch]])

    def switch_on(self) -> bool:
        """The lever's tip lifted ``on_height`` above its pivot."""
        m, d = self.sim.model, self.sim.data
        tip = d.site_xpos[m.site("lever_tip").id]
        return bool(tip[2] - d.xpos[self.body["lever"]][2] > self.layout.params["on_height"])

    def satisfied(self, yaw_rad: float | None = None) -> bool:
        """The task's condition at this instant (``yaw_rad``: the body's true yaw now, if already read)."""
        task, d = self.layout.task, self.sim.data
        if task == "debris":
            return not self.covered("connector_a") and not self.covered("connector_b")
        if task == "retrieval":
            lifted = all(d.xpos[self.body[r]][2] > self.start[r][2] + 0.05 for r in ("connector_a", "connector_b"))
            one_each = (self.in_hand("connector_a", 0) and self.in_hand("connector_b", 1)) or (
                self.in_hand("connector_a", 1) and self.in_hand("connector_b", 0)
            )
            return lifted and one_each
        if task == "reconnection":
            return bool(self._eq["mated"] >= 0 and d.eq_active[self._eq["mated"]])
        if task == "securing":
            raised = d.xpos[self.body["connector"]][2] > self.layout.params["start_z"] + 0.10
            hooked = bool(self._eq["hooked"] >= 0 and d.eq_active[self._eq["hooked"]])
            return hooked and raised and self.flags["handed_over"]
        if task == "power":
            psi = float(self.sim.truth().euler_rad[2]) if yaw_rad is None else yaw_rad
            yaw = math.degrees(abs(math.remainder(psi - math.pi, 2 * math.pi)))
            return yaw < 30.0 and self.switch_on()
        raise ValueError(task)

    def succeeded(self, hold_s: float = 0.5) -> bool:
        """The condition has held for ``hold_s`` (things stay mated, lifted, uncovered...)."""
        return self.success_since is not None and self.sim.time - self.success_since >= hold_s

    def metrics(self) -> dict[str, Any]:
        return {
            "peak_tilt_deg": round(self.peak_tilt_deg, 3),
            "peak_hand_contact_n": round(self.peak_hand_force_n, 2),
            "tether_tension_range_n": [round(self.tension_range[0], 2), round(self.tension_range[1], 2)],
            "events": [(round(t, 2), e) for t, e in self.events],
        }
