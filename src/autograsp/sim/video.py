"""Video recording of any camera to mp4 (H.264 via imageio-ffmpeg)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from autograsp.errors import ConfigError


class VideoRecorder:
    """Writes frames of one camera at ``fps`` while a simulation runs.

    Use ``recorder.on_step`` as the simulator's ``on_step`` hook, or call ``capture``.
    Frames go to a temporary file that ``close`` renames, so an interrupted run leaves
    no half-written video behind.

    Args:
        sim: the simulator.
        path: the mp4 to write.
        camera: scene camera name.
        fps: frames per simulated second.
        overlay: optional ``f(frame, sim) -> frame`` to draw on each frame.
    """

    def __init__(self, sim, path: str | Path, camera: str = "top", fps: int = 25,
                 width: int = 640, height: int = 480, overlay=None) -> None:
        import imageio_ffmpeg

        if fps <= 0:
            raise ConfigError(f"fps: got {fps!r}; expected > 0")
        self.sim, self.path = sim, Path(path)
        self.cam = sim.camera(camera)
        self.width, self.height = width, height
        self.period = 1.0 / fps
        self.next_t = sim.t
        self.overlay = overlay
        self.frames = 0
        self.fps = fps
        self._tmp = self.path.with_name(f".{self.path.name}.part.mp4")
        self._writer: Any = None  # opened with the first frame: a run that ends before one writes nothing
        self._closed = False
        self._ffmpeg = imageio_ffmpeg

    def _open(self):
        w = self._ffmpeg.write_frames(
            str(self._tmp), (self.width, self.height), fps=self.fps, codec="libx264", quality=6,
            macro_block_size=8, pix_fmt_out="yuv420p", ffmpeg_log_level="error",
        )
        w.send(None)
        return w

    def capture(self) -> None:
        r = self.sim.renderer(self.width, self.height)
        r.disable_depth_rendering()
        r.update_scene(self.sim.data, self.cam.cam_id, scene_option=self.sim.scene_option)
        frame = r.render()
        if self.overlay is not None:
            frame = self.overlay(frame, self.sim)
        if self._closed:
            return
        if self._writer is None:
            self._writer = self._open()
        self._writer.send(np.ascontiguousarray(frame))
        self.frames += 1

    def on_step(self, sim) -> None:
        if sim.t + 1e-9 >= self.next_t:
            self.capture()
            self.next_t += self.period

    def close(self, keep: bool = True) -> None:
        """Finish the file; ``keep=False`` discards it (a recorder that caught no frame
        writes nothing)."""
        if self._closed:
            return
        self._closed = True
        if self._writer is None:
            return
        self._writer.close()
        self._writer = None
        if keep and self.frames:
            self._tmp.replace(self.path)
        else:
            self._tmp.unlink(missing_ok=True)
