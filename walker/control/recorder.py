"""The walker's log row: what one tick measured and planned, beside the tick (the controller hands it its results).

The pattern runs ``servo_lead_frames`` = a frames ahead of the robot (:mod:`walker.control.walking_controller`),
so its columns (:data:`PATTERN_COLUMNS`) are logged a ticks late: row k of a log is the robot at time t0 + k dt,
its reference ZMP the one the measured ZMP must match then. The first a rows, still standing, repeat tick 0's.
The other columns are of this tick: the estimate (of a sensor record ``sensor_delay_frames`` old), the observer's
correction, the IK.

Columns: ``frame``, ``sensor_t`` [s]; ``zmp_x/y`` measured ZMP (NaN without load); ``com_x/y/z`` estimated CoM
(plan frame), ``com_odo_x/y`` the same by leg odometry (world frame); ``e_com_x/y`` the observer's CoM correction;
``ik_iterations``, ``ik_com_error`` [m]; pattern columns: ``zmp_ref_x/y`` reference ZMP, ``com_ref_x/y`` the whole
robot's planned CoM, ``obs_zmp_x/y`` its planned ZMP, ``obs_com_vel_x/y`` the LIPM's CoM velocity, ``step_index``
the support footstep, ``support`` (:data:`SUPPORT_CODES`), ``step_mod_x/y`` the reference shift the balance
strategy has made so far.
"""

from __future__ import annotations

from collections import deque

import numpy as np

SUPPORT_CODES = {None: 0.0, "left": 1.0, "right": 2.0}  # double support, left, right

PATTERN_COLUMNS = (
    "zmp_ref_x",
    "zmp_ref_y",
    "com_ref_x",
    "com_ref_y",
    "obs_zmp_x",
    "obs_zmp_y",
    "obs_com_vel_x",
    "obs_com_vel_y",
    "step_index",
    "support",
    "step_mod_x",
    "step_mod_y",
)


class Recorder:
    """Builds the info row of each tick (module docstring)."""

    def __init__(self, lead: int) -> None:
        self._history: deque[tuple[float, ...]] = deque(maxlen=int(lead) + 1)

    def row(
        self,
        k: int,
        estimate: object,
        e: np.ndarray,
        ik: object,
        pattern: tuple[float, ...],
    ) -> dict[str, float]:
        """The row of tick ``k``: ``estimate`` the tick's :class:`walker.estimation.Estimate`, ``e`` (3, 2) the
        observer's correction, ``ik`` the :class:`walker.kinematics.IKResult`, ``pattern`` the values of
        :data:`PATTERN_COLUMNS` planned at this tick."""
        self._history.append(pattern)
        zmp = estimate.zmp.zmp  # type: ignore[attr-defined]
        com = estimate.com  # type: ignore[attr-defined]
        odo = com if estimate.com_odometry is None else estimate.com_odometry  # type: ignore[attr-defined]
        # each entry's float (tolist: one call per array instead of an index and a float per entry)
        zx, zy = (np.nan, np.nan) if zmp is None else np.asarray(zmp, dtype=float)[:2].tolist()
        cx, cy, cz = np.asarray(com, dtype=float)[:3].tolist()
        ox, oy = np.asarray(odo, dtype=float)[:2].tolist()
        ex, ey = np.asarray(e, dtype=float)[0, :2].tolist()
        row = {
            "frame": float(k),
            "sensor_t": float(estimate.t),  # type: ignore[attr-defined]
            "zmp_x": zx,
            "zmp_y": zy,
            "com_x": cx,
            "com_y": cy,
            "com_z": cz,
            "com_odo_x": ox,
            "com_odo_y": oy,
            "e_com_x": ex,
            "e_com_y": ey,
            "ik_iterations": float(ik.iterations),  # type: ignore[attr-defined]
            "ik_com_error": float(ik.com_error),  # type: ignore[attr-defined]
        }
        row.update(zip(PATTERN_COLUMNS, self._history[0], strict=True))
        return row
