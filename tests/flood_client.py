"""A flooding operator, in a process of its own: `python tests/flood_client.py URL SECONDS OUT.json`.

It takes the lease, then sends valid input messages as fast as it can for SECONDS, and
writes {seq: wall-clock send time} to OUT.json.
"""

from __future__ import annotations

import json
import sys
import time

from websockets.sync.client import connect

from samavatar.teleop.protocol import ControllerState, InputMessage, Pose, encode, input_json


def main() -> None:
    url, seconds, out = sys.argv[1], float(sys.argv[2]), sys.argv[3]
    sent: dict[int, float] = {}
    right = ControllerState(Pose((0.2, 1.0, -0.3), (1.0, 0.0, 0.0, 0.0)), 1.0, 0.0)
    head = Pose((0.0, 1.6, 0.0), (1.0, 0.0, 0.0, 0.0))
    with connect(url) as ws:
        ws.send(encode("hello", role="operator", client="flood"))
        time.sleep(0.3)
        t_end = time.time() + seconds
        seq = 0
        while time.time() < t_end:
            seq += 1
            now = time.time()
            sent[seq] = now
            ws.send(input_json(InputMessage(seq, now * 1000.0, head, None, right)))
    with open(out, "w", encoding="utf-8") as f:
        json.dump(sent, f)


if __name__ == "__main__":
    main()
