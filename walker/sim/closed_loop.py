"""The closed loop: MuJoCo physics at ``physics_dt``, a controller at ``control_dt``, sensors in, servo targets out.

The physics step of a control tick is split into ``mj_step1`` (positions, velocities, sensors at ``data.time``) and
``mj_step2`` (forces, integration), so the controller sees sensors that describe the current time and its targets
act from this very step on; so is a step that places a push (the push's point needs the step's positions). The
tick's other steps are one ``mj_step`` each. The controller only ever sees
:class:`~walker.interfaces.SensorRecord` values passed through a
:class:`~walker.sim.sensor_model.DelayedNoisySensors`; ground truth goes to the log.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from types import EllipsisType

import mujoco
import numpy as np

from walker.errors import ConfigError, ModelError, check_range
from walker.interfaces import Controller
from walker.sim.monitors import DivergenceMonitor, FallCriteria, FallDetector, all_finite
from walker.sim.mujoco_sensors import MujocoSensors, SensorMap
from walker.sim.push import Push, PushInjector
from walker.sim.sensor_model import DelayedNoisySensors, SensorModel


@dataclass(frozen=True)
class LoopConfig:
    physics_dt: float = 0.001  # [s] MuJoCo timestep (implicitfast is stable at 1-10 ms; see SimConfig)
    control_dt: float = 0.01  # [s] controller period (Nao DCM: 10 ms)
    duration: float = 10.0  # [s]
    interpolate_targets: bool = True  # ramp the servo targets linearly over each control period (as the Nao's
    # DCM does with timed commands) instead of stepping them every control_dt: a staircase of targets saws the
    # ZMP within every tick

    def __post_init__(self) -> None:
        check_range("sim.physics_dt", self.physics_dt, 0.0005, 0.005, unit="s")
        check_range("sim.control_dt", self.control_dt, self.physics_dt, 0.05, unit="s")
        check_range("sim.duration", self.duration, 0.0, 3600.0, lo_open=True, unit="s")
        ratio = self.control_dt / self.physics_dt
        if abs(ratio - round(ratio)) > 1e-9:
            raise ConfigError(
                f"sim.control_dt = {self.control_dt} s must be a whole multiple of sim.physics_dt = {self.physics_dt} s"
            )

    @property
    def substeps(self) -> int:
        return round(self.control_dt / self.physics_dt)

    @property
    def ticks(self) -> int:
        return math.floor(self.duration / self.control_dt + 1e-9)


@dataclass
class LoopResult:
    status: str  # "ok", "fell" or "diverged"
    reason: str  # why the run ended early ("" when it ran to the end)
    t_end: float  # [s]
    columns: dict[str, np.ndarray] = field(default_factory=dict)  # one value per control tick
    # what the controller's foot force and orientation readings were made of (walker.sim.mujoco_sensors.sensing):
    # a run summary states it, e.g. that a robot without foot force sensors was given contact forces
    sensing: dict[str, str] = field(default_factory=dict)


class _Recorder:
    """Preallocated per-tick columns; controller ``info`` keys become columns on the first tick.

    A row is the loop's own values (their keys ``head_keys``, the same every tick) and the controller's info. Rows
    with the same keys in the same order as the row before (every tick of a run, in practice) are kept as
    value tuples and written into the columns in one go when the keys change or at :meth:`finish` (one numpy
    conversion instead of a store per value and tick; the same float64 values).
    """

    def __init__(self, n: int, head_keys: tuple[str, ...] = ()) -> None:
        self.n = n
        self.i = 0
        self.cols: dict[str, np.ndarray] = {}
        self._keys: tuple[str, ...] = ()  # keys of the pending rows
        self._pending: list[tuple[float, ...]] = []
        self._first = 0  # row index of the first pending row
        self._head_keys = head_keys  # the keys of add's head values
        self._info_keys: tuple[str, ...] | None = None  # the info keys of the row before
        self._merged: tuple[str, ...] = ()  # and that row's keys

    def add(self, head: tuple[float, ...], info: dict[str, float]) -> None:
        """Add the row ``dict(zip(head_keys, head)) | info``, without building it: the row is kept as the tuple
        of the head values and the info values, its keys joined once while the info keys stay those of the row
        before. An info key that repeats a head key is in the row twice; :meth:`_flush` stores the keys' values
        in order, so the info value ends up in the head key's column, as in the dict."""
        info_keys = tuple(info)
        if info_keys != self._info_keys:
            self._info_keys = info_keys
            self._merged = self._head_keys + info_keys
        keys = self._merged
        if keys is not self._keys:  # the same tuple object while the keys stay
            self._flush()
            self._keys = keys
        self._pending.append(head + tuple(info.values()))
        self.i += 1

    def _flush(self) -> None:
        if not self._pending:
            self._first = self.i
            return
        if not self.cols:
            self.cols = {k: np.full(self.n, np.nan) for k in self._keys}
        block = np.array(self._pending, dtype=float).reshape(len(self._pending), len(self._keys))
        rows = slice(self._first, self._first + len(self._pending))
        for j, k in enumerate(self._keys):
            col = self.cols.get(k)
            if col is None:  # a signal that appeared later: NaN before it
                col = self.cols[k] = np.full(self.n, np.nan)
            col[rows] = block[:, j]
        self._pending = []
        self._first = self.i

    def finish(self) -> dict[str, np.ndarray]:
        self._flush()
        return {k: v[: self.i].copy() for k, v in self.cols.items()}


def _actuator_map(model: mujoco.MjModel, joint_names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """For each joint-driven actuator: its id and the index of its joint in ``joint_names``."""
    index = {n: i for i, n in enumerate(joint_names)}
    act_ids, cmd_idx = [], []
    for a in range(model.nu):
        if int(model.actuator_trntype[a]) != int(mujoco.mjtTrn.mjTRN_JOINT):
            continue
        jname = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, int(model.actuator_trnid[a, 0]))
        if jname not in index:
            raise ModelError(
                f"actuator on joint {jname!r} has no target in the controller's command "
                f"(commanded joints: {', '.join(joint_names)})"
            )
        act_ids.append(a)
        cmd_idx.append(index[jname])
    return np.array(act_ids, dtype=int), np.array(cmd_idx, dtype=int)


def run_closed_loop(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    controller: Controller,
    *,
    config: LoopConfig,
    sensor_model: SensorModel,
    seed: int,
    pushes: tuple[Push, ...] = (),
    fall: FallCriteria | None = None,
    progress: Callable[[int], None] | None = None,
    on_tick: Callable[[mujoco.MjData], None] | None = None,
    sensor_map: SensorMap | None = None,
) -> LoopResult:
    """Run ``controller`` on the model from the state in ``data`` for ``config.duration`` seconds.

    The run ends early, with status ``fell`` or ``diverged`` and a reason, instead of raising: a sweep must record
    the outcome and go on. Falls and divergence are checked once per control tick, after its physics steps (a
    divergence in any of them still shows then, :class:`~walker.sim.monitors.DivergenceMonitor`); a diverged run's
    ``t_end`` is the end of the last tick that passed. ``on_tick(data)`` is called after every control tick (e.g. a
    video recorder). ``sensor_map`` names the robot's sensors, soles, feet, root body and floor (default:
    nao_like's; a described robot's from :func:`walker.sim.robot_model.build_mujoco`).
    """
    if abs(model.opt.timestep - config.physics_dt) > 1e-12:
        model.opt.timestep = config.physics_dt
    names = SensorMap() if sensor_map is None else sensor_map
    sensors = MujocoSensors(model, sensor_map=names)
    delayed = DelayedNoisySensors(sensor_model, seed)
    injector = PushInjector(model, pushes)
    falls = FallDetector(
        model, fall or FallCriteria(), torso=names.root_body, feet=names.foot_bodies, floor=names.floor
    )
    divergence = DivergenceMonitor(data)
    l_sole = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, names.sole_sites[0])
    r_sole = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, names.sole_sites[1])
    feet = l_sole >= 0 and r_sole >= 0
    foot_keys = tuple(f"foot_{k}_{c}" for k in ("left", "right") for c in "xyz") if feet else ()
    # a log row: these values, then the controller's info (_Recorder.add)
    rec = _Recorder(
        config.ticks,
        head_keys=(
            "t",
            "com_true_x",
            "com_true_y",
            "com_true_z",
            "zmp_true_x",
            "zmp_true_y",
            "force_left",
            "force_right",
            *foot_keys,
            "push_fx",
            "push_fy",
        ),
    )
    act_map: tuple[np.ndarray, np.ndarray] | None = None
    act_ids: np.ndarray | EllipsisType = Ellipsis
    previous = targets = np.zeros(0)
    ramp = np.zeros((0, 0))
    substeps = config.substeps
    # The ctrl ramp over a tick's substeps is built as one flat array, substep after substep: the actuators'
    # targets gathered once per substep (q_target[ramp_idx]), so that its arithmetic runs over one contiguous
    # array (numpy's broadcast of a column of fractions against a row of targets costs more than the arithmetic;
    # the same numbers). fractions: (sub + 1) / substeps of the way from the last target to this one.
    ramp_idx = fractions = np.zeros(0, dtype=int)
    n_act = 0
    min_advance = (substeps - 0.5) * config.physics_dt  # a tick's steps move time on by substeps * physics_dt
    status, reason = "ok", ""
    t_good = float(data.time)
    # per-tick work in locals: views into data are fixed for its life, bound methods looked up once
    ctrl, interpolate, no_pushes = data.ctrl, config.interpolate_targets, not pushes
    push_active, apply_pushes, clear_pushes = injector.active, injector.apply, injector.clear
    mj_step, mj_step1, mj_step2 = mujoco.mj_step, mujoco.mj_step1, mujoco.mj_step2
    read, push_record, step, truth_values = sensors.read, delayed.push, controller.step, sensors.truth_values
    add_row, check_divergence, check_fall = rec.add, divergence.check, falls.check
    site_xpos = data.site_xpos
    ones: np.ndarray = np.zeros(0)
    no_push = (0.0, 0.0)  # without pushes the injector would return (0, 0): not called
    for tick in range(config.ticks):
        # The control tick's step: sensors of data.time (mj_step1), the controller, its targets into this step.
        mj_step1(model, data)
        command = step(push_record(read(data)))
        q_target = command.q_target
        if len(ones) != len(q_target):
            ones = np.ones(len(q_target))
        if not all_finite(q_target, ones):
            bad = [n for n, v in zip(command.joint_names, q_target, strict=True) if not np.isfinite(v)]
            status = "diverged"
            reason = f"controller returned non-finite targets at t = {data.time:.3f} s for {bad}"
            break
        if act_map is None:
            act_map = _actuator_map(model, command.joint_names)
            ids = act_map[0]
            # ctrl[...] = row: numpy's cheapest whole-array store (a third cheaper than ctrl[:] = row)
            act_ids = Ellipsis if np.array_equal(ids, np.arange(model.nu)) else ids
            n_act = len(ids)
            ramp_idx = np.tile(act_map[1], substeps)
            fractions = np.repeat(np.arange(1, substeps + 1) / substeps, n_act)
            previous = q_target[ramp_idx]
        targets = q_target[ramp_idx]  # a new array (an index array gathers a copy): next tick's previous as is
        ramp = (previous + fractions * (targets - previous)).reshape(substeps, n_act)
        previous = targets
        com, zmp, forces = truth_values(data)
        ctrl[act_ids] = ramp[0] if interpolate else targets[:n_act]
        # the log row's values in the order of the recorder's head_keys
        head = (
            float(data.time),
            *com,
            *zmp,
            *forces,
            *(site_xpos[l_sole].tolist() + site_xpos[r_sole].tolist() if feet else ()),
            *(no_push if no_pushes else apply_pushes(data).tolist()),
        )
        add_row(head, command.info)
        mj_step2(model, data)
        # The tick's other steps. ctrl and xfrc_applied only enter the second half of a step, so without a push to
        # place one mj_step equals mj_step1, setting them, mj_step2 (bit for bit) and saves a call.
        if no_pushes:
            if interpolate:
                for sub in range(1, substeps):
                    ctrl[act_ids] = ramp[sub]
                    mj_step(model, data)
            else:
                for _ in range(1, substeps):
                    mj_step(model, data)
        else:
            for sub in range(1, substeps):
                if push_active(data.time):
                    mj_step1(model, data)  # the push's point needs this step's positions
                    if interpolate:
                        ctrl[act_ids] = ramp[sub]
                    apply_pushes(data)
                    mj_step2(model, data)
                else:
                    if interpolate:
                        ctrl[act_ids] = ramp[sub]
                    clear_pushes(data)  # a push that has just ended
                    mj_step(model, data)
        # Once per tick: a MuJoCo reset leaves its warning counted and time set back to zero, so a divergence in any
        # step of the tick still shows at its end (DivergenceMonitor); the steps after it ran from the reset state.
        problem = check_divergence(data, min_advance)
        if problem:
            status, reason = "diverged", problem
            break
        t_good = float(data.time)
        problem = check_fall(data)
        if problem:
            status, reason = "fell", problem
            break
        if on_tick is not None:
            on_tick(data)
        if progress is not None:
            progress(tick)
    return LoopResult(status=status, reason=reason, t_end=t_good, columns=rec.finish(), sensing=sensors.sensing())
