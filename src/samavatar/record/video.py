"""MP4 recording of a simulation from one of its cameras (H.264 through PyAV's FFmpeg).

    rec = VideoRecorder(sim, "run.mp4", camera="chase", fps=15)
    ... rec.step() after every simulator step (it renders when a frame is due) ...
    rec.close()

Rendering needs an OpenGL backend (MUJOCO_GL=egl on a GPU, osmesa on a CPU).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import mujoco

from samavatar.sim.simulator import Simulator

CAMERAS = ("chase", "head")  # a camera beside the work area, or the robot's left eye


class VideoRecorder:
    def __init__(
        self,
        sim: Simulator,
        path: str | Path,
        camera: str = "chase",
        fps: float = 15.0,
        size: tuple[int, int] = (640, 480),
    ) -> None:
        if camera not in CAMERAS:
            raise ValueError(f"camera must be one of {', '.join(CAMERAS)}, got {camera!r}")
        if not 1.0 <= fps <= 60.0:
            raise ValueError(f"fps must be within 1-60, got {fps}")
        width, height = size
        if width < 16 or height < 16 or width % 2 or height % 2:
            raise ValueError(f"video size must be even and at least 16 x 16, got {width} x {height}")
        import av  # deferred: only recording needs FFmpeg

        self.sim, self.period = sim, 1.0 / fps
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._cam: int | mujoco.MjvCamera = int(sim.ids.eye_cameras[0])
        if camera == "chase":  # a free camera in front of the robot, to one side, looking at the work
            cam = mujoco.MjvCamera()
            cam.type = mujoco.mjtCamera.mjCAMERA_FREE
            cam.lookat[:] = (0.1, 0.0, 1.05)
            cam.distance, cam.azimuth, cam.elevation = 2.0, 210.0, -22.0
            self._cam = cam
        self._renderer = mujoco.Renderer(sim.model, height, width)
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
            self._renderer.scene.flags[flag] = 0  # ~5x cheaper on a CPU (see Simulator.render_eyes)
        self._container: Any = av.open(str(self.path), mode="w")
        self._stream: Any = self._container.add_stream("libx264", rate=round(fps))
        self._stream.width, self._stream.height, self._stream.pix_fmt = width, height, "yuv420p"
        self._av = av
        self._next_t = sim.time
        self.frames = 0

    def step(self) -> None:
        """Render and encode a frame if one is due at the simulator's time."""
        if self.sim.time + 1e-9 < self._next_t:
            return
        self._next_t += self.period
        self._renderer.update_scene(self.sim.data, camera=self._cam)
        frame = self._av.VideoFrame.from_ndarray(self._renderer.render(), format="rgb24")
        for packet in self._stream.encode(frame):
            self._container.mux(packet)
        self.frames += 1

    def close(self) -> None:
        for packet in self._stream.encode():  # flush the encoder
            self._container.mux(packet)
        self._container.close()
        self._renderer.close()
