"""Issue 17: the paper's joint-space baseline and brax's own trainers beside our ARS, on our model.

    python experiments/baselines.py train    [--quick] [--minutes M] [--trainers NAME,...]   # one GPU
    python experiments/baselines.py evaluate [--quick] [--backend mjx|mujoco|both] [--workers N]
    python experiments/baselines.py all      [...]                                          # both, in turn

`train` runs every trainer of TRAINERS on the slope task, one after another on the one device, each through
`python -m mjx_digit.train` with the same time cap (--minutes, counted from launch, compilation included), into `runs/<out's name>/NAME/`, and copies each exported policy to `<out>/policies/NAME.npz`
and its metrics.csv to `<out>/NAME_metrics.csv`.
From each run's metrics.csv: wall-clock and env steps to the first evaluation with >= 90 % survival on the
slope training set (PPO, brax-ARS: brax's evaluation of the deterministic policy on the training
distribution; our ARS: the survival of the iteration's perturbed rollouts, which the unperturbed policy
does at least as well as in practice, so its figure is conservative), and parameters learned.

`evaluate` plays the slope sweep (sweeps.ANGLES) and the cost of transport of the slope groups of Table I
(sweeps.COT_GROUPS: slope, varying slope) for every policy in `<out>/policies/` and the committed pi_slope,
and writes results.json, slope_sweep.csv, cot.csv and slope_sweep.png. Default out:
experiments/results/baselines[-quick]/. `report(results_root)` renders the section of REPORT.md.
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import os
import pathlib
import shutil
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import common  # noqa: E402
from mjx_digit import cli_args  # noqa: E402
import sweeps  # noqa: E402

# name -> (algo, preset, quick preset)
TRAINERS = {
    "ars": ("ars", "full", "smoke"),
    "ppo": ("ppo", "full", "smoke"),
    "brax-ars-default": ("brax-ars", "default", "smoke"),
    "brax-ars-batch": ("brax-ars", "full", "smoke"),
}
SURVIVAL = 0.9
FOLDER = "baselines"
LABEL = {"ars": "ours: ARS, linear task space (masked)", "ppo": "PPO, MLP 2x64, joint space (brax)",
         "brax-ars-default": "brax ARS, dense linear, brax defaults", "brax-ars-batch": "brax ARS, dense linear, our batch",
         "committed": "committed pi_slope (ARS)"}


def _sha256(path) -> str:
    return hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()


def _label(name: str, entry: dict, committed_sha256: str, short: bool = False) -> str:
    """The report's name of a policy (short: the figure's, its results name); "committed" measured on a
    file other than the committed pi_slope (`committed_sha256`, its hash now; results.json keeps each
    policy's) says so, with the first digits of its hash."""
    if name == "committed" and entry.get("sha256") and entry["sha256"] != committed_sha256:
        return (f"previous pi_slope ({entry['sha256'][:8]})" if short
                else f"the previous committed pi_slope (ARS, sha256 {entry['sha256'][:8]})")
    return name if short else LABEL.get(name, name)


def build_parser():
    p = common.parser("baselines", __doc__)
    p.add_argument("stage", choices=("train", "evaluate", "all"))
    p.add_argument("--minutes", type=float, default=7.5, help="time cap of each training, from launch")
    p.add_argument("--trainers", default=",".join(TRAINERS), help=f"comma list of {', '.join(TRAINERS)}")
    p.add_argument("--episodes", type=cli_args.positive_int, default=None, help="evaluate: episodes per scenario (full 16, quick 2)")
    p.add_argument("--seconds", type=cli_args.positive, default=None, help="evaluate: episode seconds (full 20, quick 4)")
    p.add_argument("--policies", default=None,
                   help="evaluate: comma list of the policies to play (committed and <out>/policies/'s names; default "
                        "all); the results of the others, and of other backends, are kept from results.json where it "
                        "was made with the same angles, episodes and seconds")
    return p


def parse_args(argv=None):
    args = build_parser().parse_args(argv)
    args.trainers = [t.strip() for t in args.trainers.split(",") if t.strip()]
    unknown = [t for t in args.trainers if t not in TRAINERS]
    if unknown or not args.trainers:
        common.fail(f"--trainers: unknown {unknown}; expected a comma list of {', '.join(TRAINERS)}")
    if not (math.isfinite(args.minutes) and args.minutes > 0):
        common.fail(f"--minutes must be > 0, got {args.minutes}")
    episodes, seconds = sweeps.SIZES[args.quick]
    args.episodes = episodes if args.episodes is None else args.episodes
    args.seconds = seconds if args.seconds is None else args.seconds
    if args.policies is not None:
        args.policies = [t.strip() for t in args.policies.split(",") if t.strip()]
        if not args.policies:
            common.fail("--policies: an empty list")
    return args


# ------------------------------------------------------------------------------------------------ train

def _rows(path) -> list[dict]:
    if not os.path.exists(path):
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def to_survival(run_dir, algo: str, threshold: float = SURVIVAL) -> dict:
    """From a run's metrics.csv: wall-clock (s, training time: ARS its iterations' sum, brax's trainers
    their own wall clock since launch) and env steps to the first row with survival >= threshold, and the
    last row's survival (None where no row)."""
    rows = _rows(os.path.join(run_dir, "metrics.csv"))
    out = {"reached": False, "wall_s": None, "env_steps": None, "final_survival": None, "rows": len(rows)}
    if not rows:
        return out
    if algo == "ars":
        cfg = json.load(open(os.path.join(run_dir, "config.json")))["ars"]
        per_iteration = 2 * cfg["directions"] * cfg["episodes_per_direction"] * round(cfg["episode_seconds"] / cfg["step_seconds"])
        wall = np.cumsum([float(r["iteration_s"]) for r in rows])
        steps = [int(r["iteration"]) * per_iteration for r in rows]
    else:
        wall = [float(r["wall_s"]) for r in rows]
        steps = [int(float(r["env_steps"])) for r in rows]
    surv = [float(r["survival_rate"]) for r in rows]
    out["final_survival"] = surv[-1]
    for w, s, v in zip(wall, steps, surv):
        if v >= threshold:
            out.update(reached=True, wall_s=float(w), env_steps=int(s))
            break
    return out


def parameters(policy_path: str) -> int:
    """Numbers the trainer learned: the mask's entries of a linear policy, every weight of an MLP."""
    from mjx_digit import export, mlp

    if mlp.is_mlp_file(policy_path):
        return int(sum(w.size + b.size for w, b in mlp.load(policy_path).weights))
    pol = export.load_policy(policy_path)
    return int(pol.mask.sum())


def train(args, out: pathlib.Path) -> dict:
    runs, pols = common.ROOT / "runs" / out.name, out / "policies"  # run directories (checkpoints) stay out of results
    pols.mkdir(parents=True, exist_ok=True)
    path = out / "training.json"
    record = json.load(open(path)) if path.exists() else {"trainers": {}}
    record.update(minutes=args.minutes, quick=bool(args.quick))
    for name in args.trainers:
        algo, full, quick = TRAINERS[name]
        preset = quick if args.quick else full
        run_dir = runs / name
        if run_dir.exists():
            shutil.rmtree(run_dir)  # a fresh run: the comparison is of launch-to-policy times
        cmd = [sys.executable, "-m", "mjx_digit.train", "--algo", algo, "--task", "slope", "--preset", preset,
               "--run-dir", str(run_dir), "--seed", str(args.seed)]
        # the same time cap for every trainer (brax's ARS: its preset's num_timesteps is only an upper bound)
        cmd += ["--max-minutes", str(args.minutes)] + ([] if args.quick or algo != "ars" else ["--iterations", "1000"])
        t0 = time.perf_counter()
        with open(out / f"{name}.log", "w") as log:
            rc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT).returncode
        wall = time.perf_counter() - t0
        entry = {"algo": algo, "preset": preset, "command": " ".join(cmd[1:]), "exit_code": rc, "launch_to_end_s": wall,
                 "minutes": args.minutes}  # its own cap: trainers may run in separate calls
        src = run_dir / "policy.npz"
        if rc == 0 and src.exists():
            shutil.copy(src, pols / f"{name}.npz")
            entry["parameters"] = parameters(str(src))
        entry["to_survival"] = to_survival(run_dir, algo)
        if (run_dir / "metrics.csv").exists():
            shutil.copy(run_dir / "metrics.csv", out / f"{name}_metrics.csv")
        record["trainers"][name] = entry
        common.write_json(path, record)  # after every trainer: a call cut short keeps what finished
        print(json.dumps({name: entry}), flush=True)
    return record


# --------------------------------------------------------------------------------------------- evaluate

def _policies(out: pathlib.Path) -> dict[str, str]:
    found = {p.stem: str(p) for p in sorted((out / "policies").glob("*.npz"))} if (out / "policies").is_dir() else {}
    return {"committed": common.POLICY["slope"], **found}


def evaluate(args, out: pathlib.Path) -> dict:
    from mjx_digit import evaluation

    lo, hi, step = sweeps.ANGLES[args.quick]
    angles = sweeps.parse_angles(f"{lo},{hi},{step}")
    sweep_sc = [evaluation.Scenario(terrain=f"slope:{a:g}") for a in angles]
    groups = {g: v for g, (t, v) in sweeps.COT_GROUPS.items() if t == "slope"}
    cot_specs = [s for v in groups.values() for s in v]
    found = _policies(out)
    chosen = list(found) if args.policies is None else args.policies
    unknown = [n for n in chosen if n not in found]
    if unknown:
        common.fail(f"--policies: no policy {unknown} (found: {', '.join(found)})")
    res_all = {"angles_deg": angles, "episodes": args.episodes, "seconds": args.seconds, "seed": args.seed, "backends": [],
               "paper_cot": {g: sweeps.PAPER_COT[g] for g in groups}, "policies": {}}
    sha = {n: _sha256(p) for n, p in found.items()}
    kept = json.load(open(out / "results.json")) if (out / "results.json").exists() else None
    if kept and all(kept.get(k) == res_all[k] for k in ("angles_deg", "episodes", "seconds", "seed")):
        # the other policies' and backends' results stay, where made of the same file (a policy retrained or
        # gone from policies/ loses them)
        res_all["policies"] = {n: e for n, e in kept["policies"].items() if n in found and e.get("sha256") == sha[n]}
    for name in chosen:
        path = found[name]
        entry = res_all["policies"].get(name, {})
        entry = {"path": os.path.relpath(path, common.ROOT), "sha256": sha[name], "sweep": entry.get("sweep", {}),
                 "cot": entry.get("cot", {})}
        for b in common.backends(args):
            try:
                res = evaluation.run(path, sweep_sc, args.episodes, args.seconds, backend=b, seed=args.seed, workers=args.workers)
                cres = evaluation.run(path, [evaluation.Scenario(terrain=s) for s in cot_specs], args.episodes, args.seconds,
                                      backend=b, seed=args.seed, workers=args.workers)
            except ValueError as e:
                common.fail(f"{path}: {e}")
            entry["sweep"][b] = [{"angle_deg": a} | res.summaries[i] | sweeps._extra(res.episodes, i) for i, a in enumerate(angles)]
            pooled = {}
            for g, specs in groups.items():
                idx = [cot_specs.index(s) for s in specs]
                m, sd, n = sweeps._pooled(np.asarray(cres.episodes["cot"])[idx])
                pooled[g] = {"cot_mean": m, "cot_std": sd, "cot_n": n,
                             "success_rate": float(np.mean(np.asarray(cres.episodes["success"])[idx]))}
            entry["cot"][b] = pooled
            res_all["policies"][name] = entry
            res_all["backends"] = sorted({b for e in res_all["policies"].values() for b in e["sweep"]})
            common.write_json(out / "results.json", res_all)  # after every (policy, backend): a cut run keeps them
    sweep_rows = [{"policy": n, "backend": b} | r for n, e in res_all["policies"].items() for b, per in e["sweep"].items()
                  for r in per]
    cot_rows = [{"policy": n, "backend": b, "group": g} | c for n, e in res_all["policies"].items()
                for b, pooled in e["cot"].items() for g, c in pooled.items()]
    common.write_csv(out / "slope_sweep.csv", sweep_rows)
    common.write_csv(out / "cot.csv", cot_rows)
    _figure(res_all, out / "slope_sweep.png")
    return res_all


# the sweep's panels: (field of a sweep row, axis label); steps_fail_mean is None where no episode fell
PANELS = (("success_rate", "success rate"), ("distance_m_mean", "distance walked (m)"),
          ("steps_fail_mean", "control steps before a fall (mean of falls)"),
          ("in_band_frac", "live steps with the torso in the paper's bands"))


def _value(row, field) -> float:
    v = row.get(field)
    return float("nan") if v is None else float(v)


def _figure(res: dict, path) -> None:
    fig, axes = common.figure(2, 2, figsize=(11, 7.5))
    axes = np.asarray(axes).ravel()
    committed = _sha256(common.POLICY["slope"])
    for k, (name, entry) in enumerate(res["policies"].items()):
        for b, per in entry["sweep"].items():  # a colour per policy, a line style per backend
            a = [r["angle_deg"] for r in per]
            style = dict(color=f"C{k}", marker="o", ms=3)
            for ax, (field, _) in zip(axes, PANELS):
                ax.plot(a, [_value(r, field) for r in per], sweeps.STYLE[b], label=f"{_label(name, entry, committed, short=True)} ({b})", **style)
    for ax, (field, label) in zip(axes, PANELS):
        ax.set(xlabel="slope (deg)", ylabel=label)
    axes[0].set_ylim(-0.05, 1.05)
    axes[3].set_ylim(-0.05, 1.05)
    axes[0].legend(fontsize=7)
    common.save_figure(fig, path)


def _summary(per: list[dict]) -> dict:
    """One sweep's numbers in a line: the contiguous range around 0 deg where success >= sweeps.SUCCESS_BAND
    (sweeps._band, as the Section V slope sweep reports it), the mean distance, the mean control steps before a
    fall (over the angles where any episode fell) and the mean in-band fraction."""
    fails = [_value(r, "steps_fail_mean") for r in per if r.get("steps_fail_mean") is not None]
    return {"range": sweeps._band(per), "distance": float(np.mean([_value(r, "distance_m_mean") for r in per])),
            "steps_fail": float(np.mean(fails)) if fails else None, "fell_at": len(fails),
            "band": float(np.nanmean([_value(r, "in_band_frac") for r in per]))}


# ---------------------------------------------------------------------------------------------- report

def report(results_root) -> str:
    folder = common.results_folder(results_root, FOLDER)
    if folder is None:
        return ""
    d = pathlib.Path(results_root) / folder
    lines = ["## Baselines: joint-space PPO and brax's ARS beside ours (Section V-A)", ""]
    tr = json.load(open(d / "training.json")) if (d / "training.json").exists() else None
    if tr:
        lines += ["Training on the slope task, each capped at its minutes from launch (older brax-ARS records: an env-step budget):", "",
                  "| trainer | cap (min) | parameters | to >= 90 % survival (s) | env steps then | final survival | launch to end (s) |",
                  "|---|---|---|---|---|---|---|"]
        for name, e in tr["trainers"].items():
            ts = e.get("to_survival", {})
            reached = _f(ts.get('wall_s'), 0) if ts.get('reached') else 'not reached'
            if e.get("exit_code"):  # a trainer that crashed is not one that failed to learn
                reached += f" (the run failed: exit {e['exit_code']}, `{name}.log`)"
            cap = e.get("minutes", tr.get("minutes"))  # older records: one cap for all; brax-ARS's then None (a step budget)
            lines.append(f"| {LABEL.get(name, name)} | {_f(cap, 1) if cap else '-'} | {e.get('parameters', '-')} | {reached} | "
                         f"{ts.get('env_steps') or '-'} | {_f(ts.get('final_survival'))} | {_f(e['launch_to_end_s'], 0)} |")
        lines.append("")
    res = json.load(open(d / "results.json")) if (d / "results.json").exists() else None
    if res:
        committed = _sha256(common.POLICY["slope"])
        lines += [f"Slope sweep ({res['episodes']} episodes of {res['seconds']:g} s per angle), success rate:", ""]
        angles = res["angles_deg"]
        lines += ["| policy (backend) | " + " | ".join(f"{a:g}" for a in angles) + " |", "|---" * (len(angles) + 1) + "|"]
        for name, e in res["policies"].items():
            for b, per in e["sweep"].items():
                lines.append(f"| {_label(name, e, committed)} ({b}) | " + " | ".join(_f(r["success_rate"]) for r in per) + " |")
        lines += ["", "The sweep in a line per policy: the slopes around 0 deg walked by >= 80 % of the episodes, the "
                  "distance (mean over angles), the control steps before a fall (mean over the angles where any "
                  "episode fell; 0.008 s each), the live steps with the torso in the paper's bands (mean over angles):", "",
                  "| policy (backend) | >= 80 % from .. to (deg) | distance (m) | steps before a fall (angles with falls) | "
                  "in bands |", "|---|---|---|---|---|"]
        for name, e in res["policies"].items():
            for b, per in e["sweep"].items():
                m = _summary(per)
                span = "none" if m["range"] is None else f"{m['range'][0]:g} .. {m['range'][1]:g}"
                fell = "-" if m["steps_fail"] is None else f"{m['steps_fail']:.0f} ({m['fell_at']} of {len(per)})"
                lines.append(f"| {_label(name, e, committed)} ({b}) | {span} | {m['distance']:.2f} | {fell} | {m['band']:.2f} |")
        lines += ["", "Cost of transport (mean ± std over the episodes it is defined for, their number in brackets; "
                  "the paper: ours / its NN baseline):", "",
                  "| policy (backend) | " + " | ".join(res["paper_cot"]) + " |", "|---" * (len(res["paper_cot"]) + 1) + "|"]
        lines.append("| paper: linear / NN | " + " | ".join(f"{p[0][0]:.3f} / {p[1][0]:.3f}" if p[1] else f"{p[0][0]:.3f}"
                                                         for p in res["paper_cot"].values()) + " |")
        for name, e in res["policies"].items():
            for b, per in e["cot"].items():
                lines.append(f"| {_label(name, e, committed)} ({b}) | " + " | ".join(
                    f"{_f(per[g]['cot_mean'], 3)} ± {_f(per[g]['cot_std'], 3)}"
                    + (f" ({per[g]['cot_n']})" if "cot_n" in per[g] else "") for g in res["paper_cot"]) + " |")
        lines += ["", f"![slope sweep]({folder}/slope_sweep.png)", ""]
    return "\n".join(lines) + "\n"


def _f(x, digits=2) -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.{digits}f}"


def main(argv=None) -> int:
    args = parse_args(argv)
    out = common.out_dir(args, FOLDER)
    if args.stage in ("train", "all"):
        train(args, out)
    if args.stage in ("evaluate", "all"):
        evaluate(args, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
