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


def riser_gap(rise: float, band: float) -> float:
    """The climb through which the pelvis is outside the height band wherever it is along the stairs: from
    `band` above its nominal height over one tread to `band` below it over the next, |rise| - 2 band (0 for
    risers of 2 band or less)."""
    return max(abs(rise) - 2 * band, 0.0)


def climb_timing(pos, live, start: float, dt: float, gap: float, max_seconds: float = 2.0, down: bool = False) -> dict:
    """From the pelvis's logged world positions (..., T, 3) at control period dt, over live steps with the
    pelvis past the first riser (x >= start): the mean forward speed and the shortest time in which the pelvis
    rose (down: fell) by `gap` anywhere in any episode (None if it never did within max_seconds). Rising by
    `gap` anywhere is no slower than rising through a riser's gap, so the bound it gives errs on the safe side."""
    pos, live = np.asarray(pos, float), np.asarray(live, bool)
    if pos.shape[:-1] != live.shape or pos.shape[-1] != 3:
        raise ValueError(f"pos {pos.shape} is not live's shape {live.shape} plus (3,)")
    if not (dt > 0 and gap >= 0 and max_seconds > 0):
        raise ValueError(f"dt {dt} and max_seconds {max_seconds} must be positive, gap {gap} not negative")
    pos, live = pos.reshape(-1, pos.shape[-2], 3), live.reshape(-1, live.shape[-1])
    ok = live & (pos[..., 0] >= start) & np.isfinite(pos).all(-1)
    pair = ok[:, 1:] & ok[:, :-1]
    vx = (np.diff(pos[..., 0], axis=1) / dt)[pair]
    z = np.where(ok, -pos[..., 2] if down else pos[..., 2], np.nan)
    fastest = None
    for k in range(1, int(round(max_seconds / dt)) + 1):
        if k >= z.shape[1]:
            break
        rises = z[:, k:] - z[:, :-k]
        rose = np.nanmax(rises) if np.isfinite(rises).any() else -np.inf
        if rose >= gap:
            fastest = k * dt
            break
    return {"speed_mps": float(vx.mean()) if len(vx) else None, "fastest_gap_climb_s": fastest}


def riser_bound(rise: float, length: float, band: float, speed: float, climb_seconds: float, share: float = 0.95) -> dict:
    """What a pelvis must spend outside the height band on a staircase, whatever its controller.

    Through the riser's gap (`riser_gap`) the pelvis is outside the band wherever it is along the stairs: over
    the lower tread too high, over the upper one too low. Crossing one tread every length / speed s and taking
    at least climb_seconds to rise through a gap, it spends at least climb_seconds of every tread outside the
    band. Returns that least share of its steps on the stairs, and the time a pelvis may take through the gap
    for `share` of them in the band (an upper bound on the in-band share, not a measurement)."""
    if not (length > 0 and band > 0 and speed > 0 and climb_seconds >= 0 and 0 < share < 1):
        raise ValueError(f"length {length}, band {band} and speed {speed} must be positive, climb_seconds "
                         f"{climb_seconds} not negative and share {share} in (0, 1)")
    gap = riser_gap(rise, band)
    return {"gap_m": gap, "least_out_share": min(climb_seconds * speed / length, 1.0) if gap > 0 else 0.0,
            "climb_seconds_allowed": (1 - share) * length / speed}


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
        speeds = climb_timing(res.logs.pos[i], res.logs.live[i], start, env.ctrl.control_dt, riser_gap(rise, band),
                              down=rise < 0)
        bound = (riser_bound(rise, length, band, speeds["speed_mps"], speeds["fastest_gap_climb_s"])
                 if speeds["speed_mps"] and speeds["speed_mps"] > 0 and speeds["fastest_gap_climb_s"] is not None else None)
        variants.append({"terrain": scenarios[i].terrain, "length_m": length, "height_m": rise,
                         "success_rate": summary["success_rate"], "in_height_frac": summary["in_height_frac"],
                         "in_band_frac": summary["in_band_frac"], **prof, **speeds, "bound": bound})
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
    if all(v.get("bound") for v in v0):  # results written before session 44 have no bound
        lines.append("| on the stairs: in the height band | " + " | ".join(fmt(v["in_height_on_stairs"]) for v in v0) + " |")
        lines.append("| on the stairs: mean forward speed (m/s) | " + " | ".join(f"{v['speed_mps']:.2f}" for v in v0) + " |")
        lines.append("| the riser's gap: riser - 4 cm (m) | " + " | ".join(f"{v['bound']['gap_m']:.3f}" for v in v0) + " |")
        lines.append("| the pelvis's fastest rise through the gap, any episode (s) | "
                     + " | ".join(f"{v['fastest_gap_climb_s']:.3f}" for v in v0) + " |")
        lines.append("| bound: the most in the band on the stairs for a pelvis never rising through the gap faster | "
                     + " | ".join(fmt(1 - v["bound"]["least_out_share"]) for v in v0) + " |")
        lines.append("| what 0.95 on the stairs would allow for the gap, at that forward speed (s) | "
                     + " | ".join(f"{v['bound']['climb_seconds_allowed']:.3f}" for v in v0) + " |")
        lines += ["", "The bound (`riser_bound`): while the pelvis rises from 2 cm above its nominal height over one tread "
                  "to 2 cm below it over the next (the riser less 4 cm, the gap) it is outside the band wherever it is "
                  "along the stairs, so taking at least t s through each gap while crossing a tread of length L at "
                  "forward speed v, it spends at least t v / L of its steps on the stairs outside the band, whatever "
                  "the controller."]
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
