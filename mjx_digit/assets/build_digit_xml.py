"""Writes `digit.xml`, our Digit-class MJCF, from the numbers of `../shared/digit_facts.md`.

The left leg is described once, in the sagittal plane of the standing pose; the right leg is its mirror
image (y -> -y, hinge axes (ax, ay, az) -> (ax, -ay, az), joint values negated, ranges mirrored), which is
the convention of Digit itself: a mirror-symmetric pose has right joint = -left joint.

Run `python -m mjx_digit.assets.build_digit_xml` after changing a number here; the XML is committed so that
loading the robot needs no code. `assets/README.md` lists where the model departs from Digit and why.
"""

from __future__ import annotations

import math
import pathlib

DEG = math.pi / 180.0

# Joint axis points of the left leg in the standing pose (pelvis frame, m); fact sheet section 8, with the
# 21.5 deg hip splay removed so that the leg below the hip-yaw joint lies in the plane y = LEG_Y.
LEG_Y = 0.12
HIP_ROLL = (-0.001, 0.091, 0.0)
HIP_YAW = (-0.045, LEG_Y, -0.047)
HIP_PITCH = (-0.045, LEG_Y, -0.118)
KNEE = (0.022, LEG_Y, -0.218)
SHIN = (0.016, LEG_Y, -0.294)
TARSUS = (-0.265, LEG_Y, -0.627)
TOE = (0.005, LEG_Y, -0.934)
FOOT_BOX_CENTRE = (0.004, LEG_Y, -0.985)
FOOT_HALF = (0.1175, 0.04, 0.0115)  # half-extents, x (length), y (width), z (thickness)

# Standing joint values (Digit's own convention, RR reset pose), used as each joint's `ref`: the model's
# geometry is written at these values, so joint readings match Digit's.
STAND = {
    "hip_roll": 0.0,
    "hip_yaw": 0.0,
    "hip_pitch": 0.1924,
    "knee": 0.229,
    "shin": 0.0,
    "tarsus": -0.2315,
    "toe_pitch": -0.0035,
    "toe_roll": 0.0,
}

# name: (axis of the left joint, range in deg of the left joint or None, armature, damping, stiffness)
JOINTS = {
    "hip_roll": ((-1, 0, 0), (-60.0, 60.0), 0.1738, 1.0, 0.0),
    "hip_yaw": ((0, 0, -1), (-40.0, 40.0), 0.0679, 1.0, 0.0),
    "hip_pitch": ((0, 1, 0), (-60.0, 90.0), 0.1205, 1.0, 0.0),
    "knee": ((0, -1, 0), (-80.0, 58.4), 0.1205, 1.0, 0.0),
    "shin": ((0, -1, 0), None, 0.0, 1.0, 6000.0),
    "tarsus": ((0, -1, 0), (-50.3, 71.6), 0.0, 0.1, 0.0),
    "toe_pitch": ((0, -1, 0), (-44.0, 34.0), 0.066, 1.0, 0.0),
    "toe_roll": ((1, 0, 0), (-37.0, 33.0), 0.0065, 1.0, 0.0),
}

# Joint torque limits (N m): fact sheet section 4 (toe pitch/roll: the A/B motor pair worked back).
MOTORS = {
    "hip_roll": 126.7,
    "hip_yaw": 79.2,
    "hip_pitch": 216.9,
    "knee": 231.3,
    "toe_pitch": 80.0,
    "toe_roll": 25.0,
}

# Achilles linkage: with both springs rigid the rod loop gives tarsus = -knee; a shin-spring deflection moves
# the tarsus by d tarsus / d shin = -1.35 (fact sheet section 6). One fixed-tendon equality per leg,
# knee + tarsus + 1.35 shin = const, keeps the shin spring in the load path, as on Digit.
ACHILLES_SHIN_COEF = 1.35

# Bodies of the left leg: name, joint, parent-relative position (from the axis points above),
# mass (kg), COM in the body frame, principal inertia, principal z axis (None: body axes).
# Rod, heel-spring and toe-crank masses are lumped into shin and tarsus (fact sheet section 2).


def _sub(a, b):
    return tuple(round(x - y, 6) for x, y in zip(a, b))


LEG_BODIES = [
    ("hip_roll", _sub(HIP_ROLL, (0, 0, 0)), 0.915, (-0.022, 0.015, -0.025), (0.00115, 0.00102, 0.00077), None),
    ("hip_yaw", _sub(HIP_YAW, HIP_ROLL), 0.819, (0.0, 0.0, -0.035), (0.00193, 0.00163, 0.00077), None),
    ("hip_pitch", _sub(HIP_PITCH, HIP_YAW), 6.244, (0.040, 0.0, -0.060), (0.0340, 0.0333, 0.0115), _sub(KNEE, HIP_PITCH)),
    ("knee", _sub(KNEE, HIP_PITCH), 1.227, (-0.005, 0.0, -0.061), (0.0070, 0.0061, 0.0017), None),
    ("shin", _sub(SHIN, KNEE), 1.074, (-0.112, 0.0, -0.133), (0.0245, 0.0242, 0.0012), _sub(TARSUS, SHIN)),
    ("tarsus", _sub(TARSUS, SHIN), 2.004, (0.0675, 0.0, -0.0768), (0.0220, 0.0220, 0.0015), _sub(TOE, TARSUS)),
    ("toe_pitch", _sub(TOE, TARSUS), 0.044, (0.0, 0.0, 0.0), (1e-5, 1e-5, 1e-5), None),
    ("toe_roll", (0.0, 0.0, 0.0), 0.531, (0.0, 0.0, -0.028), (0.0005, 0.0019, 0.0019), None),
]

# Visual/inertia-free capsules of the leg links: body, start, end (left, pelvis frame).
LEG_LINKS = [
    ("hip_pitch", HIP_PITCH, KNEE, 0.045),
    ("knee", KNEE, SHIN, 0.035),
    ("shin", SHIN, TARSUS, 0.03),
    ("tarsus", TARSUS, TOE, 0.02),
]
BODY_ORIGIN = {
    "hip_roll": HIP_ROLL,
    "hip_yaw": HIP_YAW,
    "hip_pitch": HIP_PITCH,
    "knee": KNEE,
    "shin": SHIN,
    "tarsus": TARSUS,
    "toe_pitch": TOE,
    "toe_roll": TOE,
}

TORSO_MASS = 15.028
TORSO_COM = (0.0016, 0.0002, 0.2593)
TORSO_INERTIA = (0.3762, 0.3442, 0.0985)
# Arms (3.592 kg each) are rigid at Digit's standing arm pose: shoulder-roll + upper arm + shoulder-yaw
# (3.040 kg) as one body, forearm (0.551 kg) as another. No joints: the paper holds them fixed. Elbow and
# hand in the pelvis frame as a public Digit v3 model stands (digit_facts.md section 12: the arms hang
# down and out, elbows behind the shoulders; our first pose held them 8 cm further forward, moving the
# whole-body CoM 1.7 cm forward). The upper arm's CoM lies UPPER_ARM_COM_FRACTION of the way from the
# shoulder to the elbow, the forearm's FOREARM_COM_M along the forearm (Digit's elbow-body CoM, 0.108 m).
SHOULDER = (-0.001, 0.12, 0.40)
ELBOW = (-0.095, 0.317, 0.086)
HAND = (0.137, 0.325, -0.18)
UPPER_ARM_COM_FRACTION = 0.48
FOREARM_COM_M = 0.108
# Foot-ground contact time constant (s): a public Digit v3 model uses 0.005 at a 0.0005 s timestep; at
# our 0.004 s MuJoCo clamps a time constant to at least two timesteps (its "refsafe"), so 0.008 is the
# stiffest this timestep simulates. The default 0.02 was softer than the robot (issue 15: a standing
# sideways push the public model survives felled ours; 0.005-0.008 alone restores it).
FOOT_CONTACT_TIMECONST = 0.008

PELVIS_HEIGHT = round(-(FOOT_BOX_CENTRE[2] - FOOT_HALF[2]) + 0.0005, 4)


def _fmt(v):
    return " ".join(f"{x:.6g}" for x in v)


def _mirror(v, side):
    return v if side > 0 else (v[0], -v[1], v[2])


def _range(rng, side):
    lo, hi = rng
    return (lo, hi) if side > 0 else (-hi, -lo)


def _leg(side: int, prefix: str) -> list[str]:
    lines = []
    depth = 2
    for name, pos, mass, com, inertia, zaxis in LEG_BODIES:
        ind = "  " * depth
        lines.append(f'{ind}<body name="{prefix}{name}" pos="{_fmt(_mirror(pos, side))}">')
        orient = f' zaxis="{_fmt(_mirror(zaxis, side))}"' if zaxis else ""
        lines.append(
            f'{ind}  <inertial pos="{_fmt(_mirror(com, side))}" mass="{mass}" diaginertia="{_fmt(inertia)}"{orient}/>'
        )
        axis, rng, armature, damping, stiffness = JOINTS[name]
        attrs = [f'name="{prefix}{name}"', f'axis="{_fmt(_mirror(axis, side))}"', f'ref="{side * STAND[name]:.6g}"']
        if rng is not None:
            lo, hi = _range(rng, side)
            attrs.append(f'range="{lo * DEG:.6g} {hi * DEG:.6g}"')
        else:
            attrs.append('limited="false"')
        attrs.append(f'armature="{armature}" damping="{damping}"')
        if stiffness:
            attrs.append(f'stiffness="{stiffness}"')
        lines.append(f'{ind}  <joint {" ".join(attrs)}/>')
        origin = BODY_ORIGIN[name]
        for body, a, b, r in LEG_LINKS:
            if body == name:
                fa, fb = _mirror(_sub(a, origin), side), _mirror(_sub(b, origin), side)
                lines.append(f'{ind}  <geom class="visual" type="capsule" size="{r}" fromto="{_fmt(fa)} {_fmt(fb)}"/>')
        if name == "toe_roll":
            centre = _mirror(_sub(FOOT_BOX_CENTRE, TOE), side)
            lines.append(
                f'{ind}  <geom name="{prefix}foot" class="foot" type="box" size="{_fmt(FOOT_HALF)}" pos="{_fmt(centre)}"/>'
            )
            touch_half = (FOOT_HALF[0] + 0.005, FOOT_HALF[1] + 0.005, FOOT_HALF[2] + 0.01)
            lines.append(
                f'{ind}  <site name="{prefix}foot_touch" type="box" size="{_fmt(touch_half)}" pos="{_fmt(centre)}"/>'
            )
            lines.append(f'{ind}  <site name="{prefix}toe" pos="0 0 0" size="0.01"/>')
        if name == "hip_pitch":
            lines.append(f'{ind}  <site name="{prefix}hip" pos="0 0 0" size="0.01"/>')
        depth += 1
    for d in range(depth - 1, 1, -1):
        lines.append("  " * d + "</body>")
    return lines


def _arm(side: int, prefix: str) -> list[str]:
    s, e, h = (_mirror(p, side) for p in (SHOULDER, ELBOW, HAND))
    el = _sub(e, s)
    fa = _sub(h, e)
    fa_len = sum(x * x for x in fa) ** 0.5
    upper_com = tuple(UPPER_ARM_COM_FRACTION * x for x in el)
    fore_com = tuple(FOREARM_COM_M / fa_len * x for x in fa)
    return [
        f'    <body name="{prefix}upper_arm" pos="{_fmt(s)}">',
        f'      <inertial pos="{_fmt(upper_com)}" mass="3.040" diaginertia="0.02 0.02 0.003"/>',
        f'      <geom class="visual" type="capsule" size="0.038" fromto="0 0 0 {_fmt(el)}"/>',
        f'      <body name="{prefix}forearm" pos="{_fmt(el)}">',
        f'        <inertial pos="{_fmt(fore_com)}" mass="0.551" diaginertia="0.0097 0.0096 0.0003"/>',
        f'        <geom class="visual" type="capsule" size="0.03" fromto="0 0 0 {_fmt(fa)}"/>',
        "      </body>",
        "    </body>",
    ]


def build() -> str:
    stand_q = [side * STAND[n] for side in (1, -1) for n in JOINTS]
    actuators = [
        f'    <motor name="{p}{n}" joint="{p}{n}" ctrlrange="{-lim} {lim}"/>'
        for p in ("left_", "right_")
        for n, lim in MOTORS.items()
    ]
    tendons, equalities = [], []
    for p in ("left_", "right_"):
        tendons += [
            f'    <fixed name="{p}achilles">',
            f'      <joint joint="{p}knee" coef="1"/>',
            f'      <joint joint="{p}shin" coef="{ACHILLES_SHIN_COEF}"/>',
            f'      <joint joint="{p}tarsus" coef="1"/>',
            "    </fixed>",
        ]
        equalities.append(f'    <tendon name="{p}achilles" tendon1="{p}achilles" solref="0.008 1"/>')
    sensors = []
    for p in ("left_", "right_"):
        sensors.append(f'    <touch name="{p}foot_touch" site="{p}foot_touch"/>')
    body = [
        '<mujoco model="mjx_digit">',
        "  <!-- Generated by mjx_digit/assets/build_digit_xml.py from ../shared/digit_facts.md. Do not edit:",
        "       change the script and run it. Departures from Digit and their reasons: assets/README.md. -->",
        '  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>',
        '  <option timestep="0.004" integrator="implicitfast" solver="Newton" iterations="4" ls_iterations="8"/>',
        "  <default>",
        '    <geom contype="0" conaffinity="0"/>',
        '    <default class="visual"><geom rgba="0.35 0.38 0.42 1" group="1"/></default>',
        '    <default class="foot"><geom rgba="0.15 0.15 0.15 1" friction="1.0 0.01 0.005"/></default>',
        '    <site group="4" rgba="0.9 0.2 0.2 0.3"/>',
        "  </default>",
        "  <visual><global offwidth=\"1280\" offheight=\"720\"/></visual>",
        "  <asset>",
        '    <texture name="grid" type="2d" builtin="checker" rgb1="0.85 0.85 0.8" rgb2="0.7 0.7 0.65" width="256" height="256"/>',
        '    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true"/>',
        "  </asset>",
        "  <worldbody>",
        '    <light pos="0 -2 4" dir="0 0.4 -1" directional="true"/>',
        '    <geom name="floor" type="plane" size="0 0 0.05" material="grid"/>',
        f'    <body name="torso" pos="0 0 {PELVIS_HEIGHT}">',
        '      <freejoint name="root"/>',
        f'      <inertial pos="{_fmt(TORSO_COM)}" mass="{TORSO_MASS}" diaginertia="{_fmt(TORSO_INERTIA)}"/>',
        '      <geom class="visual" type="box" size="0.0975 0.087 0.245" pos="0.008 0 0.21"/>',
        '      <geom class="visual" type="capsule" size="0.05" fromto="0.02 0 0.44 0.02 0 0.52"/>',
        '      <site name="imu" pos="0 0 0" size="0.01"/>',
    ]
    for side, p in ((1, "left_"), (-1, "right_")):
        body += ["  " + line for line in _arm(side, p)]
        body += _leg(side, p)
    body += [
        "    </body>",
        "  </worldbody>",
        "  <contact>",
        f'    <pair geom1="left_foot" geom2="floor" solref="{FOOT_CONTACT_TIMECONST} 1"/>',
        f'    <pair geom1="right_foot" geom2="floor" solref="{FOOT_CONTACT_TIMECONST} 1"/>',
        "  </contact>",
        "  <tendon>",
        *tendons,
        "  </tendon>",
        "  <equality>",
        *equalities,
        "  </equality>",
        "  <actuator>",
        *actuators,
        "  </actuator>",
        "  <sensor>",
        *sensors,
        "  </sensor>",
        "  <keyframe>",
        f'    <key name="stand" qpos="0 0 {PELVIS_HEIGHT} 1 0 0 0 {_fmt(stand_q)}"/>',
        "  </keyframe>",
        "</mujoco>",
        "",
    ]
    return "\n".join(body)


if __name__ == "__main__":
    out = pathlib.Path(__file__).with_name("digit.xml")
    out.write_text(build())
    print(f"wrote {out}")
