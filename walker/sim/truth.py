"""Ground-truth columns only the simulator knows, logged beside the controller's (never fed back to it).

:class:`TruthProbe` wraps a controller and adds to each tick's info: ``tilt_left/right`` [deg] the angle between
the sole normal and the world z; ``cop_margin_left/right`` [m] the distance of the foot's contact centre of pressure
inside its sole rectangle (negative: outside; NaN when the foot carries less than :data:`CONTACT_FORCE`); and, of
the controller's estimator, ``odo_support_left`` (1 left, 0 right) and ``odo_sole_x/y`` [m], the support sole and
its leg-odometry anchor (of the sensor record's time). The world-frame CoM estimate is that anchor plus the CoM
relative to the sole, so these columns split its error into the estimate's and the feet's slides on the floor,
which encoders, IMU and FSRs cannot see (:func:`walker.experiments.metrics.walk_metrics`).
"""

from __future__ import annotations

import mujoco
import numpy as np

from walker.interfaces import Controller, JointCommand, SensorRecord
from walker.sim.mujoco_sensors import MujocoSensors, SensorMap

CONTACT_FORCE = 5.0  # [N] a foot with more vertical load than this is "on the ground" for tilt, slip and CoP


class TruthProbe:
    """A controller wrapper adding simulator-truth columns to each tick's info (module docstring).

    Args:
        controller: the controller (its ``estimate`` and ``estimator.odometry`` are read, if it has them).
        model, data: the simulation.
        sole_boxes: side -> (x_lo, x_hi, y_lo, y_hi) [m] the sole rectangle in the sole frame.
        sensor_map: the robot's sensor, sole and foot names (default nao_like's).
    """

    def __init__(
        self,
        controller: Controller,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        sole_boxes: dict[str, tuple[float, float, float, float]],
        sensor_map: SensorMap | None = None,
    ) -> None:
        self.controller, self.data = controller, data
        names = sensor_map or SensorMap()
        self.sensors = MujocoSensors(model, sensor_map=names)
        sites = dict(zip(("left", "right"), names.sole_sites, strict=True))
        self.sites = {s: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, n) for s, n in sites.items()}
        self.boxes = sole_boxes

    def step(self, record: SensorRecord) -> JointCommand:
        cmd = self.controller.step(record)
        truth = self.sensors.truth(self.data)
        for i, (side, sid) in enumerate(self.sites.items()):
            R = self.data.site_xmat[sid].reshape(3, 3)
            cmd.info[f"tilt_{side}"] = float(np.degrees(np.arccos(np.clip(R[2, 2], -1.0, 1.0))))
            margin = np.nan
            if truth.foot_force[i] > CONTACT_FORCE:
                local = R.T @ (truth.foot_cop[i] - self.data.site_xpos[sid])
                x0, x1, y0, y1 = self.boxes[side]
                margin = float(min(local[0] - x0, x1 - local[0], local[1] - y0, y1 - local[1]))
            cmd.info[f"cop_margin_{side}"] = margin
        est = getattr(self.controller, "estimate", None)
        if est is not None:
            anchor = self.controller.estimator.odometry[est.support]  # type: ignore[attr-defined]
            cmd.info["odo_support_left"] = 1.0 if est.support == "left" else 0.0
            cmd.info["odo_sole_x"], cmd.info["odo_sole_y"] = float(anchor[0]), float(anchor[1])
        return cmd
