"""Launch to a usable policy (issue 14): wall-clock from `python -m mjx_digit.train` starting to the first
exported policy whose unperturbed survival on the task's training set reaches --target, with JAX's
persistent compilation cache cold (an empty cache directory) and then warm (the same configuration
launched again). Prints one JSON object and writes it to --out.

    python experiments/time_to_policy.py --task slope --directions 64 --episodes 8 --max-minutes 3   # a GPU
    python experiments/time_to_policy.py --task slope --preset smoke --iterations 2 --eval-episodes 4 --eval-seconds 1  # a CPU look

The trainer checkpoints (and so exports `policy.npz`) after every iteration; this script copies each
export out as it appears, stamped with its time since launch. After the run it evaluates the copies in
order (evaluation.run, MJX, `--eval-episodes` episodes of `--eval-seconds` on `train:TASK`, no
perturbation); the first that survives `--target` of them gives the cold figure. The warm launch (same
seed and configuration, a new run directory) should export the same matrices (`warm_same_matrix`; on a GPU
two launches of one seed are not bitwise equal, `warm_max_abs_diff_M` says by how much) and its figure is the
time at which it exported that same iteration. `start_survival` is the task's hand-tuned start on the same
episodes: where it already reaches --target, the figure measures start-up and compilation, not learning.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

from mjx_digit import cli_args

ROOT = pathlib.Path(__file__).resolve().parents[1]


def launch(args, run_dir: pathlib.Path, cache: pathlib.Path, snaps: pathlib.Path) -> tuple[list, float]:
    """Run the trainer; returns ([(seconds since launch, iteration, snapshot path)], total seconds)."""
    cmd = [sys.executable, "-m", "mjx_digit.train", "--task", args.task, "--run-dir", str(run_dir), "--seed", str(args.seed),
           "--checkpoint-every", "1", "--compile-cache", str(cache), "--iterations", str(args.iterations)]
    if args.preset:
        cmd += ["--preset", args.preset]
    if args.directions:
        cmd += ["--directions", str(args.directions), "--top", str(args.top or max(1, args.directions // 2))]
    if args.episodes:
        cmd += ["--episodes-per-direction", str(args.episodes)]
    if args.max_minutes:
        cmd += ["--max-minutes", str(args.max_minutes)]
    if args.ground:
        cmd += ["--ground", args.ground]
    snaps.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    # the trainer's output to a file: a pipe nobody reads while it runs would fill and stall the trainer
    log_path = snaps / "train.log"
    with open(log_path, "w") as log_file:
        proc = subprocess.Popen(cmd, cwd=ROOT, stdout=log_file, stderr=subprocess.STDOUT, text=True)
    policy, metrics = run_dir / "policy.npz", run_dir / "metrics.csv"
    out, last = [], None
    while True:
        alive = proc.poll() is None
        if policy.exists():
            stamp = policy.stat().st_mtime_ns
            if stamp != last:
                last = stamp
                elapsed = time.perf_counter() - t0
                rows = metrics.read_text().strip().splitlines()[1:] if metrics.exists() else []
                dst = snaps / f"policy_{len(out):04d}.npz"
                try:
                    shutil.copyfile(policy, dst)
                    out.append((elapsed, len(rows), str(dst)))
                except OSError:
                    last = None  # being replaced: next poll
        if not alive:
            break
        time.sleep(0.2)
    if proc.returncode != 0:
        raise SystemExit(f"error: training failed (exit {proc.returncode}):\n{log_path.read_text()[-3000:]}")
    return out, time.perf_counter() - t0


def survival(path: str, args) -> float:
    from mjx_digit import evaluation

    res = evaluation.run(path, [evaluation.Scenario(terrain=f"train:{args.task}")], args.eval_episodes, args.eval_seconds,
                         backend="mjx", seed=1)
    return float(res.summaries[0]["success_rate"])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--task", default="slope", choices=("slope", "stair", "command"))
    p.add_argument("--preset", default=None)
    p.add_argument("--directions", type=int)
    p.add_argument("--top", type=int)
    p.add_argument("--episodes", type=cli_args.positive_int, help="episodes per direction")
    p.add_argument("--iterations", type=int, default=300)
    p.add_argument("--max-minutes", type=float, default=None)
    p.add_argument("--ground", default=None)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--target", type=float, default=0.9)
    p.add_argument("--eval-episodes", type=int, default=256)
    p.add_argument("--eval-seconds", type=float, default=7.5)
    p.add_argument("--no-warm", action="store_true", help="skip the second launch")
    p.add_argument("--no-eval", action="store_true",
                   help="only train and keep the exports (with --snapshots): no MJX evaluation, no warm launch")
    p.add_argument("--snapshots", type=pathlib.Path, default=None,
                   help="write every export of the cold launch with its time since launch into this .tar.gz "
                        "(snapshots.json inside), for a later evaluation elsewhere (experiments/batch_choice.py)")
    p.add_argument("--out", type=pathlib.Path, default=None)
    args = p.parse_args(argv)
    work = pathlib.Path(tempfile.mkdtemp(prefix="ttp-"))
    cache = work / "jax_cache"
    result = {"task": args.task, "directions": args.directions, "episodes_per_direction": args.episodes, "seed": args.seed,
              "target": args.target, "eval_episodes": args.eval_episodes, "eval_seconds": args.eval_seconds}
    cold, total = launch(args, work / "cold", cache, work / "snaps_cold")
    result["cold_total_s"] = round(total, 1)
    result["cold_export_times"] = [[round(e, 1), it] for e, it, _ in cold]
    save(result, args.out)  # each stage's figures as they arrive: a call cut short still returns them
    if args.snapshots:
        write_snapshots(args.snapshots, cold, work / "snaps_cold" / "train.log")
    if args.no_eval:
        return finish(result, args.out)
    first = None
    evaluated = []
    for elapsed, iteration, path in cold:
        rate = survival(path, args)
        evaluated.append({"s": round(elapsed, 1), "iteration": iteration, "survival": rate})
        if rate >= args.target:
            first = (elapsed, iteration, path)
            break
    result["cold_exports"] = evaluated
    result["time_to_policy_cold_s"] = None if first is None else round(first[0], 1)
    save(result, args.out)
    # the task's hand-tuned start on the same episodes: a first export that passes where the start already
    # does measures start-up and compilation, not learning
    result["start_survival"] = survival(f"hand-tuned-{args.task}", args)
    save(result, args.out)
    if first is not None and not args.no_warm:
        # the same configuration, stopped at the iteration to compare (--iterations does not enter the
        # compiled graph, so the cache still serves it)
        warm_args = argparse.Namespace(**{**vars(args), "iterations": max(1, first[1])})
        warm, total = launch(warm_args, work / "warm", cache, work / "snaps_warm")
        result["warm_total_s"] = round(total, 1)
        same = [w for w in warm if w[1] == first[1]]
        if same:
            a, b = np.load(first[2]), np.load(same[0][2])
            result["warm_same_matrix"] = bool(np.array_equal(a["M"], b["M"]))
            # how far apart when not bitwise equal (GPU reductions are not ordered: two launches of one seed differ)
            result["warm_max_abs_diff_M"] = float(np.max(np.abs(a["M"] - b["M"])))
            result["warm_max_abs_M"] = float(np.max(np.abs(a["M"])))
            result["time_to_policy_warm_s"] = round(same[0][0], 1)
    return finish(result, args.out)


def save(result: dict, out: pathlib.Path | None) -> None:
    """Write the figures so far to `out` (atomically; nothing without --out)."""
    if out:
        tmp = out.with_suffix(".tmp")
        tmp.write_text(json.dumps(result) + "\n")
        os.replace(tmp, out)


def finish(result: dict, out: pathlib.Path | None) -> int:
    print(json.dumps(result))
    save(result, out)
    return 0


def write_snapshots(path: pathlib.Path, exports: list, log: pathlib.Path) -> None:
    """Every export (its snapshot file, policy_NNNN.npz) with snapshots.json ([{file, s, iteration}]) and the trainer's log in
    one .tar.gz, replaced atomically."""
    import io
    import tarfile

    index = [{"file": pathlib.Path(p).name, "s": round(e, 2), "iteration": it} for e, it, p in exports]
    tmp = path.with_name(path.name + ".tmp")
    with tarfile.open(tmp, "w:gz") as tar:
        for _, _, p in exports:
            tar.add(p, arcname=pathlib.Path(p).name)
        if log.exists():
            tar.add(log, arcname="train.log")
        data = json.dumps(index).encode()
        info = tarfile.TarInfo("snapshots.json")
        info.size = len(data)
        tar.addfile(info, io.BytesIO(data))
    os.replace(tmp, path)


if __name__ == "__main__":
    sys.exit(main())
