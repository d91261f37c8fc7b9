"""A controller whose own state goes non-finite ends the run as ``diverged`` on every plant (MuJoCo, the kinematic
plant, the 3D-LIPM), with the frame and the state in the reason and the log up to the tick before; a sweep records
it as a status, not as an error."""

from __future__ import annotations

import numpy as np
import pytest

from walker.control import WalkerConfig
from walker.control.lipm_walker import LipmWalker
from walker.errors import DivergenceError
from walker.experiments.run import run_scenario
from walker.experiments.scenario import Scenario, load_scenario
from walker.lipm import Observer
from walker.robots import load_robot

FRAME = 40
pytestmark = pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")  # the NaN and inf


def test_a_non_finite_observer_state_is_named_with_its_frame():
    setup = load_robot("nao_like").setup
    soles = setup.sole_positions()
    plan = Scenario(duration=6.0).plan(tuple(soles["left"][:2]), tuple(soles["right"][:2]))
    walker = LipmWalker(plan, WalkerConfig(), setup.kinematics.mass, setup.com())
    for _ in range(3):
        walker.plan_frame(walker.correct(None, None, walker.pattern.time(walker.k)))
    correction = walker.correct(None, None, walker.pattern.time(walker.k))
    walker.observer.x_hat[1, 0] = np.inf
    with pytest.raises(DivergenceError, match=r"went non-finite at frame 3 \(t = 0.030 s\).*inf"):
        walker.plan_frame(correction)


@pytest.mark.parametrize("plant", ["mujoco", "kinematic", "lipm"])
def test_a_diverging_controller_ends_the_run_as_diverged_on_every_plant(plant, monkeypatch):
    advance = Observer.advance

    def blow_up(self, u):
        x = advance(self, u)
        if self.k == FRAME + 1:
            x[2, 1] = np.nan
        return x

    monkeypatch.setattr(Observer, "advance", blow_up)
    params = {"duration": 1.0, "push.force": 0.0, "sim.plant": plant}
    if plant == "lipm":
        params["walker.servo_lead_frames"] = 0
    out = run_scenario(load_scenario("paper-push").with_params(params))
    assert out.status == "diverged" and out.metrics["diverged"]
    assert f"non-finite at frame {FRAME}" in out.reason and "nan" in out.reason
    assert len(out.columns["t"]) == FRAME and out.columns["t"][-1] == pytest.approx((FRAME - 1) * 0.01)
