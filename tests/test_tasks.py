"""The task scenes and their referee: every scene runs, doing nothing fails, and each
criterion is met by the state it describes (placed by the test, not by an operator)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from samavatar.sim.realism import load_world
from samavatar.sim.simulator import Simulator
from samavatar.tasks.monitor import TaskMonitor
from samavatar.tasks.runner import run_task
from samavatar.tasks.scenes import HOOK_OPENING, PIN_LEN, PLUG_HALF_LEN, SECURE_GRIPS, TASKS, build
from samavatar.tasks.scripts import SCRIPTS
from samavatar.teleop.local import LocalOperator
from samavatar.teleop.side import RobotSide


def _setup(task: str, seed: int = 0) -> tuple[Simulator, TaskMonitor]:
    layout = build(task, seed)
    sim = Simulator("rig", seed=seed, props_xml=layout.props_xml, extra_xml=layout.extra_xml)
    return sim, TaskMonitor(sim, layout)


def _put(sim: Simulator, body: str, pos: np.ndarray, quat: tuple[float, float, float, float] | None = None) -> None:
    j = sim.model.body(body).jntadr[0]
    a = sim.model.jnt_qposadr[j]
    sim.data.qpos[a : a + 3] = pos
    if quat is not None:
        sim.data.qpos[a + 3 : a + 7] = quat
    sim.data.qvel[sim.model.jnt_dofadr[j] : sim.model.jnt_dofadr[j] + 6] = 0.0
    mujoco.mj_forward(sim.model, sim.data)


@pytest.mark.parametrize("task", TASKS)
def test_doing_nothing_fails_every_task(task: str) -> None:
    r = run_task(task, seed=1, operator="none", timeout_s=2.0)
    assert r["success"] is False
    assert r["mujoco_warnings"] == {}
    assert r["peak_tilt_deg"] < 30.0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_scenes_are_randomised_by_the_seed(seed: int) -> None:
    a, b = build("debris", seed), build("debris", seed + 10)
    assert a.props_xml != b.props_xml and build("debris", seed).props_xml == a.props_xml


def test_debris_criterion() -> None:
    sim, mon = _setup("debris")
    assert mon.covered("connector_a") and mon.covered("connector_b")
    for name in mon.layout.bricks:  # clear every brick off the table
        _put(sim, name, np.array([1.5, 0.0, 0.1]))
    assert mon.satisfied()


def test_a_brick_beside_a_connector_does_not_cover_it_one_across_it_does() -> None:
    sim, mon = _setup("debris")
    for name in mon.layout.bricks:
        _put(sim, name, np.array([1.5, 0.0, 0.1]))  # clear the table
    c = sim.data.xpos[mon.body["connector_a"]].copy()  # lying along y
    hx, _, hz = mon.layout.brick_half_sizes["brick_0"]
    # on the table, its side against the connector's: outlines touch, underside at table level
    _put(sim, "brick_0", np.array([c[0] + hx + 0.012, c[1], 0.72 + hz]), (1, 0, 0, 0))
    assert not mon.covered("connector_a")
    # across it, turned 90 deg, resting on top
    s = math.sqrt(0.5)
    _put(sim, "brick_0", np.array([c[0], c[1] + 0.02, c[2] + 0.0125 + hz + 0.001]), (s, 0, 0, s))
    assert mon.covered("connector_a")


def test_the_switch_latches_once_flipped() -> None:
    sim, mon = _setup("power")
    j = sim.model.joint("switch")
    sim.data.qpos[j.qposadr[0]] = -1.2  # lifted by a hand...
    mujoco.mj_forward(sim.model, sim.data)
    mon.step()
    assert mon.flags["switch_on"] and (sim.time, "switch_on") in mon.events
    for _ in range(round(1.0 / sim.control_dt)):  # ...then let go for 1 s: it stays up
        sim.step()
    assert mon.switch_on()


def test_retrieval_criterion_needs_a_grip_not_just_a_place() -> None:
    sim, mon = _setup("retrieval")
    assert not mon.satisfied()
    for role, side in (("connector_a", 0), ("connector_b", 1)):
        _put(sim, role, sim.data.site_xpos[sim.ids.grasp_sites[side]].copy())
    assert not mon.satisfied()  # lifted, at the grasp points, but no fingers closed on them
    assert mon.touching("connector_a", 0) < 2


class _MisjudgingOperator(LocalOperator):
    """Sees every object 4 cm to the left of where it is."""

    def see(self, body: str) -> np.ndarray:
        return super().see(body) + np.array([0.0, 0.04, 0.0])


@pytest.mark.parametrize("operator", [LocalOperator, _MisjudgingOperator])
def test_retrieval_scripted_grasps_and_a_misjudged_grasp_misses(operator: type[LocalOperator]) -> None:
    layout = build("retrieval", 3)
    robot = RobotSide("rig", seed=3, props_xml=layout.props_xml, arm_task="pose", extra_xml=layout.extra_xml)
    op = operator(robot)
    mon = TaskMonitor(robot.sim, layout)
    op.on_step = mon.step
    SCRIPTS["retrieval"](op, layout, mon)
    op.wait(0.6)
    held = [mon.in_hand("connector_a", 0), mon.in_hand("connector_b", 1)]
    if operator is LocalOperator:
        assert held == [True, True] and mon.succeeded()
        lifted = [robot.sim.data.xpos[mon.body[r]][2] - mon.start[r][2] for r in ("connector_a", "connector_b")]
        assert min(lifted) > 0.05
    else:
        assert held == [False, False] and not mon.succeeded()
    assert robot.sim.warnings() == {}
    assert mon.peak_tilt_deg < 5.0


def _plugs(sim: Simulator, depth: float, off: float = 0.0, tilt_deg: float = 0.0) -> None:
    """Male (face -y) and female (face +y) on one axis along y, the pin ``depth`` into the sleeve,
    the female moved ``off`` sideways (x) and turned ``tilt_deg`` about x."""
    mid = np.array([0.25, 0.0, 1.0])
    male_a, female_a = math.pi / 2, -math.pi / 2 + math.radians(tilt_deg)  # about x: z -> -y, z -> +y
    _put(
        sim,
        "male",
        mid + [0.0, PLUG_HALF_LEN + PIN_LEN - depth, 0.0],
        (math.cos(male_a / 2), math.sin(male_a / 2), 0, 0),
    )
    axis = np.array([0.0, math.cos(math.radians(tilt_deg)), math.sin(math.radians(tilt_deg))])  # its face stays put
    _put(
        sim,
        "female",
        mid + [off, 0.0, 0.0] - PLUG_HALF_LEN * axis,
        (math.cos(female_a / 2), math.sin(female_a / 2), 0, 0),
    )


def test_reconnection_mates_only_with_the_pin_in_the_sleeve_then_stays() -> None:
    sim, mon = _setup("reconnection")
    _plugs(sim, depth=0.004)  # on the axis, but only 4 mm in
    mon.step()
    depth, radial, angle = mon.insertion()
    assert depth == pytest.approx(0.004, abs=1e-6) and radial < 1e-6 and angle < 1e-6
    assert not mon.satisfied()
    _plugs(sim, depth=0.010, tilt_deg=25.0)  # deep enough, but 25 deg off
    mon.step()
    depth, radial, angle = mon.insertion()
    assert depth > 0.008 and radial < 0.005 and angle == pytest.approx(math.radians(25.0), abs=1e-3)
    assert not mon.satisfied()
    _plugs(sim, depth=0.010, off=0.012)  # deep enough, beside the sleeve
    mon.step()
    assert not mon.satisfied()
    _plugs(sim, depth=0.010, off=0.002)  # in it, with some play
    mon.step()
    assert mon.satisfied()
    male, female = sim.model.body("male").id, sim.model.body("female").id
    sim.data.xfrc_applied[female, 1] = -2.0  # pulled apart: they stay together
    sim.data.xfrc_applied[female, 2] = -2.0
    for _ in range(100):
        sim.step()
    d = np.linalg.norm(sim.data.xpos[male] - sim.data.xpos[female])
    assert d == pytest.approx(2 * PLUG_HALF_LEN + PIN_LEN - 0.010, abs=0.003)


def test_securing_needs_a_handover_then_the_loop_onto_the_bar() -> None:
    sim, mon = _setup("securing")
    p = mon.layout.params
    m, d = sim.model, sim.data
    for _ in range(100):  # the hook hangs from its swivel
        sim.step()
    opening = d.site_xpos[m.site("hook").id] - d.xpos[m.body("connector").id]  # from the body's origin
    assert opening[2] == pytest.approx(-HOOK_OPENING, abs=0.002)  # straight below the cable
    on_bar = np.array([p["bar_x1"] - 0.03, p["bar_y"] + 0.004, p["bar_z"]])  # 3 cm on, 4 mm off its axis
    _put(sim, "connector", on_bar - opening)
    mon.step()
    assert not mon.satisfied()  # on the bar, but never handed from left to right
    mon.touching = lambda role, side: 2  # type: ignore[method-assign]  # grips are tested elsewhere: here the order
    for side, grip in ((0, SECURE_GRIPS[0]), (1, SECURE_GRIPS[1])):  # in the left hand, then in the right only
        _put(sim, "connector", sim.data.site_xpos[sim.ids.grasp_sites[side]] - np.array([0.0, grip, 0.0]))
        mon.step()
        assert mon.in_hand("connector", side) and not mon.in_hand("connector", 1 - side)
    assert mon.flags["handed_over"]
    # beside the bar; under it; past its end; only 5 mm onto it
    for miss in ([0.0, 0.02, 0.0], [0.0, 0.0, -0.02], [0.04, 0.0, 0.0], [0.025, 0.0, 0.0]):
        _put(sim, "connector", on_bar - opening + miss)
        mon.step()
        assert not mon.satisfied()
    assert m.geom_rgba[m.geom("hook_gate").id, 3] == 0.0  # the gate not shut
    _put(sim, "connector", on_bar - opening)
    mon.step()
    assert mon.satisfied() and m.geom_rgba[m.geom("hook_gate").id, 3] == 1.0
    for _ in range(200):  # it hangs from the bar
        sim.step()
    loop = d.site_xpos[m.site("hook").id]
    assert np.linalg.norm(loop - on_bar) < 0.005


def test_power_needs_the_turn_and_the_lever() -> None:
    sim, mon = _setup("power")
    j = sim.model.joint("switch")
    assert not mon.switch_on()  # the lever hangs down
    sim.data.qpos[j.qposadr[0]] = -1.4  # lever up, robot still facing forward
    mujoco.mj_forward(sim.model, sim.data)
    assert not mon.satisfied()
    b = sim.ids.base_qpos
    sim.data.qpos[b + 3 : b + 7] = [0.0, 0.0, 0.0, 1.0]  # turned 180 deg about z
    mujoco.mj_forward(sim.model, sim.data)
    assert mon.satisfied()
    mon.step()
    assert tuple(sim.model.geom_rgba[sim.model.geom("bulb").id][:2]) == pytest.approx((1.0, 0.95))  # lit


def test_task_scenes_open_for_teleoperation() -> None:
    from websockets.sync.client import connect

    from samavatar.cli.teleop import robot_side_for
    from samavatar.teleop.server import TeleopServer
    from samavatar.teleop.session import VideoConfig

    robot = robot_side_for("power", seed=2)
    assert robot.sim.model.body("lever").id > 0
    # the referee runs for a person too: a lever flipped up latches, and the page is told
    robot.sim.data.qpos[robot.sim.model.joint("switch").qposadr[0]] = -1.4
    for _ in range(30):
        robot.tick()
    task = json.loads(robot.telemetry(lease=False, rejected=0))["task"]
    assert task["name"] == "power" and task["success"] is False  # not turned about
    assert [e for _, e in task["events"]] == ["switch_on"]
    for name in TASKS:  # every task scene opens with its referee
        other = robot_side_for(name, seed=1)
        for _ in range(5):
            other.tick()
        assert json.loads(other.telemetry(lease=False, rejected=0))["task"]["name"] == name
    server = TeleopServer(robot, "127.0.0.1", 0, video=VideoConfig(enabled=False))
    server.run_in_thread()
    try:
        with connect(f"ws://127.0.0.1:{server.bound_port}/ws") as ws:
            assert '"welcome"' in ws.recv()
    finally:
        server.shutdown()


@pytest.mark.parametrize("task", ["debris", "reconnection", "securing", "power"])
def test_scripted_operator_completes_the_task_and_the_base_stays_steady(task: str) -> None:
    """Through the protocol only. The contact events: hands pushing bricks over the table, squeezing
    plugs and pushing one onto the other, a hook pushed up onto a bar, a palm lifting the lever."""
    # in the ideal world, the scene the scripts were built in; their success rates in paper-rig
    # (the CLI's default) are a measurement: `samavatar tasks sweep all --seeds 0-29` (README)
    r = run_task(task, seed=4, timeout_s=60.0, world=load_world("ideal"))
    assert r["success"] is True, r["events"]
    assert r["mujoco_warnings"] == {}
    assert r["peak_tilt_deg"] < 5.0  # the rig allows ~30 deg; contact pushes it ~1-2 deg
    lo, hi = r["tether_tension_range_n"]
    assert lo > 100.0 and hi < 200.0  # the tether stays taut and the counterweight keeps its place


def test_tasks_run_writes_a_video(tmp_path: Path) -> None:
    import av

    out = tmp_path / "power.mp4"
    r = run_task("power", seed=0, operator="none", timeout_s=1.0, video=out)
    assert r["video"]["frames"] >= 15  # 15 frames/s of simulated time
    with av.open(str(out)) as c:
        frames = list(c.decode(video=0))
    assert len(frames) == r["video"]["frames"] and frames[0].width == 640
    assert np.asarray(frames[-1].to_ndarray(format="rgb24")).std() > 10.0  # a picture, not a blank


def test_video_options_are_checked() -> None:
    from samavatar.record.video import VideoRecorder

    sim = Simulator("rig")
    with pytest.raises(ValueError, match="camera"):
        VideoRecorder(sim, "x.mp4", camera="top")
    with pytest.raises(ValueError, match="fps"):
        VideoRecorder(sim, "x.mp4", fps=0.0)


def test_a_sweep_summary_counts_successes_and_keeps_the_worst() -> None:
    from samavatar.tasks.runner import summarise

    def run(seed: int, ok: bool, dur: float, tilt: float, lo: float, hi: float) -> dict[str, object]:
        return {
            "seed": seed, "success": ok, "duration_s": dur, "peak_tilt_deg": tilt, "peak_hand_contact_n": 10.0 * seed,
            "tether_tension_range_n": [lo, hi], "wall_seconds": 2.0, "mujoco_warnings": {},
        }  # fmt: skip

    s = summarise(
        [run(0, True, 5.0, 1.0, 130, 150), run(1, False, 60.0, 3.0, 120, 140), run(2, True, 9.0, 2.0, 135, 160)]
    )
    assert (s["runs"], s["successes"], s["success_rate"]) == (3, 2, 0.667)
    assert s["duration_s"] == [5.0, 9.0]  # of the successes
    assert s["peak_tilt_deg"] == 3.0 and s["peak_hand_contact_n"] == 20.0
    assert s["tether_tension_range_n"] == [120, 160] and s["failed_seeds"] == [1]


def test_a_task_whose_rope_is_cut_refuses_the_tare_and_runs_on() -> None:
    """The tare reads the load cell; with the rope cut there is nothing valid to read: the run
    says so and goes on with the nominal F_t instead of stopping. (Whether the task then gets done
    is the robot's: in the ideal world the stack holds on thrust alone and the scripted operator
    finishes debris, seed 0, in 38.6 s; with MuJoCo 4.1 it did not.)"""
    from samavatar.sim.faults import Fault

    r = run_task("debris", seed=0, timeout_s=4.0, faults=[Fault.parse("tether_cut@0")], world=load_world("ideal"))
    assert r["tare"].startswith("refused: tare force must be a finite reading") and r["tare"].endswith("got 0.0")
    assert "error" not in r and r["sim_seconds"] > 4.0  # it ran on past the tare
    assert r["tether_tension_range_n"] == [0.0, 0.0]  # the rope carried nothing all along
    assert "tether_cut" in r["faults_seen"]


def test_a_task_run_that_does_not_come_back_counts_as_a_failure_with_its_error() -> None:
    from samavatar.tasks.runner import summarise

    ok = {
        "task": "debris", "seed": 0, "success": True, "duration_s": 30.0, "peak_tilt_deg": 2.0,
        "peak_hand_contact_n": 10.0, "tether_tension_range_n": [100.0, 150.0], "wall_seconds": 5.0,
        "mujoco_warnings": [], "controller": "proposed",
    }  # fmt: skip
    lost = {"task": "debris", "seed": 1, "success": False, "error": "its worker process died", "controller": "proposed"}
    s = summarise([ok, lost])
    assert s["runs"] == 2 and s["successes"] == 1 and s["failed_seeds"] == [1]
    assert s["errors"] == {"1": "its worker process died"} and s["peak_tilt_deg"] == 2.0
    assert s["wall_seconds_per_run"] == 5.0
