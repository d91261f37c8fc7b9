"""``walker render``, ``walker view`` and ``walker model-info``: look at a robot model and print its numbers."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from walker.errors import WalkerError


def register(subparsers: argparse._SubParsersAction) -> None:
    render = subparsers.add_parser("render", help="render a model's keyframe headless to a PNG file")
    render.add_argument("--out", type=Path, default=Path("results/model/nao_like.png"), help="PNG file to write")
    render.add_argument("--model", default="nao_like", help="model name or folder (default: %(default)s)")
    render.add_argument("--key", default="stand", help="keyframe to show (default: %(default)s)")
    render.add_argument("--width", type=int, default=1280, help="image width in pixels (default: %(default)s)")
    render.add_argument("--height", type=int, default=640, help="image height in pixels (default: %(default)s)")
    render.set_defaults(func=_render)

    view = subparsers.add_parser("view", help="open MuJoCo's interactive viewer on a model (needs a display)")
    view.add_argument("--model", default="nao_like", help="model name or folder (default: %(default)s)")
    view.add_argument("--key", default="stand", help="keyframe to start from (default: %(default)s)")
    view.set_defaults(func=_view)

    info = subparsers.add_parser(
        "model-info",
        help="print a model's mass, stand CoM and sole frames (MuJoCo and Pinocchio); with --robot, check a robot "
        "description and print what it found",
    )
    info.add_argument("--model", default="nao_like", help="model name or folder (default: %(default)s)")
    info.add_argument(
        "--robot",
        default=None,
        metavar="NAME|PATH",
        help="a shipped robot or a robot description (robot.toml, or its folder): check it and print what it found "
        "(docs/robots.md)",
    )
    info.add_argument(
        "--stand-seconds",
        type=float,
        default=10.0,
        help="then hold the stand keyframe this long under the servos and report (default: %(default)s)",
    )
    info.set_defaults(func=_info)


def _render(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")  # must happen before MuJoCo's first import
    import matplotlib.image

    from walker.sim.mujoco_model import load_mujoco
    from walker.sim.render import render_views

    image = render_views(load_mujoco(args.model), key=args.key, width=args.width, height=args.height)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    matplotlib.image.imsave(args.out, image)
    print(f"wrote {args.out} ({image.shape[1]}x{image.shape[0]})")
    return 0


def _view(args: argparse.Namespace) -> int:
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise WalkerError(
            "no display (neither DISPLAY nor WAYLAND_DISPLAY is set): the interactive viewer needs "
            "one; use `walker render --out FILE.png` for a headless picture"
        )
    import mujoco.viewer

    from walker.sim.mujoco_model import keyframe_data, load_mujoco

    model = load_mujoco(args.model)
    mujoco.viewer.launch(model, keyframe_data(model, args.key))
    return 0


def _info(args: argparse.Namespace) -> int:
    if args.robot is not None:
        return _robot_info(args.robot, args.stand_seconds)
    import numpy as np
    import pinocchio as pin

    from walker.model import JointMap, frame_id, load_pinocchio
    from walker.sim.mujoco_model import keyframe_data, load_mujoco

    model = load_mujoco(args.model)
    data = keyframe_data(model, "stand")
    pin_model = load_pinocchio(args.model)
    pin_data = pin_model.createData()
    q = JointMap.from_models(model, pin_model).qpos_to_q(data.qpos)
    com = pin.centerOfMass(pin_model, pin_data, q)
    pin.framesForwardKinematics(pin_model, pin_data, q)
    mass_mj = float(model.body_subtreemass[model.body("torso").id])
    np.set_printoptions(precision=6, suppress=True)
    print(f"model {args.model}: nq {model.nq}, nv {model.nv}, actuators {model.nu}, sensors {model.nsensor}")
    print(f"total mass [kg]: MuJoCo {mass_mj:.6f}, Pinocchio (URDF) {pin_data.mass[0]:.6f}")
    print(f"stand CoM [m] (world, soles on z = 0): MuJoCo {data.subtree_com[model.body('torso').id]}, Pinocchio {com}")
    for site in ("l_sole", "r_sole"):
        print(
            f"stand {site} [m]: MuJoCo {data.site(site).xpos}, "
            f"Pinocchio {pin_data.oMf[frame_id(pin_model, site)].translation}"
        )
    if args.stand_seconds > 0:
        _hold_stand(model, data, args.stand_seconds)
    return 0


def _hold_stand(model, data, seconds: float) -> None:
    import mujoco
    import numpy as np

    from walker.model import FSR_SITES
    from walker.sim.mujoco_model import sensor_value

    torso = model.body("torso").id
    com0 = data.subtree_com[torso].copy()
    drift = 0.0
    for _ in range(round(seconds / model.opt.timestep)):
        mujoco.mj_step(model, data)
        drift = max(drift, float(np.linalg.norm(data.subtree_com[torso] - com0)))
    mujoco.mj_forward(model, data)
    weight = float(model.body_subtreemass[torso]) * -model.opt.gravity[2]
    fsr = np.array([sensor_value(model, data, name)[0] for name in FSR_SITES])
    feet = [-sensor_value(model, data, f"{side}_foot_contact")[3] for side in "lr"]
    print(f"after {seconds:g} s held by the servos: CoM {data.subtree_com[torso]}, max CoM drift {1000 * drift:.2f} mm")
    print(f"FSRs [N] {dict(zip(FSR_SITES, fsr.round(2).tolist(), strict=True))}")
    print(
        f"FSR sum {fsr.sum():.3f} N = {100 * fsr.sum() / weight:.2f} % of m g ({weight:.3f} N); "
        f"foot contact sensors {feet[0]:.3f} N + {feet[1]:.3f} N"
    )


def _robot_info(name: str, stand_seconds: float) -> int:
    """``model-info --robot``: check a description (every problem raises one DescriptionError, rc 2) and print
    what was found and derived."""
    import numpy as np

    from walker.robots import load_robot, robot_path
    from walker.robots.derive import gains_summary
    from walker.robots.description import LEG_ROLES
    from walker.sim.robot_model import agreement, build_mujoco

    robot = load_robot(robot_path(name, "--robot"))
    desc, ext, setup = robot.description, robot.extras, robot.setup
    mj = build_mujoco(desc)
    model = mj.model
    geo = ext.geometry
    kind = "URDF, through MuJoCo's URDF importer" if mj.kind == "urdf" else "MJCF"
    print(f"robot {desc.name} ({desc.source}){': ' + desc.description if desc.description else ''}")
    print(f"model file: {desc.model_path} ({kind}); Pinocchio from {desc.pinocchio_path.name}")
    print(
        f"MuJoCo: nq {model.nq}, nv {model.nv}, {model.nu} actuators, {model.nsensor} sensors, timestep "
        f"{model.opt.timestep:g} s; Pinocchio: {setup.kinematics.n_joints} joints, free flyer {ext.root_body!r}"
    )
    print("added to the model file:" + ("" if mj.added else " nothing"))
    for line in mj.added:
        print(f"  + {line}")
    print(f"mass [kg]: MuJoCo {float(model.body_subtreemass[0]):.6f}, Pinocchio {geo.mass:.6f}")
    com = setup.com()
    print(f"CoM at the stand [m]: ({com[0]:.4f}, {com[1]:.4f}, {com[2]:.4f}), {geo.com_height:.4f} above the soles")
    print(
        f"sole: {desc.feet.length:g} x {desc.feet.width:g} m, centre ({desc.feet.offset[0]:g}, "
        f"{desc.feet.offset[1]:g}) m (forward, outward) in the sole frames {desc.feet.left.sole.name!r} / "
        f"{desc.feet.right.sole.name!r}, {geo.stance_width:.3f} m apart; leg length {geo.leg_length:.3f} m"
    )
    print("leg joints (left / right):")
    for role in LEG_ROLES:
        print(f"  {role:<12} {getattr(desc.legs.left, role)} / {getattr(desc.legs.right, role)}")
    coupled = ", ".join(f"{a} -> {b}" for a, b in setup.coupled_joints) or "none"
    print(f"coupled joints (driver -> follower): {coupled}; held joints: {len(setup.held_joints)}")
    imu = desc.sensors.imu
    orientation = (
        f"orientation {imu.quaternion!r}"
        if imu.orientation
        else "no orientation sensor: orientation fused from accelerometer and gyro (walker.sim.imu_fusion)"
    )
    print(
        f"sensors: joint position and velocity per joint; IMU at {imu.frame.name!r}: gyro {imu.gyro!r}, "
        f"accelerometer {imu.accelerometer!r}, {orientation}"
    )
    feet = desc.sensors.feet
    if feet.kind == "touch":
        print(
            f"  feet: FSR-like touch sensors {list(feet.left)} / {list(feet.right)}, readings at the "
            f"{'sole rectangle corners' if feet.load_points == 'corners' else 'sites'}"
        )
    elif feet.kind == "force_torque":
        print(f"  feet: a force-torque sensor per sole {list(feet.left)} / {list(feet.right)}, as four corner readings")
    else:
        print(
            "  feet: no force sensors: the walk falls back to contact forces at the soles (contact sensors "
            f"{list(feet.contact)}), as four corner readings; its summary says so"
        )
    print(f"actuators ({desc.actuators.source}): {model.nu} position servos")
    by_group: dict[int, list[int]] = {}
    for i, name in enumerate(setup.kinematics.joint_names):
        groups = desc.actuators.servo_of(name)
        if groups and setup.servo_stiffness is not None and setup.servo_stiffness[i] > 0:
            by_group.setdefault(groups[0], []).append(i)
    for g, idx in sorted(by_group.items()):
        kp = setup.servo_stiffness[idx] if setup.servo_stiffness is not None else np.zeros(0)
        kv = setup.servo_damping[idx] if setup.servo_damping is not None else np.zeros(0)
        print(
            f"  group {g} ({', '.join(desc.actuators.servo[g].joints)}): {len(idx)} joints, kp {kp.min():.4g}-"
            f"{kp.max():.4g} N m/rad, kv {kv.min():.4g}-{kv.max():.4g} N m s/rad"
        )
    p = desc.physics
    print(
        f"physics: timestep {p.timestep:g} s, {p.integrator}, noslip_iterations {p.noslip_iterations}, "
        f"friction {p.friction:g}"
    )
    print(
        f"gait: {desc.gait.speed:g} m/s, {desc.gait.step_duration:g} s steps, double support "
        f"{desc.gait.double_support:g}"
    )
    st = ext.settings
    gains = gains_summary(st, gravity=p.gravity)
    print("derived walker settings (docs/robots.md; [walker] in the description overrides):")
    print(
        f"  com_height {st.com_height:.4f} m, control_dt {st.control_dt:g} s, horizon {int(st.horizon)} frames "
        f"(preview gains inside: {100 * gains['preview_share']:.2f} %, G_I {gains['G_I']:.4g}, loop radius "
        f"{gains['preview_radius']:.4f}, observer radius {gains['observer_radius']:.4f})"
    )
    print(
        f"  step_height {st.step_height:.4f} m, ZMP path {st.zmp_heel:.4f} .. {st.zmp_toe:.4f} m, inward "
        f"{st.zmp_inward:.4f} m, full from strides of {st.zmp_path_stride:.4f} m"
    )
    print(
        f"  foot_mass {st.foot_mass:.3f} kg at {st.foot_mass_height:.4f} m, IK weights torso {st.weight_torso:.3g} "
        f"posture {st.weight_posture:.3g}, fall below {st.min_torso_height:.3f} m or beyond "
        f"{np.degrees(st.max_tilt):.0f} deg"
    )
    free = geo.ik_free_directions
    print(
        f"  IK: {free} free direction{'s' if free != 1 else ''} at the stand (the pelvis's turn between the soles)"
        if free
        else "  IK: no free direction at the stand",
        "; warm start " + ("extrapolated from its last two solutions" if st.ik_extrapolate else "its last solution"),
        sep="",
    )
    limits = ", ".join(f"{k} {v:.3g}" for k, v in ext.limits.items())
    print(f"  step limits: {limits}")
    worst, frames = agreement(model, robot.pinocchio.model, configurations=3)
    print(
        f"MuJoCo vs Pinocchio ({len(frames)} frames, stand + 3 random configurations): frames "
        f"{worst['frame_position']:.1e} m / {worst['frame_rotation']:.1e} rad, CoM {worst['com']:.1e} m, masses "
        f"{max(worst['mass'], worst['body_mass']):.1e} kg, body inertias {worst['body_inertia']:.1e} kg m^2"
    )
    if stand_seconds > 0:
        _hold_robot(mj, stand_seconds)
    return 0


def _hold_robot(mj, seconds: float) -> None:
    """Hold the stand keyframe under the servos alone and report the CoM drift, the floor contacts and the feet's
    force readings against m g."""
    import mujoco
    import numpy as np

    from walker.sim.mujoco_sensors import MujocoSensors

    model = mj.model
    data = mj.stand_data()
    sensors = MujocoSensors(model, sensor_map=mj.sensor_map)
    root = model.body(mj.sensor_map.root_body).id
    floor = model.geom(mj.sensor_map.floor).id
    soles = {
        g for g in range(model.ngeom) if model.geom(g).name.endswith("_box") or model.geom(g).name.endswith("sole")
    }
    com0 = data.subtree_com[root].copy()
    drift = 0.0
    others: set[str] = set()
    for _ in range(round(seconds / model.opt.timestep)):
        mujoco.mj_step(model, data)
        drift = max(drift, float(np.linalg.norm(data.subtree_com[root] - com0)))
        for g1, g2 in data.contact.geom[: data.ncon].tolist():
            other = g2 if g1 == floor else g1 if g2 == floor else None
            if other is not None and other not in soles:
                others.add(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(model.geom_bodyid[other])))
    mujoco.mj_step1(model, data)
    record = sensors.read(data)
    weight = float(model.body_subtreemass[root]) * -model.opt.gravity[2]
    total = float(record.fsr_left.sum() + record.fsr_right.sum())
    print(f"after {seconds:g} s held by the servos: CoM {data.subtree_com[root]}, max CoM drift {1000 * drift:.2f} mm")
    print(f"floor contacts: {'the soles only' if not others else 'also ' + ', '.join(sorted(others))}")
    print(
        f"foot force readings {total:.3f} N = {100 * total / weight:.2f} % of m g ({weight:.3f} N) "
        f"[{sensors.sensing()['foot_force']}]"
    )
