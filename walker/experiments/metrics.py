"""Metrics of a walking or push log, and the precise meaning of "stabilized".

A log has one row per control frame with at least ``t``, ``zmp_ref_x/y`` (the reference after all
modifications), ``zmp_x/y`` (measured), ``com_x/y`` (estimated), ``com_ref_x/y``, ``step_index`` (the support
footstep) and ``push_fx/fy``; ``step_mod_x/y`` (the modification applied to the footsteps so far) where a balance
strategy moved footsteps.

**Stabilized.** A support phase (one footstep's ``step_index``) is *stable* when, over the whole phase, the RMS
of the ZMP tracking error ``|zmp - zmp_ref|`` (both planes, Euclidean) is at most ``StabilityCriteria.zmp_error``
and the RMS of the CoM velocity error ``|d/dt com - d/dt com_ref|`` (finite differences of the logged positions
over ``velocity_window`` frames) is at most ``StabilityCriteria.com_velocity_error``. The bounds are the levels of
normal walking: every unpushed step of the nao_like walker stays within the defaults (docs/pushes.md), so
"stabilized" means "walking as if never pushed". An RMS, not a maximum: every touch-down spikes the measured
ZMP for a frame or two even without a push. The
robot has *stabilized* at the start of the first stable support phase that begins after the push ends, provided
it did not fall. ``steps_to_stabilize`` counts support phases from the one in which the push started (0) to that
stable one: 1 means "stable in the next step", the paper's result with a lunge. ``time_to_stabilize_s`` is the
time from the push start to the start of that phase. ``zmp_error_integral_after_push`` integrates the ZMP
tracking error over ``integral_window`` (2 s) from the push start, so runs of different lengths compare.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from walker.errors import ConfigError, check_range


@dataclass(frozen=True)
class StabilityCriteria:
    zmp_error: float = 0.025  # [m] bound on the RMS ZMP tracking error over a whole step
    com_velocity_error: float = 0.05  # [m/s] bound on the RMS CoM velocity error over a whole step
    velocity_window: int = 5  # [frames] span of the finite difference for velocities
    integral_window: float = 2.0  # [s] the ZMP error integral runs over this long from the push start

    def __post_init__(self) -> None:
        check_range("metrics.zmp_error", self.zmp_error, 0.0, 1.0, lo_open=True, unit="m")
        check_range("metrics.com_velocity_error", self.com_velocity_error, 0.0, 10.0, lo_open=True, unit="m/s")
        check_range("metrics.velocity_window", self.velocity_window, 1, 100, unit="frames")
        check_range("metrics.integral_window", self.integral_window, 0.0, 3600.0, lo_open=True, unit="s")


REQUIRED = (
    "t",
    "zmp_ref_x",
    "zmp_ref_y",
    "zmp_x",
    "zmp_y",
    "com_x",
    "com_y",
    "com_ref_x",
    "com_ref_y",
    "step_index",
    "push_fx",
    "push_fy",
)


# columns of the (delayed) sensor side: the estimate of row k is of the record of row k - delay
MEASURED = (
    "zmp_x",
    "zmp_y",
    "com_x",
    "com_y",
    "com_z",
    "com_odo_x",
    "com_odo_y",
    "odo_support_left",
    "odo_sole_x",
    "odo_sole_y",
)
CONTACT_FORCE = 5.0  # [N] a foot with more vertical load than this is on the ground (tilt, slip, CoP margin)


def align_measurements(columns: dict[str, np.ndarray], delay: int) -> None:
    """Undo the sensor delay in place: row k of each measured column becomes the value measured at t[k] (the last
    ``delay`` rows, not yet measured when the run ended, are NaN)."""
    if delay <= 0:
        return
    for key in MEASURED:
        if key in columns:
            v = np.full_like(columns[key], np.nan)
            v[:-delay] = columns[key][delay:]
            columns[key] = v


def _col(log: Any, name: str) -> np.ndarray:
    return np.asarray(log[name], dtype=float)


def _velocity(x: np.ndarray, dt: float, window: int) -> np.ndarray:
    v = np.full_like(x, np.nan)
    if len(x) > window:
        v[window:] = (x[window:] - x[:-window]) / (window * dt)
    return v


def _rms(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(np.sqrt(np.mean(x * x))) if x.size else 0.0


def check_columns(log: Any) -> None:
    missing = [c for c in REQUIRED if c not in log]
    if missing:
        raise ConfigError(
            f"log lacks column(s) {', '.join(missing)} needed for metrics; required: {', '.join(REQUIRED)}"
        )


def zmp_error(log: Any) -> np.ndarray:
    """[m] per frame, Euclidean distance between measured and reference ZMP."""
    return np.hypot(_col(log, "zmp_x") - _col(log, "zmp_ref_x"), _col(log, "zmp_y") - _col(log, "zmp_ref_y"))


def push_window(log: Any) -> tuple[float, float] | None:
    """(start, end) [s] of the frames with a non-zero push force, or None."""
    t = _col(log, "t")
    active = np.hypot(_col(log, "push_fx"), _col(log, "push_fy")) > 0
    if not active.any():
        return None
    idx = np.flatnonzero(active)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    return float(t[idx[0]]), float(t[idx[-1]] + dt)


def walk_metrics(log: Any, skip: float = 0.0) -> dict[str, float]:
    """Tracking metrics of a whole log whose measurements are aligned (:func:`align_measurements`), ignoring its
    first ``skip`` seconds. Always: ZMP error median, p99 and maximum [m] (measured vs reference, both planes),
    ``steps`` walked, ``distance_m`` (true CoM travel in the plane). Where the log has the simulator's truth
    columns (:class:`walker.sim.truth.TruthProbe`, ``foot_*``, ``force_*``): ``max_tilt_deg`` of a loaded sole,
    ``max_slip_m`` (largest horizontal sole travel during one ground contact), ``min_cop_margin_m`` (smallest
    distance of a loaded foot's contact CoP inside its sole; negative: outside), and the largest CoM estimate
    errors in the plane: ``com_error_max_m`` (world, leg odometry), ``com_rel_error_max_m`` (relative to the
    support sole, what the walker balances with) and ``anchor_error_max_m`` (the support sole's odometry anchor,
    the sum of the feet's slides); NaN where a column is missing."""
    check_columns(log)
    t = _col(log, "t")
    k0 = int(np.searchsorted(t, skip))
    err = zmp_error(log)[k0:]
    finite = err[np.isfinite(err)]
    out: dict[str, float] = {
        "max_zmp_error_m": float(finite.max()) if finite.size else float("nan"),
        "median_zmp_error_m": float(np.median(finite)) if finite.size else float("nan"),
        "p99_zmp_error_m": float(np.percentile(finite, 99)) if finite.size else float("nan"),
        "steps": int(np.nanmax(_col(log, "step_index")) - np.nanmin(_col(log, "step_index"))),
    }
    nan = float("nan")
    if "com_true_x" in log and len(t):
        cx, cy = _col(log, "com_true_x"), _col(log, "com_true_y")
        out["distance_m"] = float(np.hypot(cx[-1] - cx[0], cy[-1] - cy[0]))
    tilt = slip = nan
    if "tilt_left" in log and "force_left" in log:
        tilt = slip = 0.0
        for side in ("left", "right"):
            loaded = _col(log, f"force_{side}")[k0:] > CONTACT_FORCE
            if np.any(loaded):
                tilt = max(tilt, float(np.max(_col(log, f"tilt_{side}")[k0:][loaded])))
            slip = max(slip, _slip(_col(log, f"foot_{side}_x")[k0:], _col(log, f"foot_{side}_y")[k0:], loaded))
    parts = [_col(log, c)[k0:] for c in ("cop_margin_left", "cop_margin_right") if c in log]
    margins = np.concatenate(parts) if parts else np.zeros(0)
    margins = margins[np.isfinite(margins)]
    out["max_tilt_deg"], out["max_slip_m"] = tilt, slip
    out["min_cop_margin_m"] = float(margins.min()) if len(margins) else nan
    out["com_error_max_m"], out["com_rel_error_max_m"], out["anchor_error_max_m"] = _com_errors(log, k0)
    return out


def _slip(x: np.ndarray, y: np.ndarray, loaded: np.ndarray) -> float:
    worst, start = 0.0, None
    for i, on in enumerate(loaded):
        if on and start is None:
            start = i
        if on:
            worst = max(worst, float(np.hypot(x[i] - x[start], y[i] - y[start])))
        else:
            start = None
    return worst


def _com_errors(log: Any, k0: int) -> tuple[float, float, float]:
    """(world, relative to the support sole, the support sole's anchor) largest CoM errors [m] (walk_metrics)."""
    nan = float("nan")
    if "odo_sole_x" not in log or "com_odo_x" not in log:
        return nan, nan, nan
    left = _col(log, "odo_support_left")[k0:] > 0.5
    ok = np.isfinite(_col(log, "odo_support_left")[k0:])
    sole_true = [np.where(left, _col(log, f"foot_left_{a}")[k0:], _col(log, f"foot_right_{a}")[k0:]) for a in "xy"]
    com_err = [_col(log, f"com_odo_{a}")[k0:] - _col(log, f"com_true_{a}")[k0:] for a in "xy"]
    anchor_err = [_col(log, f"odo_sole_{a}")[k0:] - sole_true[i] for i, a in enumerate("xy")]
    rel_err = [com_err[i] - anchor_err[i] for i in range(2)]
    if not ok.any():
        return nan, nan, nan
    world, rel, anchor = (float(np.nanmax(np.hypot(*e)[ok])) for e in (com_err, rel_err, anchor_err))
    return world, rel, anchor


def push_metrics(
    log: Any, *, fell: bool, impulse_Ns: float, criteria: StabilityCriteria = StabilityCriteria()
) -> dict[str, float]:
    """Metrics after the push; NaN where undefined (no push, or never stabilized)."""
    check_columns(log)
    t = _col(log, "t")
    dt = float(np.median(np.diff(t)))
    err = zmp_error(log)
    window = push_window(log)
    out: dict[str, float] = {"impulse_Ns": float(impulse_Ns), "fell": float(fell)}
    mods = [np.abs(_col(log, c)) for c in ("step_mod_x", "step_mod_y") if c in log]
    out["max_step_modification_m"] = float(np.nanmax(np.hypot(*mods))) if len(mods) == 2 and len(t) else 0.0
    out["max_zmp_error_m"] = float(np.nanmax(err)) if len(err) else float("nan")
    if window is None:
        out.update(
            steps_to_stabilize=float("nan"),
            time_to_stabilize_s=float("nan"),
            zmp_error_integral_after_push=float("nan"),
            max_zmp_error_after_push_m=float("nan"),
        )
        return out
    t0, t1 = window
    after = t >= t0
    window_mask = after & (t < t0 + criteria.integral_window)
    out["zmp_error_integral_after_push"] = float(np.nansum(err[window_mask]) * dt)
    out["max_zmp_error_after_push_m"] = float(np.nanmax(err[after])) if after.any() else float("nan")
    w = criteria.velocity_window
    vel_err = np.hypot(
        _velocity(_col(log, "com_x"), dt, w) - _velocity(_col(log, "com_ref_x"), dt, w),
        _velocity(_col(log, "com_y"), dt, w) - _velocity(_col(log, "com_ref_y"), dt, w),
    )
    steps = _col(log, "step_index")
    push_step = steps[np.searchsorted(t, t0)]
    out["steps_to_stabilize"] = float("nan")
    out["time_to_stabilize_s"] = float("nan")
    if not fell:
        for s in np.unique(steps[steps > push_step]):
            in_step = steps == s
            t_begin = float(t[in_step][0])
            if t_begin < t1:
                continue
            complete = bool(np.flatnonzero(in_step)[-1] < len(t) - 1)  # the log saw this step end
            ok = _rms(err[in_step]) <= criteria.zmp_error and _rms(vel_err[in_step]) <= criteria.com_velocity_error
            if ok and complete:
                out["steps_to_stabilize"] = float(s - push_step)
                out["time_to_stabilize_s"] = t_begin - t0
                break
    return out
