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
        "model-info", help="print a model's mass, stand CoM and sole frames (MuJoCo and Pinocchio)"
    )
    info.add_argument("--model", default="nao_like", help="model name or folder (default: %(default)s)")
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
