"""Which ARS batch reaches a better pi_slope sooner (issue 14): the exports of `gpu_session.sh batch-choice`
(one `snaps_DxE.tar.gz` per batch, every export with its wall-clock time since `python -m mjx_digit.train`
was launched) evaluated on a bar harder than the time to policy's: --seconds (default 20 s) episodes of
the slope training set, natively, at fixed times since launch (--at).

    python experiments/batch_choice.py runs/gpu/snaps_64x8.tar.gz runs/gpu/snaps_1024x8.tar.gz --workers 2

At each time of --at, a batch's policy is its last export at or before that time (none yet: no row); the
task's hand-tuned start is evaluated once on the same episodes (what every batch starts from). Writes
`results.json` and `table.md` under --out (default experiments/results/batch_choice).
"""

from __future__ import annotations

import json
import pathlib
import re
import sys
import tarfile
import tempfile

import common  # noqa: E402  (experiments/ is the script's folder)

from mjx_digit import cli_args, evaluation  # noqa: E402

NAME = re.compile(r"snaps_(\d+)x(\d+)\.tar\.gz$")


def read_snapshots(path: pathlib.Path, into: pathlib.Path) -> tuple[int, int, list[dict]]:
    """(directions, episodes per direction, [{file, s, iteration}] with `file` an absolute path)."""
    m = NAME.search(path.name)
    if m is None:
        common.fail(f"{path}: expected a file named snaps_DxE.tar.gz (gpu_session.sh batch-choice)")
    try:
        with tarfile.open(path) as tar:
            tar.extractall(into, filter="data")
        index = json.loads((into / "snapshots.json").read_text())
    except (OSError, tarfile.TarError, json.JSONDecodeError) as e:
        common.fail(f"{path}: not a readable snapshot archive ({e})")
    for row in index:
        row["file"] = str(into / row["file"])
    return int(m.group(1)), int(m.group(2)), sorted(index, key=lambda r: r["s"])


def evaluate(policy: str, args) -> dict:
    res = evaluation.run(policy, [evaluation.Scenario(terrain="train:slope")], args.episodes, args.seconds,
                         backend="mujoco", seed=args.seed, workers=args.workers)
    s = res.summaries[0]
    return {"success_rate": s["success_rate"], "distance_m_mean": s["distance_m_mean"], "speed_mps_mean": s["speed_mps_mean"]}


def main(argv=None) -> int:
    p = common.parser("batch_choice", __doc__)
    p.add_argument("archives", nargs="+", type=pathlib.Path)
    p.add_argument("--at", type=float, nargs="+", default=[60.0, 90.0, 120.0], help="seconds since launch")
    p.add_argument("--seconds", type=cli_args.positive, default=20.0, help="episode length of the bar")
    p.add_argument("--episodes", type=cli_args.positive_int, default=64)
    args = p.parse_args(argv)
    out = common.out_dir(args, "batch_choice")
    work = pathlib.Path(tempfile.mkdtemp(prefix="batch-choice-"))
    batches = []
    for i, path in enumerate(args.archives):
        d, e, snaps = read_snapshots(path, work / str(i))
        if not snaps:
            common.fail(f"{path}: holds no export")
        batches.append({"directions": d, "episodes_per_direction": e, "rollouts": 2 * d * e,  # antithetic pairs
                        "archive": path.name, "exports": [[r["s"], r["iteration"]] for r in snaps], "_snaps": snaps})
    doc = {"seconds": args.seconds, "episodes": args.episodes, "seed": args.seed, "at_s": args.at,
           "start": evaluate("hand-tuned-slope", args), "batches": []}
    print(json.dumps({"start": doc["start"]}), file=sys.stderr)
    for b in batches:
        rows = []
        for t in args.at:
            before = [r for r in b["_snaps"] if r["s"] <= t]
            if not before:
                rows.append({"at_s": t, "export_s": None, "iteration": 0, "success_rate": None})
                continue
            r = before[-1]
            res = evaluate(r["file"], args)
            rows.append({"at_s": t, "export_s": r["s"], "iteration": r["iteration"], **res})
            print(json.dumps({"batch": f"{b['directions']}x{b['episodes_per_direction']}", **rows[-1]}), file=sys.stderr)
        doc["batches"].append({k: v for k, v in b.items() if k != "_snaps"} | {"rows": rows})
        common.write_json(out / "results.json", doc)  # after every batch: a run cut short keeps what it measured
    lines = [f"Unperturbed survival of {args.episodes} native episodes of {args.seconds:g} s on the slope training set "
             f"(hand-tuned start: {doc['start']['success_rate']:.2f}), by the policy each batch had exported by then:", "",
             "| directions x episodes | rollouts | " + " | ".join(f"{t:g} s" for t in args.at) + " | iterations done |",
             "|---|---|" + "---|" * len(args.at) + "---|"]
    for b in doc["batches"]:
        cells = [("-" if r["success_rate"] is None else f"{r['success_rate']:.2f} (it {r['iteration']})") for r in b["rows"]]
        lines.append(f"| {b['directions']} x {b['episodes_per_direction']} | {b['rollouts']} | " + " | ".join(cells)
                     + f" | {b['exports'][-1][1]} in {b['exports'][-1][0]:g} s |")
    common.write_text(out / "table.md", "\n".join(lines) + "\n")
    print(json.dumps(common._clean(doc)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
