"""The render process draws what the simulator's own cameras see, and goes away when closed."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from samavatar.sim.render_process import RenderProcessError, StereoRenderProcess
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
