"""Watching a run: falls (torso low or tilted, a non-foot body on the floor) and numerical divergence.

MuJoCo does not raise on divergence: by default it resets the state to ``qpos0`` and moves ``time`` back, and
counts the event in ``data.warning``. So a NaN check alone misses it; :class:`DivergenceMonitor` watches the sticky
BADQPOS/BADQVEL/BADQACC counters and that time keeps increasing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from walker.errors import ModelError, check_range

_BAD_WARNINGS = {
    "BADQPOS": mujoco.mjtWarning.mjWARN_BADQPOS,
    "BADQVEL": mujoco.mjtWarning.mjWARN_BADQVEL,
    "BADQACC": mujoco.mjtWarning.mjWARN_BADQACC,
}


class DivergenceMonitor:
    """Reports the first sign that the simulation diverged, as a short reason string.

    It need not run after every physics step. A MuJoCo reset zeroes every warning counter, then counts the warning
    that fired, and sets ``time`` to zero, so a divergence in any step since the last check still shows at the next
    one: as a counter above its value at construction (0 for a fresh MjData), or as ``time`` that has not moved on
    by the steps taken. Checked once every n steps of dt, pass ``min_advance`` = (n - 1/2) dt: a reset among them
    leaves ``time`` short of that (unless it struck the first step from t = 0, which a check after every step
    misses too). The time in a reason is the simulator's at the check (after a reset: counted from it), the end
    of the n steps rather than the step that diverged; a NaN or inf that the last step left in the state (MuJoCo
    would reset it at the next step) is reported as such.
    """

    def __init__(self, data: mujoco.MjData) -> None:
        self._data = data
        # views into data (fixed for its life): the warning counters and the state
        self._number, self._qpos, self._qvel = data.warning.number, data.qpos, data.qvel
        self._warnings = tuple((name, int(w), int(self._number[int(w)])) for name, w in _BAD_WARNINGS.items())
        self._last_time = float(data.time)
        self._ones_q, self._ones_v = np.ones(len(data.qpos)), np.ones(len(data.qvel))

    def check(self, data: mujoco.MjData, min_advance: float = 0.0) -> str | None:
        """The reason the state diverged since the last check, or None. ``min_advance`` [s]: how far ``time``
        must have moved on since then (0: only forwards)."""
        if data is self._data:
            number, qpos, qvel, ones_q, ones_v = self._number, self._qpos, self._qvel, self._ones_q, self._ones_v
        else:
            number, qpos, qvel = data.warning.number, data.qpos, data.qvel
            ones_q, ones_v = np.ones(len(qpos)), np.ones(len(qvel))
        counts = number.tolist()  # Python ints: compared without numpy scalars
        (_, w0, c0), (_, w1, c1), (_, w2, c2) = self._warnings
        if counts[w0] > c0 or counts[w1] > c1 or counts[w2] > c2:  # then name the first in order
            for name, w, count in self._warnings:
                if counts[w] > count:
                    return f"MuJoCo warning {name} at t = {data.time:.4f} s (state reset by the simulator)"
        t = data.time
        if t <= self._last_time + min_advance:
            return f"simulation time ran backwards or stalled ({self._last_time:.4f} s -> {t:.4f} s)"
        self._last_time = float(t)
        if not (all_finite(qpos, ones_q) and all_finite(qvel, ones_v)):
            return f"NaN or inf in the state at t = {t:.4f} s"
        return None


def all_finite(values: np.ndarray, ones: np.ndarray) -> bool:
    """Whether every entry of the 1-D ``values`` is finite; ``ones``: ``np.ones(len(values))``, kept by a caller
    that asks every tick. A sum is finite when every entry is (NaN and inf propagate), unless it overflows: then
    entry by entry (the sum as a dot product with ones: no Python-level reduction machinery)."""
    return math.isfinite(values.dot(ones)) or bool(np.isfinite(values).all())


@dataclass(frozen=True)
class FallCriteria:
    """When a run counts as fallen."""

    min_torso_height: float = 0.20  # [m] torso origin above the floor (stands at ~0.31 m)
    max_tilt: float = np.deg2rad(45.0)  # [rad] angle between torso z axis and world z
    non_foot_contact: bool = True  # any body other than the feet touching the floor

    def __post_init__(self) -> None:
        check_range("fall.min_torso_height", self.min_torso_height, 0.0, 1.0, unit="m")
        check_range("fall.max_tilt", self.max_tilt, 0.0, np.pi, lo_open=True, unit="rad")


class FallDetector:
    """Classifies the robot as fallen; the reason names the criterion that fired."""

    def __init__(
        self,
        model: mujoco.MjModel,
        criteria: FallCriteria,
        *,
        torso: str = "torso",
        feet: tuple[str, ...] = ("l_foot", "r_foot"),
        floor: str = "floor",
    ) -> None:
        self.criteria = criteria
        self._torso = _body_id(model, torso)
        fid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, floor)
        if fid < 0:
            raise ModelError(f"the scene has no geom named {floor!r} (the floor)")
        self._floor = fid
        foot_ids = {_body_id(model, f) for f in feet}
        # every geom whose body belongs to a foot subtree is allowed to touch the floor
        allowed = np.zeros(model.ngeom, dtype=bool)
        for g in range(model.ngeom):
            b = int(model.geom_bodyid[g])
            while b > 0:
                if b in foot_ids:
                    allowed[g] = True
                    break
                b = int(model.body_parentid[b])
        self._allowed = allowed.tolist()
        self._model = model
        self._cos_tilt = math.cos(criteria.max_tilt)

    def check(self, data: mujoco.MjData) -> str | None:
        """The fall criterion that holds in ``data``'s state, as a reason string, or None."""
        c = self.criteria
        height = float(data.xpos[self._torso, 2])
        if height < c.min_torso_height:
            return f"torso height {height:.3f} m below {c.min_torso_height:.3f} m"
        zz = float(data.xmat[self._torso, 8])
        # the arccos only near or past the limit: cos is monotone, and 1e-9 is far above its rounding
        if not zz >= self._cos_tilt + 1e-9:
            tilt = float(np.arccos(np.clip(zz, -1.0, 1.0)))
            if tilt > c.max_tilt:
                return f"torso tilt {np.rad2deg(tilt):.1f} deg above {np.rad2deg(c.max_tilt):.1f} deg"
        if c.non_foot_contact and data.ncon:
            floor, allowed = self._floor, self._allowed
            for g1, g2 in data.contact.geom.tolist():
                if g1 == floor:
                    other = g2
                elif g2 == floor:
                    other = g1
                else:
                    continue
                if not allowed[other]:
                    body = mujoco.mj_id2name(self._model, mujoco.mjtObj.mjOBJ_BODY, int(self._model.geom_bodyid[other]))
                    return f"body {body!r} touched the floor"
        return None


def _body_id(model: mujoco.MjModel, name: str) -> int:
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    if bid < 0:
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, i) for i in range(1, model.nbody)]
        raise ModelError(f"the model has no body named {name!r}; bodies: {names}")
    return bid
