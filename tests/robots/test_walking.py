"""Described robots through the run driver and the command line: every shipped robot walks in MuJoCo, the robot
sets the defaults a scenario leaves alone, ``--robot`` on the commands, and the errors for a robot that is not."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.robots.conftest import REPO, SHIPPED
from walker.cli.main import main
from walker.errors import ConfigError
from walker.experiments.robot_params import robot_parameters
from walker.experiments.run import run_scenario
from walker.experiments.scenario import Scenario, scenario_from_table, walking


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_robot_walks_in_mujoco(name):
    """3 s of its default gait through run_scenario: its own MuJoCo model, sensors and fall criteria."""
    scenario = walking(3.0, **{"sim.model": name, "gait.stop_at_end": False})
    robot = scenario.robot()
    out = run_scenario(scenario, truth=True)
    m = out.metrics
    assert out.status == "completed", out.reason
    assert m["steps"] >= 2 and m["distance_m"] > 0.3 * robot.extras.gait.speed * 3.0
    assert m["median_zmp_error_m"] < robot.description.feet.width / 4  # measured: 2.7, 11.5, 12.9, ... mm
    assert np.isfinite(out.columns["tilt_left"]).all()  # the truth probe read the robot's own sole sites
    assert out.sensing["foot_force_fallback"] == ("true" if name == "g1" else "false")


def test_the_pelvis_keeps_its_heading_where_the_ik_leaves_it_free():
    """G1 on the kinematic plant: its IK leaves the pelvis free to turn between the soles. With the IK's warm
    start extrapolated, that free turn went on from tick to tick (the pelvis turned by 0.2 rad within 4 s and by
    1.4 rad within 30 s, until a hip roll reached its limit); started from the last solution it stays put."""
    import pinocchio as pin

    from walker.experiments.run import _run_kinematic, build_walker
    from walker.experiments.scenario import load_scenario

    scenario = load_scenario("kinematic-walk").with_params({"sim.model": "g1", "duration": 10.0})
    setup, _, _, controller = build_walker(scenario)
    solve = controller.body.ik.solve
    yaws = []

    def watch(target, **kw):
        result = solve(target, **kw)
        yaws.append(pin.rpy.matrixToRpy(pin.Quaternion(result.q[3:7]).toRotationMatrix())[2])
        return result

    controller.body.ik.solve = watch
    _run_kinematic(scenario, setup, controller, None)
    assert len(yaws) == 1000 and np.abs(yaws).max() < 0.05  # measured 0.03 rad over 30 s


def test_the_robot_sets_the_defaults_a_scenario_leaves_alone():
    nao = Scenario()
    flat = nao.flat()
    assert {k: flat[k] for k in robot_parameters("nao_like")} == robot_parameters("nao_like")  # nao_like's own
    talos = nao.with_params({"sim.model": "talos"})
    p = robot_parameters("talos")
    assert {k: talos.flat()[k] for k in p} == p
    assert (talos.walker.horizon, talos.gait.step_width, talos.gait.step_duration) == (180, 0.17, 0.8)
    assert talos.push.body == "base_link" and talos.balance.limits.max_width == pytest.approx(0.34)
    # given values stay: in the same change, before it, or in a scenario file; the rest follows the robot
    assert nao.with_params({"sim.model": "talos", "walker.horizon": 200}).walker.horizon == 200
    g1 = nao.with_params({"gait.speed_x": 0.08}).with_params({"sim.model": "g1"})
    assert g1.gait.speed_x == 0.08 and g1.walker.com_height == robot_parameters("g1")["walker.com_height"]
    assert talos.with_params({"sim.model": "nao_like"}).flat() == flat
    from_file = scenario_from_table({"sim": {"model": "talos"}, "walker": {"horizon": 200}})
    assert from_file.walker.horizon == 200 and from_file.walker.com_height == p["walker.com_height"]
    assert from_file.gait.step_duration == 0.8


@pytest.mark.parametrize(
    ("model", "message"),
    [
        ("nao_unknown", "sim.model = 'nao_unknown' is not a robot: no shipped robot of that name; valid: a shipped"),
        ("/no/such/robot.toml", "sim.model = '/no/such/robot.toml' is not a robot: no such file or folder"),
        (str(REPO / "experiments"), "has no robot.toml; valid: a shipped robot ('g1', 'nao_like', 'romeo', 'talos')"),
        (str(REPO / "README.md"), "README.md' is not a .toml file"),
    ],
)
def test_a_robot_that_is_not_is_refused_naming_sim_model(model, message):
    with pytest.raises(ConfigError) as err:
        Scenario().with_params({"sim.model": model})
    assert message in str(err.value)


def test_the_foot_point_mass_must_be_below_half_the_robot():
    assert Scenario().with_params({"sim.model": "g1", "walker.foot_mass": 7.2}).walker.foot_mass == 7.2
    with pytest.raises(ConfigError, match=r"walker.foot_mass \(each foot of the 33.3411 kg robot 'g1'\) = 20.0 kg is "):
        Scenario().with_params({"sim.model": "g1", "walker.foot_mass": 20.0})
    with pytest.raises(ConfigError, match=r"valid range is \[0, 2.65268\) kg"):
        Scenario().with_params({"walker.foot_mass": 3.0})
    with pytest.raises(ConfigError, match=r"walker.foot_mass = -1.0 kg is out of range; valid range is \[0, inf\)"):
        Scenario().with_params({"walker.foot_mass": -1.0})


def test_walk_robot_runs_the_robot_and_says_what_it_read(tmp_path, capsys):
    out = tmp_path / "g1"
    argv = ["walk", "--robot", "g1", "--duration", "3", "--set", "gait.stop_at_end=false", "--out", str(out)]
    assert main(argv) == 0
    stdout = capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["robot"] == "g1" and summary["status"] == "completed"
    assert summary["sensing"]["foot_force_fallback"] == "true"
    assert stdout.startswith("g1: completed after 3.00 s") and "foot force: contact forces at the soles" in stdout


def test_push_robot_compares_lunge_and_none_on_the_robot(tmp_path, capsys):
    """``walker push --robot PATH --compare`` on the LIPM plant (fast): the paper push's scenario on Talos, its
    gait and settings the robot's."""
    out = tmp_path / "push"
    argv = ["push", "--robot", str(REPO / "models" / "talos"), "--scenario", "paper-push", "--compare"]
    argv += ["--duration", "5", "--set", "sim.plant=lipm", "--set", "walker.servo_lead_frames=0", "--out", str(out)]
    assert main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) == {"lunge", "none"} and (out / "fig4.png").stat().st_size > 10_000
    assert all(v["status"] in ("recovered", "fell") for v in summary.values())


def test_the_commands_refuse_a_robot_that_is_not(tmp_path, capsys):
    for argv in (
        ["walk", "--robot", "nao_unknown", "--duration", "5", "--out", str(tmp_path / "w")],
        ["push", "--robot", "nao_unknown", "--out", str(tmp_path / "p")],
        ["largest-push", "--robot", "nao_unknown", "--out", str(tmp_path / "l.md")],
        ["baselines", "--robot", "nao_unknown"],
    ):
        assert main(argv) == 2, argv
        assert "sim.model = 'nao_unknown' is not a robot" in capsys.readouterr().err, argv


def test_sweep_robot_fixes_the_robot_of_every_run(tmp_path, capsys):
    from walker.cli.sweep import with_robot
    from walker.sweep.spec import spec_from_table

    table = {"sweep": {"name": "s", "target": "push", "scenario": "paper-push"}, "grid": {"push.force": [1.0, 2.0]}}
    spec = with_robot(spec_from_table(table), "talos")
    assert spec.fixed == {"sim.model": "talos"} and all(r.params["sim.model"] == "talos" for r in spec.runs())
    varied = spec_from_table({**table, "grid": {"sim.model": ["nao_like", "g1"]}})
    with pytest.raises(ConfigError, match="the spec 's' sets sim.model itself"):
        with_robot(varied, "talos")
