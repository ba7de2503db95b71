"""Success and distance against the size of a dynamics shift no policy saw in training: the test of the
paper's central claim (issue 15: "sparse masks transfer where dense matrices overfit") and, for one
policy, its robustness curve.

Each policy walks its task's training set (`train:slope`, `train:stair`, flat for the command task) under
one shift at a time, swept over its size, the rest of the dynamics the model's:

| shift | values (full) | nominal |
|---|---|---|
| `mass` (every body's mass and inertia times) | 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3 | 1.0 |
| `friction` (foot-ground) | 0.3, 0.4, 0.5, 0.7, 1.0, 1.2 | 1.0 |
| `delay_ms` (the command reaches the motors later) | 0, 4, 8 | 0 |

16 episodes of 20 s per point (quick: 2 of 4 s, fewer values), native MuJoCo by default (the robot-side
simulator; `--backend mjx|both`), on each policy's training ground unless `--ground` names one (policies
trained on different grounds compare on one). All points of one policy are one `evaluation.run` call.

    python experiments/shift_sweep.py                                   # the committed pi_slope alone
    python experiments/shift_sweep.py --policies masked=runs/slope/policy.npz,dense=runs/slope_dense/policy.npz
    python experiments/shift_sweep.py --quick --workers 2                # a CPU look

The masked and dense policies of the comparison: `python -m mjx_digit.train --task slope` and the same
with `--dense` (same seed, start and budget; on a GPU `bash experiments/gpu_session.sh train slope
slope+dense`). Writes experiments/results/shift_sweep[-quick]/ (or --out): results.json, results.csv and
shift_sweep.png (success above, distance below, one column per shift, a line per policy).
"""

from __future__ import annotations

import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import common  # noqa: E402

NAME = "shift_sweep"
FULL = {"mass": (0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3), "friction": (0.3, 0.4, 0.5, 0.7, 1.0, 1.2), "delay_ms": (0.0, 4.0, 8.0)}
QUICK = {"mass": (0.8, 1.0, 1.2), "friction": (0.5, 1.0), "delay_ms": (0.0, 8.0)}
UNITS = {"mass": "x", "friction": "", "delay_ms": "ms"}


def _policies(text: str) -> dict[str, str]:
    """NAME=PATH,... (a bare task name or path: named after itself)."""
    out = {}
    for item in [w.strip() for w in text.split(",") if w.strip()]:
        name, eq, path = item.partition("=")
        name, path = (name.strip(), path.strip()) if eq else (pathlib.Path(item).stem, item)
        path = common.POLICY.get(path, path)
        if not name or name in out:
            common.fail(f"--policies: {'an empty' if not name else 'a repeated'} name in {text!r}")
        if not pathlib.Path(path).is_file():
            common.fail(f"--policies: no such policy file {path!r}")
        out[name] = path
    if not out:
        common.fail("--policies: empty")
    return out


def run(args, argv) -> dict:
    from mjx_digit import evaluation, gate

    values = QUICK if args.quick else FULL
    episodes, seconds = (2, 4.0) if args.quick else (16, 20.0)
    wanted = _policies(args.policies)  # bad input: exit 2 before anything is written
    out = common.out_dir(args, NAME)
    policies, rows = {}, []
    for name, path in wanted.items():
        try:
            task = evaluation.load_policy(path).task
        except (evaluation.EvaluationError, ValueError) as e:
            common.fail(f"--policies {name}: {e}")
        ter = gate.terrain_of(task)
        points = [(key, v) for key, vs in values.items() for v in vs]
        scenarios = [evaluation.Scenario(terrain=ter, dynamics=f"{key}={v:g}") for key, v in points]
        entry = {"path": path, "task": task, "terrain": ter, "shifts": {}}
        for backend in common.backends(args):
            try:
                r = evaluation.run(path, scenarios, episodes, seconds, backend=backend, seed=args.seed, workers=max(1, args.workers),
                                   ground_name=args.ground)
            except (evaluation.EvaluationError, ValueError) as e:
                common.fail(str(e))
            entry["ground"] = r.ground
            per = entry["shifts"].setdefault(backend, {})
            for (key, v), s in zip(points, r.summaries):
                per.setdefault(key, []).append({"value": v, "success_rate": s["success_rate"], "distance_m_mean": s["distance_m_mean"]})
                rows.append({"policy": name, "backend": backend, "shift": key, "value": v,
                             "success_rate": s["success_rate"], "distance_m_mean": s["distance_m_mean"]})
            print(f"{name} [{backend}] " + "; ".join(f"{k}: " + " ".join(f"{p['success_rate']:.2f}" for p in ps)
                                                    for k, ps in per.items()), flush=True)
        policies[name] = entry
    doc = {"experiment": NAME, "quick": bool(args.quick), "episodes": episodes, "seconds": seconds, "seed": args.seed,
           "values": values, "backends": list(common.backends(args)), "policies": policies,
           "friction_directions": FRICTION_DIRECTIONS,
           "command": ("python experiments/shift_sweep.py " + " ".join(argv)).strip()}
    common.write_json(out / "results.json", doc)
    common.write_csv(out / "results.csv", rows)
    _figure(doc, out / "shift_sweep.png")
    print(f"wrote {out}")
    return doc


def _figure(doc, path) -> None:
    keys = list(doc["values"])
    fig, axes = common.figure(2, len(keys), figsize=(4 * len(keys), 6), squeeze=False)
    for name, entry in doc["policies"].items():
        for backend, per in entry["shifts"].items():
            for j, key in enumerate(keys):
                pts = per.get(key, [])
                xs = [p["value"] for p in pts]
                style = "-o" if backend == "mujoco" else "--s"
                axes[0][j].plot(xs, [p["success_rate"] for p in pts], style, label=f"{name} ({backend})")
                axes[1][j].plot(xs, [p["distance_m_mean"] for p in pts], style, label=f"{name} ({backend})")
    for j, key in enumerate(keys):
        axes[0][j].set_title(f"{key} shift")
        axes[0][j].set_ylim(-0.05, 1.05)
        axes[0][j].set_ylabel("success")
        axes[1][j].set_ylabel("distance (m)")
        axes[1][j].set_xlabel(f"{key} ({UNITS[key]})" if UNITS[key] else key)
        for i in range(2):
            axes[i][j].grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle(f"{doc['episodes']} episodes of {doc['seconds']:g} s of each policy's training set per point")
    common.save_figure(fig, path)


# what a friction value shifts (randomize.apply / apply_native): recorded in results.json, so that the report
# can tell a run from before session 36, whose friction axis was the sideways coefficient alone
FRICTION_DIRECTIONS = "both sliding directions"


def report(results_root) -> str:
    doc, folder = common.load_results(results_root, NAME)
    if doc is None:
        return ""
    lines = ["## Dynamics shifts: success against the size of the shift (issue 15, the paper's mask claim)", "",
             f"From `{folder}/` ({doc['episodes']} episodes of {doc['seconds']:g} s of each policy's training set per "
             "point). Success rate (mean distance, m):", ""]
    if doc.get("friction_directions") != FRICTION_DIRECTIONS:  # a run from before session 36's fix
        lines += ["Its friction axis was measured before the friction shift acted fore-aft (until session 36 only "
                  "the feet's sideways coefficient took the value, the fore-aft one stayed 1.0: BENCHMARKS.md, "
                  "\"The friction shift was half applied\"); rerun it for the shift in both directions.", ""]
    for key, vals in doc["values"].items():
        lines += [f"| {key} | " + " | ".join(f"{v:g}" for v in vals) + " |", "|---" * (len(vals) + 1) + "|"]
        for name, entry in doc["policies"].items():
            for backend, per in entry["shifts"].items():
                cells = {p["value"]: p for p in per.get(key, [])}
                lines.append(f"| {name} ({backend}) | " + " | ".join(
                    f"{cells[v]['success_rate']:.2f} ({cells[v]['distance_m_mean']:.1f})" if v in cells else "-" for v in vals) + " |")
        lines.append("")
    names = list(doc["policies"])
    if len(names) == 1:
        lines.append(f"One policy only ({names[0]}): the masked-versus-dense comparison needs a dense policy trained "
                     "with `train --dense` (a GPU job).")
    lines += ["", f"![dynamics shifts]({folder}/shift_sweep.png)", "", f"Command: `{doc['command']}`", ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    p = common.parser(NAME, __doc__)
    p.add_argument("--policies", default="masked=slope", help="NAME=PATH,... (PATH a .npz or slope|stair|command)")
    p.add_argument("--ground", default=None, choices=("hfield", "boxes"),
                   help="what the terrain is made of (default: each policy's training ground); compare policies "
                        "trained on different grounds on one")
    args = p.parse_args(argv)
    run(args, argv)
    return 0


if __name__ == "__main__":
    sys.exit(main())
