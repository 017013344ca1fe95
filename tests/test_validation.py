"""The control-validation experiment (fast mode), and the watchdog in simulation."""

from __future__ import annotations

import contextlib
import io
import json

import numpy as np
import pytest

from samavatar.cli import main
from samavatar.control.base import ControllerModel
from samavatar.control.planner import OperatorIntent
from samavatar.control.stack import OnboardStack
from samavatar.experiments.validation import METRICS, PAPER, Flight, Sequence, flight_seeds, fly_all, statistics
from samavatar.mass import com
from samavatar.params import DEFAULT_ROBOT
from samavatar.record.log import SceneSink
from samavatar.sim.realism import load_world
from samavatar.sim.simulator import Simulator

# one test process runs the module (pytest-xdist): its module fixture is computed once
pytestmark = pytest.mark.xdist_group("validation")

NOISE_FLOOR_DEG = 0.01  # roll and yaw barely move in this symmetric test: noise decides


@pytest.fixture(scope="module")
def fast_run(tmp_path_factory: pytest.TempPathFactory) -> dict:  # type: ignore[type-arg]
    out = tmp_path_factory.mktemp("validation")
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["validate", "--fast", "--json", "--flights", "2", "--out", str(out)]) == 0
    summary = json.loads(buf.getvalue())
    summary["_out"] = out
    return summary  # type: ignore[no-any-return]


def test_json_contract(fast_run: dict) -> None:  # type: ignore[type-arg]
    assert fast_run["world"] == "paper-rig" and fast_run["flights"] == 2
    rows = ("dji", "proposed", "dji_sd", "proposed_sd", "ratio", "ratio_sd")
    for row in (*rows, "whole_body", "whole_body_sd", "ratio_whole_body", "ratio_whole_body_sd"):
        assert set(fast_run[row]) == set(METRICS), row
    assert set(fast_run["paper"]) == {"dji", "proposed"}
    assert fast_run["paper"]["dji"]["theta_deg"] == 2.0367
    for row in ("dji", "proposed"):
        assert all(v > 0.0 for v in fast_run[f"{row}_sd"].values())  # two flights, two noise draws
    assert fast_run["sim_seconds"] > 0 and fast_run["wall_seconds"] > 0
    assert fast_run["max_counterweight_accel_m_s2"] > 0.0


def test_proposed_beats_the_baseline_in_pitch(fast_run: dict) -> None:  # type: ignore[type-arg]
    dji, prop = fast_run["dji"], fast_run["proposed"]
    assert dji["theta_deg"] > 0.5  # the CoM shift and error really tilt the baseline
    assert prop["theta_deg"] < dji["theta_deg"] - fast_run["proposed_sd"]["theta_deg"]


def test_whole_body_beats_the_papers_law_on_pitch_and_roll(fast_run: dict) -> None:  # type: ignore[type-arg]
    # it cancels the torque of the CoM error and of the turbulence that its observer finds
    wb, prop, dji = fast_run["whole_body"], fast_run["proposed"], fast_run["dji"]
    spread = fast_run["whole_body_sd"]["theta_deg"] + fast_run["proposed_sd"]["theta_deg"]
    assert wb["theta_deg"] < prop["theta_deg"] - spread
    assert fast_run["ratio_whole_body"]["theta_deg"] < 0.5
    assert wb["phi_deg"] < dji["phi_deg"]
    for k in ("px_m", "py_m", "psi_deg"):  # no axis worse than DJI beyond the spread
        assert wb[k] <= dji[k] + 2.0 * (fast_run["whole_body_sd"][k] + fast_run["dji_sd"][k]) + 1e-3, k
    # p_z is the static offset on the rig's upper stop (~8 cm), the same altitude law in every
    # mode: whole-body sits ~2 mm higher (traced: its tether pulls ~0.5 N more, inside the
    # guide's 2 N stiction, where the counterweight stops depends on how the body moved), within
    # the ~2 cm dead band that stiction leaves the P altitude law
    assert abs(wb["pz_m"] - dji["pz_m"]) < 0.005


def test_roll_is_not_worse_beyond_the_spread_and_yaw_stays_bounded(fast_run: dict) -> None:  # type: ignore[type-arg]
    dji, prop = fast_run["dji"], fast_run["proposed"]
    spread = fast_run["dji_sd"]["phi_deg"] + fast_run["proposed_sd"]["phi_deg"]
    assert prop["phi_deg"] <= dji["phi_deg"] + 2.0 * spread + NOISE_FLOOR_DEG
    # yaw is worse under the proposed law in paper-rig (1.18 +- 0.20 of the DJI's over 10 full
    # flights: its rate commands take the SDK's 50 Hz, 20 ms path; the fast sequence, four times
    # quicker, exaggerates it): bounded, not unstable
    assert prop["psi_deg"] < 2.0 * dji["psi_deg"]


def test_positions_stay_in_the_rig_and_offsets_are_apart(fast_run: dict) -> None:  # type: ignore[type-arg]
    half_height = DEFAULT_ROBOT.rig.height_m / 2.0
    for ctrl in ("dji", "proposed", "whole_body"):
        assert fast_run[ctrl]["px_m"] < 0.05 and fast_run[ctrl]["py_m"] < 0.05
        assert fast_run[ctrl]["pz_m"] < half_height  # the rig's stops are 8.5 cm away
        for k in ("px", "py", "pz"):
            # the static offset is part of the RMS about the reference, never more
            assert abs(fast_run["offsets"][ctrl][f"{k}_offset_m"]) <= fast_run[ctrl][f"{k}_m"] + 1e-12
    # the compensation mismatch lifts the robot: the p_z RMS is mostly its static offset
    assert fast_run["offsets"]["dji"]["pz_offset_m"] > 0.7 * fast_run["dji"]["pz_m"]


def test_the_counterweight_accelerates_below_the_papers_bound(fast_run: dict) -> None:  # type: ignore[type-arg]
    # [paper]: |a_c| < 0.7 m/s^2 in normal work; here with the robot resting on the rig's padded
    # upper stop and the arms moving four times faster than in the full sequence
    assert 0.0 < fast_run["max_counterweight_accel_m_s2"] < 0.7
    per = fast_run["max_counterweight_accel_by_controller"]
    assert (
        set(per) == {"dji", "proposed", "whole_body"} and max(per.values()) == fast_run["max_counterweight_accel_m_s2"]
    )
    # the raw 100 Hz finite difference beside it, never below the averaged (the rope's vibration)
    raw = fast_run["max_counterweight_accel_raw_by_controller"]
    assert max(raw.values()) == fast_run["max_counterweight_accel_raw_m_s2"]
    assert all(raw[k] >= per[k] for k in per)


def test_the_counterweight_acceleration_raw_and_through_its_50_ms_average() -> None:
    """a_c from the logged velocity: the raw finite difference follows a 1 Hz swing and a 20 Hz
    vibration both; the 50 ms average (a 20 Hz accelerometer) takes the 20 Hz out whole."""
    from samavatar.experiments.validation import A_C_FILTER_S, counterweight_accel
    from samavatar.record.log import RunLog

    assert A_C_FILTER_S == 0.05
    t = np.arange(0.0, 10.0, 0.01)  # the log's 100 Hz
    swing, buzz = 0.02, 0.002  # [m/s]: peak accelerations 2 pi 0.02 = 0.126 and 2 pi 20 0.002 = 0.251
    v = swing * np.sin(2 * np.pi * t) + buzz * np.sin(2 * np.pi * 20.0 * t + 0.3)
    log = RunLog({"t_s": t, "generator_vel_m_s": v})
    raw, avg = counterweight_accel(log, 0.0), counterweight_accel(log)
    inner = slice(10, -10)  # away from the ends, where the average sees half a window
    want_swing = 2 * np.pi * swing * np.cos(2 * np.pi * t)
    # the 20 Hz buzz is sampled 5 times a period: the central difference sees sin(2 pi/5)/(2 pi/5) of it
    assert np.abs(raw[inner]).max() == pytest.approx(2 * np.pi * (swing + 20 * buzz * 0.757), rel=0.03)
    assert np.abs(avg[inner] - want_swing[inner]).max() < 0.01 * np.abs(want_swing).max()
    assert np.array_equal(counterweight_accel(log, 0.001), raw)  # a window under one sample: raw


def test_figure_json_table_and_logs_are_written(fast_run: dict) -> None:  # type: ignore[type-arg]
    out = fast_run["_out"]
    assert (out / "validation.png").stat().st_size > 10_000
    saved = json.loads((out / "validation.json").read_text())
    assert saved["proposed"]["theta_deg"] == fast_run["proposed"]["theta_deg"]
    assert len(saved["per_flight"]["dji"]) == 2
    assert "paper dji" in (out / "table.txt").read_text()
    assert "ratio whole-body" in (out / "table.txt").read_text()
    for name in ("dji.mcap", "proposed.mcap", "whole_body.mcap"):
        assert (out / name).stat().st_size > 1000


def test_the_calibrated_world_reproduces_the_papers_dji_row() -> None:
    # two full-length DJI flights on validate's own seeds (not the calibration's): the means
    # near the paper's DJI row (the bounds are 15 % / 30 % over ten flights; two
    # flights scatter more, so 25 % / 40 % here)
    world = load_world("paper-rig")
    plan = [Flight("dji", sd, 1.0, world) for sd in flight_seeds(0, "dji", 2)]
    mean, _ = statistics(fly_all(plan, jobs=2), METRICS)
    for k in ("theta_deg", "phi_deg", "psi_deg", "pz_m"):
        assert mean[k] == pytest.approx(PAPER["dji"][k], rel=0.25), k
    for k in ("px_m", "py_m"):
        assert mean[k] == pytest.approx(PAPER["dji"][k], rel=0.4), k


def test_sequence_moves_the_com_along_x_and_a_little_along_y() -> None:
    seq = Sequence(1.0)
    cs = np.array([com(np.concatenate([seq.joints(t), [0.0, 0.0]])) for t in np.linspace(0, seq.duration_s, 400)])
    span = np.ptp(cs, axis=0)
    assert span[0] > 0.01 and span[0] > 3 * span[1]
    assert span[1] > 0.001  # the right arm's lag and the shoulder twist swing c_y: the roll row is not zero


def test_watchdog_holds_within_half_a_second_in_simulation() -> None:
    sim = Simulator("rig", seed=0)
    stack = OnboardStack(ControllerModel.nominal(sim.cad, sim.cad_tether_force_n), "proposed")
    state = sim.state()
    stack.start(state)
    shoulder = np.array(DEFAULT_ROBOT.left_arm_mount.p_B)
    last_intent = 0.0
    for _ in range(150):  # 1.5 s of operator input: hands moving, hands closing, climbing
        t = state.t_s
        targets = np.array([shoulder + [0.2, 0.0, -0.35], shoulder * [1, -1, 1] + [0.2, 0.0, -0.35]])
        intent = OperatorIntent(
            t, climb_rate_m_s=0.02, yaw_rate_rad_s=0.1, hand_targets_B=targets, hand_closure=np.array([0.6, 0.6])
        )
        state = sim.step(stack.tick(state, intent))
        last_intent = t
    held_at = None
    motors, closure, z_refs, yaw_rates = [], [], [], []
    for _ in range(150):  # the operator goes silent
        cmd = stack.tick(state, None)
        if held_at is None and stack.supervisor.mode == "hold":
            held_at = state.t_s
        if stack.supervisor.mode == "hold":
            motors.append(np.concatenate([cmd.left_arm_motors_rad, cmd.right_arm_motors_rad]))
            closure.append(cmd.hand_closure.copy())
            z_refs.append(stack.planner.ref.z_m)
            yaw_rates.append(stack.planner.ref.yaw_rate_rad_s)
        state = sim.step(cmd)
    assert held_at is not None and held_at - last_intent <= 0.5 + 0.011
    assert np.ptp(np.array(motors), axis=0).max() < 1e-12  # arms stop
    assert np.ptp(np.array(closure), axis=0).max() == 0.0  # hands keep their grasp
    assert closure[0][0] > 0.2
    assert np.ptp(z_refs) == 0.0 and max(np.abs(yaw_rates)) == 0.0  # altitude held, yaw rate zero
    assert sim.warnings() == {}


def test_the_process_count_follows_samavatar_jobs_and_a_bad_value_is_named(monkeypatch: pytest.MonkeyPatch) -> None:
    import os

    from samavatar.experiments.validation import default_jobs

    monkeypatch.delenv("SAMAVATAR_JOBS", raising=False)
    assert default_jobs() == min(8, len(os.sched_getaffinity(0)))  # the CPUs this process may use
    monkeypatch.setenv("SAMAVATAR_JOBS", "1")
    assert default_jobs() == 1
    for bad in ("0", "two", "-3"):
        monkeypatch.setenv("SAMAVATAR_JOBS", bad)
        with pytest.raises(ValueError, match="SAMAVATAR_JOBS must be a whole number"):
            default_jobs()


class _Viewer(SceneSink):
    """A live view that keeps what it is sent (and lets the loop run at full speed)."""

    REALTIME = False

    def __init__(self) -> None:
        super().__init__()
        self.rows: list[float] = []
        self.events: list[str] = []

    def write(self, row: dict[str, object], t_s: float) -> None:
        self.rows.append(t_s)

    def eyes(self, *args: object) -> None:
        pass

    def event(self, t_s: float, text: str, level: str = "info") -> None:
        self.events.append(text)


def test_a_live_view_follows_a_validation_flight() -> None:
    """`validate --foxglove`: the flight's every tick (settle and record) reaches the live view,
    and the flight's figures are those of the same flight without one."""
    from samavatar.experiments.validation import Sequence, rms_metrics, run_controller, settle_s

    world = load_world("paper-rig")
    viewer = _Viewer()
    seq = Sequence(0.05)
    log, _, ref = run_controller("dji", seq, seed=1, world=world, live=viewer)
    plain, _, _ = run_controller("dji", seq, seed=1, world=world)
    assert viewer.events == ["validation flight: dji, seed 1"]
    assert len(viewer.rows) == round((settle_s(seq.time_scale) + seq.duration_s) / 0.01)  # the settle, then the record
    assert rms_metrics(log, ref) == rms_metrics(plain, ref)


def test_validate_with_a_live_view_keeps_every_flight_in_its_place(monkeypatch: pytest.MonkeyPatch) -> None:
    """The first flight of each controller is flown here for the viewer, the rest as before;
    the results come back in the plan's order."""
    import samavatar.experiments.validation as v

    def result(f: v.Flight) -> dict[str, object]:
        return {
            **{k: 0.001 * f.seed for k in v.METRICS},
            **{k: 0.0 for k in v.OFFSETS},
            "max_counterweight_accel_m_s2": 0.0,
            "max_counterweight_accel_raw_m_s2": 0.0,
            "sim_s": 1.0,
            "seed": f.seed,
        }

    shown: list[tuple[str, int]] = []

    def fake_fly(f: v.Flight, live: object = None) -> dict[str, object]:
        assert live is viewer
        shown.append((f.mode, f.seed))
        return result(f)

    monkeypatch.setattr(v, "fly", fake_fly)
    monkeypatch.setattr(v, "fly_all", lambda plan, **kw: [result(f) for f in plan])
    viewer = _Viewer()
    out = v.validate(fast=True, flights=3, out_dir=None, live=viewer)
    for mode in ("dji", "proposed", "whole_body"):
        seeds = [r["seed"] for r in out["per_flight"][mode]]
        assert seeds == v.flight_seeds(0, mode.replace("_", "-"), 3)  # type: ignore[arg-type]
    assert [m for m, _ in shown] == ["dji", "proposed", "whole-body"]


def test_a_flight_that_does_not_come_back_is_named_and_left_out(monkeypatch: pytest.MonkeyPatch) -> None:
    """A worker that died mid-sweep: the summary names the lost flight, its statistics are over
    the flights that came back."""
    import samavatar.experiments.validation as v
    from samavatar.parallel import RunFailed

    def result(f: v.Flight) -> dict[str, object]:
        return {
            **{k: 0.001 * (1 + f.seed % 7) for k in v.METRICS},
            **{k: 0.0 for k in v.OFFSETS},
            "max_counterweight_accel_m_s2": 0.0,
            "max_counterweight_accel_raw_m_s2": 0.0,
            "sim_s": 1.0,
            "seed": f.seed,
        }

    def fly_all(plan: list[v.Flight], **kw: object) -> list[object]:
        assert kw.get("allow_failed") is True
        return [RunFailed(i, "its worker process died") if i == 4 else result(f) for i, f in enumerate(plan)]

    monkeypatch.setattr(v, "fly_all", fly_all)
    out = v.validate(fast=True, flights=3, out_dir=None)
    lost = v.flight_seeds(0, "proposed", 3)[1]  # plan index 4: the second proposed flight
    assert out["failed_flights"] == [{"controller": "proposed", "seed": lost, "error": "its worker process died"}]
    assert [r["seed"] for r in out["per_flight"]["proposed"]] == [
        s for s in v.flight_seeds(0, "proposed", 3) if s != lost
    ]
    assert len(out["per_flight"]["dji"]) == 3 and out["sim_seconds"] == 8.0
