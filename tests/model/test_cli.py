"""The model commands: headless render (in a fresh process, for MUJOCO_GL), viewer without display, info."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest

from walker.cli import model as model_cli
from walker.errors import WalkerError

REPO = Path(__file__).resolve().parents[2]


def _parse(argv):
    parser = argparse.ArgumentParser()
    model_cli.register(parser.add_subparsers(dest="command"))
    return parser.parse_args(argv)


def test_render_writes_a_picture_of_the_robot(tmp_path):
    out = tmp_path / "sub" / "robot.png"
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}  # the command must set it itself
    code = (
        "import sys; from walker.cli.main import main; "
        f"sys.exit(main(['render', '--out', {str(out)!r}, '--width', '256', '--height', '128']))"
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert f"wrote {out} (256x128)" in proc.stdout
    image = matplotlib.image.imread(out)
    assert image.shape[:2] == (128, 256)
    # The robot is in the picture: the light-grey body differs from the blue floor and sky in the centre column.
    centre = image[:, 40:90, :3]
    assert np.any(np.all(centre > 0.75, axis=-1)), "no light robot pixels in the left panel"


def test_view_without_display_is_a_clear_error(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    args = _parse(["view"])
    with pytest.raises(WalkerError, match="no display .* use `walker render --out FILE.png`"):
        args.func(args)


def test_model_info_prints_mass_and_stand_com(capsys):
    args = _parse(["model-info", "--stand-seconds", "1"])
    assert args.func(args) == 0
    out = capsys.readouterr().out
    assert "total mass [kg]: MuJoCo 5.305350, Pinocchio (URDF) 5.305350" in out
    assert "stand CoM [m]" in out and "0.262766" in out
    assert "after 1 s held by the servos" in out and "% of m g (52.045 N)" in out
