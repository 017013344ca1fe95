"""The head cameras rendered in a process of their own, so that rendering never holds up physics.

MuJoCo's offscreen rendering keeps Python's interpreter lock while it draws (with OSMesa on
a CPU a 640 x 360 stereo pair takes tens of milliseconds), so a render thread beside the
robot loop makes control ticks late. Here a child process owns a copy of the model and its
own renderer; the parent sends it the physics state that drawing needs (positions, mocap
bodies, geometry colours, which the task referee changes) and gets back one JPEG of the
left and right images side by side. Waiting for the answer releases the lock.

    with StereoRenderProcess(sim.model, sim.ids.eye_cameras) as r:
        jpeg, render_ms = r.render(sim.data, 640, 360, quality=80)
"""

from __future__ import annotations

import contextlib
import os
import pickle
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from multiprocessing.connection import Connection
from types import TracebackType
from typing import Any

import mujoco
import numpy as np

from samavatar.geometry import Array

RENDER_QUALITY = {"offsamples": 0, "numslices": 16, "numstacks": 8}  # see _worker for the reasons
RENDER_THREADS = "1"  # llvmpipe threads in the child: one core draws, the other runs the robot loop


class RenderProcessError(RuntimeError):
    """The render process could not start, or died, or did not answer in time."""


@dataclass(frozen=True)
class _Request:
    qpos: Array
    mocap_pos: Array
    mocap_quat: Array
    geom_rgba: Array
    width: int
    height: int
    quality: int
    separate: bool = False  # one JPEG per eye instead of one of both side by side


def _worker(conn: Connection) -> None:  # pragma: no cover - runs in the child process
    import io

    from PIL import Image

    model_bytes, cameras = conn.recv()
    model = pickle.loads(model_bytes)
    # What the operator's view needs, not a film: with OSMesa on a CPU the tessellation of the
    # ~100 capsules, cylinders and spheres dominates a frame (27 ms a 640 x 360 eye at MuJoCo's
    # 28 x 16 slices and stacks, 18 ms at 16 x 8, measured here) and 4x multisampling adds a
    # third again. Edges show their facets a little; nothing the operator uses changes.
    model.vis.quality.offsamples = RENDER_QUALITY["offsamples"]
    model.vis.quality.numslices = RENDER_QUALITY["numslices"]
    model.vis.quality.numstacks = RENDER_QUALITY["numstacks"]
    data = mujoco.MjData(model)
    renderer: Any = None
    size = (0, 0)
    conn.send(("ready", 0.0))
    while True:
        try:
            req = conn.recv()
        except EOFError:
            break
        if req is None:
            break
        t0 = time.perf_counter()
        try:
            data.qpos[:] = req.qpos
            data.mocap_pos[:] = req.mocap_pos
            data.mocap_quat[:] = req.mocap_quat
            model.geom_rgba[:] = req.geom_rgba
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            mujoco.mj_tendon(model, data)
            mujoco.mj_camlight(model, data)
            if renderer is None or size != (req.width, req.height):
                if renderer is not None:
                    renderer.close()
                renderer = mujoco.Renderer(model, req.height, req.width)
                size = (req.width, req.height)
                # shadows and reflections cost ~5x on a CPU (OSMesa) and show nothing the operator needs
                renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
                renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
            images = []
            for cam in cameras:
                renderer.update_scene(data, camera=cam)
                images.append(renderer.render())

            def jpeg(image: Any, quality: int) -> bytes:
                buf = io.BytesIO()
                Image.fromarray(image).save(buf, format="JPEG", quality=quality)
                return buf.getvalue()

            q = req.quality
            out: Any = tuple(jpeg(i, q) for i in images) if req.separate else jpeg(np.concatenate(images, axis=1), q)
            conn.send((out, 1000.0 * (time.perf_counter() - t0)))
        except Exception as exc:  # tell the parent, keep serving
            conn.send(("error", f"{exc.__class__.__name__}: {exc}"))
    if renderer is not None:
        renderer.close()


class StereoRenderProcess:
    """A child process that renders the two eye cameras and JPEG-encodes them side by side.

    The child is a fresh interpreter (``python -m samavatar.record.render_process``) joined by a
    socket pair, so that it neither forks a process holding threads and a GL context nor
    re-imports the caller's main module."""

    def __init__(self, model: mujoco.MjModel, cameras: Any, start_timeout_s: float = 60.0) -> None:
        parent, child = socket.socketpair()
        env = dict(os.environ)
        env.setdefault("LP_NUM_THREADS", RENDER_THREADS)
        env.setdefault("MUJOCO_GL", "osmesa" if not env.get("DISPLAY") else "glfw")
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "samavatar.record.render_process", str(child.fileno())],
            pass_fds=(child.fileno(),),
            stdin=subprocess.DEVNULL,
            env=env,
        )
        child.close()
        self._conn = Connection(parent.detach())
        try:
            self._conn.send((pickle.dumps(model), [int(c) for c in cameras]))
        except OSError as exc:
            self.close()
            raise RenderProcessError(f"the render process did not take the model ({exc})") from None
        if not self._conn.poll(start_timeout_s):
            self.close()
            raise RenderProcessError(f"the render process did not start within {start_timeout_s:.0f} s")
        try:
            self._conn.recv()
        except (EOFError, OSError):
            self.close()
            raise RenderProcessError("the render process exited at start (is an OpenGL backend installed?)") from None

    def render(
        self, data: mujoco.MjData, width: int, height: int, quality: int = 80, timeout_s: float = 10.0
    ) -> tuple[bytes, float]:
        """One stereo JPEG (left | right) of ``data`` and the milliseconds the child took.

        Copies what drawing needs out of ``data`` before it returns from sending, so the
        caller may hold a lock around :meth:`request` only; see :meth:`send` / :meth:`receive`."""
        self.send(data, width, height, quality)
        return self.receive(timeout_s)

    def send(self, data: mujoco.MjData, width: int, height: int, quality: int = 80, separate: bool = False) -> None:
        """Ask for the eyes of ``data`` (copied here): one side-by-side JPEG, or with ``separate``
        one per eye (:meth:`receive_eyes`)."""
        m = data.model
        req = _Request(
            data.qpos.copy(),
            data.mocap_pos.copy(),
            data.mocap_quat.copy(),
            np.array(m.geom_rgba, dtype=np.float32),
            int(width),
            int(height),
            int(quality),
            bool(separate),
        )
        try:
            self._conn.send(req)
        except (OSError, ValueError) as exc:
            raise RenderProcessError(f"the render process is gone ({exc})") from None

    def _receive(self, timeout_s: float) -> tuple[Any, float]:
        try:
            if not self._conn.poll(timeout_s):
                raise RenderProcessError(f"no image from the render process within {timeout_s:.1f} s")
            out = self._conn.recv()
        except (EOFError, OSError) as exc:
            raise RenderProcessError(f"the render process is gone ({exc.__class__.__name__})") from None
        if isinstance(out[0], str) and out[0] == "error":
            raise RenderProcessError(f"the render process failed: {out[1]}")
        return out[0], float(out[1])

    def receive(self, timeout_s: float = 10.0) -> tuple[bytes, float]:
        """The side-by-side JPEG asked for and the child's milliseconds."""
        out, ms = self._receive(timeout_s)
        return bytes(out), ms

    def receive_eyes(self, timeout_s: float = 10.0) -> tuple[tuple[bytes, bytes], float]:
        """The left and right JPEGs asked for with ``separate`` and the child's milliseconds."""
        out, ms = self._receive(timeout_s)
        return (bytes(out[0]), bytes(out[1])), ms

    def ready(self) -> bool:
        """An answer is waiting (:meth:`receive` would not block)."""
        try:
            return bool(self._conn.poll(0))
        except (EOFError, OSError):
            return True  # receive() names what happened

    @property
    def alive(self) -> bool:
        return self._proc.poll() is None

    def close(self) -> None:
        with contextlib.suppress(OSError, ValueError):
            self._conn.send(None)
        try:
            self._proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait(timeout=2.0)
        with contextlib.suppress(OSError):
            self._conn.close()

    def __enter__(self) -> StereoRenderProcess:
        return self

    def __exit__(self, et: type[BaseException] | None, e: BaseException | None, tb: TracebackType | None) -> None:
        self.close()


if __name__ == "__main__":  # pragma: no cover - the child: python -m samavatar.record.render_process FD
    _worker(Connection(int(sys.argv[1])))
