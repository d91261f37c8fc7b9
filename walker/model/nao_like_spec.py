"""The numbers that define the ``nao_like`` robot, each with its source: the single source of truth.

``walker.model.generate`` writes the MJCF and the URDF from these tables, so the two formats cannot disagree. The
source keys (URDF5, ALD-links33, DS6, ...) are those of ``shared/reference/nao-parameters.md`` and are repeated in
the model card ``models/nao_like/README.md``.

Frames (Aldebaran convention): x forward, y left, z up. Every link frame sits at the joint that moves the link and
is parallel to the torso frame at q = 0 (URDF5 style), so joint origins are pure translations and all axes are
given in torso coordinates. Inertia tensors are about the link's centre of mass, axes parallel to the link frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from walker.errors import check_range

Vec3 = tuple[float, float, float]

SQRT1_2 = math.sqrt(0.5)

# ALD-links33 / URDF5 lengths [m]
NECK_OFFSET_Z = 0.1265
SHOULDER_OFFSET_Y = 0.098
SHOULDER_OFFSET_Z = 0.100
UPPER_ARM_LENGTH = 0.105
ELBOW_OFFSET_Y = 0.015
LOWER_ARM_LENGTH = 0.05595
HIP_OFFSET_Y = 0.050
HIP_OFFSET_Z = 0.085
THIGH_LENGTH = 0.100
TIBIA_LENGTH = 0.1029
# AnkleRoll axis -> sole plane. 45.19 mm (Aldebaran doc V3.3+, URDF6 Sole frame, B-Human, Nao Devils, HULKs) rather
# than URDF5's 45.11 mm; used for the sole box bottom, the sole frames and the FSR sites alike.
FOOT_HEIGHT = 0.04519


@dataclass(frozen=True)
class Motor:
    """A servo class: DC motor behind a gear train (DS6 motor data, ALD-motors32 / URDF5 gear ratios).

    Joint-level stall torque and no-load speed are motor values times / divided by the gear ratio (gearbox
    efficiency is not published, so it is not included).
    """

    name: str
    motor_type: str  # DS6 motor make
    stall_torque_motor: float  # [N m] at the motor shaft
    no_load_rpm: float  # [rev/min] at the motor shaft
    gear_ratio: float  # [-]
    rotor_inertia: float  # [kg m^2] ESTIMATE for the motor's size class (no public figure), see the model card

    @property
    def stall_torque(self) -> float:  # [N m] at the joint
        return self.stall_torque_motor * self.gear_ratio

    @property
    def no_load_speed(self) -> float:  # [rad/s] at the joint
        return self.no_load_rpm * 2.0 * math.pi / 60.0 / self.gear_ratio

    @property
    def back_emf_damping(self) -> float:  # [N m s/rad]: slope of the DC motor's torque-speed line
        return self.stall_torque / self.no_load_speed

    @property
    def armature(self) -> float:  # [kg m^2] rotor inertia reflected through the gears
        return self.rotor_inertia * self.gear_ratio**2


# DS6 (NAO6 datasheet): type 1/5 22NT 65 mN m stall, 8700 rpm; type 3 16GT 14.3 mN m, 10700 rpm;
# type 4 DCX 16S 22.4 mN m, 11400 rpm; type 2 17N 9.4 mN m, 8400 rpm. Gear ratios: ALD-motors32, URDF5, DS6.
MOTORS: dict[str, Motor] = {
    m.name: m
    for m in (
        Motor("leg_roll", "22NT82213P (type 1)", 0.065, 8700.0, 201.3, 1.0e-7),
        Motor("leg_pitch", "22NT Z20 (type 5)", 0.065, 8700.0, 130.85, 1.0e-7),
        Motor("head_arm_150", "16GT83210E (type 3)", 0.0143, 10700.0, 150.27, 0.3e-7),
        Motor("head_arm_173", "16GT83210E (type 3)", 0.0143, 10700.0, 173.22, 0.3e-7),
        Motor("shoulder_pitch", "DCX 16S (type 4)", 0.0224, 11400.0, 150.27, 0.4e-7),
        Motor("wrist", "17N88208E (type 2)", 0.0094, 8400.0, 50.61, 0.3e-7),
    )
}

# Servo model: a position controller that commands the full stall torque at this error, i.e. kp = stall / error.
SERVO_SATURATION_ERROR = 0.1  # [rad]
# Passive viscous friction of the gear train as a fraction of the back-EMF damping (estimate, see the card).
GEAR_DAMPING_FRACTION = 0.1


@dataclass(frozen=True)
class Joint:
    name: str
    axis: Vec3  # unit vector, torso frame at q = 0
    lower: float  # [rad]
    upper: float  # [rad]
    motor: str  # key of MOTORS
    actuated: bool = True  # False only for RHipYawPitch (driven by the LHipYawPitch motor through an equality)


@dataclass(frozen=True)
class Inertial:
    mass: float  # [kg]
    com: Vec3  # [m] in the link frame
    inertia: tuple[float, float, float, float, float, float]  # [kg m^2] Ixx Iyy Izz Ixy Ixz Iyz about the CoM


@dataclass(frozen=True)
class Geom:
    """A primitive collision/visual shape; ``size`` follows MuJoCo (half-extents for a box, radius for a sphere)."""

    name: str
    kind: str  # "box" | "sphere"
    size: tuple[float, ...]  # [m]
    pos: Vec3  # [m] in the link frame
    group: str  # "body" (floor only), "left_leg" / "right_leg" (floor and the other leg)


@dataclass(frozen=True)
class Link:
    name: str
    parent: str | None
    origin: Vec3  # [m] joint position in the parent link frame
    joint: Joint | None
    inertial: Inertial
    geoms: tuple[Geom, ...] = ()
    rgba: tuple[float, float, float, float] = (0.85, 0.85, 0.88, 1.0)


@dataclass(frozen=True)
class Site:
    """A frame fixed to a link (MJCF site, URDF fixed joint + massless link); ``size`` is the MJCF site box."""

    name: str
    link: str
    pos: Vec3  # [m] in the link frame
    size: Vec3  # [m] half-extents of the site box (touch-sensor volume for the FSRs)


X_AXIS: Vec3 = (1.0, 0.0, 0.0)
Y_AXIS: Vec3 = (0.0, 1.0, 0.0)
Z_AXIS: Vec3 = (0.0, 0.0, 1.0)

# URDF5 joint limits [rad] (both sides as written in URDF5; the Aldebaran docs give slightly different right-leg
# limits, see the model card). Axes: URDF5 (HipYawPitch exactly 1/sqrt(2) instead of URDF5's 0.707106).
_JOINTS = [
    Joint("HeadYaw", Z_AXIS, -2.08567, 2.08567, "head_arm_150"),
    Joint("HeadPitch", Y_AXIS, -0.67195, 0.51487, "head_arm_173"),
    Joint("LShoulderPitch", Y_AXIS, -2.08567, 2.08567, "shoulder_pitch"),
    Joint("LShoulderRoll", Z_AXIS, -0.31416, 1.32645, "head_arm_173"),
    Joint("LElbowYaw", X_AXIS, -2.08567, 2.08567, "head_arm_150"),
    Joint("LElbowRoll", Z_AXIS, -1.54462, -0.03491, "head_arm_173"),
    Joint("LWristYaw", X_AXIS, -1.82387, 1.82387, "wrist"),
    Joint("RShoulderPitch", Y_AXIS, -2.08567, 2.08567, "shoulder_pitch"),
    Joint("RShoulderRoll", Z_AXIS, -1.32645, 0.31416, "head_arm_173"),
    Joint("RElbowYaw", X_AXIS, -2.08567, 2.08567, "head_arm_150"),
    Joint("RElbowRoll", Z_AXIS, 0.03491, 1.54462, "head_arm_173"),
    Joint("RWristYaw", X_AXIS, -1.82387, 1.82387, "wrist"),
    Joint("LHipYawPitch", (0.0, SQRT1_2, -SQRT1_2), -1.14529, 0.74072, "leg_roll"),
    Joint("LHipRoll", X_AXIS, -0.37944, 0.79046, "leg_roll"),
    Joint("LHipPitch", Y_AXIS, -1.53589, 0.48398, "leg_pitch"),
    Joint("LKneePitch", Y_AXIS, -0.09233, 2.11255, "leg_pitch"),
    Joint("LAnklePitch", Y_AXIS, -1.18944, 0.92258, "leg_pitch"),
    Joint("LAnkleRoll", X_AXIS, -0.39776, 0.76899, "leg_roll"),
    Joint("RHipYawPitch", (0.0, SQRT1_2, SQRT1_2), -1.14529, 0.74072, "leg_roll", actuated=False),
    Joint("RHipRoll", X_AXIS, -0.79046, 0.37944, "leg_roll"),
    Joint("RHipPitch", Y_AXIS, -1.53589, 0.48398, "leg_pitch"),
    Joint("RKneePitch", Y_AXIS, -0.09233, 2.11255, "leg_pitch"),
    Joint("RAnklePitch", Y_AXIS, -1.18630, 0.93201, "leg_pitch"),
    Joint("RAnkleRoll", X_AXIS, -0.76899, 0.39776, "leg_roll"),
]
JOINTS: dict[str, Joint] = {j.name: j for j in _JOINTS}
JOINT_NAMES: tuple[str, ...] = tuple(j.name for j in _JOINTS)
UNACTUATED_JOINTS: dict[str, str] = {
    "RHipYawPitch": "driven by the single HipYawPitch motor of the real Nao: joint equality RHipYawPitch = "
    "LHipYawPitch, actuated through LHipYawPitch",
}

# Geometry: primitive shapes sized like B-Human's SimRobot NaoV6H25 collision geometry (BH), torso box and head
# sphere as there; arm, hip and leg shapes trimmed so that no two shapes overlap in the stand posture.
_SOLE_HALF = (0.0775, 0.0455, 0.015)  # [m] reference section 1.4 "Recommended MJCF sole box"; 30 mm thick as BH
_SOLE_CENTRE_X = 0.0225  # [m] outline-box centre (HULKs LEFT_SOLE_OUTLINE, G17/G18)
_SOLE_CENTRE_Y = 0.0065  # [m] towards the outside of the foot


def _sole_box(side: str) -> Geom:
    s = 1.0 if side == "l" else -1.0
    group = "left_leg" if side == "l" else "right_leg"
    return Geom(
        f"{side}_sole", "box", _SOLE_HALF, (_SOLE_CENTRE_X, s * _SOLE_CENTRE_Y, -FOOT_HEIGHT + _SOLE_HALF[2]), group
    )


def _arm_links(side: str) -> list[Link]:
    s = 1.0 if side == "l" else -1.0
    up = side.upper()
    arm_rgba = (0.85, 0.85, 0.88, 1.0)
    # URDF5 inertials (left from reference section 8.2, right from section 2.1, which lists URDF5's right tensors).
    if side == "l":
        shoulder = Inertial(
            0.09304,
            (-0.00165, -0.02663, 0.00014),
            (1.83025e-5, 1.39005e-5, 2.01862e-5, 2.06011e-6, 1.88776e-9, -3.66592e-7),
        )
        bicep = Inertial(
            0.15777,
            (0.02455, 0.00563, 0.00330),
            (8.71810e-5, 2.74712e-4, 2.41812e-4, -2.53381e-5, -1.42130e-5, 4.71439e-7),
        )
        forearm = Inertial(
            0.07761,
            (0.02556, 0.00281, 0.00076),
            (2.46746e-5, 3.83837e-5, 3.59708e-5, 3.23152e-6, 1.58221e-6, 1.39194e-7),
        )
        wrist = Inertial(
            0.18533,
            (0.03434, -0.00088, 0.00308),
            (6.86477e-5, 1.35756e-4, 1.33228e-4, 1.15465e-7, -2.87254e-6, 2.67539e-6),
        )
    else:
        shoulder = Inertial(
            0.09304,
            (-0.00165, 0.02663, 0.00014),
            (1.8302e-05, 1.3901e-05, 2.0186e-05, -2.0601e-06, 1.8878e-09, 3.6659e-07),
        )
        bicep = Inertial(
            0.15777,
            (0.02455, -0.00563, 0.00330),
            (1.0340e-04, 2.7077e-04, 2.5453e-04, 5.4885e-05, -1.3264e-05, 9.1671e-06),
        )
        forearm = Inertial(
            0.07761,
            (0.02556, -0.00281, 0.00076),
            (2.4733e-05, 3.8472e-05, 3.5932e-05, -3.2418e-06, 9.0645e-07, -1.3880e-07),
        )
        wrist = Inertial(
            0.18533,
            (0.03434, 0.00088, 0.00308),
            (6.8648e-05, 1.3576e-04, 1.3323e-04, 1.1317e-05, -2.8725e-06, 3.6800e-06),
        )
    elbow = Inertial(
        0.06483, (-0.02744, 0.0, -0.00014), (5.59588e-6, 2.66179e-5, 2.76294e-5, 4.21e-9, 2.92241e-7, -1.84e-9)
    )
    return [
        Link(
            f"{side}_shoulder",
            "torso",
            (0.0, s * SHOULDER_OFFSET_Y, SHOULDER_OFFSET_Z),
            JOINTS[f"{up}ShoulderPitch"],
            shoulder,
        ),
        Link(
            f"{side}_bicep",
            f"{side}_shoulder",
            (0.0, 0.0, 0.0),
            JOINTS[f"{up}ShoulderRoll"],
            bicep,
            (Geom(f"{side}_upper_arm", "box", (0.06, 0.025, 0.025), (0.045, s * 0.0075, 0.0), "body"),),
            arm_rgba,
        ),
        Link(
            f"{side}_elbow",
            f"{side}_bicep",
            (UPPER_ARM_LENGTH, s * ELBOW_OFFSET_Y, 0.0),
            JOINTS[f"{up}ElbowYaw"],
            elbow,
        ),
        Link(
            f"{side}_forearm",
            f"{side}_elbow",
            (0.0, 0.0, 0.0),
            JOINTS[f"{up}ElbowRoll"],
            forearm,
            (Geom(f"{side}_lower_arm", "box", (0.0275, 0.0235, 0.0235), (0.03, 0.0, 0.0), "body"),),
            arm_rgba,
        ),
        Link(
            f"{side}_wrist",
            f"{side}_forearm",
            (LOWER_ARM_LENGTH, 0.0, 0.0),
            JOINTS[f"{up}WristYaw"],
            wrist,
            (Geom(f"{side}_hand", "box", (0.04, 0.025, 0.025), (0.04, 0.0, -0.005), "body"),),
            (0.35, 0.35, 0.38, 1.0),
        ),
    ]


def _leg_links(side: str) -> list[Link]:
    s = 1.0 if side == "l" else -1.0
    up = side.upper()
    group = "left_leg" if side == "l" else "right_leg"
    if side == "l":  # URDF5, reference section 8.2
        inertials = [
            Inertial(
                0.06981,
                (-0.00781, -0.01114, 0.02661),
                (2.34070e-5, 4.76355e-5, 4.97021e-5, 1.07922e-6, -1.76003e-6, 2.76058e-6),
            ),
            Inertial(
                0.14053,
                (-0.01549, 0.00029, -0.00515),
                (2.38445e-5, 6.08246e-5, 5.43691e-5, -6.53605e-7, 7.12893e-6, -2.14072e-7),
            ),
            Inertial(
                0.38968,
                (0.00138, 0.00221, -0.05373),
                (5.09844e-4, 4.65358e-4, 3.01098e-4, 2.11296e-6, 5.64129e-5, -7.91029e-6),
            ),
            Inertial(
                0.30142,
                (0.00453, 0.00225, -0.04936),
                (4.46171e-4, 3.88084e-4, 1.85516e-4, 3.70584e-6, -3.09008e-5, 6.01953e-6),
            ),
            Inertial(
                0.13416,
                (0.00045, 0.00029, 0.00685),
                (3.22034e-5, 6.79430e-5, 5.48269e-5, -8.83212e-9, 4.27549e-6, 2.84849e-7),
            ),
            Inertial(
                0.17184,
                (0.02542, 0.00330, -0.03239),
                (8.72911e-5, 3.53024e-4, 4.12846e-4, 8.71925e-6, -2.10563e-6, 3.73459e-7),
            ),
        ]
    else:  # URDF5 right-leg values, reference section 2.1
        inertials = [
            Inertial(
                0.06981,
                (-0.00781, 0.01114, 0.02661),
                (3.1877e-05, 5.1836e-05, 5.3966e-05, -1.0715e-06, -1.7729e-06, -7.0066e-06),
            ),
            Inertial(
                0.14053,
                (-0.01549, -0.00029, -0.00515),
                (2.3848e-05, 6.0824e-05, 5.4373e-05, 6.1209e-07, 7.1023e-06, 2.1239e-07),
            ),
            Inertial(
                0.38968,
                (0.00138, -0.00221, -0.05373),
                (5.1061e-04, 4.6650e-04, 3.0133e-04, -2.0280e-06, 5.6989e-05, 7.0956e-06),
            ),
            Inertial(
                0.30142,
                (0.00453, -0.00225, -0.04936),
                (4.4692e-04, 3.8771e-04, 1.8374e-04, -3.9687e-06, -3.9401e-05, -5.0003e-06),
            ),
            Inertial(
                0.13416,
                (0.00045, -0.00029, 0.00685),
                (3.2202e-05, 6.7988e-05, 5.4875e-05, 4.6832e-08, 4.2882e-06, -2.7109e-07),
            ),
            Inertial(
                0.17184,
                (0.02542, -0.00330, -0.03239),
                (8.7151e-05, 3.5216e-04, 4.1213e-04, -8.5399e-06, -2.3518e-06, -4.8171e-07),
            ),
        ]
    pelvis, hip, thigh, tibia, ankle, foot = inertials
    leg_rgba = (0.85, 0.85, 0.88, 1.0)
    return [
        Link(f"{side}_pelvis", "torso", (0.0, s * HIP_OFFSET_Y, -HIP_OFFSET_Z), JOINTS[f"{up}HipYawPitch"], pelvis),
        Link(
            f"{side}_hip",
            f"{side}_pelvis",
            (0.0, 0.0, 0.0),
            JOINTS[f"{up}HipRoll"],
            hip,
            (Geom(f"{side}_hip", "sphere", (0.04,), (-0.01, 0.0, 0.0), "body"),),
            (0.35, 0.35, 0.38, 1.0),
        ),
        Link(
            f"{side}_thigh",
            f"{side}_hip",
            (0.0, 0.0, 0.0),
            JOINTS[f"{up}HipPitch"],
            thigh,
            (Geom(f"{side}_thigh", "box", (0.035, 0.035, 0.045), (0.0, 0.0, -0.05), group),),
            leg_rgba,
        ),
        Link(
            f"{side}_tibia",
            f"{side}_thigh",
            (0.0, 0.0, -THIGH_LENGTH),
            JOINTS[f"{up}KneePitch"],
            tibia,
            (Geom(f"{side}_tibia", "box", (0.035, 0.035, 0.045), (0.0, 0.0, -0.05), group),),
            leg_rgba,
        ),
        Link(f"{side}_ankle_pitch", f"{side}_tibia", (0.0, 0.0, -TIBIA_LENGTH), JOINTS[f"{up}AnklePitch"], ankle),
        Link(
            f"{side}_foot",
            f"{side}_ankle_pitch",
            (0.0, 0.0, 0.0),
            JOINTS[f"{up}AnkleRoll"],
            foot,
            (_sole_box(side),),
            (0.35, 0.35, 0.38, 1.0),
        ),
    ]


def _links() -> list[Link]:
    torso = Link(
        "torso",
        None,
        (0.0, 0.0, 0.0),
        None,
        Inertial(
            1.04956,
            (-0.00413, 0.0, 0.04342),  # URDF5 = URDF6 (M1)
            (3.08361e-3, 2.88350e-3, 1.59240e-3, 1.43116e-5, -3.30211e-5, -2.70793e-5),
        ),
        (Geom("torso", "box", (0.05, 0.06, 0.095), (0.0, 0.0, 0.02), "body"),),
    )  # BH torso box
    neck = Link(
        "neck",
        "torso",
        (0.0, 0.0, NECK_OFFSET_Z),
        JOINTS["HeadYaw"],
        Inertial(
            0.07842,
            (-0.00001, 0.0, -0.02742),  # URDF5 V5 neck (M2)
            (1.60324e-5, 1.70394e-5, 5.53372e-6, 1.57e-9, 3.16276e-9, -5.295e-8),
        ),
    )
    head = Link(
        "head",
        "neck",
        (0.0, 0.0, 0.0),
        JOINTS["HeadPitch"],
        Inertial(
            0.60533,
            (-0.00112, 0.0, 0.05258),  # URDF5 V4/V5 head (M3)
            (9.57766e-4, 8.16836e-4, 9.84976e-4, 8.78814e-6, 5.33702e-6, -2.99579e-5),
        ),
        (Geom("head", "sphere", (0.062,), (0.0, 0.0, 0.055), "body"),),
    )  # BH head sphere
    return [torso, neck, head, *_arm_links("l"), *_arm_links("r"), *_leg_links("l"), *_leg_links("r")]


LINKS: tuple[Link, ...] = tuple(_links())
LINK_BY_NAME: dict[str, Link] = {link.name: link for link in LINKS}
TOTAL_MASS = 5.30535  # [kg] URDF5 sum of inertials (M15); checked against sum(LINKS) by the tests


def _fsr_sites() -> list[Site]:
    """FSR sites at the ALD-fsr / URDF5 positions (G20, G21), on the sole plane z = -FOOT_HEIGHT.

    MuJoCo's box-on-plane contact puts its (up to) four contact points at the corners of the sole box. Each FSR's
    touch volume is a box centred on the real sensor and reaching just past the sole-box corner of its quadrant,
    so the four corner contacts are split one to one onto the four FSRs (see the model card).
    """
    fsr_xy = {
        "L": {"FL": (0.07025, 0.0299), "FR": (0.07025, -0.0231), "RL": (-0.03025, 0.0299), "RR": (-0.02965, -0.0191)},
        "R": {"FL": (0.07025, 0.0231), "FR": (0.07025, -0.0299), "RL": (-0.03025, 0.0191), "RR": (-0.02965, -0.0299)},
    }
    sites = []
    for side, table in fsr_xy.items():
        sy = 1.0 if side == "L" else -1.0
        x_lo = _SOLE_CENTRE_X - _SOLE_HALF[0]
        x_hi = _SOLE_CENTRE_X + _SOLE_HALF[0]
        y_lo = sy * _SOLE_CENTRE_Y - _SOLE_HALF[1]
        y_hi = sy * _SOLE_CENTRE_Y + _SOLE_HALF[1]
        for key, (x, y) in table.items():
            corner_x = x_hi if key[0] == "F" else x_lo
            corner_y = y_hi if y > 0 else y_lo
            margin = 0.003  # [m] beyond the corner, so soft-contact points just outside still count
            half = (abs(corner_x - x) + margin, abs(corner_y - y) + margin, 0.005)
            sites.append(Site(f"{side}Fsr{key}", f"{side.lower()}_foot", (x, y, -FOOT_HEIGHT), half))
    return sites


def fsr_load_points(side: str) -> tuple[Vec3, Vec3, Vec3, Vec3]:
    """Where the force each FSR of foot ``side`` ("L"/"R") reads acts, in the sole frame, order FL, FR, RL, RR.

    MuJoCo's box-on-plane contact loads the sole box at its corners, and each FSR's touch volume catches the corner
    of its quadrant (:func:`_fsr_sites`), so in this model an FSR reading is the force at that corner, not at the
    sensor's nominal position. A ZMP estimator that weights the corners by the readings recovers the contact
    centre of pressure exactly; weighting the nominal FSR positions gives a contracted image of it.
    """
    sy = 1.0 if side == "L" else -1.0
    x = (_SOLE_CENTRE_X + _SOLE_HALF[0], _SOLE_CENTRE_X - _SOLE_HALF[0])  # front, rear
    y = (sy * _SOLE_CENTRE_Y + _SOLE_HALF[1], sy * _SOLE_CENTRE_Y - _SOLE_HALF[1])  # left, right
    return ((x[0], y[0], 0.0), (x[0], y[1], 0.0), (x[1], y[0], 0.0), (x[1], y[1], 0.0))


SITES: tuple[Site, ...] = (
    Site("imu", "torso", (-0.008, 0.00606, 0.027), (0.005, 0.005, 0.005)),  # accelerometer, URDF5 / URDF6 (G16)
    Site("l_sole", "l_foot", (0.0, 0.0, -FOOT_HEIGHT), (0.005, 0.005, 0.001)),
    Site("r_sole", "r_foot", (0.0, 0.0, -FOOT_HEIGHT), (0.005, 0.005, 0.001)),
    *_fsr_sites(),
)
FSR_SITES: tuple[str, ...] = tuple(s.name for s in SITES if "Fsr" in s.name)

FRICTION = 0.7  # [-] sole-floor Coulomb friction, BHdim soleFriction (C15)

TIMESTEP = 0.001  # [s] MuJoCo step (implicitfast), the walker's default (walker.experiments.scenario.SimConfig)
# MuJoCo's soft contacts let a loaded sole creep along the floor under any tangential force, well inside the
# friction cone (summing to centimetres of odometry drift in a minute of walking: docs/walking.md); rubber
# soles on a floor do not. The noslip post-solver removes that creep and keeps real slip (beyond the cone).
NOSLIP_ITERATIONS = 2  # [-] more iterations change the walk by less than its seed-to-seed spread
# Joint equality RHipYawPitch = LHipYawPitch: time constant twice the largest step the walker allows (2 ms), the
# stiffest MuJoCo recommends there (it was 2 x TIMESTEP when the step was 2 ms).
HIP_YAW_PITCH_SOLREF = (0.004, 1.0)  # [s, -] at least two physics steps at 1-2 ms

# The stand posture: B-Human / HULKs walking hip height (C10), torso upright, feet flat under the hips.
STAND_HIP_HEIGHT = 0.23  # [m] sole plane -> hip joints
STAND_ARMS = {  # arms hanging down along the body (ShoulderPitch +90 deg), slightly away from the thighs
    "ShoulderPitch": math.pi / 2,
    "ShoulderRoll": 0.1,
    "ElbowYaw": 0.0,
    "ElbowRoll": -0.05,
    "WristYaw": 0.0,
}


def leg_pitch_angles(hip_height: float) -> tuple[float, float, float]:
    """Hip, knee and ankle pitch [rad] that put the hip ``hip_height`` above a flat sole, ankle under the hip.

    The hip-ankle distance d = hip_height - FOOT_HEIGHT closes the thigh-tibia triangle:
    cos(knee) = (d^2 - L1^2 - L2^2) / (2 L1 L2); the thigh leans forward by a = atan2(L2 sin k, L1 + L2 cos k), so
    hip pitch = -a (Nao: negative pitch swings the leg forward) and ankle pitch = a - knee keeps the sole level.
    """
    l1, l2 = THIGH_LENGTH, TIBIA_LENGTH
    check_range("hip_height", hip_height, FOOT_HEIGHT + abs(l1 - l2), FOOT_HEIGHT + l1 + l2, unit="m")
    d = hip_height - FOOT_HEIGHT
    cos_k = (d * d - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    knee = math.acos(min(1.0, max(-1.0, cos_k)))
    a = math.atan2(l2 * math.sin(knee), l1 + l2 * math.cos(knee))
    return -a, knee, a - knee


def stand_posture() -> dict[str, float]:
    """Joint angles [rad] of the ``stand`` keyframe, by joint name (all 24 joints)."""
    hip, knee, ankle = leg_pitch_angles(STAND_HIP_HEIGHT)
    q = dict.fromkeys(JOINT_NAMES, 0.0)
    for side, sign in (("L", 1.0), ("R", -1.0)):
        q[f"{side}HipPitch"] = hip
        q[f"{side}KneePitch"] = knee
        q[f"{side}AnklePitch"] = ankle
        for joint, angle in STAND_ARMS.items():
            name = f"{side}{joint}"
            # Mirroring in y flips rotations about x and z and keeps those about y (section 3.1 ranges).
            q[name] = angle if JOINTS[name].axis == Y_AXIS else sign * angle
    return q
