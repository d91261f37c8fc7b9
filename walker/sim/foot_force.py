"""FSR-like readings for a robot without FSRs: from a force-torque sensor per sole, or from the contact forces.

The walker's sensor record carries four force readings per foot (:data:`walker.interfaces.FSR_ORDER`), which the
estimator turns into the foot's load and centre of pressure. A robot with other foot sensing fills them from what
it measures, each foot's normal force F_n and centre of pressure c (x, y in its sole frame): the four readings
are the forces at four points p_j of the sole frame (the sole rectangle's corners) that sum to F_n and have their
centre of pressure at c (:func:`walker.estimation.zmp.split_force_over_fsrs`), so the estimator recovers F_n and
c exactly while c lies inside the corners' rectangle, and its closest point otherwise.

* :class:`ForceTorqueFeet`: a 6-axis force-torque sensor at the sole frame, on a massless body between the foot
  and its sole box (Talos has one at each ankle). Its force and torque sensors give the wrench (F, tau) the body
  passes on to the foot, in the sensor frame, torque about the frame's origin on the sole plane; the floor's
  wrench on the sole is its negative, so with z the sole normal F_n = -F_z, and the floor's torque sum_k p_k x f_k
  over contact points p_k on z = 0, (y_c F_n, -x_c F_n), gives c = (tau_y, -tau_x) / F_n.
* :class:`ContactFeet`: no foot force sensors (the fallback): each foot's contact sensor (reduce="netforce") gives
  the floor's net force on the foot and the point it acts at, in the world frame; F_n is that force along the sole
  normal and c the point in the sole frame. These are the simulator's contact forces, not a sensor model: a run
  that uses them says so (:attr:`walker.sim.mujoco_sensors.MujocoSensors.foot_force_fallback`).

A foot without load (F_n <= 0) reads zeros. The contact and force sensors are computed with the constraint forces,
so after ``mj_step1`` they are those of the previous physics step, as the touch sensors of an FSR robot are.
"""

from __future__ import annotations

import mujoco
import numpy as np

from walker.errors import ModelError
from walker.estimation.zmp import split_force_over_fsrs


def _slice(model: mujoco.MjModel, name: str, dim: int) -> slice:
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
    if sid < 0:
        raise ModelError(f"the model has no sensor named {name!r}")
    adr, n = int(model.sensor_adr[sid]), int(model.sensor_dim[sid])
    if n < dim:
        raise ModelError(f"sensor {name!r} has {n} values, expected at least {dim}")
    return slice(adr, adr + n)


def _site(model: mujoco.MjModel, name: str) -> int:
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
    if sid < 0:
        raise ModelError(f"the model has no site named {name!r}")
    return sid


def _points(points) -> list[np.ndarray]:
    out = [np.asarray(p, dtype=float).reshape(-1, 3)[:, :2] for p in points]
    if len(out) != 2 or any(p.shape[0] < 3 for p in out):
        raise ModelError("FSR-like readings need at least 3 points per foot")
    return out


class _SoleReadings:
    """The four readings per foot from each foot's normal force and centre of pressure (:meth:`foot`)."""

    _points: list[np.ndarray]  # per foot, the FSR-like points (x, y) in its sole frame

    def foot(self, data: mujoco.MjData, side: int) -> tuple[float, np.ndarray]:
        raise NotImplementedError

    def __call__(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        out = []
        for side in (0, 1):
            normal, cop = self.foot(data, side)
            n = self._points[side].shape[0]
            out.append(split_force_over_fsrs(normal, cop, self._points[side]) if normal > 0.0 else np.zeros(n))
        return out[0], out[1]


class ContactFeet(_SoleReadings):
    """Readings from the per-foot contact sensors (module docstring)."""

    def __init__(self, model: mujoco.MjModel, contact: tuple[str, str], soles: tuple[str, str], points) -> None:
        self._contact = [_slice(model, name, 10) for name in contact]
        self._soles = [_site(model, name) for name in soles]
        self._points = _points(points)

    def foot(self, data: mujoco.MjData, side: int) -> tuple[float, np.ndarray]:
        """The normal force [N] and the centre of pressure (x, y) [m] in the sole frame of foot ``side``."""
        block = data.sensordata[self._contact[side]]
        if block[0] <= 0:
            return 0.0, np.full(2, np.nan)
        sid = self._soles[side]
        R = data.site_xmat[sid].reshape(3, 3)
        force = -block[1:4]  # the sensor reports the force on the foot's side as the floor's reaction, negated
        normal = float(force @ R[:, 2])
        cop = R.T @ (block[7:10] - data.site_xpos[sid])
        return normal, cop[:2]


class ForceTorqueFeet(_SoleReadings):
    """Readings from a force-torque sensor per sole (module docstring)."""

    def __init__(
        self, model: mujoco.MjModel, sensors: tuple[tuple[str, ...], tuple[str, ...]], soles: tuple[str, str], points
    ) -> None:
        self._force, self._torque = [], []
        for names in sensors:
            if len(names) != 2:
                raise ModelError(f"a force-torque foot needs (force, torque) sensor names, got {list(names)}")
            self._force.append(_slice(model, names[0], 3))
            self._torque.append(_slice(model, names[1], 3))
        self._soles = [_site(model, name) for name in soles]
        self._points = _points(points)

    def foot(self, data: mujoco.MjData, side: int) -> tuple[float, np.ndarray]:
        f = data.sensordata[self._force[side]]
        tau = data.sensordata[self._torque[side]]
        normal = -float(f[2])
        if normal <= 0.0:
            return 0.0, np.full(2, np.nan)
        return normal, np.array([float(tau[1]) / normal, -float(tau[0]) / normal])
