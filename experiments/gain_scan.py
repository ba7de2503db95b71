"""What one entry of a policy's matrix does: the entry scaled by each of --scales (a copy of the policy per
scale, every other field unchanged), each copy evaluated on the same scenarios (natively by default). A
diagnostic, not a training: a scaled copy is not a policy to ship.

    python experiments/gain_scan.py --policy experiments/policies/command.npz --entry y_shift/e_vy \\
        --scales 1 2 3 --speed 0 --lateral 0.1 0.15 0.2 --workers 2

Each row: the scale, the scenario's lateral and forward command, success rate, mean v_x and v_y (heading
frame), share of live steps with the torso in all four bands. Writes results.json and table.md under --out
(default experiments/results/gain_scan).
"""

from __future__ import annotations

import json
import pathlib
import sys
import tempfile

import numpy as np

import common  # noqa: E402  (experiments/ is the script's folder)

from mjx_digit import cli_args, evaluation, export, policy  # noqa: E402


def scaled_copy(src: str, action: str, obs: str, scale: float, folder: pathlib.Path) -> str:
    """A copy of the .npz at `src` with M[action, obs] multiplied by `scale`; returns its path."""
    data = dict(np.load(src, allow_pickle=False))
    M = np.array(data["M"], copy=True)
    M[policy.ACTION_NAMES.index(action), policy.OBS_NAMES.index(obs)] *= scale
    data["M"] = M
    path = folder / f"scaled_{scale:g}.npz"
    np.savez(path, **data)
    return str(path)


def main(argv=None) -> int:
    p = common.parser("gain_scan", __doc__)
    p.add_argument("--policy", required=True, help="an exported .npz")
    p.add_argument("--entry", required=True, metavar="ACTION/OBSERVATION",
                   help=f"actions {', '.join(policy.ACTION_NAMES)}; observations {', '.join(policy.OBS_NAMES)}")
    p.add_argument("--scales", type=float, nargs="+", default=[1.0, 2.0])
    p.add_argument("--speed", type=float, nargs="+", default=[None])
    p.add_argument("--lateral", type=float, nargs="+", default=[0.0])
    p.add_argument("--terrain", default="flat")
    p.add_argument("--episodes", type=cli_args.positive_int, default=16)
    p.add_argument("--seconds", type=cli_args.positive, default=20.0)
    args = p.parse_args(argv)
    action, _, obs = args.entry.partition("/")
    if action not in policy.ACTION_NAMES or obs not in policy.OBS_NAMES:
        common.fail(f"--entry {args.entry!r}: expected ACTION/OBSERVATION, actions {', '.join(policy.ACTION_NAMES)}, "
                    f"observations {', '.join(policy.OBS_NAMES)}")
    if not all(np.isfinite(args.scales)):
        common.fail(f"--scales {args.scales}: must be finite")
    try:
        evaluation.load_policy(args.policy)
    except (export.PolicyFileError, evaluation.EvaluationError, OSError) as e:
        common.fail(f"--policy {args.policy}: {e}")
    scenarios = [evaluation.Scenario(terrain=args.terrain, speed=v, lateral=y) for v in args.speed for y in args.lateral]
    try:
        for sc in scenarios:
            sc.check()
    except ValueError as e:
        common.fail(str(e))
    out = common.out_dir(args, "gain_scan")
    work = pathlib.Path(tempfile.mkdtemp(prefix="gain-scan-"))
    rows = []
    for scale in args.scales:
        path = scaled_copy(args.policy, action, obs, scale, work)
        res = evaluation.run(path, scenarios, args.episodes, args.seconds, backend=args.backend, seed=args.seed,
                             workers=args.workers)
        for sc, s in zip(scenarios, res.summaries):
            rows.append({"scale": scale, "speed": sc.speed, "lateral": sc.lateral, "terrain": sc.terrain,
                         "success_rate": s["success_rate"], "vx_mean_mps": s["vx_mean_mps"], "vy_mean_mps": s["vy_mean_mps"],
                         "in_band_frac": s["in_band_frac"]})
            print(json.dumps(rows[-1]), file=sys.stderr)
    doc = {"policy": args.policy, "entry": args.entry, "value": float(np.load(args.policy)["M"][
        policy.ACTION_NAMES.index(action), policy.OBS_NAMES.index(obs)]), "episodes": args.episodes,
        "seconds": args.seconds, "backend": args.backend, "seed": args.seed, "rows": rows}
    common.write_json(out / "results.json", doc)
    lines = [f"{args.entry} of {args.policy} (M entry {doc['value']:.4g}) scaled; {args.episodes} episodes of "
             f"{args.seconds:g} s, {args.backend}:", "",
             "| scale | v_x^d | v_y^d | walked | mean v_x | mean v_y | torso in all bands |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        v = "default" if r["speed"] is None else f"{r['speed']:g}"
        lines.append(f"| {r['scale']:g} | {v} | {r['lateral']:g} | {r['success_rate']:.2f} | {r['vx_mean_mps']:.3f} | "
                     f"{r['vy_mean_mps']:.3f} | {r['in_band_frac']:.3f} |")
    common.write_text(out / "table.md", "\n".join(lines) + "\n")
    print(json.dumps(common._clean(doc)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
