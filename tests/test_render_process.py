"""The render process draws what the simulator's own cameras see, and goes away when closed."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from samavatar.record.render_process import RenderProcessError, StereoRenderProcess
from samavatar.sim.simulator import Simulator


def test_the_render_process_draws_both_eyes_as_the_simulator_does() -> None:
    sim = Simulator("rig", seed=0)
    left, right = sim.render_eyes(160, 90)
    r = StereoRenderProcess(sim.model, sim.ids.eye_cameras)
    try:
        jpeg, ms = r.render(sim.data, 160, 90, quality=90)
        img = np.asarray(Image.open(io.BytesIO(jpeg)).convert("RGB")).astype(float)
        assert img.shape == (90, 320, 3) and ms > 0.0
        own = [np.abs(img[:, :160] - left).mean(), np.abs(img[:, 160:] - right).mean()]
        crossed = np.abs(img[:, :160] - right).mean()
        assert max(own) < 6.0 and max(own) < 0.7 * crossed, (own, crossed)  # same views, eyes not swapped
        sim.data.qpos[sim.ids.head_qpos[1]] = 0.6  # the state it is sent is the state it draws
        moved, _ = r.render(sim.data, 160, 90)
        assert moved != jpeg
    finally:
        r.close()
    assert not r.alive
    with pytest.raises(RenderProcessError):
        r.render(sim.data, 160, 90)


def test_a_run_in_real_time_gets_its_eyes_from_the_render_process_without_waiting() -> None:
    """The loop's eyes for a real-time run: asking never waits, a tick while the last pair is
    still being drawn is skipped, and the pair that comes back is the two eyes of the tick it
    was asked at (as the simulator draws them), one JPEG each."""
    import time

    from samavatar.record.loop import _Eyes

    sim = Simulator("rig", seed=0)
    eyes = _Eyes(sim, (160, 90), in_process=True)
    try:
        assert eyes.elsewhere  # started before the first tick
        assert eyes.capture(1.25) is None and eyes.capture(1.26) is None  # asked; the second skipped
        t_end = time.monotonic() + 20.0
        frame = None
        while frame is None and time.monotonic() < t_end:
            frame = eyes.collect()
            time.sleep(0.01)
        assert frame is not None and frame[0] == 1.25 and not eyes.failed
        left, right = sim.render_eyes(160, 90)
        for jpeg, own, other in ((frame[1][0], left, right), (frame[1][1], right, left)):
            img = np.asarray(Image.open(io.BytesIO(jpeg)).convert("RGB")).astype(float)
            assert img.shape == (90, 160, 3)
            assert np.abs(img - own).mean() < min(6.0, 0.7 * np.abs(img - other).mean())
        assert eyes.collect() is None  # nothing more was asked
    finally:
        eyes.close()
        sim.close()
