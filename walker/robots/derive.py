"""The walker's settings derived from a robot, by formulas; a description's ``[walker]`` and ``[limits]`` tables
override any of them.

The walker's settings were tuned on ``nao_like``. For another robot they are scaled from nao_like's by geometric
and dynamic (Froude) similarity, with the robot's own leg and sole as the length scales:

* ``l``: leg length, the distance from the hip-pitch joint to the sole frame with the legs straight (q = 0);
  nao_like's is ``REFERENCE.leg_length`` = 0.1 + 0.1029 + 0.04519 m;
* ``L_s``, ``W_s``: the sole rectangle's length and width;
* ``z_c``: the CoM height above the soles at the stand; ``T_c = sqrt(z_c / g)`` the LIPM's time constant;
* ``w_0``: the lateral distance of the two sole frames at the stand; ``h_0`` the root body's height.

Then, with the reference robot's values marked ``_ref`` (:data:`REFERENCE`) and k = l / l_ref:

* preview horizon N = 10 ceil(6 T_c / (10 dt)) frames: the preview gains G_d(j) of the LIPM preview controller
  decay with the pendulum's time constant, and 6 T_c covers more than 99 % of their sum (0.997 for nao_like's
  100 frames); the gains themselves, and the observer's, follow from z_c and dt (:func:`gains`);
* lengths of the walk (swing height, step limits, the foot point mass's height) scale by k; step widths by
  w_0 / w_0_ref; the ZMP path over the sole by L_s / L_s_ref (along) and W_s / W_s_ref (across);
* speeds scale by sqrt(k) (equal Froude number v^2 / (g l)), durations by sqrt(k), turn rates by 1 / sqrt(k);
* the IK's torso and posture weights (on errors in radians) by k^2: the CoM and sole tasks weigh errors in
  metres, whose Jacobians grow with the robot's size, so this keeps the trade-off between them;
* the foot point mass is 0 (the whole-body LIPM): the feet-as-point-masses model is an effective one, tuned on
  nao_like (1.2 kg, which its description gives), and a leg's mass in its place makes a bigger robot worse
  (``docs/robots.md``); the fall height threshold is the reference's share of h_0;
* the IK warm-starts each tick from its last two solutions extrapolated only when its tasks fix every variable
  (``RobotGeometry.ik_free_directions`` 0): where they leave the pelvis free to turn about the vertical (six
  independent joints per leg), the extrapolation carries that free motion on from tick to tick and the pelvis
  wanders until a hip joint reaches its limit;
* the control period stays the reference's 10 ms (the Nao's DCM cycle) unless the description overrides it;
* the balance strategies' step-adjustment limits and triggers (:func:`derive_balance`): lengths by k, step widths
  by w_0 / w_0_ref; the levels of "stabilized" after a push (:func:`stability_levels`): the ZMP error by k, the
  CoM velocity error by sqrt(k); push impulses (:func:`impulse_scale`) by m / m_ref sqrt(k), a change of the
  CoM's velocity at equal Froude number.

Measured values for the shipped robots are in ``docs/robots.md``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass

from walker.errors import ConfigError


@dataclass(frozen=True)
class RobotGeometry:
    """The robot's measured scales (from its Pinocchio model at the stand; :func:`walker.robots.measure`)."""

    mass: float  # [kg]
    com_height: float  # [m] z_c, CoM above the soles at the stand
    leg_length: float  # [m] l
    root_height: float  # [m] h_0, root body origin above the soles at the stand
    stance_width: float  # [m] w_0, lateral distance of the sole frames at the stand
    sole_length: float  # [m] L_s
    sole_width: float  # [m] W_s
    leg_mass: float  # [kg] the bodies moved by one leg's joints
    ik_free_directions: int = 0  # directions of the IK's variables its tasks leave free at the stand


# nao_like's values (walker.model.nao_like_spec; the stand of its `stand` keyframe)
REFERENCE = RobotGeometry(
    mass=5.30535,
    com_height=0.26,  # the walker's LIPM height for nao_like (its stand CoM is at 0.2628 m)
    leg_length=0.1 + 0.1029 + 0.04519,
    root_height=0.315,
    stance_width=0.1,
    sole_length=0.155,
    sole_width=0.091,
    leg_mass=1.20744,
)

# The walker's settings on the reference robot (walker.control.WalkerConfig, walker.gait.WalkLimits and
# walker.sim.monitors.FallCriteria defaults)
_REF_WALKER = {
    "step_height": 0.02,
    "zmp_heel": -0.01,
    "zmp_toe": 0.02,
    "zmp_inward": 0.02,
    "zmp_path_stride": 0.04,
    "foot_mass_height": 0.03,
    "weight_torso": 1.0,
    "weight_posture": 0.1,
    "min_torso_height": 0.20,
}
_REF_LIMITS = {
    "max_speed_forward": 0.20,
    "max_speed_backward": 0.10,
    "max_speed_lateral": 0.10,
    "max_turn_rate": 0.5,
    "max_step_forward": 0.08,
    "max_step_backward": 0.05,
    "max_step_lateral": 0.08,
    "max_step_yaw": 0.5,
    "min_step_duration": 0.2,
    "max_step_duration": 2.0,
    "min_step_width": 0.08,
    "max_step_width": 0.16,
}
_LIMIT_SCALING = {  # how each limit scales: "length", "width", "speed", "time", "rate", or "none"
    "max_speed_forward": "speed",
    "max_speed_backward": "speed",
    "max_speed_lateral": "speed",
    "max_turn_rate": "rate",
    "max_step_forward": "length",
    "max_step_backward": "length",
    "max_step_lateral": "length",
    "max_step_yaw": "none",
    "min_step_duration": "time",
    "max_step_duration": "none",  # the slowest walk is not a property of the robot
    "min_step_width": "width",
    "max_step_width": "width",
}


# The balance strategies' settings in metres (scenario parameters under balance.; their defaults, in
# walker.balance.registry.BalanceConfig, are the reference robot's) and how each scales
_BALANCE_KINDS = {
    "limits.max_dx": "length",
    "limits.max_dy": "length",
    "limits.min_width": "width",
    "limits.max_width": "width",
    "limits.max_length": "length",
    "lunge.threshold": "length",
    "capture_point.threshold": "length",
    "capture_point.release": "length",
}
# how walker.experiments.metrics.StabilityCriteria's levels scale (their defaults are the reference robot's)
_STABILITY_KINDS = {"zmp_error": "length", "com_velocity_error": "speed"}


def similarity(geometry: RobotGeometry, reference: RobotGeometry = REFERENCE) -> dict[str, float]:
    """Scale factors against the reference robot by kind of quantity (module docstring)."""
    k = geometry.leg_length / reference.leg_length
    return {
        "length": k,
        "width": geometry.stance_width / reference.stance_width,
        "speed": math.sqrt(k),
        "time": math.sqrt(k),
        "rate": 1.0 / math.sqrt(k),
        "none": 1.0,
    }


def derive_balance(geometry: RobotGeometry, *, reference: RobotGeometry = REFERENCE) -> dict[str, float]:
    """The balance strategies' step limits and triggers (keys below the scenario's ``balance.``), scaled."""
    from walker.balance.registry import BalanceConfig

    defaults, scale = BalanceConfig(), similarity(geometry, reference)
    out = {}
    for key, kind in _BALANCE_KINDS.items():
        table, name = key.split(".")
        out[key] = _rounded(getattr(getattr(defaults, table), name) * scale[kind])
    return out


def stability_levels(
    geometry: RobotGeometry, levels: Mapping[str, float], *, reference: RobotGeometry = REFERENCE
) -> dict[str, float]:
    """Fields of :class:`walker.experiments.metrics.StabilityCriteria`: the reference's ``levels`` of normal
    walking (its defaults), scaled."""
    scale = similarity(geometry, reference)
    return {key: _rounded(levels[key] * scale[kind]) for key, kind in _STABILITY_KINDS.items()}


def impulse_scale(geometry: RobotGeometry, *, reference: RobotGeometry = REFERENCE) -> float:
    """m / m_ref sqrt(l / l_ref), to three significant digits: how push impulses compare across robots."""
    k = geometry.leg_length / reference.leg_length
    return float(f"{geometry.mass / reference.mass * math.sqrt(k):.3g}")


def limit_fields() -> tuple[str, ...]:
    """The keys of a description's ``[limits]`` table (:class:`walker.gait.WalkLimits` fields)."""
    return tuple(_REF_LIMITS)


@dataclass(frozen=True)
class DerivedSettings:
    """What the walker needs besides the description, for one robot (module docstring for the formulas)."""

    control_dt: float  # [s]
    com_height: float  # [m] LIPM height z_c
    horizon: float  # [frames] preview horizon N (an integer value)
    step_height: float  # [m] swing apex
    zmp_heel: float  # [m] ZMP path over a support sole, from this x in the sole frame ...
    zmp_toe: float  # [m] ... to this x
    zmp_inward: float  # [m] lateral offset of that path towards the other foot
    zmp_path_stride: float  # [m] stride from which the full heel-to-toe path is used
    foot_mass: float  # [kg] each foot as a point mass on its trajectory
    foot_mass_height: float  # [m] its height above the sole
    weight_torso: float  # [-] IK weight of the torso orientation
    weight_posture: float  # [-] IK weight of a held-joint posture task
    ik_extrapolate: float  # 1: the IK starts each tick from its last two solutions extrapolated; 0: from the last
    min_torso_height: float  # [m] fall: root body below this height
    max_tilt: float  # [rad] fall: root body tilted beyond this

    def walker_config_fields(self) -> dict[str, float | int]:
        """The fields of :class:`walker.control.WalkerConfig` these settings give."""
        return {
            "control_dt": self.control_dt,
            "com_height": self.com_height,
            "horizon": int(self.horizon),
            "step_height": self.step_height,
            "zmp_heel": self.zmp_heel,
            "zmp_toe": self.zmp_toe,
            "zmp_inward": self.zmp_inward,
            "zmp_path_stride": self.zmp_path_stride,
            "foot_mass": self.foot_mass,
            "foot_mass_height": self.foot_mass_height,
        }


def _rounded(value: float) -> float:
    """``value`` to 12 significant digits: a derived setting is a scale, not a measurement, and the reference robot
    gets its tuned values exactly (its measured leg length differs from the tuned one in the last bit)."""
    return float(f"{value:.12g}")


def horizon_frames(com_height: float, dt: float, gravity: float = 9.81) -> int:
    """N = 10 ceil(6 sqrt(z_c / g) / (10 dt)): six LIPM time constants, in whole tens of frames."""
    return 10 * math.ceil(6.0 * math.sqrt(com_height / gravity) / (10.0 * dt) - 1e-9)


def derive_settings(
    geometry: RobotGeometry,
    overrides: dict[str, float] | None = None,
    *,
    gravity: float = 9.81,
    reference: RobotGeometry = REFERENCE,
) -> DerivedSettings:
    """The derived settings of a robot of ``geometry`` (module docstring), then ``overrides`` by field name."""
    k = geometry.leg_length / reference.leg_length
    along = geometry.sole_length / reference.sole_length
    across = geometry.sole_width / reference.sole_width
    r = _REF_WALKER
    control_dt = float((overrides or {}).get("control_dt", 0.01))
    com_height = float((overrides or {}).get("com_height", geometry.com_height))
    values: dict[str, float] = {
        "control_dt": control_dt,
        "com_height": com_height,
        "horizon": float(horizon_frames(com_height, control_dt, gravity)),
        "step_height": r["step_height"] * k,
        "zmp_heel": r["zmp_heel"] * along,
        "zmp_toe": r["zmp_toe"] * along,
        "zmp_inward": r["zmp_inward"] * across,
        "zmp_path_stride": r["zmp_path_stride"] * along,
        "foot_mass": 0.0,
        "foot_mass_height": r["foot_mass_height"] * k,
        "weight_torso": r["weight_torso"] * k * k,
        "weight_posture": r["weight_posture"] * k * k,
        "ik_extrapolate": 1.0 if geometry.ik_free_directions == 0 else 0.0,
        "min_torso_height": r["min_torso_height"] * geometry.root_height / reference.root_height,
        "max_tilt": math.radians(45.0),
    }
    values = {key: _rounded(v) for key, v in values.items()}
    for key, v in (overrides or {}).items():
        if key not in values:
            raise ConfigError(f"unknown walker setting {key!r}; valid keys: {', '.join(values)}")
        values[key] = float(v)
    if values["ik_extrapolate"] not in (0.0, 1.0):
        raise ConfigError(f"walker.ik_extrapolate = {values['ik_extrapolate']!r} must be 0 or 1")
    if values["horizon"] != int(values["horizon"]) or values["horizon"] < 4:
        raise ConfigError(f"walker.horizon = {values['horizon']!r} must be a whole number of frames >= 4")
    return DerivedSettings(**values)


def derive_limits(
    geometry: RobotGeometry, overrides: dict[str, float] | None = None, *, reference: RobotGeometry = REFERENCE
) -> dict[str, float]:
    """:class:`walker.gait.WalkLimits` fields scaled from the reference robot's (module docstring)."""
    scale = similarity(geometry, reference)
    out = {name: _rounded(value * scale[_LIMIT_SCALING[name]]) for name, value in _REF_LIMITS.items()}
    for key, v in (overrides or {}).items():
        if key not in out:
            raise ConfigError(f"unknown step limit {key!r}; valid keys: {', '.join(out)}")
        out[key] = float(v)
    return out


def gains_summary(settings: DerivedSettings, gravity: float = 9.81) -> dict[str, float]:
    """The preview and observer gains the walker computes from ``settings`` (walker.lipm, the walker's default
    weights): integral gain G_I, the share of the preview gains' sum inside the horizon (against a horizon
    three times longer), and the spectral radii of the preview loop and of the observer's error dynamics."""
    import numpy as np

    from walker.control.config import WalkerConfig
    from walker.lipm import LipmParams, ObserverWeights, PreviewWeights, observer_gain, preview_gains
    from walker.lipm.observer import observer_error_matrix

    defaults = WalkerConfig()
    lipm = LipmParams(dt=settings.control_dt, com_height=settings.com_height, gravity=gravity)
    n = int(settings.horizon)
    long = preview_gains(lipm, PreviewWeights(horizon=3 * n, Qe=defaults.Qe, Qx=defaults.Qx, R=defaults.R))
    gd = -np.asarray(long.Gd[1:])
    covered = float(gd[:n].sum() / gd.sum())
    L = observer_gain(lipm, ObserverWeights(Ql=np.diag(defaults.observer_Ql), Ro=np.diag(defaults.observer_Ro)))
    return {
        "G_I": float(long.GI),
        "preview_share": covered,
        "preview_radius": float(np.abs(np.linalg.eigvals(long.Ac)).max()),
        "observer_radius": float(np.abs(np.linalg.eigvals(observer_error_matrix(lipm, L))).max()),
    }


def settings_table(settings: DerivedSettings) -> dict[str, float]:
    return {f.name: getattr(settings, f.name) for f in dataclasses.fields(settings)}
