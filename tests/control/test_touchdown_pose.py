"""Where an early touch-down stops the swing foot (WalkerConfig.touchdown_pose): at the tick that sees it, or at
the sensor record that shows it."""

import pytest

from walker.control import WalkerConfig
from walker.errors import ConfigError
from walker.experiments.run import run_scenario
from walker.experiments.scenario import load_scenario
from walker.gait.feet import FeetTrajectory


def _first_touch_down(monkeypatch, pose: str) -> tuple[str, float]:
    calls: list[tuple[str, float]] = []
    original = FeetTrajectory.touch_down

    def spy(self, side, t):
        out = original(self, side, t)
        if out is not None:
            calls.append((side, t))
        return out

    monkeypatch.setattr(FeetTrajectory, "touch_down", spy)
    # 2 N s forward at 0.5 s steps: the robot pitches forward and the right foot lands about 0.1 s early
    sc = load_scenario("paper-push").with_params(
        {
            "duration": 3.0,
            "gait.step_duration": 0.5,
            "push.phase": "left_single",
            "push.progress": 0.4,
            "push.at": 2.0,
            "push.direction": 0.0,
            "push.force": 200.0,
            "balance.strategy": "none",
            "walker.touchdown_pose": pose,
        }
    )
    run_scenario(sc)
    assert calls, "no early touch-down in this run"
    return calls[0]


def test_contact_stops_the_foot_at_the_record_that_shows_the_touch_down(monkeypatch):
    side, t_seen = _first_touch_down(monkeypatch, "command")
    side_c, t_record = _first_touch_down(monkeypatch, "contact")
    cfg = WalkerConfig()
    # both runs are the same up to that tick; the record is sensor_delay frames old and the pattern runs
    # servo_lead frames ahead of the robot, one frame ahead of the tick
    frames = 1 + cfg.servo_lead_frames + cfg.sensor_delay_frames
    assert side_c == side == "right"
    assert t_record == pytest.approx(t_seen - frames * cfg.control_dt, abs=1e-9)


def test_an_unknown_touchdown_pose_is_rejected_with_the_choices():
    with pytest.raises(ConfigError, match=r"walker.touchdown_pose.*command.*contact"):
        WalkerConfig(touchdown_pose="measured")
