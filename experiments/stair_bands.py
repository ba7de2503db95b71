"""Where on a stair's tread the pelvis leaves the paper's height band (issue 15's pi_stair band row).

The height band (metrics.py, the paper's Section V-A) holds the pelvis within +-2 cm of its nominal height
above the terrain *under the pelvis*. On a staircase that terrain is a step function: the moment the pelvis
passes over a riser, the ground under it is one step height higher, while the pelvis, carried by the leg
still standing on the lower tread, can only rise as the next leg takes the load. This experiment measures
where the out-of-band steps fall: pi_stair natively on each staircase of its training set, every live
control step binned by where the pelvis is along its tread (0 = just past a riser, 1 = at the next one),
with the share of those steps inside the height band and the mean height error in each bin.

A diagnostic of the band row, not a second ruler: the target table (targets.py) keeps the paper's
definition unchanged.

    python experiments/stair_bands.py --workers 2          # 8 episodes of 20 s per staircase (about 3 min)
    python experiments/stair_bands.py --quick              # 1 episode of 6 s: a look, not the figures

Writes experiments/results/stair_bands[-quick]/ (or --out): results.json, table.md, stair_bands.png.
`report(results_root)` renders its section of REPORT.md.
"""

from __future__ import annotations

import os
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import common  # noqa: E402
from mjx_digit import cli_args  # noqa: E402

NAME = "stair_bands"
BINS = 10


def tread_profile(x, height_err, live, start: float, length: float, band: float, bins: int = BINS) -> dict:
    """Live steps of one staircase binned by where the pelvis is on its tread.

    x, height_err, live: arrays of the same shape (pelvis world x, pelvis height above the terrain under it
    minus the nominal height, whether the step counts); the staircase's first riser is at x = start, one
    every `length` m. Returns the share of live steps before the stairs, the height-band share before the
    stairs and on them, and per tread bin (of `bins` equal parts) the live steps, their share inside the
    band and their mean height error."""
    x, err, live = (np.asarray(a).ravel() for a in (x, height_err, live))
    if not (x.shape == err.shape == live.shape):
        raise ValueError(f"x, height_err and live differ in size: {x.shape}, {err.shape}, {live.shape}")
    if not (length > 0 and band > 0 and bins >= 1):
        raise ValueError(f"length {length}, band {band} and bins {bins} must be positive")
    live = live.astype(bool) & np.isfinite(x) & np.isfinite(err)
    x, err = x[live], err[live]
    s = x - start
    on = s >= 0
    where = np.clip((s[on] % length) / length, 0.0, np.nextafter(1.0, 0.0))
    idx = (where * bins).astype(int)
    inside = np.abs(err) <= band
    inside_on, err_on = inside[on], err[on]
    rows = []
    for b in range(bins):
        m = idx == b
        n = int(m.sum())
        rows.append({"from": b / bins, "to": (b + 1) / bins, "steps": n,
                     "in_height_frac": float(inside_on[m].mean()) if n else None,
                     "height_err_mean_m": float(err_on[m].mean()) if n else None})
    return {"live_steps": int(live.sum()), "before_stairs_frac": float((~on).mean()) if len(on) else None,
            "in_height_before_stairs": float(inside[~on].mean()) if (~on).any() else None,
            "in_height_on_stairs": float(inside[on].mean()) if on.any() else None, "bins": rows}


def measure(args) -> dict:
    from mjx_digit import evaluation, export, terrain
    from mjx_digit.config import EvalConfig, TerrainConfig

    episodes, seconds = (1, 6.0) if args.quick else (args.episodes, args.seconds)
    try:
        pol = evaluation.load_policy(args.policy)
    except (export.PolicyFileError, evaluation.EvaluationError, OSError) as e:  # a clear error, nothing written
        common.fail(f"--policy {args.policy}: {e}")
    stairs = terrain.TRAIN_STAIRS
    scenarios = [evaluation.Scenario(terrain=f"stairs:{length:g},{rise:g}") for length, rise in stairs]
    res = evaluation.run(args.policy, scenarios, episodes, seconds, backend="mujoco", seed=args.seed, log=True,
                         workers=args.workers)
    env = evaluation.eval_env(pol, seconds, res.ground)
    band, start = EvalConfig().height_band_m, TerrainConfig().flat_landing
    variants = []
    for i, ((length, rise), summary) in enumerate(zip(stairs, res.summaries)):
        prof = tread_profile(res.logs.pos[i][..., 0], res.logs.height[i] - env.nominal_height, res.logs.live[i],
                             start, length, band)
        variants.append({"terrain": scenarios[i].terrain, "length_m": length, "height_m": rise,
                         "success_rate": summary["success_rate"], "in_height_frac": summary["in_height_frac"],
                         "in_band_frac": summary["in_band_frac"], **prof})
        print(f"{scenarios[i].terrain}: in the height band {summary['in_height_frac']:.2f} of live steps "
              f"(before the stairs {prof['in_height_before_stairs']}, on them {prof['in_height_on_stairs']})", file=sys.stderr)
    return {"policy": os.path.relpath(args.policy, common.ROOT), "episodes": episodes, "seconds": seconds, "backend": "mujoco", "seed": args.seed,
            "band_m": band, "nominal_height_m": env.nominal_height, "stairs_start_m": start, "variants": variants}


def table(doc: dict) -> str:
    lines = [f"pi_stair ({doc['policy']}) natively on its training staircases, {doc['episodes']} episodes of "
             f"{doc['seconds']:g} s each; share of live steps with the pelvis within +-{doc['band_m'] * 100:g} cm of its "
             "nominal height above the terrain under it, by where the pelvis is on the tread (0 = just past a riser):", ""]
    v0 = doc["variants"]
    head = "| where on the tread | " + " | ".join(v["terrain"] for v in v0) + " |"
    lines += [head, "|---|" + "---|" * len(v0)]
    fmt = lambda x: "-" if x is None else f"{x:.2f}"  # noqa: E731
    cm = lambda x: "" if x is None else f" ({x * 100:+.1f} cm)"  # noqa: E731
    lines.append("| flat ground before the stairs | " + " | ".join(fmt(v["in_height_before_stairs"]) for v in v0) + " |")
    for b in range(len(v0[0]["bins"])):
        cells = [fmt(v["bins"][b]["in_height_frac"]) + cm(v["bins"][b]["height_err_mean_m"]) for v in v0]
        r = v0[0]["bins"][b]
        lines.append(f"| {r['from']:.1f}-{r['to']:.1f} | " + " | ".join(cells) + " |")
    lines.append("| whole episode (the target row's height share) | " + " | ".join(fmt(v["in_height_frac"]) for v in v0) + " |")
    lines.append("| whole episode, all four bands | " + " | ".join(fmt(v["in_band_frac"]) for v in v0) + " |")
    return "\n".join(lines) + "\n"


def plot(doc: dict, path) -> None:
    fig, ax = common.figure(1, 2, figsize=(10, 3.8))
    for v in doc["variants"]:
        mid = [(r["from"] + r["to"]) / 2 for r in v["bins"]]
        ax[0].plot(mid, [np.nan if r["in_height_frac"] is None else r["in_height_frac"] for r in v["bins"]], "o-", label=v["terrain"])
        ax[1].plot(mid, [np.nan if r["height_err_mean_m"] is None else 100 * r["height_err_mean_m"] for r in v["bins"]], "o-",
                   label=v["terrain"])
    ax[0].set(xlabel="pelvis along the tread (0 = just past a riser)", ylabel="share of live steps in the height band",
              ylim=(-0.05, 1.05))
    ax[1].axhspan(-100 * doc["band_m"], 100 * doc["band_m"], color="0.9")
    ax[1].set(xlabel="pelvis along the tread (0 = just past a riser)", ylabel="mean height error (cm)")
    ax[0].legend(fontsize=8)
    common.save_figure(fig, path)


def report(results_root) -> str:
    doc, folder = common.load_results(results_root, NAME)
    if doc is None:
        return ""
    return (f"## pi_stair's height band, by where the pelvis is on the tread (`{folder}/`)\n\n"
            "A diagnostic of the band row above (`python experiments/stair_bands.py`): the paper's height band is "
            "measured against the terrain under the pelvis, which on a staircase jumps by a whole step height "
            "at every riser.\n\n" + table(doc) + f"\n![]({folder}/stair_bands.png)\n")


def main(argv=None) -> int:
    p = common.parser(NAME, __doc__)
    p.add_argument("--policy", default=common.POLICY["stair"], help="an exported stair-task .npz")
    p.add_argument("--episodes", type=cli_args.positive_int, default=8)
    p.add_argument("--seconds", type=cli_args.positive, default=20.0)
    args = p.parse_args(argv)
    if args.backend != "mujoco":
        common.fail("--backend: this diagnostic runs natively (mujoco) only")
    doc = measure(args)
    out = common.out_dir(args, NAME)
    common.write_json(out / "results.json", doc)
    common.write_text(out / "table.md", table(doc))
    plot(doc, out / "stair_bands.png")
    print(f"wrote {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
