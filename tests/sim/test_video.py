"""Headless MP4 of a short run (software EGL, shadows off)."""

from __future__ import annotations

import mujoco
import numpy as np

from tests.sim.conftest import TINY_BIPED


def test_video_recorder_writes_frames_at_its_rate(tmp_path):
    import imageio.v2 as imageio
    import imageio_ffmpeg

    from walker.sim.video import VideoRecorder

    model = mujoco.MjModel.from_xml_string(
        TINY_BIPED.replace("<worldbody>", "<visual><global offwidth='320' offheight='240'/></visual><worldbody>")
    )
    data = mujoco.MjData(model)
    rec = VideoRecorder(model, tmp_path / "run.mp4", fps=20, width=160, height=120)
    for _ in range(250):  # 0.5 s at 2 ms
        mujoco.mj_step(model, data)
        rec.capture(data)
    path = rec.close()
    assert rec.frames == 11  # t = 0, 0.05, ..., 0.5 s
    assert imageio_ffmpeg.count_frames_and_secs(str(path))[0] == 11
    first = imageio.get_reader(str(path)).get_data(0)
    assert first.shape == (120, 160, 3)
    assert float(np.std(first)) > 1.0  # a picture, not a blank frame
