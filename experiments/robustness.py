"""Issue 15's last target row: the policies under dynamics they were not trained on (mass +-15 %, foot
friction 0.5-1.2, +5 ms command delay), each policy on its own terrains, against the nominal dynamics; and
under the robot's motor limits and contact stiffness, which the model idealises (actuator.py), the stiffer
contact and the robot-like mix at the 0.5 ms step (Digit's motor loop) that such a contact needs, natively only.

    python experiments/robustness.py                    # native MuJoCo, 16 episodes of 20 s per cell
    python experiments/robustness.py --quick            # 4 episodes of 5 s: a CPU look
    python experiments/robustness.py --backend both     # MJX beside native

Writes experiments/results/robustness[-quick]/ (or --out): results.json, results.csv (one row per policy x
terrain x dynamics x backend: the evaluation summary and `walked_rate`, the share of episodes without a fall
that covered a quarter of v_x^d T at least) and robustness.png (walked share per dynamics shift).
results.json's `policy_sha256` holds {task: SHA-256 of the policy file its rows were measured with}.
All dynamics of one policy and terrain are one `evaluation.run` call (one MJX compile).
"""

from __future__ import annotations

import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import common  # noqa: E402

NAME = "robustness"
MIN_PROGRESS_FRAC = 0.25  # an episode walked: no fall and at least this share of v_x^d T along the heading (limits.py's rule)
SHIFTS = {  # label: evaluate --dynamics spec (randomize.parse_spec)
    "nominal": "",
    "mass -15%": "mass=0.85",
    "mass +15%": "mass=1.15",
    "friction 0.5": "friction=0.5",
    "friction 1.2": "friction=1.2",
    "delay +5 ms": "delay_ms=5",
    "all worst": "mass=1.15,friction=0.5,delay_ms=5",
    # the robot where the model idealises it (issue 15; actuator.py): Digit's motor limits, its stiffer contact.
    # A contact time constant below two simulation steps is simulated as two (MuJoCo's refsafe: 0.008 s at the
    # model's 4 ms), so the public model's 0.005 s runs natively at its 0.5 ms step, which is also Digit's
    # 2 kHz motor loop: the torque PD of deploy.Controller at every step (the first row alone, the second with it)
    "Digit motors": "torque_speed=1,toe_coupling=1",
    "0.5 ms step": "timestep_ms=0.5",
    "contact 0.005 s, 0.5 ms": "timestep_ms=0.5,contact_s=0.005",
    "robot-like": "torque_speed=1,toe_coupling=1,timestep_ms=0.5,contact_s=0.005,delay_ms=3",
}
NATIVE_ONLY = tuple(label for label, spec in SHIFTS.items() if "timestep_ms" in spec)  # MJX has the model's step only
TERRAINS = {"slope": ("slope:13", "slope:-13", "varying:10,-10,5,-5"), "stair": ("stairs:0.4,0.085", "stairs:0.4,-0.085"),
            "command": ("flat",)}


def main(argv=None) -> int:
    p = common.parser(NAME, __doc__)
    p.add_argument("--policies", default="slope,stair,command", help="comma list of slope, stair, command")
    p.add_argument("--merge-into", metavar="DIR", help="replace the rows of --policies in DIR's results (a full run of "
                   "the same episodes and seconds) with this run's, keep the others, and rewrite DIR")
    p.add_argument("--merge-from", metavar="RUN_DIR", help="with --merge-into: measure nothing; take the rows of "
                   "--policies from RUN_DIR's results.json (an earlier run, e.g. with --out elsewhere) instead")
    args = p.parse_args(argv)
    tasks = [t.strip() for t in args.policies.split(",") if t.strip()]
    bad = [t for t in tasks if t not in TERRAINS]
    if bad or not tasks:
        common.fail(f"--policies: unknown {bad or 'empty'}; expected a comma list of {', '.join(TERRAINS)}")
    episodes, seconds = (4, 5.0) if args.quick else (16, 20.0)
    command = "python experiments/robustness.py " + " ".join(argv if argv is not None else sys.argv[1:])
    if args.merge_from:
        if not args.merge_into:
            common.fail("--merge-from needs --merge-into DIR (the results its rows replace)")
        run = _run_rows(pathlib.Path(args.merge_from), tasks, episodes, seconds)
        rows, command, sha256 = _merged(pathlib.Path(args.merge_into), run["rows"], tasks, episodes, seconds,
                                        f"{run['command']} (from {args.merge_from})", run["policy_sha256"])
        _write(pathlib.Path(args.merge_into), episodes, seconds, rows, command, sha256)
        print(f"wrote {args.merge_into}")
        return 0
    if args.merge_into:  # refuse a folder it cannot merge into before the measurement, not after it
        _read_run(pathlib.Path(args.merge_into), "--merge-into", episodes, seconds)
    from mjx_digit import evaluation

    out = common.out_dir(args, NAME)
    rows, sha256 = [], common.policy_sha256s(tasks)
    for task in tasks:
        for ter in TERRAINS[task]:
            for backend in common.backends(args):
                labels = [lab for lab in SHIFTS if backend == "mujoco" or lab not in NATIVE_ONLY]
                scenarios = [evaluation.Scenario(terrain=ter, dynamics=SHIFTS[lab]) for lab in labels]
                res = evaluation.run(common.POLICY[task], scenarios, episodes, seconds, backend=backend, seed=args.seed,
                                     workers=args.workers)
                v = evaluation.default_speed(task)
                walked = (res.episodes["success"] > 0.5) & (res.episodes["distance_m"] >= MIN_PROGRESS_FRAC * v * seconds)
                for i, (label, summary) in enumerate(zip(labels, res.summaries)):
                    rows.append(common.summary_row(summary, policy=task, terrain=ter, dynamics=label, spec=SHIFTS[label],
                                                   backend=backend, ground=res.ground, walked_rate=float(walked[i].mean())))
                print(f"{task} {ter} [{backend}] " + ", ".join(f"{label}: {w.mean():.2f}" for label, w in zip(labels, walked)),
                      flush=True)
    if args.merge_into:
        rows, command, sha256 = _merged(pathlib.Path(args.merge_into), rows, tasks, episodes, seconds, command.strip(),
                                        sha256)
        out = pathlib.Path(args.merge_into)
    _write(out, episodes, seconds, rows, command.strip(), sha256)
    print(f"wrote {out}")
    return 0


def _merged(folder: pathlib.Path, rows: list, tasks: list, episodes: int, seconds: float, command: str,
            sha256: dict) -> tuple[list, str, dict]:
    """The rows of folder/results.json with those of `tasks` replaced by `rows`; its command with this one
    appended; its policy_sha256 with those of `tasks` replaced by `sha256` (the hashes `rows` were measured
    with). Exits (common.fail) if that run cannot be read or its episodes or seconds differ from this one's."""
    old = _read_run(folder, "--merge-into", episodes, seconds)
    kept = [r for r in old["rows"] if r["policy"] not in tasks]
    hashes = {t: h for t, h in old["policy_sha256"].items() if t not in tasks}
    hashes |= {t: sha256[t] for t in tasks if t in sha256}
    return kept + rows, f"{old['command']} ; {command} (merged: its {', '.join(tasks)} rows replaced)", hashes


def _run_rows(folder: pathlib.Path, tasks: list, episodes: int, seconds: float) -> dict:
    """folder/results.json (a finished run) with its rows cut to those of `tasks`. Exits (common.fail) if the
    file is missing or malformed, holds another protocol, or lacks a row of some task's terrains and shifts."""
    run = _read_run(folder, "--merge-from", episodes, seconds)
    have = {(r["policy"], r["terrain"], r["dynamics"]) for r in run["rows"]}
    native = {(r["policy"], r["terrain"]) for r in run["rows"] if r.get("backend") == "mujoco"}
    missing = [f"{t} {ter} {lab}" for t in tasks for ter in TERRAINS[t] for lab in SHIFTS if (t, ter, lab) not in have
               and (lab not in NATIVE_ONLY or (t, ter) in native)]  # an MJX-only run has no NATIVE_ONLY row
    if missing:
        common.fail(f"--merge-from: {folder / 'results.json'} lacks {len(missing)} row(s) of --policies, e.g. {missing[0]}")
    return dict(run, rows=[r for r in run["rows"] if r["policy"] in tasks],
                policy_sha256={t: h for t, h in run["policy_sha256"].items() if t in tasks})


def _read_run(folder: pathlib.Path, flag: str, episodes: int, seconds: float) -> dict:
    """folder/results.json of a robustness run, every row naming its policy, terrain and dynamics, measured
    with `episodes` x `seconds` (its `command` "an earlier run" where it names none, its `policy_sha256` {}
    where it records none). Exits (common.fail, naming `flag`) otherwise."""
    import json

    path = folder / "results.json"
    try:
        run = json.loads(path.read_text())
        bad = [r for r in run["rows"] if not {"policy", "terrain", "dynamics"} <= set(r)]
        if bad:
            raise ValueError(f"a row without its policy, terrain or dynamics: {bad[0]}")
        protocol = (run["episodes"], run["seconds"])
    except (OSError, ValueError, KeyError, TypeError) as e:
        common.fail(f"{flag}: cannot read a robustness run from {path}: {e}")
    if protocol != (episodes, seconds):
        common.fail(f"{flag}: {folder} holds {protocol[0]} x {protocol[1]} s episodes, this run {episodes} x {seconds} s")
    run.setdefault("command", "an earlier run")
    run.setdefault("policy_sha256", {})
    return run


def _write(out: pathlib.Path, episodes: int, seconds: float, rows: list, command: str, sha256: dict) -> None:
    """results.json, results.csv and robustness.png of `rows` under `out`; sha256: {task: the hash of the
    policy file its rows were measured with}."""
    common.write_json(out / "results.json", {"episodes": episodes, "seconds": seconds, "shifts": SHIFTS, "rows": rows,
                                             "command": command, "policy_sha256": sha256})
    keys = list(dict.fromkeys(k for r in rows for k in r))  # merged runs may carry different metrics
    common.write_csv(out / "results.csv", [{k: r.get(k) for k in keys} for r in rows])
    fig, ax = common.figure(figsize=(11, 4.5))
    labels = list(SHIFTS)
    groups = sorted({(r["policy"], r["terrain"], r["backend"]) for r in rows}, key=str)
    width = 0.8 / max(1, len(groups))
    for g, key in enumerate(groups):
        vals = [next((r["walked_rate"] for r in rows if (r["policy"], r["terrain"], r["backend"]) == key and r["dynamics"] == lab),
                     0.0) for lab in labels]  # MJX has no row of a NATIVE_ONLY shift
        ax.bar(np.arange(len(labels)) + g * width, vals, width, label=f"{key[0]} {key[1]} ({key[2]})")
    ax.set_xticks(np.arange(len(labels)) + 0.4 - width / 2, labels, rotation=25, ha="right")
    ax.set_ylabel(f"walked ({episodes} x {seconds:g} s)")
    ax.set_ylim(0, 1.05)
    ax.axhline(0.8, color="k", lw=0.8, ls="--")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))  # beside the bars, which reach 1.0
    common.save_figure(fig, out / "robustness.png")


def report(results_root: pathlib.Path) -> str:
    """The markdown section for the results report (report.py): walked share per policy, terrain and
    dynamics shift, from <results_root>/robustness, else robustness-quick."""
    import json

    results_root = pathlib.Path(results_root)
    lines = ["### Unseen dynamics (issue 15's robustness row; beyond the paper)", ""]
    folder = common.results_folder(results_root, NAME)
    if folder is None:
        return "\n".join(lines + [f"No results: run `python experiments/{NAME}.py` (or `--quick`).", ""])
    res = json.loads((results_root / folder / "results.json").read_text())
    labels = list(res["shifts"])
    if folder.endswith("-quick"):
        lines += ["*Quick variant (the full run's folder is missing): few short episodes, indicative only.*", ""]
    lines += [f"Share of {res['episodes']} episodes of {res['seconds']:g} s that walked (no fall and at least a quarter "
              f"of v_x^d T along the heading) under each shift of the simulated robot's dynamics (`evaluate "
              f"--dynamics`; a 5 ms delay is simulated as two 4 ms steps). The 0.5 ms shifts run natively only (-: "
              f"no MJX row): MuJoCo simulates a contact time constant below two steps as two, so the public Digit "
              f"model's 0.005 s needs its finer step.", "",
              "| policy | terrain | backend | " + " | ".join(labels) + " |", "|---|---|---|" + "---|" * len(labels)]
    keys = []
    for r in res["rows"]:
        k = (r["policy"], r["terrain"], r["backend"])
        if k not in keys:
            keys.append(k)
    held = []
    for k in keys:
        cells = {r["dynamics"]: r["walked_rate"] for r in res["rows"] if (r["policy"], r["terrain"], r["backend"]) == k}
        lines.append(f"| {k[0]} | {k[1]} | {k[2]} | " + " | ".join(f"{cells[lab]:.2f}" if lab in cells else "-" for lab in labels) + " |")
        if all(cells.get(lab, 0.0) >= 0.8 for lab in labels if lab in cells):
            held.append(f"{k[0]} on {k[1]}")
    lines += ["", f"![robustness]({folder}/robustness.png)", "",
              ("Every shift at >= 80 %: " + ", ".join(held) + "; the others lose that under at least one shift."
               if held else "No policy walks >= 80 % under every shift."), "", f"Made by `{res.get('command', 'python experiments/robustness.py')}`.", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
