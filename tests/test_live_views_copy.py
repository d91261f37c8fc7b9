"""Objects that read Pinocchio data through live views stay right when copied (deepcopy and pickle)."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pinocchio as pin

from walker.control.servo_targets import ServoTargets
from walker.estimation.base import FloatingBaseEstimator
from walker.kinematics import IKTarget, WholeBodyIK
from walker.robots import load_robot


def test_copies_take_their_views_from_their_own_data():
    setup = load_robot("nao_like").setup
    kin, fr = setup.kinematics, setup.frames
    ik = WholeBodyIK(kin, setup.ik_config(2), setup.q_stand.copy())
    base = FloatingBaseEstimator(kin, fr.imu, fr.left_sole, fr.right_sole, points=(*fr.left_fsr, *fr.right_fsr))
    ff = ServoTargets(ik, 0.01, None, setup.servo_stiffness, setup.coupled_joints, 1.0, 9.81, 0.26)
    rng = np.random.default_rng(0)
    q = pin.integrate(kin.model, setup.q_stand, rng.normal(scale=0.05, size=kin.model.nv))
    kin.update(q, jacobians=False)
    target = IKTarget(kin.com(), kin.placement(fr.left_sole), kin.placement(fr.right_sole))
    quat = [1.0, 0.0, 0.0, 0.0]
    # the originals take their views (and fill their buffers) before they are copied
    ik.solve(target)
    base.update(q[7:], quat, "left", np.zeros(3))
    ff.torques(q, None, np.zeros(2), np.zeros(2))
    for clone in (copy.deepcopy, lambda x: pickle.loads(pickle.dumps(x))):
        ik2, base2, ff2 = clone(ik), clone(base), clone(ff)
        ik.reset(setup.q_stand)
        ik2.reset(setup.q_stand)
        assert np.array_equal(ik2.solve(target).q, ik.solve(target).q)
        for support in ("left", "right"):
            a, b = base.update(q[7:], quat, support, np.ones(3)), base2.update(q[7:], quat, support, np.ones(3))
            assert np.array_equal(a[0].com, b[0].com) and np.array_equal(a[2], b[2])
        args = (q, "left", np.array([0.01, 0.0]), np.zeros(2))
        assert np.array_equal(ff2.torques(*args), ff.torques(*args))


def test_a_copied_walking_controller_continues_as_the_original_and_keeps_its_stage_on_its_ik():
    from walker.control import WalkingController
    from walker.gait import WalkCommand
    from walker.plant import KinematicPlant, walker_config

    setup = load_robot("nao_like").setup
    plan = setup.plan_walk(WalkCommand(speed_x=0.05, step_duration=1.0), 6.0, t_start=0.2)
    config = walker_config()
    ctrl, plant = WalkingController(setup, plan, config), KinematicPlant(setup, config.control_dt)
    for _ in range(60):
        plant.apply(ctrl.step(plant.record()))
    runs = []
    for c, p in (copy.deepcopy((ctrl, plant)), copy.deepcopy((ctrl, plant)), pickle.loads(pickle.dumps((ctrl, plant)))):
        assert c.body.servo.ik is c.body.ik and c.body.ik.kernel is not ctrl.body.ik.kernel
        targets = []
        for _ in range(60):
            command = c.step(p.record())
            p.apply(command)
            targets.append(command.q_target)
        runs.append(np.array(targets))
    assert np.array_equal(runs[0], runs[1]) and np.array_equal(runs[0], runs[2])
