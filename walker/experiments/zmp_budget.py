"""Where the walker's ZMP tracking error comes from: the same gaits on two plants, with exact and with Nao sensors
(``walker zmp-budget [--duration 20] [--seeds 0 1 2 3] [--out results/zmp-error-budget.md]``).

Four rows per gait, each the same walker (estimation, observer, preview control, feet, IK):

- *kinematic plant, exact sensors*: ``walker.plant.KinematicPlant`` (ideal servos, rigid robot, cart-table ZMP),
  its exact sensors one frame late; the walker set for it (:data:`KINEMATIC_WALKER`). What is left is the
  controller's own tracking.
- *kinematic plant, Nao sensors*: the same, its records passed through the Nao sensor model of the MuJoCo runs
  (``walker.sim.sensor_model.SensorModel()``: 3 more frames of delay, encoder quantisation, IMU and FSR noise).
- *kinematic plant + servo lag*: its joints first-order servos with the nao_like model's lags kv / kp (
  ``sim.servo_lag``), the walker with its MuJoCo servo lead (3 frames) and velocity feed-forward (half
  of kv / kp times the joint rate); exact and Nao sensors. The servos' lag without their compliance, the
  robot's dynamics or the contacts' softness.
- *MuJoCo, exact sensors*: the nao_like model (servos, soft contacts), sensors 3 frames late without noise
  (``SensorModel.ideal(3)``), the walker's defaults (its servo lead and feed-forwards are tuned to these servos).
- *MuJoCo, Nao sensors*: the default walk of the gait table in docs/walking.md.

Columns: the median and p99 of |measured ZMP - reference| (the walker's FSR ZMP, realigned by its delay) and of
|plant ZMP - reference| (the cart-table ZMP, or the contact-force centre of pressure taken into the plan's frame,
where the reference is: the feet drift off the plan in the world as they land);
noisy rows give the range over the seeds. The first second (the start from the stand) is left out.
"""

from __future__ import annotations

import dataclasses
import sys
from typing import Any

import numpy as np

from walker.experiments.run import run_scenario
from walker.experiments.scenario import walking
from walker.sim.sensor_model import SensorModel

GAITS = (
    ("5 cm/s, 1 s steps (paper)", {"speed_x": 0.05, "step_duration": 1.0}),
    ("10 cm/s, 0.5 s steps", {"speed_x": 0.1, "step_duration": 0.5}),
    ("sideways 3 cm/s, 0.5 s steps", {"speed_y": 0.03, "step_duration": 0.5}),
)
SKIP = 1.0  # [s] left out at the start
# the walker set for the kinematic plant: its sensors one frame late, no servo lead, lag or compliance to make up
# for, the whole-body LIPM (the plant's ZMP is the cart-table ZMP of the whole-body CoM)
KINEMATIC_WALKER = {
    "walker.servo_lead_frames": 0,
    "walker.servo_feedforward": 0.0,
    "walker.velocity_feedforward": 0.0,
    "walker.foot_mass": 0.0,
}


def _sensors(model: SensorModel) -> dict[str, Any]:
    return {f"sensors.{f.name}": getattr(model, f.name) for f in dataclasses.fields(model)}


def _errors(columns: dict[str, np.ndarray]) -> tuple[float, float, float, float]:
    """(measured median, p99, plant median, p99) [m] of an aligned log."""
    c = dict(columns)
    if "com_odo_x" in c and not np.array_equal(c["com_odo_x"], c["com_x"], equal_nan=True):
        # MuJoCo: the reference and the walker's estimates live in the plan's frame, from which the feet drift in
        # the world as they land; the contact CoP is taken into that frame by the support sole's offset, world
        # minus plan (leg odometry minus the plan-anchored CoM)
        for a in "xy":
            c[f"zmp_true_{a}"] = c[f"zmp_true_{a}"] - (c[f"com_odo_{a}"] - c[f"com_{a}"])
    late = c["t"] >= SKIP
    out = []
    for prefix in ("zmp_", "zmp_true_"):
        e = np.hypot(c[prefix + "x"] - c["zmp_ref_x"], c[prefix + "y"] - c["zmp_ref_y"])
        e = e[late & np.isfinite(e)]
        out += [float(np.median(e)), float(np.percentile(e, 99))]
    return out[0], out[1], out[2], out[3]


def kinematic(gait: dict[str, Any], duration: float, model: SensorModel, seed: int, lag: bool = False) -> tuple:
    """The walk on the kinematic plant with the sensor model ``model`` (its delay on top of the plant's frame)."""
    params = {**gait, **KINEMATIC_WALKER, **_sensors(model), "sim.plant": "kinematic"}
    params["walker.sensor_delay_frames"] = 1 + model.delay_frames
    if lag:  # the walker's servo lead and velocity feed-forward, as it walks in MuJoCo
        params.update({"sim.servo_lag": True, "walker.servo_lead_frames": 3, "walker.velocity_feedforward": 0.5})
    return _errors(run_scenario(walking(duration, seed, **params)).columns)


def mujoco(gait: dict[str, Any], duration: float, model: SensorModel, seed: int) -> tuple:
    out = run_scenario(walking(duration, seed, **gait, **_sensors(model)))
    if out.status != "completed":
        raise RuntimeError(f"the MuJoCo walk ended {out.status}: {out.reason}")
    return _errors(out.columns)


def _cells(runs: list[tuple[float, ...]]) -> str:
    cols = []
    for j in range(4):
        lo, hi = (f"{1e3 * v:.1f}" for v in (min(r[j] for r in runs), max(r[j] for r in runs)))
        cols.append(lo if lo == hi else f"{lo}-{hi}")
    return " | ".join(cols)


def budget(duration: float, seeds: list[int], command: str) -> str:
    """The Markdown report (module docstring); progress rows go to stderr."""
    exact, nao = SensorModel.ideal(0), SensorModel()
    rows = [
        "| gait | plant, sensors | measured ZMP error median [mm] | p99 [mm] | plant ZMP error median [mm] "
        "| p99 [mm] |",
        "|---|---|---|---|---|---|",
    ]
    for label, gait in GAITS:
        cases = (
            ("kinematic, exact", [kinematic(gait, duration, exact, 0)]),
            ("kinematic, Nao sensors", [kinematic(gait, duration, nao, s) for s in seeds]),
            ("kinematic + servo lag, exact", [kinematic(gait, duration, exact, 0, lag=True)]),
            ("kinematic + servo lag, Nao sensors", [kinematic(gait, duration, nao, s, lag=True) for s in seeds]),
            ("MuJoCo, exact", [mujoco(gait, duration, SensorModel.ideal(3), 0)]),
            ("MuJoCo, Nao sensors", [mujoco(gait, duration, nao, s) for s in seeds]),
        )
        for case, runs in cases:
            rows.append(f"| {label} | {case} | {_cells(runs)} |")
            print(rows[-1], file=sys.stderr)
    # the Nao model's noise sources one at a time (its 3-frame delay kept), on the plant that shows them
    ideal = SensorModel.ideal(3)
    gait = GAITS[0][1]
    sources = [
        "| sensors (kinematic plant, paper gait) | measured ZMP error median [mm] | p99 [mm] | plant ZMP error "
        "median [mm] | p99 [mm] |",
        "|---|---|---|---|---|",
    ]
    for name, field in (
        ("3 frames late, exact", None),
        (f"+ encoder quantisation only ({np.degrees(nao.joint_resolution):g} deg)", "joint_resolution"),
        (f"+ IMU orientation noise only ({1e3 * nao.orientation_noise:g} mrad)", "orientation_noise"),
        (f"+ gyro noise only ({1e3 * nao.gyro_noise:g} mrad/s)", "gyro_noise"),
        (f"+ accelerometer noise only ({nao.acc_noise:g} m/s^2)", "acc_noise"),
        (f"+ FSR noise only ({nao.fsr_noise:g} N)", "fsr_noise"),
        ("all of the Nao model", "*"),
    ):
        model = (
            nao
            if field == "*"
            else ideal
            if field is None
            else dataclasses.replace(ideal, **{field: getattr(nao, field)})
        )
        runs = [kinematic(gait, duration, model, s) for s in seeds]
        sources.append(f"| {name} | {_cells(runs)} |")
        print(sources[-1], file=sys.stderr)
    return "\n".join(
        [
            "# Where the ZMP tracking error comes from",
            "",
            f"Generated by `{command}` ({duration:g} s per run, noise seeds {', '.join(map(str, seeds))}; the first "
            f"{SKIP:g} s left out). The rows are described in `walker/experiments/zmp_budget.py`: the same walker on "
            "the kinematic plant (no dynamics) and in MuJoCo, with exact sensors and with the Nao sensor model.",
            "",
            *rows,
            "",
            "The Nao model's noise sources one at a time, on the kinematic plant at the paper's gait (ranges over the "
            "seeds):",
            "",
            *sources,
            "",
        ]
    )
