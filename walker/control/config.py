"""Parameters of the whole-body walker (everything between the sensors and the servo targets)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from walker.errors import ConfigError, check_choice, check_range
from walker.lipm import ObserverWeights, PreviewWeights


def _default_observer() -> ObserverWeights:
    return ObserverWeights(Ql=np.eye(3), Ro=np.eye(2))


@dataclass(frozen=True)
class WalkerConfig:
    """The walker's controller settings; the gait (speeds, step timing) is a :class:`walker.gait.WalkCommand`.

    Why each default is what it is, with the runs that chose it: docs/walking.md ("Settings").
    """

    com_height: float = 0.26  # [m] LIPM height
    control_dt: float = 0.01  # [s] control period
    gravity: float = 9.81  # [m/s^2]
    horizon: int = 100  # [frames] preview horizon N
    Qe: float = 1.0  # preview weight on the ZMP tracking error
    Qx: float = 0.0  # preview weight on the incremental state
    R: float = 1e-6  # preview weight on the input increment
    observer_Ql: tuple[float, float, float] = (1.0, 1.0, 1e-6)  # diagonal of the observer state weight (c, dc, p)
    observer_Ro: tuple[float, float] = (100.0, 100.0)  # diagonal of the observer's measurement weight (CoM, ZMP)
    sensor_delay_frames: int = 3  # [frames] age of the sensor data; the observer compares a measurement with its
    # state of that many frames ago (delay compensation)
    servo_delay_frames: int = 0  # [frames] how far the measured CoM is taken to lag the servo targets (added to
    # the observer's delay)
    servo_lead_frames: int = 3  # [frames] the pattern runs this many control frames ahead of the robot: the servo
    # targets sent at t are the plan's for t + servo_lead_frames * control_dt
    step_height: float = 0.02  # [m] swing apex above the ground
    zmp_heel: float = -0.01  # [m] ZMP path over a support foot: from this x in the sole frame ...
    zmp_toe: float = 0.02  # [m] ... to this x, at constant speed (paper objective 1)
    zmp_path_stride: float = 0.04  # [m] forward stride from which the full heel-to-toe path is used; shorter
    # strides shrink it about its middle (0 = always the full path)
    zmp_inward: float = 0.02  # [m] lateral offset of that path towards the other foot
    touchdown_force: float = 0.25  # [-] share of the body weight on a descending swing foot that counts as an
    # early touch-down (the swing stops descending, sole parallel: paper section 4)
    touchdown_pose: str = "command"  # where an early touch-down stops the swing foot: "command", its pose on the
    # swing trajectory at the tick that sees the contact, or "contact", its pose at the time of the sensor record
    # that shows the contact
    early_transfer: bool = False  # on an early touch-down, the support of the landed foot (the double support, the
    # reference ZMP's transfer onto it) begins at once, not at the planned landing (preview law only)
    orientation_time_constant: float = 0.1  # [s] the estimator's complementary filter of the IMU's orientation and
    # gyro (walker.estimation.orientation; 0 = the reported orientation as it is)
    ik_iterations: int = 2  # [-] IK iterations per control tick (warm started)
    com_feedforward: float = 0.0  # [s] lead of the CoM target along the planned CoM velocity (servo lag)
    observer_feedback: bool = True  # False: open-loop preview control (sensors only logged)
    plan_anchors: bool = True  # estimation references the support sole to its planned (or early-landed) pose
    # rather than to where the kinematics put it at the support change
    foot_mass: float = 1.2  # [kg] each foot as a point mass on its planned trajectory, the LIPM carries the rest
    # (walker.control.body_model; 0 = whole-body LIPM); an effective value that stands for the swing leg, below
    # half the robot's mass (a robot's own is derived from its leg's mass, walker.robots.derive)
    foot_mass_height: float = 0.03  # [m] height of that point mass above the sole
    velocity_feedforward: float = 0.5  # [-] share of kv / kp times the planned joint rate added to the targets
    # (a position servo's steady lag behind a moving target)
    servo_feedforward: float = 1.0  # [-] share of the servo-compliance feedforward tau / kp added to the IK
    # targets (walker.control.compliance; 0 = plain IK angles); needs RobotSetup.servo_stiffness

    def __post_init__(self) -> None:
        check_range("walker.com_height", self.com_height, 0.05, 2.0, unit="m")
        check_range("walker.control_dt", self.control_dt, 0.001, 0.05, unit="s")
        check_range("walker.gravity", self.gravity, 0.0, 100.0, lo_open=True, unit="m/s^2")
        if isinstance(self.horizon, bool) or not isinstance(self.horizon, int):
            raise ConfigError(f"walker.horizon = {self.horizon!r} must be an integer number of frames in [4, 1000]")
        check_range("walker.horizon", self.horizon, 4, 1000, unit="frames")
        for name in ("sensor_delay_frames", "servo_delay_frames", "servo_lead_frames"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ConfigError(f"walker.{name} = {value!r} must be an integer number of frames in [0, 50]")
            check_range(f"walker.{name}", value, 0, 50, unit="frames")
        if not isinstance(self.early_transfer, bool):
            raise ConfigError(f"walker.early_transfer = {self.early_transfer!r} must be true or false")
        check_range("walker.step_height", self.step_height, 0.0, 0.3, unit="m")
        check_range("walker.zmp_heel", self.zmp_heel, -0.2, 0.2, unit="m")
        check_range("walker.zmp_toe", self.zmp_toe, -0.2, 0.2, unit="m")
        check_range("walker.zmp_inward", self.zmp_inward, -0.1, 0.1, unit="m")
        check_range("walker.zmp_path_stride", self.zmp_path_stride, 0.0, 0.5, unit="m")
        check_range("walker.touchdown_force", self.touchdown_force, 0.0, 1.0, lo_open=True)
        check_choice("walker.touchdown_pose", self.touchdown_pose, ("command", "contact"))
        check_range("walker.ik_iterations", self.ik_iterations, 1, 20)
        check_range("walker.orientation_time_constant", self.orientation_time_constant, 0.0, 10.0, unit="s")
        check_range("walker.com_feedforward", self.com_feedforward, 0.0, 0.2, unit="s")
        check_range("walker.servo_feedforward", self.servo_feedforward, 0.0, 2.0)
        check_range("walker.velocity_feedforward", self.velocity_feedforward, 0.0, 2.0)
        check_range("walker.foot_mass", self.foot_mass, 0.0, unit="kg")  # and below half the robot's mass (Scenario)
        check_range("walker.foot_mass_height", self.foot_mass_height, 0.0, 0.3, unit="m")
        if len(self.observer_Ql) != 3 or len(self.observer_Ro) != 2:
            raise ConfigError("walker.observer_Ql needs 3 values and walker.observer_Ro 2 (diagonals)")
        for i, v in enumerate(self.observer_Ql):
            check_range(f"walker.observer_Ql[{i}]", v, 0.0, 1e9)
        for i, v in enumerate(self.observer_Ro):
            check_range(f"walker.observer_Ro[{i}]", v, 0.0, 1e9, lo_open=True)

    @property
    def preview_weights(self) -> PreviewWeights:
        return PreviewWeights(horizon=self.horizon, Qe=self.Qe, Qx=self.Qx, R=self.R)

    @property
    def observer_weights(self) -> ObserverWeights:
        return ObserverWeights(Ql=np.diag(self.observer_Ql), Ro=np.diag(self.observer_Ro))
