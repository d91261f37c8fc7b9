"""Push injection through MuJoCo's applied wrench (``data.xfrc_applied``).

``xfrc_applied[body]`` is a force at the body's centre of mass plus a torque, persistent until cleared; a push at a
point ``r`` away from the CoM therefore adds the torque ``r x F``. Direction follows the walker's convention:
0 deg = forward (+x), 90 deg = left (+y).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from walker.errors import ConfigError, ModelError, check_range


@dataclass(frozen=True)
class Push:
    """A horizontal push of constant force for ``duration`` seconds starting at ``t_start``."""

    force: float  # [N] magnitude
    direction: float  # [deg] in the horizontal plane, 0 = forward, 90 = left
    duration: float  # [s]
    t_start: float  # [s]
    body: str = "torso"
    point: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [m] application point in the body frame

    def __post_init__(self) -> None:
        check_range("push.force", self.force, 0.0, 1e5, unit="N")
        check_range("push.direction", self.direction, -360.0, 360.0, unit="deg")
        check_range("push.duration", self.duration, 0.0, 10.0, lo_open=True, unit="s")
        check_range("push.t_start", self.t_start, 0.0, None, unit="s")
        if not isinstance(self.body, str) or not self.body:
            raise ConfigError(f"push.body must be a body name, got {self.body!r}")
        if len(self.point) != 3:
            raise ConfigError(f"push.point must be three numbers [m], got {self.point!r}")
        for i, v in enumerate(self.point):
            check_range(f"push.point[{i}]", v, -1.0, 1.0, unit="m")

    @property
    def impulse(self) -> float:
        """[N s] magnitude of the impulse."""
        return self.force * self.duration

    @property
    def t_end(self) -> float:
        return self.t_start + self.duration

    @property
    def force_world(self) -> np.ndarray:
        a = math.radians(self.direction)
        return np.array([self.force * math.cos(a), self.force * math.sin(a), 0.0])

    @property
    def window(self) -> tuple[float, float]:
        """[s] (lo, hi): the push acts at times lo <= t < hi, the half-open [t_start, t_end) less 1e-12 s for the
        rounding of a sum of time steps (a 0.01 s push at 1 ms physics is exactly ten steps)."""
        return self.t_start - 1e-12, self.t_end - 1e-12

    def active(self, t: float) -> bool:
        lo, hi = self.window
        return lo <= t < hi


class PushInjector:
    """Writes the active pushes' wrenches into ``data.xfrc_applied`` each physics step (and clears them after)."""

    def __init__(self, model: mujoco.MjModel, pushes: tuple[Push, ...] | list[Push]) -> None:
        self.pushes = tuple(pushes)
        self._bodies = []
        for p in self.pushes:
            bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, p.body)
            if bid < 0:
                names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, i) for i in range(1, model.nbody)]
                raise ModelError(f"push.body = {p.body!r} is not a body of the model; valid bodies: {', '.join(names)}")
            self._bodies.append(bid)
        self._touched: set[int] = set()
        self._windows = tuple(p.window for p in self.pushes)  # asked every physics step: taken once

    def active(self, t: float) -> bool:
        """Whether a push acts at time ``t`` (then :meth:`apply` needs the positions of this step)."""
        for lo, hi in self._windows:
            if lo <= t < hi:  # Push.active
                return True
        return False

    def clear(self, data: mujoco.MjData) -> None:
        """:meth:`apply` for a step at which no push acts (see :meth:`active`): clear the wrenches of pushes that
        have ended, if any."""
        for b in self._touched:
            data.xfrc_applied[b] = 0.0
        self._touched.clear()

    def apply(self, data: mujoco.MjData) -> np.ndarray:
        """Set the wrenches for ``data.time``; returns the total applied horizontal force (fx, fy) [N]."""
        if not self.pushes:
            return np.zeros(2)
        self.clear(data)
        total = np.zeros(2)
        for p, b in zip(self.pushes, self._bodies, strict=True):
            if not p.active(data.time):
                continue
            f = p.force_world
            # torque about the body CoM of a force applied at the given point of the body frame
            point_world = data.xpos[b] + data.xmat[b].reshape(3, 3) @ np.asarray(p.point)
            r = point_world - data.xipos[b]
            data.xfrc_applied[b, :3] += f
            data.xfrc_applied[b, 3:] += np.cross(r, f)
            self._touched.add(b)
            total += f[:2]
        return total
