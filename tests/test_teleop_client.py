"""The scripted operator drives the robot through the protocol only."""

from __future__ import annotations

import time

import numpy as np

from samavatar.teleop.client import OperatorClient
from samavatar.teleop.server import TeleopServer
from samavatar.teleop.session import VideoConfig
from samavatar.teleop.side import RobotSide


def test_scripted_operator_moves_a_hand_and_closes_it() -> None:
    server = TeleopServer(RobotSide("rig"), "127.0.0.1", 0, video=VideoConfig(enabled=False))
    server.run_in_thread()
    try:
        with OperatorClient(f"ws://127.0.0.1:{server.bound_port}/ws") as op:
            op.hold_for(0.3)
            start = np.array(op.telemetry()["hand_targets_B"][0])
            op.move_hand("left", (0.0, 0.06, -0.03), seconds=0.6)  # 6 cm up (OpenXR +y), 3 cm forward
            op.left.trigger = 1.0
            # The hand closes in the simulator's time, which runs slower than the wall clock on a
            # loaded machine: hold the trigger until it has closed, or 15 s of wall clock at most.
            deadline = time.perf_counter() + 15.0
            op.hold_for(1.2)
            t = op.telemetry()
            while t["hands"][0] <= 0.8 and time.perf_counter() < deadline:
                op.hold_for(0.2)
                t = op.telemetry()
            assert t["mode"] == "flying" and t["lease"]
            moved = np.array(t["hand_targets_B"][0]) - start
            np.testing.assert_allclose(moved, [0.03, 0.0, 0.06], atol=0.005)
            assert t["hands"][0] > 0.8  # the left hand closed
            assert op.ping() < 100.0
            # No protocol error. The input gate may drop a message that waited over 100 ms in a
            # starved event loop (a loaded test machine); that is the gate working, and it is rare.
            assert [e for e in op.errors if e.get("code") != "stale_input"] == []
            admitted = sum(c.gate.admitted for c in server.clients.values())
            assert server.dropped.get("stale_input", 0) <= 0.05 * admitted
    finally:
        server.shutdown()
