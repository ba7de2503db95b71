"""Experiment 3 of Section V: the limits of each policy, found by bisection.

For each policy (slope, stair, command; `--policies`) and each limit kind (`--kinds`), bisection over
the kind's bracket [easy end, hard end] finds the hardest value at which at least 80 % (`--threshold`) of
16 episodes of 20 s succeed (quick: 2 bisection steps, 2 episodes of 4 s):

| kind       | scenario                                   | bracket        |
|------------|--------------------------------------------|----------------|
| incline    | `slope:X` at the policy's default v_x^d     | [0, 30] deg    |
| decline    | `slope:X`                                  | [0, -30] deg   |
| stair_up   | `stairs:0.4,X` (0.4 m treads)              | [0, 0.25] m    |
| stair_down | `stairs:0.4,X`                             | [0, -0.25] m   |
| forward    | flat, v_x^d = X                            | [0.2, 1.0] m/s |
| forward_ramp | flat, v_x^d ramped from 0 to X at 0.2 m/s per 3 s, then held | [0.2, 1.0] m/s |
| backward   | flat, v_x^d = X                            | [0, -1.0] m/s  |
| sideways   | flat, v_x^d = 0, v_y^d = X                 | [0, 0.5] m/s   |
| turn       | flat, v_x^d = 0, heading turning at X      | [0, 60] deg/s  |

Success of one episode, per kind:

- terrain kinds (incline, decline, stair_up, stair_down): the episode never fell AND the pelvis advanced
  along the commanded heading by at least 25 % of the commanded distance v_x^d T (1.0 m for 20 s at the
  terrain policies' 0.2 m/s; 1.5 m for the command policy's 0.3 m/s), so that standing still (or
  shuffling in place) on a slope or in front of a riser does not count;
- speed kinds (forward, backward, sideways): never fell AND the mean velocity reached the command: the
  mean over the live steps of the commanded component (v_x for forward/backward, v_y for sideways, in the
  heading frame, as the controller filters it) within 0.05 m/s + 25 % of |X| of the command X. The mean
  velocity rather than the mean error |v - v^d|: the error's mean also holds the stride's sideways sway
  (about 0.1-0.15 m/s of it at any command, measured natively over 5 s), the mean velocity only what was
  reached; the first second from rest costs about 5 % of a 20 s mean;
- forward_ramp: as forward, with the command ramped from 0 (`RAMP_ACCEL`, the largest change of the
  paper's training commands, 0.2 m/s per 3 s period: a command step from rest to X is outside what
  pi_command was trained on, the ramp inside), and the mean velocity taken over the live steps after the
  ramp reached X (metrics' "settled" steps): at X = 0.5 m/s the ramp takes 7.5 s of the 20, the last
  12.5 s are judged; at X = 1.0, 15 s and 5 s;
- turn: never fell AND the mean heading error |phi^d - phi| over the live steps is at most 10 deg
  (the commanded heading turns at X deg/s from the start, v_x^d = v_y^d = 0).

The bisection (`bisect`, a pure function): the first evaluation plays both ends of every bracket. If the
easy end fails the limit is "below lo" (no limit); if the hard end passes the limit is the hard end
("at hi", i.e. >= hi). Otherwise each of `--steps` steps plays the midpoint of the bracket [last pass,
first fail] and keeps the half that still straddles the threshold; the limit reported is the last value
that passed (conservative; the first failure lies within (hi - lo) / 2^steps of it). All limits of one
policy advance together: each step evaluates every kind's point in one batch.

Ground: the terrain kinds need the heightfield, which is only TerrainConfig.length_x x width_y
(16 m x 2 m, x in [-2, 14] m, |y| <= 1 m) with nothing outside it; a sideways walk of 20 s at 0.1 m/s, a
backward one at 0.2 m/s or a forward one at 1 m/s would leave it and fall. So each step is one
`evaluation.run` call per ground: the terrain kinds on the heightfield, the speed and turn kinds on the
(infinite) plane. With `--backend both` every policy is bisected in each backend separately and the
limits are reported side by side (sim-to-sim).

Output (experiments/results/limits/, quick: limits-quick/, or --out): results.json, limits.csv, table.md
(rows = kinds, columns = policy x backend, and the paper's figures) and limits.png (a bar per limit).
results.json's entry of each policy names its `file` and that file's `sha256` (None for a hand-tuned one).

    python experiments/limits.py                      # full: 6 steps, 16 episodes of 20 s (a GPU job with --backend mjx)
    python experiments/limits.py --quick --workers 2  # CPU variant
    python experiments/limits.py --policies slope --kinds incline,decline --backend both
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import json
import math
import os
import pathlib
import shlex
import sys
import threading
import time
from typing import Callable

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import common  # noqa: E402
from mjx_digit import cli_args  # noqa: E402

NAME = "limits"
THRESHOLD = 0.8
STAIR_TREAD = 0.4  # m
MIN_PROGRESS_FRAC = 0.25  # terrain kinds: distance >= this share of v_x^d T
TRACK_ABS = 0.05  # m/s  speed kinds: |mean v - v^d| <= TRACK_ABS + TRACK_REL |v^d| (the commanded component)
TRACK_REL = 0.25
RAMP_ACCEL = 0.2 / 3.0  # m/s^2, forward_ramp: the paper's largest training command change (0.2 m/s) per 3 s period
HEADING_TOL_DEG = 10.0  # turn: mean heading error <= this


@dataclasses.dataclass(frozen=True)
class Kind:
    name: str
    label: str
    unit: str
    bracket: tuple  # (easy end, hard end)
    ground: str  # "hfield" (terrain kinds) or "flat"
    success: str  # the success definition, in words
    paper: float | None = None  # the paper's figure (Krishna et al. 2022), None: not reported
    paper_policy: str | None = None  # the policy the paper's figure belongs to


_TERRAIN_OK = (f"never fell and walked >= {MIN_PROGRESS_FRAC:g} x v_x^d x T along the heading "
               f"(1.0 m for 20 s at 0.2 m/s)")
_SPEED_OK = f"never fell and |mean v - v^d| <= {TRACK_ABS:g} m/s + {TRACK_REL:g} |v^d| (commanded component)"
_RAMP_OK = (f"v_x^d ramped from 0 at {RAMP_ACCEL:.4g} m/s^2 to X, then held; never fell and |mean v_x - X| <= "
            f"{TRACK_ABS:g} m/s + {TRACK_REL:g} |X| over the held part")
_TURN_OK = f"never fell and mean |phi^d - phi| <= {HEADING_TOL_DEG:g} deg"

KINDS = {k.name: k for k in (
    Kind("incline", "incline (slope)", "deg", (0.0, 30.0), "hfield", _TERRAIN_OK, 25.0, "slope"),
    Kind("decline", "decline (slope)", "deg", (0.0, -30.0), "hfield", _TERRAIN_OK, -20.0, "slope"),
    Kind("stair_up", "stair up (0.4 m tread)", "m", (0.0, 0.25), "hfield", _TERRAIN_OK, 0.15, "stair"),
    Kind("stair_down", "stair down (0.4 m tread)", "m", (0.0, -0.25), "hfield", _TERRAIN_OK),
    # forward starts at the terrain policies' training target 0.2 m/s: they were never trained to stand
    # (their step length has a fixed 0.1 m part), so v_x^d = 0 is not the easy end of their forward range
    Kind("forward", "forward v_x^d", "m/s", (0.2, 1.0), "flat", _SPEED_OK, 0.5, "command"),
    Kind("forward_ramp", "forward v_x^d, ramped", "m/s", (0.2, 1.0), "flat", _RAMP_OK, 0.5, "command"),
    Kind("backward", "backward v_x^d", "m/s", (0.0, -1.0), "flat", _SPEED_OK),
    Kind("sideways", "sideways v_y^d", "m/s", (0.0, 0.5), "flat", _SPEED_OK),
    Kind("turn", "turn in place (yaw rate)", "deg/s", (0.0, 60.0), "flat", _TURN_OK),
)}
POLICY_NAMES = tuple(common.POLICY)  # slope, stair, command


# ---------------------------------------------------------------- bisection (pure, no simulation)

def _as_point(r) -> dict:
    return dict(r) if isinstance(r, dict) else {"success_rate": float(r)}


def bisect(brackets: dict[str, tuple[float, float]], steps: int,
           evaluate: Callable[[dict[str, float]], dict[str, object]], threshold: float = THRESHOLD) -> dict[str, dict]:
    """Bisect every bracket (easy end, hard end) together for the hardest value whose success rate is
    >= threshold. `evaluate({key: x, ...})` plays one batch of points and returns {key: success rate}
    (a float in [0, 1], or a dict with "success_rate" and any extra numbers to record). It is called
    first with both ends of every bracket (keys "<name>@lo" and "<name>@hi"), then once per step with
    the midpoint of every bracket still open (keys "<name>"): at most steps + 1 calls in all.

    Returns per name: limit (the hardest value that passed; None if the easy end failed), status
    ("below lo", "at hi" or "bracketed"), bracket [last pass, first fail] (None where not bracketed),
    width (its length), history [{step, x, success_rate, passed, ...extras}] in the order played."""
    if steps < 1:
        raise ValueError(f"steps must be >= 1, got {steps}")
    for name, (lo, hi) in brackets.items():
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo == hi:
            raise ValueError(f"bracket {name} = [{lo}, {hi}] must have two different finite ends")
    out = {n: {"limit": None, "status": None, "bracket": None, "width": None, "history": []} for n in brackets}

    def record(name, step, x, r):
        p = _as_point(r)
        rate = float(p["success_rate"])
        p.update(step=step, x=x, success_rate=rate, passed=bool(rate >= threshold))
        out[name]["history"].append(p)
        return p["passed"]

    # step 0: both ends of every bracket, in one batch (keys "<name>@lo", "<name>@hi")
    ends = {f"{n}@lo": lo for n, (lo, _) in brackets.items()} | {f"{n}@hi": hi for n, (_, hi) in brackets.items()}
    rates = evaluate(ends)
    open_ = {}
    for n, (lo, hi) in brackets.items():
        ok_lo = record(n, 0, lo, rates[f"{n}@lo"])
        ok_hi = record(n, 0, hi, rates[f"{n}@hi"])
        if not ok_lo:
            out[n]["status"] = "below lo"
        elif ok_hi:
            out[n].update(status="at hi", limit=hi)
        else:
            open_[n] = [lo, hi]  # [last pass, first fail]
    for step in range(1, steps + 1):
        if not open_:
            break
        mids = {n: 0.5 * (p + f) for n, (p, f) in open_.items()}
        rates = evaluate(mids)
        for n, x in mids.items():
            if record(n, step, x, rates[n]):
                open_[n][0] = x
            else:
                open_[n][1] = x
    for n, (p, f) in open_.items():
        out[n].update(status="bracketed", limit=p, bracket=[p, f], width=abs(f - p))
    return out


# ---------------------------------------------------------------- simulation

def scenario(kind: str, x: float):
    from mjx_digit import evaluation

    if kind in ("incline", "decline"):
        return evaluation.Scenario(terrain=f"slope:{x:.10g}")
    if kind in ("stair_up", "stair_down"):
        return evaluation.Scenario(terrain=f"stairs:{STAIR_TREAD:g},{x:.10g}")
    if kind in ("forward", "backward"):
        return evaluation.Scenario(speed=x)
    if kind == "forward_ramp":
        return evaluation.Scenario(speed=x, accel_mps2=RAMP_ACCEL)
    if kind == "sideways":
        return evaluation.Scenario(speed=0.0, lateral=x)
    if kind == "turn":
        return evaluation.Scenario(speed=0.0, yaw_rate_deg_s=x)
    raise KeyError(kind)


def episode_success(kind: str, x: float, ep: dict, default_speed: float, seconds: float):
    """Per-episode success (bool array) of one scenario of `kind` at `x`; ep: {metric: (E,) array}.
    Also returns the kind's deciding metric (its name and per-episode values)."""
    import numpy as np

    alive = np.asarray(ep["success"]) > 0.5
    if KINDS[kind].ground == "hfield":
        metric, v = "distance_m", np.asarray(ep["distance_m"])
        return alive & (v >= MIN_PROGRESS_FRAC * default_speed * seconds), metric, v
    if kind == "turn":
        metric, v = "heading_err_deg_mean", np.asarray(ep["heading_err_deg_mean"])
        return alive & (v <= HEADING_TOL_DEG), metric, v
    metric = {"sideways": "vy_mean_mps", "forward_ramp": "vx_settled_mps"}.get(kind, "vx_mean_mps")
    v = np.asarray(ep[metric])
    with np.errstate(invalid="ignore"):  # NaN (a ramp not ended within the episode) fails
        return alive & (np.abs(v - x) <= TRACK_ABS + TRACK_REL * abs(x)), metric, v


def make_evaluate(policy_file: str, backend: str, episodes: int, seconds: float, seed: int, workers: int,
                  clock: dict, log=print, max_batch: int = 4096):
    """The `evaluate` of `bisect` for one policy and backend: one evaluation.run per ground per call."""
    import numpy as np

    from mjx_digit import evaluation

    task = evaluation.load_policy(policy_file).task
    v0 = evaluation.default_speed(task)

    def evaluate(points: dict[str, float]) -> dict[str, dict]:
        out = {}
        for ground in ("hfield", "flat"):
            keys = [k for k in points if KINDS[k.split("@")[0]].ground == ground]
            if not keys:
                continue
            scs = [scenario(k.split("@")[0], points[k]) for k in keys]
            # every step of a ground batches at most both ends of its kinds: one MJX compile per ground
            n_kinds = sum(1 for kind in KINDS if KINDS[kind].ground == ground)
            res = evaluation.run(policy_file, scs, episodes, seconds, backend=backend, seed=seed, workers=workers,
                                 min_batch=min(max_batch, 2 * n_kinds * episodes), max_batch=max_batch)
            clock["wall_s"] += res.wall_s
            for s, k in enumerate(keys):
                ep = {m: v[s] for m, v in res.episodes.items()}
                ok, metric, vals = episode_success(k.split("@")[0], points[k], ep, v0, seconds)
                out[k] = {"success_rate": float(np.mean(ok)), "survival_rate": float(np.mean(ep["success"])),
                          metric: float(np.mean(vals))}  # its mean over the episodes
            log(f"  [{backend}] " + ", ".join(f"{k}={points[k]:.4g}: {out[k]['success_rate']:.2f}" for k in keys)
                + f"  ({res.wall_s:.1f} s)")
        return out

    return evaluate, task


# ---------------------------------------------------------------- tables, figure, report

def fmt(kind: str, x) -> str:
    if x is None:
        return "—"
    unit = KINDS[kind].unit
    digits = {"deg": 1, "m": 3, "m/s": 2, "deg/s": 1}[unit]
    return f"{x:+.{digits}f} {unit}"


def cell(kind: str, r: dict | None) -> str:
    if r is None:
        return "—"
    lo, hi = r["history"][0]["x"], r["history"][1]["x"]
    if r["status"] == "below lo":
        return f"fails at {fmt(kind, lo)}"
    if r["status"] == "at hi":
        return f"≥ {fmt(kind, hi)}"
    return fmt(kind, r["limit"])


def columns(res: dict) -> list[tuple[str, str]]:
    return [(p, b) for p in res["policies"] for b in res["backends"] if b in res["policies"][p]["limits_by_backend"]]


def table_md(res: dict) -> str:
    cols = columns(res)
    head = "| limit | " + " | ".join(f"{p} ({b})" for p, b in cols) + " | paper |"
    lines = [head, "|" + "---|" * (len(cols) + 2)]
    for k in res["kinds"]:
        kind = KINDS[k]
        row = [cell(k, res["policies"][p]["limits"].get(k, {}).get(b)) for p, b in cols]
        paper = "—" if kind.paper is None else f"{fmt(k, kind.paper)} ({kind.paper_policy})"
        lines.append(f"| {kind.label} | " + " | ".join(row) + f" | {paper} |")
    return "\n".join(lines) + "\n"


def csv_rows(res: dict) -> list[dict]:
    rows = []
    for p, b in columns(res):
        for k in res["kinds"]:
            r = res["policies"][p]["limits"].get(k, {}).get(b)
            if r is None:
                continue
            rows.append({"policy": p, "backend": b, "kind": k, "unit": KINDS[k].unit, "limit": r["limit"],
                         "status": r["status"], "last_pass": (r["bracket"] or [None, None])[0],
                         "first_fail": (r["bracket"] or [None, None])[1], "width": r["width"],
                         "points": len(r["history"]), "paper": KINDS[k].paper})
    return rows


def interpretation(res: dict) -> str:
    """One line: which of the paper's figures our limits meet (the paper's policy for that figure, or
    else the best policy present), per backend."""
    met, missed = [], []
    for k in res["kinds"]:
        kind = KINDS[k]
        if kind.paper is None:
            continue
        pols = [kind.paper_policy] if kind.paper_policy in res["policies"] else list(res["policies"])
        for b in res["backends"]:
            best = None
            for p in pols:
                r = res["policies"][p]["limits"].get(k, {}).get(b)
                if r is None:
                    continue
                v = r["limit"]
                if best is None or (v is not None and (best[1] is None or abs(v) > abs(best[1]))):
                    best = (p, v)
            if best is None:
                continue
            p, v = best
            where = f"{p}/{b}"
            if v is not None and abs(v) >= abs(kind.paper) - 1e-9 and v * kind.paper > 0:
                met.append(f"{k} ({where} {fmt(k, v)} vs {fmt(k, kind.paper)})")
            else:
                missed.append(f"{k} ({where} {fmt(k, v) if v is not None else 'none'} vs {fmt(k, kind.paper)})")
    if not met and not missed:
        return "None of the paper's four figures (incline, decline, stair up, forward speed) was measured."
    return (f"Paper figures met: {', '.join(met) or 'none'}; not met: {', '.join(missed) or 'none'} "
            f"({res['episodes']} episodes of {res['seconds']:g} s, >= {res['threshold']:.0%} success).")


def plot(res: dict, path: pathlib.Path) -> None:
    import numpy as np

    kinds = list(res["kinds"])
    ncol = min(4, len(kinds))
    nrow = math.ceil(len(kinds) / ncol)
    fig, axes = common.figure(nrow, ncol, figsize=(3.2 * ncol, 2.9 * nrow), squeeze=False)
    cols = columns(res)
    colors = {"mujoco": "tab:blue", "mjx": "tab:orange"}
    for ax, k in zip(axes.flat, kinds):
        kind = KINDS[k]
        lo, hi = res["brackets"][k]
        for i, (p, b) in enumerate(cols):
            r = res["policies"][p]["limits"].get(k, {}).get(b)
            if r is None:  # a merged run that did not bisect this kind in this backend
                continue
            v = 0.0 if r["limit"] is None else r["limit"]
            ax.bar(i, v, width=0.6, color=colors.get(b, "tab:gray"), alpha=0.85)
            if r["status"] == "bracketed":  # the first failing point above the bar
                ax.plot([i, i], r["bracket"], color="k", lw=1)
            note = {"below lo": "fail@lo", "at hi": "≥hi"}.get(r["status"])
            if note:
                ax.text(i, v, note, ha="center", va="bottom" if hi > lo else "top", fontsize=7)
        if kind.paper is not None:
            ax.axhline(kind.paper, color="red", ls="--", lw=1, label=f"paper {kind.paper:g}")
            ax.legend(fontsize=7, loc="best")
        pad = 0.12 * abs(hi - lo)
        ax.set_ylim(min(lo, hi) - (pad if hi < lo else 0.0), max(lo, hi) + (pad if hi > lo else 0.0))
        ax.set_xlim(-0.7, len(cols) - 0.3)
        ax.axhline(0, color="k", lw=0.5)
        ax.set_xticks(np.arange(len(cols)), [f"{p}\n{b}" for p, b in cols], fontsize=7)
        ax.set_title(f"{kind.label} [{kind.unit}]", fontsize=9)
    for ax in list(axes.flat)[len(kinds):]:
        ax.axis("off")
    fig.suptitle(f"limits at >= {res['threshold']:.0%} success of {res['episodes']} x {res['seconds']:g} s "
                 f"(blue: mujoco, orange: mjx)", fontsize=9)
    common.save_figure(fig, path)


def write_outputs(res: dict, out: pathlib.Path) -> None:
    common.write_json(out / "results.json", res)
    common.write_csv(out / "limits.csv", csv_rows(res))
    common.write_atomic(out / "table.md", lambda f: f.write(table_md(res).encode()))
    plot(res, out / "limits.png")


def report(results_root: pathlib.Path) -> str:
    """The markdown section of this experiment for the results report: the table, the figure, one line
    of interpretation and the command; from <results_root>/limits, else limits-quick."""
    results_root = pathlib.Path(results_root)
    lines = ["### Limits (experiment 3)", ""]
    folder = common.results_folder(results_root, NAME)
    if folder is None:
        return "\n".join(lines + [f"No results: run `python experiments/{NAME}.py` (or `--quick`); "
                                  f"neither {results_root / NAME} nor {results_root / (NAME + '-quick')} has results.json.", ""])
    res = json.loads((results_root / folder / "results.json").read_text())
    if folder.endswith("-quick"):
        lines += ["*Quick variant (the full run's folder is missing): few episodes and steps, indicative only.*", ""]
    if not res.get("complete", True):
        lines += ["*Partial: the run was cut short; the columns present are complete.*", ""]
    lines += [f"Hardest value at >= {res['threshold']:.0%} success of {res['episodes']} episodes of {res['seconds']:g} s, "
              f"after {res['steps']} bisection steps. Success: terrain: {_TERRAIN_OK}; speed: {_SPEED_OK}; turn: {_TURN_OK}.",
              "", table_md(res), f"![limits]({folder}/limits.png)", "", interpretation(res), "",
              f"Made by `{res['command']}`.", ""]
    return "\n".join(lines)


def merge(docs: list[dict]) -> dict:
    """One results document from runs of the same configuration (e.g. MJX on a GPU host, native MuJoCo
    elsewhere, or one backend's kinds split over two machines): the union of their cells (a run may cover
    fewer policies, kinds or backends; missing cells stay empty). ValueError if the runs differ in sizes,
    threshold, seed or the bracket of a kind both have, or if two runs measured the same cell (policy, kind,
    backend), or the same policy name from two files (a different or missing "sha256")."""
    same = ("steps", "episodes", "seconds", "threshold", "seed", "quick")
    first = docs[0]
    for d in docs[1:]:
        diff = [k for k in same if d.get(k) != first.get(k)]
        diff += [f"the bracket of {k}" for k in set(d["kinds"]) & set(first["kinds"]) if d["brackets"][k] != first["brackets"][k]]
        if diff:
            raise ValueError(f"the runs differ in {', '.join(diff)}: only runs of one configuration merge")
    for i, a in enumerate(docs):
        for b in docs[i + 1:]:
            clash = sorted(f"{pol}/{k}/{backend}" for pol, entry in b["policies"].items() if pol in a["policies"]
                           for k, per_backend in entry["limits"].items() for backend in per_backend
                           if backend in a["policies"][pol]["limits"].get(k, {}))
            if clash:
                raise ValueError(f"two runs measured the same limits ({', '.join(clash[:4])}"
                                 f"{', ...' if len(clash) > 4 else ''}): a backend merges only over disjoint kinds")
            files = sorted(pol for pol, entry in b["policies"].items()
                           if pol in a["policies"] and entry.get("sha256") != a["policies"][pol].get("sha256"))
            if files:
                raise ValueError(f"two runs measured {', '.join(files)} from different policy files (their sha256 "
                                 f"differ, or one records none): only runs of the same file merge")
    out = json.loads(json.dumps(first))
    for d in docs[1:]:
        out["kinds"] = [k for k in KINDS if k in out["kinds"] or k in d["kinds"]]
        for key in ("brackets", "success", "units", "paper"):
            out[key] = {**d.get(key, {}), **out.get(key, {})}
        out["backends"] += [b for b in d["backends"] if b not in out["backends"]]
        out["complete"] = bool(out.get("complete")) and bool(d.get("complete"))
        out["total_wall_s"] = max(out.get("total_wall_s") or 0.0, d.get("total_wall_s") or 0.0)
        for pol, entry in d["policies"].items():
            mine = out["policies"].setdefault(pol, json.loads(json.dumps(entry)) | {"wall_s": {}, "limits_by_backend": [],
                                                                                   "limits": {k: {} for k in entry["limits"]}})
            mine["task"] = mine.get("task") or entry.get("task")
            for backend, seconds in entry["wall_s"].items():  # one backend in two runs: its seconds add up
                mine["wall_s"][backend] = round(mine["wall_s"].get(backend, 0.0) + seconds, 1)
            mine["limits_by_backend"] += [b for b in entry["limits_by_backend"] if b not in mine["limits_by_backend"]]
            for k, per_backend in entry["limits"].items():
                mine["limits"].setdefault(k, {}).update(per_backend)
    # the policies in POLICY_NAMES' order (then any other), whichever run brought them
    out["policies"] = dict(sorted(out["policies"].items(),
                                  key=lambda kv: POLICY_NAMES.index(kv[0]) if kv[0] in POLICY_NAMES else len(POLICY_NAMES)))
    order = [b for b in ("mjx", "mujoco") if b in out["backends"]]
    out["backends"] = order
    for entry in out["policies"].values():
        entry["limits_by_backend"] = [b for b in order if b in entry["limits_by_backend"]]
    # every run's command once, under one "merged: ", however often a merged folder is merged again
    commands = []
    for d in docs:
        for c in d["command"].split(" ; "):
            while c.startswith("merged: "):
                c = c[len("merged: "):]
            if c not in commands:
                commands.append(c)
    out["command"] = "merged: " + " ; ".join(commands)
    return out


# ---------------------------------------------------------------- command line

def _parse_bracket(text: str) -> tuple[str, tuple[float, float]]:
    name, sep, body = text.partition("=")
    parts = body.split(",")
    if not sep or len(parts) != 2:
        raise ValueError(f"--bracket {text!r}: expected KIND=LO,HI")
    try:
        lo, hi = float(parts[0]), float(parts[1])
    except ValueError:
        raise ValueError(f"--bracket {text!r}: LO and HI must be numbers") from None
    return name.strip(), (lo, hi)


def main(argv=None) -> int:
    p = common.parser(NAME, __doc__)
    p.add_argument("--policies", default=",".join(POLICY_NAMES),
                   help="comma list of slope, stair, command (experiments/policies/), hand-tuned-<task> or PATH.npz "
                        "(a candidate policy; choose its --kinds)")
    p.add_argument("--kinds", default=",".join(KINDS), help=f"comma list of {', '.join(KINDS)}")
    p.add_argument("--steps", type=int, default=None, help="bisection steps after the end check (default 6, quick 2)")
    p.add_argument("--episodes", type=cli_args.positive_int, default=None, help="episodes per point (default 16, quick 2)")
    p.add_argument("--seconds", type=cli_args.positive, default=None, help="episode length (default 20, quick 4)")
    p.add_argument("--max-batch", type=int, default=4096,
                   help="MJX: members per compiled batch (a CPU: 32; 128 episodes of 20 s hang there, BENCHMARKS.md)")
    p.add_argument("--threshold", type=float, default=THRESHOLD, help="success rate a point needs (default 0.8)")
    p.add_argument("--parallel", action="store_true",
                   help="bisect every policy x backend at once (threads; native episodes on --workers processes each)")
    p.add_argument("--bracket", action="append", default=[], metavar="KIND=LO,HI",
                   help="override a kind's bracket (easy end LO, hard end HI); repeatable")
    p.add_argument("--merge", nargs="+", type=pathlib.Path, metavar="DIR",
                   help="merge the results.json of these runs (one configuration, other backends) into --out and stop")
    args = p.parse_args(argv)
    if args.merge:
        try:
            merged = merge([json.loads((d / "results.json").read_text()) for d in args.merge])
        except (OSError, ValueError, KeyError) as e:
            common.fail(f"--merge: {e}")
        out = common.out_dir(args, NAME)
        write_outputs(merged, out)
        print(table_md(merged))
        print(interpretation(merged))
        print(f"wrote {out}")
        return 0
    steps = args.steps if args.steps is not None else (2 if args.quick else 6)
    episodes = args.episodes if args.episodes is not None else (2 if args.quick else 16)
    seconds = args.seconds if args.seconds is not None else (4.0 if args.quick else 20.0)

    # --- validate everything before anything runs or is written
    from mjx_digit import evaluation

    policies = [s.strip() for s in args.policies.split(",") if s.strip()]
    known = POLICY_NAMES + tuple(n for n in evaluation.POLICIES if n != "stand")
    for pol in policies:
        if pol not in known and not pol.endswith(".npz"):
            common.fail(f"unknown policy {pol!r} in --policies: expected one of {', '.join(known)} or a PATH.npz")
    if not policies or len(set(policies)) != len(policies):
        common.fail(f"--policies {args.policies!r}: give each policy once, at least one")
    kinds = [s.strip() for s in args.kinds.split(",") if s.strip()]
    for k in kinds:
        if k not in KINDS:
            common.fail(f"unknown kind {k!r} in --kinds: expected one of {', '.join(KINDS)}")
    if not kinds or len(set(kinds)) != len(kinds):
        common.fail(f"--kinds {args.kinds!r}: give each kind once, at least one")
    brackets = {k: KINDS[k].bracket for k in kinds}
    for text in args.bracket:
        try:
            k, b = _parse_bracket(text)
        except ValueError as e:
            common.fail(str(e))
        if k not in KINDS:
            common.fail(f"--bracket {text!r}: unknown kind {k!r}")
        if k not in brackets:
            common.fail(f"--bracket {text!r}: kind {k!r} is not in --kinds")
        brackets[k] = b
    for k, (lo, hi) in brackets.items():
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo == hi:
            common.fail(f"bracket of {k} = [{lo:g}, {hi:g}]: its ends must be finite and different")
        for x in (lo, hi):
            try:
                scenario(k, x).check()
            except ValueError as e:
                common.fail(f"bracket of {k} = [{lo:g}, {hi:g}]: {e}")
    if steps < 1:
        common.fail(f"--steps {steps}: at least 1 bisection step")
    if not 0 < args.threshold <= 1:
        common.fail(f"--threshold {args.threshold}: must be in (0, 1]")
    if args.max_batch < 1:
        common.fail(f"--max-batch {args.max_batch}: at least 1")
    files = {pol: common.POLICY.get(pol, pol) for pol in policies}
    from mjx_digit import evaluation

    for pol, f in files.items():
        if f.endswith(".npz") and not os.path.exists(f):
            common.fail(f"policy file {f} is missing")
        try:
            evaluation.load_policy(f)  # a malformed file, or one for another model or controller
        except ValueError as e:
            common.fail(str(e))

    out = common.out_dir(args, NAME)
    res = {
        "experiment": NAME, "complete": False,
        "command": "python experiments/limits.py" + ("".join(" " + shlex.quote(a) for a in (sys.argv[1:] if argv is None else argv))),
        "quick": args.quick, "steps": steps, "episodes": episodes, "seconds": seconds, "threshold": args.threshold,
        "seed": args.seed, "backends": list(common.backends(args)), "kinds": kinds,
        "brackets": {k: list(b) for k, b in brackets.items()},
        "success": {k: KINDS[k].success for k in kinds},
        "units": {k: KINDS[k].unit for k in kinds},
        "paper": {k: {"value": KINDS[k].paper, "policy": KINDS[k].paper_policy} for k in kinds},
        "policies": {},
    }
    t_all = time.perf_counter()
    for pol in policies:
        res["policies"][pol] = {"file": os.path.relpath(files[pol], common.ROOT) if files[pol].endswith(".npz") else files[pol],
                                "sha256": common.policy_file_sha256(files[pol]), "task": None, "wall_s": {},
                                "limits_by_backend": [], "limits": {k: {} for k in kinds}}
    lock = threading.Lock()

    def run_pair(pol: str, backend: str) -> None:
        entry = res["policies"][pol]
        print(f"{pol} ({backend}): bisecting {', '.join(kinds)}", flush=True)
        clock = {"wall_s": 0.0}
        evaluate, task = make_evaluate(files[pol], backend, episodes, seconds, args.seed, args.workers, clock,
                                       max_batch=args.max_batch)
        found = bisect(brackets, steps, evaluate, args.threshold)
        with lock:
            entry["task"] = task
            for k, r in found.items():
                entry["limits"][k][backend] = r | {"success": KINDS[k].success}
                print(f"  {pol} ({backend}) {k}: {cell(k, r)}", flush=True)
            entry["wall_s"][backend] = clock["wall_s"]
            entry["limits_by_backend"].append(backend)
            write_outputs(res, out)  # after every policy x backend: a run cut short keeps what it finished

    pairs = [(pol, b) for pol in policies for b in res["backends"]]
    if args.parallel:  # every policy x backend at once (a GPU host: MJX on the card, native on the cores)
        with concurrent.futures.ThreadPoolExecutor(len(pairs)) as pool:
            for f in [pool.submit(run_pair, *pb) for pb in pairs]:
                f.result()
    else:
        for pb in pairs:
            run_pair(*pb)
    res["complete"] = True
    res["total_wall_s"] = time.perf_counter() - t_all
    write_outputs(res, out)
    print(table_md(res))
    print(interpretation(res))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
