"""Fits the closed form of the paper's "reduced IK" (Section II-B): writes `mjx_digit/assets/ik_coefficients.json`.

    .venv/bin/python experiments/fit_ik.py            # fit, validate against MuJoCo, write the file
    .venv/bin/python experiments/fit_ik.py --dry-run  # fit and validate only

1. Geometry: reads the left leg's offsets, joint axes, reference (standing) values and the Achilles coupling
   (the fixed tendon `left_achilles` and its equality) from the MuJoCo model, once, and checks the
   structure that `mjx_digit.kinematics` assumes (roll about x, yaw about z, a sagittal chain about y).
2. Reduced IK, solved numerically: the knee is sampled densely over its joint range; for each sample MuJoCo's
   `mj_kinematics` (free joint at the identity, hip pitch at its reference, shin spring at rest, tarsus
   from the coupling) gives the toe relative to the hip-pitch joint, hence the virtual leg length L and the
   angle beta0 of the leg at zero hip-pitch deflection. Each sample is an exact solution of the reduced IK
   for its L: knee = f(L), hip_pitch = g(L) - s_p beta with g(L) = pitch_ref + s_p beta0(L).
3. Regression: f and g are least-squares polynomials in u = (L - L_mid) / L_half over the range of L that
   the trajectory workspace needs (with a margin); the degree is the smallest whose worst toe-position
   error on held-out samples (the midpoints of the knee grid) is below `--tol-mm`.
4. Validation: random targets over the workspace, both legs, through `kinematics.leg_ik` and then MuJoCo
   forward kinematics; the errors are printed and stored in the file with the fit residuals.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import sys

import mujoco
import numpy as np

from mjx_digit import kinematics, model

# The trajectory workspace: toe relative to the hip-roll joint (left leg, torso frame, m) and hip yaw (rad).
WORKSPACE = {"x": (-0.35, 0.35), "y": (0.0, 0.12), "z": (-0.96, -0.70), "hip_yaw": (-0.3, 0.3)}
LENGTH_MARGIN = 0.02  # m, added to both ends of the workspace's range of L
KNEE_SAMPLES = 4001
DEGREES = range(2, 11)


def _rows_exact(v, axes_name: str, body_or_joint: str, keep: tuple[int, ...], tol: float = 1e-9) -> None:
    drop = [i for i in range(3) if i not in keep]
    if np.any(np.abs(np.asarray(v)[drop]) > tol):
        raise RuntimeError(f"{body_or_joint}: {axes_name} {v} has components outside axes {keep}")


def _unit_axis(m: mujoco.MjModel, joint: str, axis: int) -> float:
    a = m.joint(joint).axis
    _rows_exact(a, "axis", joint, (axis,))
    if abs(abs(a[axis]) - 1.0) > 1e-9:
        raise RuntimeError(f"{joint}: axis {a} is not a unit coordinate axis")
    return float(np.sign(a[axis]))


def read_geometry(m: mujoco.MjModel) -> dict:
    """The geometry fields of `kinematics.LegModel`, read from the model's left leg."""
    for b in ("hip_roll", "hip_yaw", "hip_pitch", "knee", "shin", "tarsus", "toe_pitch", "toe_roll"):
        if not np.allclose(m.body(f"left_{b}").quat, (1.0, 0.0, 0.0, 0.0)):
            raise RuntimeError(f"left_{b} is rotated in its parent: kinematics assumes aligned leg bodies")
    if np.linalg.norm(m.body("left_toe_roll").pos) > 1e-9 or np.linalg.norm(m.site("left_toe").pos) > 1e-9:
        raise RuntimeError("the toe site must sit at the toe-pitch joint")
    if m.body("left_hip_roll").parentid != m.body("torso").id:
        raise RuntimeError("left_hip_roll must be a child of the torso")
    pitch = m.body("left_hip_pitch").pos
    _rows_exact(pitch, "position", "left_hip_pitch", (0, 2))
    sagittal = []
    for b in ("knee", "shin", "tarsus", "toe_pitch"):
        pos = m.body(f"left_{b}").pos
        _rows_exact(pos, "position", f"left_{b}", (0, 2))
        sagittal.append((float(pos[0]), float(pos[2])))
    joints = [f"left_{j}" for j in kinematics.SAGITTAL_JOINTS]
    tendon = m.tendon("left_achilles")
    adr, num = int(m.tendon_adr[tendon.id]), int(m.tendon_num[tendon.id])
    coupled = {int(m.wrap_objid[adr + i]): float(m.wrap_prm[adr + i]) for i in range(num)}
    coef = tuple(coupled.get(m.joint(f"left_{j}").id, 0.0) for j in ("knee", "shin", "tarsus"))
    if sorted(coupled) != sorted(m.joint(f"left_{j}").id for j in ("knee", "shin", "tarsus")):
        raise RuntimeError("left_achilles must couple exactly the knee, shin and tarsus")
    eq = [i for i in range(m.neq) if m.eq_type[i] == mujoco.mjtEq.mjEQ_TENDON and m.eq_obj1id[i] == tendon.id]
    if len(eq) != 1 or m.eq_obj2id[eq[0]] != -1 or np.any(m.eq_data[eq[0], 1:5] != (1.0, 0.0, 0.0, 0.0)):
        raise RuntimeError("expected one equality holding left_achilles at a constant length")
    return {
        "hip_roll_pos": tuple(float(v) for v in m.body("left_hip_roll").pos),
        "roll_axis": _unit_axis(m, "left_hip_roll", 0),
        "yaw_offset": tuple(float(v) for v in m.body("left_hip_yaw").pos),
        "yaw_axis": _unit_axis(m, "left_hip_yaw", 2),
        "pitch_offset": (float(pitch[0]), float(pitch[2])),
        "sagittal_offsets": tuple(sagittal),
        "sagittal_axes": tuple(_unit_axis(m, j, 1) for j in joints),
        "sagittal_refs": tuple(float(m.qpos0[m.joint(j).qposadr[0]]) for j in joints),
        "achilles_coef": coef,
        "achilles_const": float(m.tendon_length0[tendon.id] + m.eq_data[eq[0], 0]),
        "foot_axes": (_unit_axis(m, "left_toe_pitch", 1), _unit_axis(m, "left_toe_roll", 0)),
        "foot_refs": tuple(float(m.qpos0[m.joint(f"left_{j}").qposadr[0]]) for j in ("toe_pitch", "toe_roll")),
    }


def _geometry_only(geometry: dict) -> kinematics.LegModel:
    """A LegModel for step 1 and the exact FK, which use no fitted field (those are placeholders here)."""
    return kinematics.LegModel(**geometry, length_range=(0.0, 1.0), knee_poly=(0.0,), pitch_poly=(0.0,))


class MujocoLegs:
    """MuJoCo forward kinematics of the real model's legs (`mj_kinematics` on a private MjData)."""

    def __init__(self, m: mujoco.MjModel):
        self.m, self.d = m, mujoco.MjData(m)
        self.idx = model.indices()
        self.hip_roll = [m.body(f"{s}_hip_roll").id for s in model.SIDES]
        self.torso = m.body("torso").id

    def forward(self, row: int, q_leg: np.ndarray, torso_pos=(0.0, 0.0, 0.0), torso_quat=(1.0, 0.0, 0.0, 0.0)):
        """Poses the robot: leg `row` (0 left, 1 right) at its 8 LEG_JOINTS values, the rest at the reference."""
        self.d.qpos[:] = self.m.qpos0
        self.d.qpos[0:3], self.d.qpos[3:7] = torso_pos, torso_quat
        self.d.qpos[self.idx.leg_qpos[row]] = q_leg
        mujoco.mj_kinematics(self.m, self.d)

    def toe_from_hip_roll(self, row: int) -> np.ndarray:
        """After `forward`: the toe site relative to the hip-roll joint point, in the torso frame."""
        rel = self.d.site_xpos[self.idx.toe_site[row]] - self.d.xpos[self.hip_roll[row]]
        return self.d.xmat[self.torso].reshape(3, 3).T @ rel

    def toe_from_hip_pitch(self, row: int) -> np.ndarray:
        """After `forward`: the toe site relative to the hip site (at the hip-pitch joint), world frame."""
        return self.d.site_xpos[self.idx.toe_site[row]] - self.d.site_xpos[self.idx.hip_site[row]]


def leg_qpos(q_ik: np.ndarray, side: int, leg_model: kinematics.LegModel) -> np.ndarray:
    """The 8 LEG_JOINTS values for IK joints (hip roll, yaw, pitch, knee): shin 0, tarsus coupled, toe 0."""
    q = np.zeros(len(model.LEG_JOINTS))
    for name, v in zip(kinematics.IK_JOINTS, q_ik):
        q[model.LEG_JOINTS.index(name)] = v
    q[model.LEG_JOINTS.index("tarsus")] = kinematics.tarsus_from_knee(q_ik[3], side, 0.0, leg_model)
    return q


def solve_reduced_ik(legs: MujocoLegs, leg_model: kinematics.LegModel, knee: np.ndarray):
    """Exact reduced-IK samples from MuJoCo FK: (L, g) for each knee value, g = pitch_ref + s_p beta0.

    Torso at the identity, hip roll and yaw at zero, hip pitch at its reference: the hip-pitch frame is the
    world frame, and the toe relative to the hip site is (x, 0, z) in the sagittal plane.
    """
    pitch_ref, s_p = leg_model.sagittal_refs[0], leg_model.sagittal_axes[0]
    length, g = np.empty_like(knee), np.empty_like(knee)
    for i, k in enumerate(knee):
        legs.forward(0, leg_qpos(np.array([0.0, 0.0, pitch_ref, k]), 1, leg_model))
        v = legs.toe_from_hip_pitch(0)
        if abs(v[1]) > 1e-9:
            raise RuntimeError("the leg below the hip pitch left its sagittal plane")
        length[i] = np.hypot(v[0], v[2])
        g[i] = pitch_ref + s_p * np.arctan2(v[0], -v[2])
    return length, g


def workspace_targets(n: int, rng: np.random.Generator, side: int = 1):
    """n uniform random targets (n, 3) and hip yaws (n,) of the workspace, for side `side` (mirrored)."""
    lo = np.array([WORKSPACE[a][0] for a in ("x", "y", "z")])
    hi = np.array([WORKSPACE[a][1] for a in ("x", "y", "z")])
    target = rng.uniform(lo, hi, size=(n, 3)) * np.array([1.0, side, 1.0])
    return target, side * rng.uniform(*WORKSPACE["hip_yaw"], size=n)


def workspace_length_range(leg_model: kinematics.LegModel) -> tuple[float, float]:
    """Range of the virtual leg length L over a dense grid of the workspace (step 1 is exact)."""
    axes = [np.linspace(*WORKSPACE[a], 21) for a in ("x", "y", "z", "hip_yaw")]
    x, y, z, yaw = (g.ravel() for g in np.meshgrid(*axes, indexing="ij"))
    _, x_s, z_s = kinematics.sagittal_target(np.stack([x, y, z], -1), yaw, 1, np, leg_model)
    length = np.hypot(x_s, z_s)
    return float(length.min()), float(length.max())


def _polyfit(u: np.ndarray, y: np.ndarray, degree: int) -> tuple[float, ...]:
    vander = np.vander(u, degree + 1, increasing=True)
    return tuple(float(c) for c in np.linalg.lstsq(vander, y, rcond=None)[0])


def fit(geometry: dict, knee: np.ndarray, length: np.ndarray, g: np.ndarray, tol_mm: float):
    """Polynomial fits of f and g; returns the LegModel of the chosen degree and the table of residuals."""
    base = _geometry_only(geometry)
    lo, hi = workspace_length_range(base)
    lo, hi = lo - LENGTH_MARGIN, hi + LENGTH_MARGIN
    in_range = np.flatnonzero((length >= lo) & (length <= hi))
    if length.min() > lo or length.max() < hi:
        raise RuntimeError(f"the knee range does not reach every L in [{lo:.4f}, {hi:.4f}] m")
    if np.any(np.diff(in_range) != 1) or not np.all(np.diff(length[in_range]) > 0):
        raise RuntimeError("L is not an increasing function of the knee over the fitted range: f is not unique")
    train, held_out = in_range[0::2], in_range[1::2]
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    table = []
    chosen = None
    for degree in DEGREES:
        knee_poly = _polyfit((length[train] - mid) / half, knee[train], degree)
        pitch_poly = _polyfit((length[train] - mid) / half, g[train], degree)
        lm = dataclasses.replace(base, length_range=(lo, hi), knee_poly=knee_poly, pitch_poly=pitch_poly)
        # Held-out check in the sagittal plane: fitted (pitch, knee) of the exact toe at beta = 0.
        x_ex, z_ex = 0.0 * length[held_out], -length[held_out]
        pitch_fit, knee_fit = kinematics.reduced_ik(x_ex, z_ex, np, lm)
        x_fit, z_fit = kinematics.sagittal_fk(pitch_fit, knee_fit, np, lm)
        err_mm = 1000.0 * np.hypot(x_fit - x_ex, z_fit - z_ex)
        row = {
            "degree": degree,
            "knee_max_abs_rad": float(np.abs(knee_fit - knee[held_out]).max()),
            "pitch_max_abs_rad": float(np.abs(pitch_fit - g[held_out]).max()),
            "toe_max_mm": float(err_mm.max()),
            "toe_mean_mm": float(err_mm.mean()),
        }
        table.append(row)
        if chosen is None and row["toe_max_mm"] < tol_mm:
            chosen = (lm, row)
    if chosen is None:
        raise RuntimeError(f"no degree in {list(DEGREES)} fits within {tol_mm} mm: {table}")
    return chosen[0], chosen[1], table, len(train), len(held_out)


def validate(legs: MujocoLegs, leg_model: kinematics.LegModel, n: int, seed: int) -> dict:
    """IK of random workspace targets, both legs, checked by MuJoCo FK at a random torso pose (errors in mm)."""
    rng = np.random.default_rng(seed)
    out = {}
    for row, (name, side) in enumerate(zip(model.SIDES, model.SIDE_SIGN)):
        side = int(side)
        target, yaw = workspace_targets(n, rng, side)
        q_ik = kinematics.leg_ik(target, yaw, side, np, leg_model)
        err = np.empty(n)
        for i in range(n):
            quat = rng.normal(size=4)
            legs.forward(row, leg_qpos(q_ik[i], side, leg_model), rng.normal(size=3), quat / np.linalg.norm(quat))
            err[i] = 1000.0 * np.linalg.norm(legs.toe_from_hip_roll(row) - target[i])
        out[name] = {"max_mm": float(err.max()), "mean_mm": float(err.mean()), "n": n}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tol-mm", type=float, default=0.05, help="worst held-out toe error allowed for the degree")
    ap.add_argument("--validate", type=int, default=5000, help="random workspace targets per leg to check")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--dry-run", action="store_true", help="do not write the coefficients file")
    args = ap.parse_args(argv)

    m = model.load_mj_model()
    geometry = read_geometry(m)
    legs = MujocoLegs(m)
    knee_range = m.joint("left_knee").range
    knee = np.linspace(knee_range[0], knee_range[1], KNEE_SAMPLES)
    length, g = solve_reduced_ik(legs, _geometry_only(geometry), knee)
    leg_model, row, table, n_train, n_held = fit(geometry, knee, length, g, args.tol_mm)
    for r in table:
        print(json.dumps(r))
    lo, hi = leg_model.length_range
    print(f"chosen degree {row['degree']}, L in [{lo:.4f}, {hi:.4f}] m")
    check = validate(legs, leg_model, args.validate, args.seed)
    print("validation (IK -> MuJoCo FK):", json.dumps(check))
    record = {
        "generated_by": "experiments/fit_ik.py",
        "generated_at": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "model_sha256": model.model_sha256(),
        "workspace": WORKSPACE,
        "fit": {
            "form": "knee = f(L), hip_pitch = g(L) - s_p * beta; f, g polynomials in u = (L - L_mid) / L_half",
            "knee_samples": KNEE_SAMPLES,
            "train_samples": n_train,
            "held_out_samples": n_held,
            "length_margin_m": LENGTH_MARGIN,
            "tol_mm": args.tol_mm,
            "chosen": row,
            "degrees": table,
        },
        "validation": check,
        "model": dataclasses.asdict(leg_model),
    }
    if not args.dry_run:
        kinematics.COEFFICIENTS_FILE.write_text(json.dumps(record, indent=1) + "\n")
        print(f"wrote {kinematics.COEFFICIENTS_FILE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
