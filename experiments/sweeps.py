"""The paper's Section V evaluations of the committed policies: a slope sweep, terrain vs target velocity
(Fig. 8) and the cost of transport (Table I).

    python experiments/sweeps.py slope-sweep [--quick] [--backend mjx|mujoco|both] [--angles LO,HI,STEP]
    python experiments/sweeps.py velocity    [--quick] [--backend ...] [--velocities V,V,...]
    python experiments/sweeps.py cot         [--quick] [--backend ...]

Every experiment also takes --episodes N and --seconds S (override the full / quick sizes), --workers,
--seed and --out (default experiments/results/<slope_sweep|velocity|cot>[-quick]/). With --backend both
every number is computed in MJX and in native MuJoCo and shown side by side. Results are written only
after the computation (atomic writers of common.py); bad input exits with code 2 and writes nothing.
Each results.json names the committed policy file(s) it measured ("policy" or "policies") and their
SHA-256 beside them ("policy_sha256": the hash, or {task: hash}).

`report(results_root)` turns the result folders found under `results_root` into markdown sections.
"""

from __future__ import annotations

import json
import math
import pathlib
import shlex
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import common  # noqa: E402
from mjx_digit import cli_args  # noqa: E402

EXPERIMENTS = ("slope-sweep", "velocity", "cot")
FOLDER = {"slope-sweep": "slope_sweep", "velocity": "velocity", "cot": "cot"}
BACKEND_LABEL = {"mjx": "MJX", "mujoco": "native"}

# sizes: (episodes, seconds) full and quick
SIZES = {False: (16, 20.0), True: (2, 4.0)}
ANGLES = {False: (-25.0, 25.0, 1.0), True: (-20.0, 20.0, 10.0)}
VELOCITIES = {False: (0.1, 0.2, 0.3, 0.4, 0.5), True: (0.1, 0.3, 0.5)}

# Fig. 8: (label, policy task, terrain spec)
VELOCITY_TERRAINS = (
    ("incline", "slope", "slope:10"),
    ("decline", "slope", "slope:-10"),
    ("varying slope", "slope", "varying:5,10,-5,-10"),
    ("sinusoid", "slope", "sine:0.05,2.0"),
    ("stairs", "stair", "stairs:0.4,0.085"),
)

# Table I: group -> (policy task, variant terrain specs)
COT_GROUPS = {
    "slope": ("slope", ("slope:-13", "slope:-7", "slope:0", "slope:7", "slope:13")),
    "varying slope": ("slope", ("varying:5,10,-5,-10", "varying:0,7,13,7", "varying:0,-7,-13,-7")),
    "sinusoid": ("slope", ("sine:0.03,1.5", "sine:0.05,2.0", "sine:0.08,3.0")),
    "stairs": ("stair", ("stairs:0.3,0.05", "stairs:0.4,0.085", "stairs:0.5,0.1")),
}
# the paper's Table I: group -> (ours mean, std), (baseline NN mean, std) or None
PAPER_COT = {
    "slope": ((0.1704, 0.0339), (0.2594, 0.0176)),
    "varying slope": ((0.2158, 0.0176), (0.3217, 0.0197)),
    "sinusoid": ((0.2539, 0.0118), None),
    "stairs": ((0.3040, 0.0452), None),
}
SUCCESS_BAND = 0.8  # the slope-sweep interpretation: the angle range where success >= this


# ----------------------------------------------------------------------------------------------- parsing


def _numbers(text: str, what: str) -> list[float]:
    try:
        vals = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        common.fail(f"{what}: {text!r} is not a comma-separated list of numbers")
    if not all(math.isfinite(v) for v in vals):
        common.fail(f"{what}: {text!r} has a value that is not finite")
    return vals


def parse_angles(text: str) -> list[float]:
    """LO,HI,STEP (inclusive) -> the angles; fails (exit 2) on an empty or malformed range."""
    vals = _numbers(text, "--angles")
    if len(vals) != 3:
        common.fail(f"--angles wants LO,HI,STEP, got {text!r}")
    lo, hi, step = vals
    if not step > 0:
        common.fail(f"--angles: STEP must be > 0, got {step:g}")
    if lo > hi:
        common.fail(f"--angles: empty range, LO {lo:g} > HI {hi:g}")
    n = int(math.floor((hi - lo) / step + 1e-9)) + 1
    angles = [round(lo + i * step, 6) for i in range(n)]
    bad = [a for a in angles if abs(a) > 30.0]
    if bad:
        common.fail(f"--angles: {bad[0]:g} deg is beyond the terrain's +-30 deg")
    return angles


def parse_velocities(text: str) -> list[float]:
    vals = _numbers(text, "--velocities")
    if not vals:
        common.fail("--velocities: empty list")
    if any(v < 0 for v in vals):
        common.fail(f"--velocities: target velocities must be >= 0, got {text!r}")
    return vals


def build_parser():
    p = common.parser("sweeps", __doc__)
    p.add_argument("experiment", choices=EXPERIMENTS, help="which evaluation of Section V")
    p.add_argument("--angles", default=None, help="slope-sweep: LO,HI,STEP in degrees (inclusive)")
    p.add_argument("--velocities", default=None, help="velocity: target v_x^d values, comma-separated (m/s)")
    p.add_argument("--episodes", type=cli_args.positive_int, default=None, help="episodes per scenario (full 16, quick 2)")
    p.add_argument("--seconds", type=cli_args.positive, default=None, help="episode length in s (full 20, quick 4)")
    return p


def parse_args(argv=None):
    args = build_parser().parse_args(argv)
    if args.angles is not None and args.experiment != "slope-sweep":
        common.fail("--angles applies to slope-sweep only")
    if args.velocities is not None and args.experiment != "velocity":
        common.fail("--velocities applies to velocity only")
    episodes, seconds = SIZES[args.quick]
    # sizes other than the full / quick presets
    args.custom = any(x is not None for x in (args.angles, args.velocities, args.episodes, args.seconds))
    args.episodes = episodes if args.episodes is None else args.episodes
    args.seconds = seconds if args.seconds is None else args.seconds
    return args


# --------------------------------------------------------------------------------------------- computing


def _evaluate(args, task: str, scenarios, backend: str):
    """evaluation.run for the committed policy of `task`; bad input (a terrain spec, ...) exits 2."""
    from mjx_digit import evaluation

    try:
        return evaluation.run(common.POLICY[task], scenarios, args.episodes, args.seconds, backend=backend,
                              seed=args.seed, workers=args.workers)
    except ValueError as e:  # EvaluationError, terrain spec errors, PushSpecError, PolicyFileError
        common.fail(str(e))


def _extra(ep: dict, s: int) -> dict:
    """What the summary lacks: falls, and the mean steps of the episodes that fell (None if none did)."""
    fell = ep["success"][s] == 0
    return {"episodes_fell": int(fell.sum()),
            "steps_fail_mean": float(np.mean(ep["steps"][s][fell])) if fell.any() else None}


def _episodes_json(res) -> dict:
    return {k: np.asarray(v).tolist() for k, v in res.episodes.items()}


def _header(args, name: str) -> dict:
    return {"experiment": name, "command": "python experiments/sweeps.py " + shlex.join(sys.argv[1:]),
            "backends": list(common.backends(args)), "episodes": args.episodes, "seconds": args.seconds,
            "control_dt": 0.008, "seed": args.seed, "quick": bool(args.quick), "custom": bool(args.custom),
            "wall_s": {}}


def slope_sweep(args) -> tuple[dict, list[dict]]:
    from mjx_digit import evaluation

    angles = parse_angles(args.angles) if args.angles is not None else parse_angles(",".join(map(str, ANGLES[args.quick])))
    scenarios = [evaluation.Scenario(terrain=f"slope:{a:g}") for a in angles]
    out = _header(args, "slope-sweep") | {"policy": common.POLICY["slope"],
                                          "policy_sha256": common.file_sha256(common.POLICY["slope"]), "angles_deg": angles,
                                          "per_backend": {}, "episode_metrics": {}}
    rows = []
    for b in common.backends(args):
        res = _evaluate(args, "slope", scenarios, b)
        out["wall_s"][b] = res.wall_s
        per = []
        for s, a in enumerate(angles):
            row = {"angle_deg": a, "terrain": scenarios[s].terrain} | res.summaries[s] | _extra(res.episodes, s)
            per.append(row)
            rows.append({"backend": b} | row)
        out["per_backend"][b] = per
        out["episode_metrics"][b] = _episodes_json(res)
    return out, rows


def velocity(args) -> tuple[dict, list[dict]]:
    from mjx_digit import evaluation

    vels = parse_velocities(args.velocities) if args.velocities is not None else list(VELOCITIES[args.quick])
    out = _header(args, "velocity") | {
        "policies": {t: common.POLICY[t] for t in ("slope", "stair")},
        "policy_sha256": common.policy_sha256s(("slope", "stair")), "velocities_mps": vels,
        "terrains": [{"name": n, "policy": t, "terrain": spec} for n, t, spec in VELOCITY_TERRAINS],
        "per_backend": {}, "episode_metrics": {}}
    rows = []
    for b in common.backends(args):
        out["wall_s"][b] = 0.0
        per, eps = [], {}
        for task in ("slope", "stair"):
            ters = [(n, spec) for n, t, spec in VELOCITY_TERRAINS if t == task]
            scen = [evaluation.Scenario(terrain=spec, speed=v) for _, spec in ters for v in vels]
            res = _evaluate(args, task, scen, b)
            out["wall_s"][b] += res.wall_s
            for s, sc in enumerate(scen):
                name = ters[s // len(vels)][0]
                row = {"terrain_name": name, "terrain": sc.terrain, "policy": task, "target_mps": sc.speed} \
                    | res.summaries[s] | _extra(res.episodes, s)
                per.append(row)
                rows.append({"backend": b} | row)
                eps[f"{name}@{sc.speed:g}"] = {k: np.asarray(v[s]).tolist() for k, v in res.episodes.items()}
        out["per_backend"][b] = per
        out["episode_metrics"][b] = eps
    return out, rows


def _pooled(values: np.ndarray) -> tuple[float | None, float | None, int]:
    v = np.asarray(values, np.float64).ravel()
    v = v[np.isfinite(v)]
    if v.size == 0:
        return None, None, 0
    return float(np.mean(v)), float(np.std(v)), int(v.size)


def cot(args) -> tuple[dict, list[dict]]:
    from mjx_digit import evaluation

    bs = common.backends(args)
    out = _header(args, "cot") | {
        "policies": {t: common.POLICY[t] for t in ("slope", "stair")},
        "policy_sha256": common.policy_sha256s(("slope", "stair")),
        "groups": {g: {"policy": t, "variants": list(v)} for g, (t, v) in COT_GROUPS.items()},
        "paper": {g: {"ours_mean": p[0][0], "ours_std": p[0][1],
                      "baseline_nn_mean": p[1][0] if p[1] else None, "baseline_nn_std": p[1][1] if p[1] else None}
                  for g, p in PAPER_COT.items()},
        "per_backend": {}, "variants": {}}
    for b in bs:
        out["wall_s"][b] = 0.0
        pooled, variants = {}, {}
        for task in ("slope", "stair"):
            groups = [g for g, (t, _) in COT_GROUPS.items() if t == task]
            specs = [spec for g in groups for spec in COT_GROUPS[g][1]]
            res = _evaluate(args, task, [evaluation.Scenario(terrain=s) for s in specs], b)
            out["wall_s"][b] += res.wall_s
            for g in groups:
                idx = [specs.index(s) for s in COT_GROUPS[g][1]]
                ep = {k: np.asarray(v)[idx] for k, v in res.episodes.items()}
                c_mean, c_std, c_n = _pooled(ep["cot"])
                p_mean, p_std, p_n = _pooled(ep["cot_pos"])
                pooled[g] = {"episodes": int(ep["success"].size), "success_rate": float(np.mean(ep["success"])),
                             "cot_mean": c_mean, "cot_std": c_std, "cot_n": c_n,
                             "cot_pos_mean": p_mean, "cot_pos_std": p_std, "cot_pos_n": p_n,
                             "distance_m_mean": float(np.mean(ep["distance_m"]))}
                for s in idx:
                    variants[specs[s]] = {"group": g} | res.summaries[s] | {
                        "cot": np.asarray(res.episodes["cot"][s]).tolist(),
                        "cot_pos": np.asarray(res.episodes["cot_pos"][s]).tolist(),
                        "success": np.asarray(res.episodes["success"][s]).tolist()}
        out["per_backend"][b] = pooled
        out["variants"][b] = variants
    rows = []
    for g in COT_GROUPS:
        (pm, ps), base = PAPER_COT[g]
        row = {"group": g, "variants": " ".join(COT_GROUPS[g][1]), "paper_cot_mean": pm, "paper_cot_std": ps,
               "baseline_nn_cot_mean": base[0] if base else None, "baseline_nn_cot_std": base[1] if base else None}
        for b in bs:
            r = out["per_backend"][b][g]
            for k in ("cot_mean", "cot_std", "cot_pos_mean", "cot_pos_std", "success_rate", "episodes", "cot_n"):
                row[f"{k}_{b}"] = r[k]
        rows.append(row)
    return out, rows


# ----------------------------------------------------------------------------------------------- figures

STYLE = {"mjx": "-", "mujoco": "--"}


def _nan(x):
    return np.nan if x is None else x


def slope_figure(out: dict, path) -> None:
    panels = [("success_rate", "success rate"), ("distance_m_mean", "distance (m)"),
              ("steps_mean", "steps before failure"), ("in_band_frac", "torso in-band share"), ("cot_mean", "CoT")]
    fig, grid = common.figure(2, 3, figsize=(12, 6.4))
    axes = list(grid.ravel())
    axes[-1].axis("off")
    for b, per in out["per_backend"].items():
        x = [r["angle_deg"] for r in per]
        for ax, (key, label) in zip(axes, panels):
            y = np.array([_nan(r[key]) for r in per], float)
            if key == "cot_mean":
                e = np.array([_nan(r["cot_std"]) for r in per], float)
                ax.fill_between(x, y - e, y + e, alpha=0.2)
            ax.plot(x, y, STYLE[b], marker="o", ms=3, label=BACKEND_LABEL[b])
            ax.set_xlabel("slope (deg)")
            ax.set_ylabel(label)
    axes[0].set_ylim(-0.05, 1.05)
    axes[0].legend()
    fig.suptitle(f"pi_slope, {out['episodes']} episodes of {out['seconds']:g} s per angle")
    common.save_figure(fig, path)


def velocity_figure(out: dict, path) -> None:
    fig, axes = common.figure(1, 2, figsize=(10, 3.8))
    colors = {}
    for b, per in out["per_backend"].items():
        for t in out["terrains"]:
            rs = [r for r in per if r["terrain_name"] == t["name"]]
            x = [r["target_mps"] for r in rs]
            for ax, key in zip(axes, ("distance_m_mean", "steps_mean")):
                (line,) = ax.plot(x, [r[key] for r in rs], STYLE[b], marker="o", ms=3, color=colors.get(t["name"]),
                                  label=f"{t['name']} ({BACKEND_LABEL[b]})" if len(out["per_backend"]) > 1 else t["name"])
                colors[t["name"]] = line.get_color()
    axes[0].set_ylabel("distance travelled (m)")
    axes[1].set_ylabel("steps before failure (mean)")
    for ax in axes:
        ax.set_xlabel("target velocity v_x^d (m/s)")
    axes[1].legend(fontsize=7)
    fig.suptitle(f"terrain vs target velocity, {out['episodes']} episodes of {out['seconds']:g} s")
    common.save_figure(fig, path)


def cot_figure(out: dict, path) -> None:
    groups = list(COT_GROUPS)
    bars = [("paper (ours)", [PAPER_COT[g][0] for g in groups]),
            ("paper (baseline NN)", [PAPER_COT[g][1] or (np.nan, np.nan) for g in groups])]
    for b, pooled in out["per_backend"].items():
        bars.append((f"{BACKEND_LABEL[b]} cot", [(_nan(pooled[g]["cot_mean"]), _nan(pooled[g]["cot_std"])) for g in groups]))
        bars.append((f"{BACKEND_LABEL[b]} cot_pos", [(_nan(pooled[g]["cot_pos_mean"]), _nan(pooled[g]["cot_pos_std"])) for g in groups]))
    fig, ax = common.figure(figsize=(8, 4))
    w = 0.8 / len(bars)
    x = np.arange(len(groups))
    for i, (label, ms) in enumerate(bars):
        m = np.array([v[0] for v in ms], float)
        s = np.array([v[1] for v in ms], float)
        ax.bar(x - 0.4 + w * (i + 0.5), m, w, yerr=s, capsize=2, label=label)
    ax.set_xticks(x, groups)
    ax.set_ylabel("cost of transport")
    ax.legend(fontsize=7)
    ax.set_title(f"Table I: CoT, {out['episodes']} episodes of {out['seconds']:g} s per variant")
    common.save_figure(fig, path)


def main(argv=None) -> int:
    args = parse_args(argv)
    name = FOLDER[args.experiment]
    compute = {"slope-sweep": slope_sweep, "velocity": velocity, "cot": cot}[args.experiment]
    out, rows = compute(args)  # everything is computed before any folder or file is made
    d = common.out_dir(args, name)
    if args.experiment == "slope-sweep":
        common.write_csv(d / "results.csv", rows)
        slope_figure(out, d / "slope_sweep.png")
    elif args.experiment == "velocity":
        common.write_csv(d / "results.csv", rows)
        velocity_figure(out, d / "velocity.png")
    else:
        common.write_csv(d / "cot.csv", rows)
        cot_figure(out, d / "cot.png")
    common.write_json(d / "results.json", out)
    print(f"wrote {d} ({', '.join(f'{BACKEND_LABEL[b]} {t:.1f} s' for b, t in out['wall_s'].items())})")
    return 0


# ------------------------------------------------------------------------------------------------ report


def _f(x, digits=2) -> str:
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.{digits}f}"


def _pm(m, s, digits=3) -> str:
    return "–" if m is None else f"{m:.{digits}f} ± {_f(s, digits)}"


def _table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def _band(per: list[dict]) -> tuple[float, float] | None:
    """The contiguous angle range around 0 deg (or the nearest angle to it) where success >= SUCCESS_BAND."""
    ok = [r["success_rate"] >= SUCCESS_BAND for r in per]
    if not any(ok):
        return None
    angles = [r["angle_deg"] for r in per]
    centre = min((i for i in range(len(per)) if ok[i]), key=lambda i: abs(angles[i]))
    lo = hi = centre
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    while hi < len(per) - 1 and ok[hi + 1]:
        hi += 1
    return angles[lo], angles[hi]


def _slope_section(d: pathlib.Path, res: dict, rel: str) -> list[str]:
    bs = res["backends"]
    header = ["angle (deg)"] + [f"{c} ({BACKEND_LABEL[b]})" for b in bs
                                for c in ("success", "distance m", "steps", "in-band", "CoT")]
    rows = []
    for i, a in enumerate(res["angles_deg"]):
        row = [f"{a:g}"]
        for b in bs:
            r = res["per_backend"][b][i]
            row += [_f(r["success_rate"]), _f(r["distance_m_mean"]), f"{r['steps_mean']:.0f}", _f(r["in_band_frac"]),
                    _pm(r["cot_mean"], r["cot_std"], 2)]
        rows.append(row)
    parts = []
    for b in bs:
        band = _band(res["per_backend"][b])
        parts.append(f"no angle reaches {SUCCESS_BAND:.0%} success {BACKEND_LABEL[b] if b != 'mujoco' else 'natively'}"
                     if band is None else
                     f"success >= {SUCCESS_BAND:.0%} from {band[0]:g} to {band[1]:g} deg "
                     f"{'natively' if b == 'mujoco' else 'in MJX'}")
    return [_table(header, rows), "",
            f"Interpretation: {'; '.join(parts)} (the paper: inclines up to 25 deg, declines down to -20 deg).", "",
            f"![slope sweep]({rel}/slope_sweep.png)", "",
            f"Figure: success, distance, steps before failure, torso in-band share and CoT vs slope angle, "
            f"one line per backend.", ""]


def _velocity_section(d: pathlib.Path, res: dict, rel: str) -> list[str]:
    bs = res["backends"]
    header = ["terrain", "v_x^d (m/s)"] + [f"{c} ({BACKEND_LABEL[b]})" for b in bs
                                            for c in ("success", "distance m", "steps", "speed m/s")]
    rows = []
    n = len(res["per_backend"][bs[0]])
    for i in range(n):
        r0 = res["per_backend"][bs[0]][i]
        row = [f"{r0['terrain_name']} (`{r0['terrain']}`)", f"{r0['target_mps']:g}"]
        for b in bs:
            r = res["per_backend"][b][i]
            row += [_f(r["success_rate"]), _f(r["distance_m_mean"]), f"{r['steps_mean']:.0f}", _f(r["speed_mps_mean"])]
        rows.append(row)
    b = "mujoco" if "mujoco" in bs else bs[0]
    best = []
    for t in res["terrains"]:
        rs = [r for r in res["per_backend"][b] if r["terrain_name"] == t["name"]]
        ok = [r for r in rs if r["success_rate"] >= SUCCESS_BAND]
        top = max(ok, key=lambda r: (r["distance_m_mean"], r["steps_mean"])) if ok else None
        best.append(f"{t['name']} {'none' if top is None else format(top['target_mps'], 'g')}")
    where = "natively" if b == "mujoco" else "in MJX"
    return [_table(header, rows), "",
            f"Interpretation: the target velocity of the longest walk with success >= {SUCCESS_BAND:.0%} {where} (m/s): "
            f"{', '.join(best)} (the paper: sinusoid 0.1, incline/decline/varying 0.2, stairs ~0.4).", "",
            f"![terrain vs target velocity]({rel}/velocity.png)", "",
            "Figure: distance travelled and steps before failure vs target velocity, a line per terrain.", ""]


def _cot_section(d: pathlib.Path, res: dict, rel: str) -> list[str]:
    bs = res["backends"]
    header = ["terrain", "paper (ours)", "paper (baseline NN)"] + [
        f"{c} ({BACKEND_LABEL[b]})" for b in bs for c in ("CoT", "CoT pos", "success")]
    rows = []
    for g in COT_GROUPS:
        (pm, ps), base = PAPER_COT[g]
        row = [g, _pm(pm, ps, 4), _pm(base[0], base[1], 4) if base else "–"]
        for b in bs:
            r = res["per_backend"][b][g]
            row += [_pm(r["cot_mean"], r["cot_std"]), _pm(r["cot_pos_mean"], r["cot_pos_std"]), _f(r["success_rate"])]
        rows.append(row)
    b = "mujoco" if "mujoco" in bs else bs[0]
    ours = {g: res["per_backend"][b][g]["cot_mean"] for g in COT_GROUPS}
    known = [g for g in COT_GROUPS if ours[g] is not None]
    order = sorted(known, key=lambda g: ours[g])
    paper_order = sorted(COT_GROUPS, key=lambda g: PAPER_COT[g][0][0])
    ratios = [ours[g] / PAPER_COT[g][0][0] for g in known]
    where = "natively" if b == "mujoco" else "in MJX"
    if known:
        same = order == [g for g in paper_order if g in known]
        paper = "the paper's order" if same else "paper: " + " < ".join(paper_order)
        line = (f"Interpretation: {where}, CoT ascends {' < '.join(order)} ({paper}); "
                f"ours is {min(ratios):.1f}x to {max(ratios):.1f}x the paper's.")
    else:
        line = f"Interpretation: no episode walked far enough for a CoT {where}."
    return [_table(header, rows), "", line, "",
            f"![cost of transport]({rel}/cot.png)", "",
            "Figure: CoT (mean ± std over the pooled episodes) beside the paper's Table I.", ""]


def report(results_root: pathlib.Path) -> str:
    """Markdown sections for the slope sweep, velocity and CoT experiments from the result folders under
    `results_root` (the full folder if present, else the -quick one; a line for each missing one)."""
    results_root = pathlib.Path(results_root)
    titles = {"slope-sweep": "Slope sweep (pi_slope)",
              "velocity": "Terrain vs target velocity (Fig. 8)",
              "cot": "Cost of transport (Table I)"}
    sections = {"slope-sweep": _slope_section, "velocity": _velocity_section, "cot": _cot_section}
    lines = []
    for exp in EXPERIMENTS:
        name = FOLDER[exp]
        lines += [f"### {titles[exp]}", ""]
        found = common.results_folder(results_root, name)
        d = None if found is None else results_root / found
        if d is None:
            lines += [f"Not run yet: no `{name}/` or `{name}-quick/` results (`python experiments/sweeps.py {exp}`).", ""]
            continue
        try:
            res = json.loads((d / "results.json").read_text())
            body = sections[exp](d, res, d.relative_to(results_root).as_posix())
        except (OSError, ValueError, KeyError, TypeError, IndexError) as e:
            lines += [f"Results in `{d.name}/` could not be read: {e!r}.", ""]
            continue
        size = ("quick" if res.get("quick") else "full") + (", sizes overridden" if res.get("custom") else "")
        lines += [f"From `{d.name}/` ({size}: {res['episodes']} episode(s) of "
                  f"{res['seconds']:g} s per scenario; {', '.join(BACKEND_LABEL[b] for b in res['backends'])}).", ""]
        lines += body
        lines += [f"Command: `{res['command']}`", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
