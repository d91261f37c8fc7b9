"""Servo-compliance feedforward: the joint torques the planned motion needs, divided by the servo stiffness.

A position servo delivers ``tau = kp (q_target - q) - kv dq``. Holding a load ``tau`` it therefore settles at
``q = q_target - tau / kp``: the Nao's legs (kp = stall torque / 0.1 rad) sag by up to a degree per joint under
the body weight, the CoM height drops by ~7 mm during a walk, and in single support the stance hip and ankle
roll joints give way laterally, the body tilts towards the swing foot and the swing foot scuffs the ground
before its touch-down. Sending ``q_target = q_ik + tau / kp`` instead puts the joints where the IK wants them.

The torque is the quasi-static inverse dynamics of the IK configuration q with the contact wrenches the plan
expects (no joint accelerations: the swing and CoM accelerations are small next to gravity for the Nao):

    tau = g(q) - sum_i J_i(q)^T w_i                                                   (joint rows of)

where g is the generalised gravity (Pinocchio ``computeGeneralizedGravity``), J_i the sole frame Jacobian
(LOCAL_WORLD_ALIGNED, origin at the sole frame) and w_i = (f_i, (r_i - o_i) x f_i) the ground wrench on foot i:
a force f_i acting at its centre of pressure r_i. The total ground force is the LIPM's, f = m (omega^2 (c - p),
g) with omega^2 = g / z_c, at the LIPM ZMP p. In single support the support foot takes all of it at p; in double
support p is split between the feet by its projection on the segment between the sole frames (load share
alpha for the left foot), each foot's centre of pressure being its sole origin plus the part of p off that
segment. For a joint pair driven by one motor (the Nao's HipYawPitch) the motor holds both torques.

The stiffness ``kp`` of each joint comes from the robot's model spec (:class:`RobotSetup`), never from the
simulator.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from walker.errors import ConfigError
from walker.kinematics.robot import RobotKinematics


def split_between_feet(p: np.ndarray, o_left: np.ndarray, o_right: np.ndarray) -> tuple[float, np.ndarray]:
    """A ground force at ``p`` (2,) shared by two feet at ``o_left``, ``o_right`` (2,) [m]: the left foot's share
    alpha, by where ``p`` lies along the segment between them (clipped to [0, 1]; 1/2 for coincident feet), and
    the offset (2,) of ``p`` from the shares' weighted point, which each foot's share keeps from its own point
    (so the total acts at ``p``)."""
    seg = o_left - o_right
    n2 = float(seg @ seg)
    alpha = 0.5 if n2 < 1e-12 else float(np.clip((p - o_right) @ seg / n2, 0.0, 1.0))
    return alpha, p - (alpha * o_left + (1.0 - alpha) * o_right)


class ComplianceFeedforward:
    """Joint-target offsets tau / kp for a configuration and the expected ground reaction (module docstring).

    Args:
        robot: the robot's kinematics (a private Pinocchio data is used; the robot's own is at most read, see
            ``placed`` of :meth:`generalized`).
        stiffness: [N m/rad] (n_joints,) servo stiffness per joint in ``robot.joint_names`` order; 0 for a joint
            without its own motor (driven through ``coupled_joints``).
        left_sole, right_sole: sole frame names.
        coupled_joints: (driver, follower) pairs: the driver's motor holds the follower's torque too.
    """

    def __init__(
        self,
        robot: RobotKinematics,
        stiffness: np.ndarray,
        left_sole: str,
        right_sole: str,
        coupled_joints: tuple[tuple[str, str], ...] = (),
    ) -> None:
        kp = np.asarray(stiffness, dtype=float)
        if kp.shape != (robot.n_joints,):
            raise ConfigError(
                f"servo stiffness has shape {kp.shape}; expected ({robot.n_joints},) in the order "
                f"of RobotKinematics.joint_names"
            )
        if np.any(kp < 0.0) or not np.all(np.isfinite(kp)):
            raise ConfigError(f"servo stiffness must be finite and >= 0 N m/rad, got {kp.tolist()}")
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.sole = {"left": robot.frame_id(left_sole), "right": robot.frame_id(right_sole)}
        self.pairs = [(robot.joint_index(a), robot.joint_index(b)) for a, b in coupled_joints]
        for a, b in self.pairs:
            if kp[a] <= 0.0:
                raise ConfigError(f"coupled joint driver {robot.joint_names[a]!r} needs a servo stiffness > 0")
            kp[b] = 0.0
        self.inv_kp = np.divide(1.0, kp, out=np.zeros_like(kp), where=kp > 0.0)
        self.mass = robot.mass
        self._gravity = np.array(robot.model.gravity.linear)
        self._zero = np.zeros(robot.model.nv)
        self._fext = pin.StdVec_Force()  # per joint, in the joint's frame; zero but where a foot is loaded
        for _ in range(robot.model.njoints):
            self._fext.append(pin.Force.Zero())
        self._loaded: list[int] = []  # joints whose entry of _fext is set
        # each sole frame's parent joint and placement in it (Model.frames copies a frame on every access)
        frames = robot.model.frames
        self._views_of: object = None  # the Pinocchio data of self._live
        self._live: tuple = ()
        self._sole_frames = {
            side: (int(frames[fid].parentJoint), frames[fid].placement) for side, fid in self.sole.items()
        }

    def __getstate__(self) -> dict:
        # the live views belong to this object's Pinocchio data: a copy (deepcopy, pickle) takes them anew
        state = self.__dict__.copy()
        state["_views_of"], state["_live"] = None, ()
        return state

    def wrenches(
        self, q_sole: dict[str, np.ndarray], support: str | None, zmp: np.ndarray, force: np.ndarray
    ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Ground force and centre of pressure per loaded foot: side -> (f (3,), r (3,))."""
        if support is not None:
            return {support: (force, np.array([zmp[0], zmp[1], q_sole[support][2]]))}
        o_l, o_r = q_sole["left"], q_sole["right"]
        alpha, off = split_between_feet(np.array([zmp[0], zmp[1]], dtype=float), o_l[:2], o_r[:2])
        off_x, off_y = float(off[0]), float(off[1])
        out = {}
        for side, share, o in (("left", alpha, o_l), ("right", 1.0 - alpha, o_r)):
            if share > 0.0:
                out[side] = (share * force, np.array([o[0] + off_x, o[1] + off_y, o[2]]))
        return out

    def torques(
        self,
        q: np.ndarray,
        support: str | None,
        zmp: np.ndarray,
        com: np.ndarray,
        gravity: float,
        com_height: float,
        placed: pin.Data | None = None,
    ) -> np.ndarray:
        """Joint torques [N m] (n_joints,): the joint rows of :meth:`generalized`, which takes the same arguments."""
        return self.generalized(q, support, zmp, com, gravity, com_height, placed)[6:]

    def generalized(
        self,
        q: np.ndarray,
        support: str | None,
        zmp: np.ndarray,
        com: np.ndarray,
        gravity: float,
        com_height: float,
        placed: pin.Data | None = None,
    ) -> np.ndarray:
        """Generalised forces (nv,) g(q) - sum J_i^T w_i holding ``q`` against gravity and the ground reaction.

        The first six (free-flyer) rows are the unbalanced wrench on the base: zero when the ground force and
        its point balance gravity at the configuration's CoM (a consistency check of the signs).

        Args:
            q: full configuration (IK solution).
            support: the only foot on the ground, or None in double support.
            zmp: [m] (2,) LIPM ZMP (where the total ground force acts).
            com: [m] (2,) LIPM CoM, for the horizontal force m omega^2 (c - p).
            gravity: [m/s^2]; com_height: [m] LIPM height.
            placed: optional Pinocchio data of the robot's model whose joint and frame placements are those of
                ``q`` already (the IK's right after it solved for ``q``): only read, instead of a forward pass
                of this object's own (the same placements: Pinocchio computes them by the same products). Or
                the native IK's kernel (:attr:`WholeBodyIK.kernel`) right after it solved for ``q``: the torques
                are then its static forces on its kinematics of ``q``.
        """
        if placed is not None and not isinstance(placed, pin.Data):
            return self._generalized_native(placed, support, zmp, com, gravity, com_height)
        m, d = self.model, self.data
        # One recursive Newton-Euler pass with the ground wrenches as external forces (Pinocchio subtracts
        # J^T f_ext): the same torques as g(q) - sum J_i^T w_i without building any Jacobian.
        if placed is None:
            pin.forwardKinematics(m, d, q)
            placed = d
        zx, zy = float(zmp[0]), float(zmp[1])
        force = self._ground_force(zmp, com, gravity, com_height)
        # oMf = oMi[parent] * placement, the same SE3 product as oMi[parent].act(placement)
        # the sole origins and joint placements as live views into `placed` (Pinocchio's bindings share its memory)
        if self._views_of is not placed:
            oMf, oMi = placed.oMf, placed.oMi
            self._live = tuple(
                (fid, oMf[fid].translation, oMi[self._sole_frames[side][0]])
                for side, fid in (("left", self.sole["left"]), ("right", self.sole["right"]))
            )
            self._views_of = placed
        (fid_l, o_l, oMi_l), (fid_r, o_r, oMi_r) = self._live
        if placed is d:
            pin.updateFramePlacement(m, d, fid_l)
            pin.updateFramePlacement(m, d, fid_r)
        fext = self._fext
        for joint in self._loaded:
            fext[joint].setZero()
        self._loaded = []
        for side, (f, r) in self._wrenches_fast(o_l, o_r, support, zx, zy, force):
            joint = self._sole_frames[side][0]
            # the wrench in the world frame about the world origin, then in the joint's local frame
            fx, fy, fz = f
            rx, ry, rz = r
            moment = np.array([ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx])  # r x f
            fext[joint] = (oMi_l if side == "left" else oMi_r).actInv(pin.Force(np.array(f), moment))
            self._loaded.append(joint)
        return pin.rnea(m, d, q, self._zero, self._zero, fext).copy()

    def _ground_force(self, zmp: np.ndarray, com: np.ndarray, gravity: float, com_height: float) -> list[float]:
        """The LIPM's ground force m (omega^2 (c - p), g)."""
        w2 = gravity / com_height
        mass = self.mass
        zx, zy = float(zmp[0]), float(zmp[1])
        return [mass * (w2 * (float(com[0]) - zx)), mass * (w2 * (float(com[1]) - zy)), mass * gravity]

    def _generalized_native(
        self, kernel: Any, support: str | None, zmp: np.ndarray, com: np.ndarray, gravity: float, com_height: float
    ) -> np.ndarray:
        """:meth:`generalized` on a native kernel's kinematics (walker.kinematics.native): g(q) - sum J^T f with
        each foot's force at its centre of pressure, the feet's shares as :meth:`wrenches` has them, and the ground
        force as :meth:`_ground_force` has it (the kernel computes it, by the same products)."""
        code = 0 if support is None else (1 if support == "left" else 2)
        return kernel.ground_static_forces(
            self._gravity, self.sole["left"], self.sole["right"], code, zmp, com, gravity, com_height, self.mass
        )

    def native_servo_targets(
        self, lag_gain: np.ndarray | None, dt: float, share: float, gravity: float, com_height: float
    ) -> Any:
        """The compiled servo-target stage on this feedforward's robot (native/servo.hpp, used by
        :class:`walker.control.servo_targets.ServoTargets`): ``lag_gain`` [s] (n_joints,) or None, the control
        period ``dt`` [s], the share of the feedforward, the LIPM's ``gravity`` and ``com_height``."""
        from walker.kinematics import native

        return native.load().ServoTargets(
            [] if lag_gain is None else np.asarray(lag_gain, dtype=float).tolist(),
            dt,
            self.inv_kp.tolist(),
            self.pairs,
            share,
            self._gravity.tolist(),
            self.sole["left"],
            self.sole["right"],
            gravity,
            com_height,
            self.mass,
        )

    @staticmethod
    def _wrenches_fast(
        o_l: np.ndarray, o_r: np.ndarray, support: str | None, zx: float, zy: float, force: list[float]
    ) -> list[tuple[str, tuple[list[float], list[float]]]]:
        """:meth:`wrenches` (:func:`split_between_feet`) in floats, bit for bit: (side, (f, r)) pairs in its order,
        the products and sums elementwise as numpy's, the two dot products still numpy's (their rounding is BLAS's)."""
        if support is not None:
            o = o_l if support == "left" else o_r
            return [(support, (force, [zx, zy, float(o[2])]))]
        lx, ly, lz = o_l.tolist()
        rx, ry, rz = o_r.tolist()
        seg = np.array([lx - rx, ly - ry])
        n2 = float(seg @ seg)
        alpha = 0.5 if n2 < 1e-12 else min(max(float(np.array([zx - rx, zy - ry]) @ seg / n2), 0.0), 1.0)
        beta = 1.0 - alpha
        off_x, off_y = zx - (alpha * lx + beta * rx), zy - (alpha * ly + beta * ry)
        out = []
        for side, share, (ox, oy, oz) in (("left", alpha, (lx, ly, lz)), ("right", beta, (rx, ry, rz))):
            if share > 0.0:
                out.append((side, ([share * v for v in force], [ox + off_x, oy + off_y, oz])))
        return out

    def offsets(self, tau: np.ndarray) -> np.ndarray:
        """Target offsets tau / kp [rad]; a coupled pair's torques both go to the driver's target."""
        t = np.array(tau, dtype=float)
        for a, b in self.pairs:
            t[a] += t[b]
            t[b] = 0.0
        out = t * self.inv_kp
        for a, b in self.pairs:
            out[b] = out[a]  # keeps the command consistent with the coupling (the follower has no motor)
        return out
