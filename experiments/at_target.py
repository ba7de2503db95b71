"""A limit's criterion at one value, on more episodes than the bisection spends (issue 15's near misses).

`limits.py` bisects each kind on 16 episodes per point, so a point within a few per cent of the 80 % bar
passes or fails by the draw of the initial joint noise: pi_stair on `stairs:0.4,-0.15234375` walked 11 of
16 there and 14 of 16 on the evaluate command's draws. This script plays the limits' scenario and success
rule (`limits.scenario`, `limits.episode_success`) at one value, 16 episodes per seed over several seeds
(each seed its own noise draws, native MuJoCo), and reports every seed's count and the pooled rate with
its binomial standard error, so a target at the bar can be called met or not on 64 episodes instead of 16.

    python experiments/at_target.py --policy stair --kind stair_down --value -0.15 --seeds 0,1,2,3 --workers 2
    python experiments/at_target.py --policy command --kind forward --value 0.5 --seeds 0,1,2,3 --workers 2

Output (experiments/results/at_target/, or --out): results.json, one entry per (policy, kind, value),
merged with the entries already there (re-running one replaces its entry), written atomically. An entry
names its policy (`policy`: the task name or the path given) and the file's SHA-256 (`sha256`).
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import common  # noqa: E402
import limits  # noqa: E402
from mjx_digit import cli_args  # noqa: E402

NAME = "at_target"


def _seeds(s: str) -> list[int]:
    try:
        seeds = [int(v) for v in s.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{s!r} is not a comma list of whole numbers") from None
    if len(set(seeds)) != len(seeds) or min(seeds) < 0:
        raise argparse.ArgumentTypeError(f"{s!r}: seeds must be distinct and >= 0")
    return seeds


def measure(policy_file: str, kind: str, value: float, seeds: list[int], episodes: int, seconds: float,
            workers: int, log=print, dynamics: str = "") -> dict:
    """Per seed the episodes that meet the kind's success rule at `value`; the pooled rate and its
    standard error sqrt(p (1 - p) / n). dynamics: a dynamics spec (randomize.parse_spec) the scenario runs
    under ("": the model's; the entry then has no `dynamics` field, as before the option existed)."""
    import dataclasses

    from mjx_digit import evaluation

    task = evaluation.load_policy(policy_file).task
    v0 = evaluation.default_speed(task)
    sc = dataclasses.replace(limits.scenario(kind, value), dynamics=dynamics)
    per_seed, wall = [], 0.0
    for seed in seeds:
        res = evaluation.run(policy_file, [sc], episodes, seconds, backend="mujoco", seed=seed, workers=workers)
        ep = {m: v[0] for m, v in res.episodes.items()}
        ok, metric, vals = limits.episode_success(kind, value, ep, v0, seconds)
        per_seed.append({"seed": seed, "ok": int(ok.sum()), "episodes": episodes, metric + "_mean": float(vals.mean())})
        wall += res.wall_s
        log(f"  {kind} = {value:g}, seed {seed}: {int(ok.sum())} of {episodes}  ({res.wall_s:.1f} s)")
    n = episodes * len(seeds)
    k = sum(r["ok"] for r in per_seed)
    p = k / n
    return {"kind": kind, "value": value, "unit": limits.KINDS[kind].unit, "success": limits.KINDS[kind].success,
            "seconds": seconds, "per_seed": per_seed, "ok": k, "episodes": n, "rate": p,
            "stderr": math.sqrt(p * (1 - p) / n), "threshold": limits.THRESHOLD, "meets": p >= limits.THRESHOLD,
            "wall_s": wall} | ({"dynamics": dynamics} if dynamics else {})


def main(argv=None) -> int:
    p = common.parser(NAME, __doc__)
    p.add_argument("--policy", required=True, help=f"one of {', '.join(common.POLICY)} or a PATH.npz")
    p.add_argument("--kind", required=True, choices=sorted(limits.KINDS))
    p.add_argument("--value", required=True, type=cli_args.finite, help="the point, in the kind's unit")
    p.add_argument("--seeds", type=_seeds, default=[0, 1, 2, 3], help="comma list (default 0,1,2,3)")
    p.add_argument("--episodes", type=cli_args.positive_int, default=None, help="per seed (default 16, quick 2)")
    p.add_argument("--seconds", type=cli_args.positive, default=None, help="episode length (default 20, quick 2)")
    p.add_argument("--dynamics", type=cli_args.dynamics_spec, default="",
                   help="KEY=VALUE,... a dynamics shift (evaluate --dynamics), e.g. timestep_ms=0.5,contact_s=0.005; "
                        "its entry is kept apart from the nominal one (the targets table reads only those)")
    args = p.parse_args(argv)
    if args.seed != 0:
        common.fail("--seed: this experiment draws from every seed of --seeds (e.g. --seeds 5,6,7)")
    if args.backend != "mujoco":
        common.fail("--backend: this is a native MuJoCo figure (the targets' simulator); only mujoco is accepted")
    policy_file = common.POLICY.get(args.policy, args.policy)
    if not pathlib.Path(policy_file).is_file():
        common.fail(f"--policy {args.policy!r}: expected one of {', '.join(common.POLICY)} or an existing PATH.npz")
    lo, hi = limits.KINDS[args.kind].bracket
    if not min(lo, hi) <= args.value <= max(lo, hi):
        common.fail(f"--value {args.value:g} lies outside {args.kind}'s range [{min(lo, hi):g}, {max(lo, hi):g}]")
    episodes = args.episodes or (2 if args.quick else 16)
    seconds = args.seconds or (2.0 if args.quick else 20.0)
    out = common.out_dir(args, NAME)
    path = out / "results.json"
    try:  # read before measuring: a file that cannot be merged into must not cost the episodes
        doc = json.load(open(path)) if path.is_file() else {"experiment": NAME, "entries": []}
        if not isinstance(doc.get("entries"), list):
            raise ValueError("no list 'entries'")
    except (ValueError, AttributeError) as error:
        common.fail(f"{path} is not an at_target results file ({error}); move it away or pass another --out")
    from mjx_digit import evaluation, export

    sha256 = common.file_sha256(policy_file)  # of the file the episodes play
    try:
        entry = measure(policy_file, args.kind, args.value, args.seeds, episodes, seconds, args.workers,
                        dynamics=args.dynamics)
    except (evaluation.EvaluationError, export.PolicyFileError) as error:
        common.fail(str(error))
    entry["policy"] = args.policy
    entry["sha256"] = sha256
    entry["command"] = "python experiments/at_target.py " + " ".join(argv if argv is not None else sys.argv[1:])
    key = (entry["policy"], entry["kind"], entry["value"], args.dynamics)
    doc["entries"] = [e for e in doc["entries"] if (e["policy"], e["kind"], e["value"], e.get("dynamics", "")) != key] + [entry]
    common.write_json(path, doc)
    print(f"{args.policy} {args.kind} = {args.value:g}{' under ' + args.dynamics if args.dynamics else ''}: "
          f"{entry['ok']} of {entry['episodes']} "
          f"({entry['rate']:.3f} +- {entry['stderr']:.3f}; the bar {limits.THRESHOLD:g}: "
          f"{'met' if entry['meets'] else 'not met'})")
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
