"""MP4 videos of runs, rendered headless (software EGL, shadows off).

Set ``MUJOCO_GL=egl`` before MuJoCo is first imported (``walker push --video`` does). Writing MP4 needs the
``video`` extra (imageio with its bundled ffmpeg).
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from walker.errors import ConfigError, check_range


class VideoRecorder:
    """Captures a frame every ``1 / fps`` seconds of simulated time, with a camera tracking the torso."""

    def __init__(
        self,
        model: mujoco.MjModel,
        path: str | Path,
        *,
        fps: int = 25,
        width: int = 640,
        height: int = 480,
        distance: float = 1.1,
        azimuth: float = -150.0,
        elevation: float = -12.0,
    ) -> None:
        try:
            import imageio.v2 as imageio
        except ImportError:
            raise ConfigError("--video needs imageio and imageio-ffmpeg: pip install 'walker[video]'") from None
        check_range("video.fps", fps, 1, 120)
        self.model = model
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.period = 1.0 / fps
        self._next = 0.0
        self.renderer = mujoco.Renderer(model, height=height, width=width)
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        self.camera.trackbodyid = model.body("torso").id
        self.camera.distance, self.camera.azimuth, self.camera.elevation = distance, azimuth, elevation
        self.writer = imageio.get_writer(str(self.path), fps=fps, codec="libx264", quality=7, macro_block_size=8)
        self.frames = 0

    def capture(self, data: mujoco.MjData) -> None:
        if data.time + 1e-9 < self._next:
            return
        self._next += self.period
        self.renderer.update_scene(data, camera=self.camera)
        self.writer.append_data(np.asarray(self.renderer.render()))
        self.frames += 1

    def close(self) -> Path:
        self.writer.close()
        self.renderer.close()
        return self.path
