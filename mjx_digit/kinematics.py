"""Leg kinematics of the Digit-class biped: the paper's inverse kinematics (Section II-B) and forward kinematics.

Written once over an array namespace `xp` (`numpy` on the robot's computer, `jax.numpy` in training): every
function is pure, has no Python control flow on values, and works under `jax.jit` / `jax.vmap`. Nothing here
imports MuJoCo: the geometry and the fitted coefficients come from `assets/ik_coefficients.json`, written by
`experiments/fit_ik.py` from the MuJoCo model.

Frames and conventions
----------------------
- A foot target is the **toe (ankle) joint position relative to the hip-roll joint point** (the origin of the
  `<side>_hip_roll` body), **expressed in the torso (pelvis) frame**, in metres; shape (..., 3).
- Joint values are Digit's own readings (the model's joint `ref`s are the standing values), ordered as
  `IK_JOINTS` = (hip_roll, hip_yaw, hip_pitch, knee); shape (..., 4). The shin spring is taken at rest
  (shin = 0) and the tarsus follows the knee through the Achilles coupling (`tarsus_from_knee`).
- `side` is +1 for the left leg and -1 for the right leg (a scalar or an array broadcasting with the batch).
  The right leg is the mirror image of the left: it is solved in "left-equivalent" coordinates, the target
  mirrored (y -> -y) and the joint values negated. Every joint value passed in or returned, `hip_yaw`
  included, is the value of that side's own joint; a mirror-symmetric gait passes `side * phi`.

Inverse kinematics (`leg_ik`)
-----------------------------
1. Closed form (trigonometry): with the hip yaw given, the target is split into the hip roll and the toe
   position (x_s, z_s) relative to the hip-pitch joint in the leg's sagittal plane (`sagittal_target`).
2. The paper's "reduced IK" (`reduced_ik`): the sagittal target becomes a virtual leg of length
   L = |(x_s, z_s)| and angle beta = atan2(x_s, -z_s) (forward of straight down). The knee alone sets L, and
   the hip pitch rotates the whole sub-leg, so

       knee = f(L),    hip_pitch = g(L) - s_p * beta,

   where s_p = +-1 is the sign of the hip-pitch axis along the torso y axis. f and g are the fitted closed
   form: polynomials in u = (L - L_mid) / L_half, fitted by least squares to the reduced IK solved
   numerically with MuJoCo forward kinematics (`experiments/fit_ik.py`; the degree, 7 at the last fit, is the
   smallest whose held-out toe error is below 0.05 mm). L is clipped to the fitted range
   [L_min, L_max] (stored in the coefficients file, which also records the fit residuals): a target closer
   or farther than that returns the pose of the nearest reachable length along the same direction.

Validity: the fit covers the trajectory workspace, toe positions relative to the hip roll of
x in [-0.35, 0.35] m, |y| in [0, 0.12] m (outward positive), z in [-0.96, -0.70] m, with hip yaw in
[-0.3, 0.3] rad, with a margin in L.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import pathlib

import numpy as np

COEFFICIENTS_FILE = pathlib.Path(__file__).parent / "assets" / "ik_coefficients.json"
IK_JOINTS = ("hip_roll", "hip_yaw", "hip_pitch", "knee")
SAGITTAL_JOINTS = ("hip_pitch", "knee", "shin", "tarsus")  # order of `sagittal_axes` and `sagittal_refs`


@dataclasses.dataclass(frozen=True)
class LegModel:
    """Geometry of the left leg and the fitted reduced-IK coefficients, all plain Python floats.

    Axis signs: the hip-roll axis is (roll_axis, 0, 0), the hip-yaw axis (0, 0, yaw_axis), the sagittal
    joints' axes (0, s, 0) for s in `sagittal_axes`. Offsets are body positions in the parent body frame at
    the standing (reference) pose.
    """

    hip_roll_pos: tuple[float, float, float]  # hip-roll joint point in the torso frame (add to a target)
    roll_axis: float
    yaw_offset: tuple[float, float, float]  # hip-yaw joint relative to the hip-roll joint
    yaw_axis: float
    pitch_offset: tuple[float, float]  # (x, z) of the hip-pitch joint relative to the hip-yaw joint
    sagittal_offsets: tuple[tuple[float, float], ...]  # (x, z): knee, shin, tarsus, toe, each from its parent
    sagittal_axes: tuple[float, float, float, float]  # hip pitch, knee, shin, tarsus
    sagittal_refs: tuple[float, float, float, float]  # joint values at which the offsets are written
    achilles_coef: tuple[float, float, float]  # (knee, shin, tarsus): coef . q = achilles_const
    achilles_const: float
    foot_axes: tuple[float, float]  # toe-pitch axis (0, s, 0) and toe-roll axis (s, 0, 0) signs
    foot_refs: tuple[float, float]  # toe-pitch and toe-roll joint values at which the foot frame is written
    length_range: tuple[float, float]  # [L_min, L_max] of the fit; L is clipped to it
    knee_poly: tuple[float, ...]  # f: knee = sum_i c_i u^i, u = (L - L_mid) / L_half
    pitch_poly: tuple[float, ...]  # g: hip_pitch at beta = 0

    @classmethod
    def from_dict(cls, d: dict) -> LegModel:
        """Builds the model from the coefficients file's dictionary (lists become tuples)."""
        names = [f.name for f in dataclasses.fields(cls)]
        missing = [n for n in names if n not in d]
        if missing:
            raise ValueError(f"coefficients are missing {', '.join(missing)}")

        def tup(v):
            return tuple(tup(x) for x in v) if isinstance(v, (list, tuple)) else float(v)

        return cls(**{n: tup(d[n]) for n in names})


def load(path: str | pathlib.Path = COEFFICIENTS_FILE) -> LegModel:
    """Reads a coefficients file written by `experiments/fit_ik.py`."""
    return LegModel.from_dict(json.loads(pathlib.Path(path).read_text())["model"])


@functools.cache
def default_model() -> LegModel:
    """The committed coefficients (`assets/ik_coefficients.json`), read once."""
    return load()


def _model(model: LegModel | None) -> LegModel:
    return default_model() if model is None else model


_F64, _F32 = np.dtype(np.float64), np.dtype(np.float32)


def components(a):
    """`a` to index along its leading axes: a 1-D or 2-D float64 (or float32) NumPy array as (nested lists
    of) Python floats (tolist: the same values; a Python float's arithmetic costs a third of a NumPy
    scalar's, and indexing a list a fifth of indexing an array), anything else (JAX arrays, traced or not;
    NumPy arrays of another dtype or rank) as it is. The controller's scalar chains take their inputs through
    it. (A float32 array's values go on in double precision, as NumPy computes them with any float64
    operand: a NumPy float32 scalar with a Python float would stay float32.)"""
    if a.__class__ is np.ndarray and (a.dtype is _F64 or a.dtype is _F32) and 0 < a.ndim <= 2:
        return a.tolist()
    return a


def scalar(x):
    """A NumPy float64 scalar or 0-d float64 array as a Python float (of the same value), anything else as
    it is (see components)."""
    c = x.__class__
    if c is np.float64 or (c is np.ndarray and x.dtype is _F64 and x.ndim == 0):
        return float(x)
    return x


def _check_side(side) -> None:
    if isinstance(side, (int, float)) and side not in (1, -1):
        raise ValueError(f"side must be +1 (left) or -1 (right), got {side!r}")


def _check_last_dim(name: str, x, n: int) -> None:
    if x.ndim == 0 or x.shape[-1] != n:
        raise ValueError(f"{name} must be an array of shape (..., {n}), got shape {tuple(x.shape)}")


def _horner(coeffs: tuple[float, ...], u):
    out = coeffs[-1] + 0.0 * u
    for c in coeffs[-2::-1]:
        out = out * u + c
    return out


def _rot_y(theta, x, z, xp):
    """Rotation about the y axis by theta, acting on the (x, z) components."""
    c, s = xp.cos(theta), xp.sin(theta)
    return c * x + s * z, c * z - s * x


def tarsus_from_knee(knee, side=1, shin=0.0, model: LegModel | None = None):
    """Tarsus angle that the Achilles coupling (knee + tarsus + 1.35 shin = const) gives for `knee` and `shin`.

    Values of that side's joints (arrays of any namespace, or floats); use it for a tarsus PD target
    consistent with a knee target.
    """
    _check_side(side)
    m = _model(model)
    ck, cs, ct = m.achilles_coef
    return side * (m.achilles_const - ck * (side * knee) - cs * (side * shin)) / ct


def sagittal_fk(hip_pitch, knee, xp=np, model: LegModel | None = None, shin=None, tarsus=None):
    """Toe position (x_s, z_s) relative to the hip-pitch joint in the leg's sagittal plane, left-equivalent.

    Exact chain hip pitch -> knee -> shin -> tarsus -> toe. shin, tarsus: the measured (left-equivalent)
    values; None takes the shin at rest (0) and the tarsus from the Achilles coupling.
    """
    m = _model(model)
    s1, s2, s3, s4 = m.sagittal_axes
    r1, r2, r3, r4 = m.sagittal_refs
    if shin is None:
        shin = 0.0
    if tarsus is None:
        tarsus = tarsus_from_knee(knee, 1, shin, m)
    (x1, z1), (x2, z2), (x3, z3), (x4, z4) = m.sagittal_offsets
    x, z = _rot_y(s4 * (tarsus - r4), x4, z4, xp)
    x, z = _rot_y(s3 * (shin - r3), x + x3, z + z3, xp)
    x, z = _rot_y(s2 * (knee - r2), x + x2, z + z2, xp)
    return _rot_y(s1 * (hip_pitch - r1), x + x1, z + z1, xp)


# Forward kinematics, one pass for the toe position and the foot orientation of a leg (legs_fk: both legs).
# Every joint turns by t = axis * (q_le - ref) about its axis, q_le the left-equivalent value (side * q); the
# cosines and sines of all of a leg's joints come from one ufunc call each on one small array, the chains
# then run on their elements (scalars for one leg: a NumPy scalar operation costs a tenth of a (2,) array's).
# The operations are those of sagittal_fk and of the chain of rotations of foot_roll_pitch, in their order,
# so the values are theirs exactly (native episodes are chaotic: a last-bit difference changes their outcome).

_COEFS: dict = {}  # id(model) -> (model, coefficients): a dataclass's hash costs microseconds a call
_LEGS_SIDE = np.array([[1.0], [-1.0]])  # config.SIDE_SIGN as a column


def _angle_coefs(model: LegModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(axis, axis * ref, side * axis of both legs (2, 8)) per joint of model.LEG_JOINTS: the joint's angle
    is t = axis * q_le - axis * ref = (side * axis) q - axis * ref."""
    hit = _COEFS.get(id(model))
    if hit is not None and hit[0] is model:
        return hit[1]
    axes = np.array((model.roll_axis, model.yaw_axis, *model.sagittal_axes, model.foot_axes[0], model.foot_axes[1]))
    refs = np.array((0.0, 0.0, *model.sagittal_refs, model.foot_refs[0], model.foot_refs[1]))
    out = (axes, axes * refs, _LEGS_SIDE * axes)
    for arr in out:
        arr.setflags(write=False)
    _COEFS[id(model)] = (model, out)
    return out


def _fk_trig(q, side_axis, axis_ref, xp):
    """cos, sin of each joint's angle t (..., 8) for q (..., 8) of model.LEG_JOINTS (side_axis = side * axis
    broadcasting with q), and of the foot's sagittal angle (...): the sum of the sagittal joints' and the toe
    pitch's angles, added in order (hip pitch first), as foot_roll_pitch sums them."""
    t = q * xp.asarray(side_axis) - xp.asarray(axis_ref)
    sag = xp.cumsum(t[..., 2:7], axis=-1)[..., 4]
    return xp.cos(t), xp.sin(t), xp.cos(sag), xp.sin(sag)


def _toe_point(ct, st, side, m: LegModel):
    """Toe position relative to the hip-roll joint, torso frame, as (x, y, z), from _fk_trig's values with the
    joint first (ct[k]: the k-th joint's; on a 1-D row, a scalar: a[..., k] would be a 0-d array, 10x slower)."""
    (x1, z1), (x2, z2), (x3, z3), (x4, z4) = m.sagittal_offsets
    # sagittal chain tarsus -> shin -> knee -> hip pitch (sagittal_fk's order of operations, so its values
    # exactly), R_y(t) (x, z) = (c x + s z, c z - s x), then the hip-pitch joint's offset
    c, s = ct[5], st[5]
    x, z = c * x4 + s * z4, c * z4 - s * x4
    c, s, x, z = ct[4], st[4], x + x3, z + z3
    x, z = c * x + s * z, c * z - s * x
    c, s, x, z = ct[3], st[3], x + x2, z + z2
    x, z = c * x + s * z, c * z - s * x
    c, s, x, z = ct[2], st[2], x + x1, z + z1
    big_x, big_z = (c * x + s * z) + m.pitch_offset[0], (c * z - s * x) + m.pitch_offset[1]
    ox, oy, oz = m.yaw_offset
    wx = ox + big_x * ct[1]  # hip yaw (axis (0, 0, yaw_axis))
    wy = oy + big_x * st[1]
    wz = oz + big_z
    c, s = ct[0], st[0]  # hip roll (axis (roll_axis, 0, 0))
    return wx, side * (c * wy - s * wz), s * wy + c * wz


def _foot_row(ct, st, cf, sf, side, torso_row):
    """(r0, r1, r2): the world z axis in the foot frame, left-equivalent (the third row of R_wb R_bf times
    P), from _fk_trig's values with the joint first (as _toe_point): roll = atan2(side r1, r2), pitch = -asin(r0)."""
    r0, r1, r2 = torso_row[0], side * torso_row[1], torso_row[2]  # row vector times P
    c, s = ct[0], st[0]  # r @ Rx(hip roll)
    r1, r2 = r1 * c + r2 * s, r2 * c - r1 * s
    c, s = ct[1], st[1]  # r @ Rz(hip yaw)
    r0, r1 = r0 * c + r1 * s, r1 * c - r0 * s
    c, s = cf, sf  # r @ Ry(sagittal joints and toe pitch)
    r0, r2 = r0 * c - r2 * s, r0 * s + r2 * c
    c, s = ct[7], st[7]  # r @ Rx(toe roll)
    r1, r2 = r1 * c + r2 * s, r2 * c - r1 * s
    return r0, r1, r2


def leg_fk(q, side=1, xp=np, model: LegModel | None = None):
    """Forward kinematics: toe position relative to the hip-roll joint, torso frame, shape (..., 3).

    q: (..., 4) joint values (hip_roll, hip_yaw, hip_pitch, knee) of side `side`'s own joints, shin spring at
    rest and tarsus from the Achilles coupling; or (..., 6) with the measured shin and tarsus appended (the
    order of model.LEG_JOINTS): the exact toe position of MuJoCo's `<side>_toe` site. Closed form from the
    stored offsets.
    """
    q = xp.asarray(q)
    if q.ndim == 0 or q.shape[-1] not in (4, 6):
        raise ValueError(f"q must be an array of shape (..., 4) or (..., 6), got shape {tuple(q.shape)}")
    _check_side(side)
    m = _model(model)
    scalar = isinstance(side, (int, float))
    column = side if scalar else xp.asarray(side)[..., None]
    zero = 0.0 * q[..., 0:1]
    if q.shape[-1] == 4:  # shin at rest, tarsus from the coupling (that side's own value)
        q = xp.concatenate([q, zero, tarsus_from_knee(q[..., 3:4], column, 0.0, m)], axis=-1)
    axis, axis_ref, _ = _angle_coefs(m)
    ct, st, _, _ = _fk_trig(xp.concatenate([q, zero, zero], axis=-1), column * axis, axis_ref, xp)  # toe joints unused
    return xp.stack(_toe_point(xp.moveaxis(ct, -1, 0), xp.moveaxis(st, -1, 0), side if scalar else xp.asarray(side), m), axis=-1)


def foot_roll_pitch(q, side, torso_row, xp=np, model: LegModel | None = None):
    """Roll and pitch (Z-Y-X Euler angles) of each foot (the `<side>_toe_roll` body) in the heading frame.

    q: (..., 8) joint values of model.LEG_JOINTS (that side's own joints); side: +1 / -1, broadcasting with
    the batch; torso_row: (3,) the third row of the torso's rotation matrix R_wb (world z in the torso
    frame). Roll and pitch depend only on the world z axis seen from the foot, z_w^T R_wb R_bf, so the yaw
    (and the heading frame) drops out. R_bf = Rx(hip roll) Rz(hip yaw) Ry(sum of the sagittal joints and toe
    pitch) Rx(toe roll), each joint turned by (q - ref) about its axis; the right leg is the mirror image
    P R_bf(left-equivalent q) P, P = diag(1, -1, 1). Returns (..., 2).
    """
    m = _model(model)
    scalar = isinstance(side, (int, float))
    axis, axis_ref, _ = _angle_coefs(m)
    trig = _fk_trig(xp.asarray(q), (side if scalar else xp.asarray(side)[..., None]) * axis, axis_ref, xp)
    ct, st, cf, sf = trig
    r0, r1, r2 = _foot_row(xp.moveaxis(ct, -1, 0), xp.moveaxis(st, -1, 0), cf, sf, side, torso_row)
    roll = xp.arctan2(side * r1, r2)
    pitch = -xp.arcsin(xp.clip(r0, -1.0, 1.0))
    return xp.stack([roll, pitch], axis=-1)


def legs_fk(q, torso_row, xp=np, model: LegModel | None = None):
    """Both legs at once: toe positions (2, 3) (leg_fk of the measured shin and tarsus) and foot roll and
    pitch (2, 2) (foot_roll_pitch) for q (2, 8), rows left/right, columns model.LEG_JOINTS (each side's own
    joints); torso_row: (3,) as for foot_roll_pitch. One pass: the cosines and sines of both legs' joints
    in two ufunc calls, then each leg's chains on scalars (Python floats on NumPy: components), one arctan2
    for both feet's roll. The values are leg_fk's and foot_roll_pitch's exactly."""
    m = _model(model)
    _, axis_ref, legs_axis = _angle_coefs(m)
    t = q * xp.asarray(legs_axis) - xp.asarray(axis_ref)  # _fk_trig's, on the components from here on
    ct, st, tc = components(xp.cos(t)), components(xp.sin(t)), components(t)
    # each foot's sagittal angle: the sagittal joints' and the toe pitch's angles added in order (the cumsum)
    sag = [r[2] + r[3] + r[4] + r[5] + r[6] for r in (tc[0], tc[1])]
    cf, sf = [xp.cos(a) for a in sag], [xp.sin(a) for a in sag]
    left, right = (ct[0], st[0]), (ct[1], st[1])
    # xp.asarray of nested lists of scalars: one call (xp.stack of stacks: three)
    toes = xp.asarray([_toe_point(*left, 1.0, m), _toe_point(*right, -1.0, m)])
    l0, l1, l2 = _foot_row(*left, cf[0], sf[0], 1.0, torso_row)
    r0, r1, r2 = _foot_row(*right, cf[1], sf[1], -1.0, torso_row)
    roll = components(xp.arctan2(xp.asarray([l1, -r1]), xp.asarray([l2, r2])))  # side * r1
    return toes, xp.asarray([[roll[0], -xp.arcsin(xp.clip(l0, -1.0, 1.0))], [roll[1], -xp.arcsin(xp.clip(r0, -1.0, 1.0))]])


def _components(a, n: int):
    """The n components along the last axis: scalars of a 1-D array (a[..., i] would give 0-d arrays, whose
    every later operation costs about ten times a NumPy scalar's), arrays (...) of a batch."""
    if a.ndim == 1:
        c = components(a)
        return tuple(c[i] for i in range(n))
    return tuple(a[..., i] for i in range(n))


def _yawed(px, py, pz, hip_yaw, side, m: LegModel, xp):
    """The first part of _sagittal: (p_y mirrored, X, w_y, w_z), the yawed leg's reach X along x and the
    roll plane's (w_y, w_z) (scalars or arrays of one batch shape)."""
    py = side * py
    theta = m.yaw_axis * (side * hip_yaw)
    ox, oy, oz = m.yaw_offset
    # The hip roll turns about x, so it leaves x alone: the yawed leg must reach p_x.
    big_x = (px - ox) / xp.cos(theta)
    wy = oy + big_x * xp.sin(theta)
    # Rolling keeps the distance to the roll axis: |(w_y, w_z)| = |(p_y, p_z)|, with the foot below the hip.
    wz = -xp.sqrt(xp.maximum(py * py + pz * pz - wy * wy, 0.0))
    return py, big_x, wy, wz


def _sagittal(px, py, pz, hip_yaw, side, m: LegModel, xp):
    """sagittal_target on the target's components (scalars or arrays of one batch shape)."""
    py, big_x, wy, wz = _yawed(px, py, pz, hip_yaw, side, m, xp)
    # The roll turns (w_y, w_z) onto (p_y, p_z).
    roll = m.roll_axis * xp.arctan2(wy * pz - wz * py, wy * py + wz * pz)
    return side * roll, big_x - m.pitch_offset[0], wz - m.yaw_offset[2] - m.pitch_offset[1]


def sagittal_target(target, hip_yaw, side=1, xp=np, model: LegModel | None = None):
    """Step 1 of the IK, closed form: (hip_roll, x_s, z_s) for a toe target at the given hip yaw.

    Returns that side's hip-roll value and the left-equivalent toe position (x_s, z_s) relative to the
    hip-pitch joint in the leg's sagittal plane (the plane through the yaw axis that yaw turns).
    """
    target = xp.asarray(target)
    _check_last_dim("target", target, 3)
    _check_side(side)
    return _sagittal(*_components(target, 3), hip_yaw, side, _model(model), xp)


def reduced_ik(x_s, z_s, xp=np, model: LegModel | None = None):
    """The paper's "reduced IK" in its fitted closed form: (hip_pitch, knee), left-equivalent.

    Virtual leg length L = |(x_s, z_s)| (clipped to the fitted range) and angle beta = atan2(x_s, -z_s);
    knee = f(L), hip_pitch = g(L) - s_p * beta, f and g the fitted polynomials (see the module docstring).
    """
    m = _model(model)
    u = _length_u(x_s, z_s, m, xp)
    beta = xp.arctan2(x_s, -z_s)
    return _horner(m.pitch_poly, u) - m.sagittal_axes[0] * beta, _horner(m.knee_poly, u)


def _length_u(x_s, z_s, m: LegModel, xp):
    """The fit's variable u = (L - L_mid) / L_half of the virtual leg length L (clipped to the fitted range)."""
    lo, hi = m.length_range
    length = xp.clip(xp.sqrt(x_s * x_s + z_s * z_s), lo, hi)
    return (length - 0.5 * (lo + hi)) / (0.5 * (hi - lo))


def leg_ik_parts(px, py, pz, hip_yaw, side=1, xp=np, model: LegModel | None = None):
    """leg_ik on the target's components px, py, pz (scalars, or arrays of one batch shape): that side's
    (hip_roll, hip_pitch, knee) values (the hip yaw is the one given)."""
    m = _model(model)
    roll, x_s, z_s = _sagittal(px, py, pz, hip_yaw, side, m, xp)
    pitch, knee = reduced_ik(x_s, z_s, xp, m)
    return roll, side * pitch, side * knee


def leg_knee(px, py, pz, hip_yaw, side=1, xp=np, model: LegModel | None = None):
    """leg_ik_parts' knee alone (the knee sets the leg's length), exactly its value, without the hip roll
    and pitch (and their two arctan2s)."""
    m = _model(model)
    _, big_x, _, wz = _yawed(px, py, pz, hip_yaw, side, m, xp)
    x_s, z_s = big_x - m.pitch_offset[0], wz - m.yaw_offset[2] - m.pitch_offset[1]  # _sagittal's
    return side * _horner(m.knee_poly, _length_u(x_s, z_s, m, xp))


def leg_ik(target, hip_yaw, side=1, xp=np, model: LegModel | None = None):
    """Inverse kinematics of one leg: joint values (hip_roll, hip_yaw, hip_pitch, knee), shape (..., 4).

    target: (..., 3) toe (ankle) joint position relative to the hip-roll joint, torso frame (m).
    hip_yaw: (...) or scalar, the hip-yaw joint value of side `side`, held (the ellipse orientation).
    side: +1 left, -1 right. Returned values are that side's own joints; tarsus: `tarsus_from_knee`.
    Step 1 is closed-form trigonometry (`sagittal_target`), step 2 the paper's "reduced IK" in its fitted
    closed form (`reduced_ik`).
    """
    target = xp.asarray(target)
    _check_last_dim("target", target, 3)
    _check_side(side)
    roll, pitch, knee = leg_ik_parts(*_components(target, 3), hip_yaw, side, xp, model)
    return xp.stack([roll, xp.broadcast_to(hip_yaw, xp.shape(roll)), pitch, knee], axis=-1)
