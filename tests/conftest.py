"""Session-wide settings: headless rendering must be chosen before MuJoCo is first imported."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("LP_NUM_THREADS", "1")
