"""Issue 15's targets, one table: every row measured in native MuJoCo (the robot-side float64 simulator),
met or not, with the experiment that measured it. The ruler each retrained policy is held against.

Most rows come from the Section V experiments' results folders (experiments/results/):

| row | from |
|---|---|
| pi_slope inclines / declines, pi_stair steps up / down, pi_command forward (a step from rest; ramped) / backward / sideways / turn | limits/ (bisection, 16 x 20 s, >= 80 %) |
| pi_slope on varying slopes and sinusoids it was not trained on | cot/ (each terrain 16 x 20 s) |
| all: the above under mass +-15 %, friction 0.5 / 1.2, +5 ms delay | robustness/ (16 x 20 s per cell) |
| all: the sim-to-sim gate (issue 15's "Sim-to-sim gate") | gate/TASK.json (`python -m mjx_digit.gate POLICY --out ...`) |
| all: the in-place pushes at every phase of a stride (front, left, right at 3.0, 3.1, ..., 3.9 s; >= 80 % per direction over the ten times) | push_phase/ (`python experiments/pushes.py phase`) |

and the two rows no other experiment measures are measured here (`python experiments/targets.py`, native,
the three committed policies):

- torso bands: each policy on its own training set (`train:slope`, `train:stair`, the flat ground of the
  command task), 16 episodes of 20 s; the share of live steps with the torso inside all four of the
  paper's bands at once (roll +-1.5 deg, pitch +-4 deg, yaw +-5 deg, height +-2 cm; metrics.py) must be
  >= 95 %;
- pushes: walking in place (v_x^d = 0) on flat ground, a 120 N push of 0.1 s on the torso at t = 4 s to the
  front (0 deg), the left (90 deg) and the right (270 deg), 16 episodes of 10 s each (6 s after the push);
  recovered = did not fall; >= 80 % per direction.

    python experiments/targets.py                 # measure the two rows (about 3 min on 2 cores), write the table
    python experiments/targets.py --table-only    # the table again from the folders, measuring nothing
    python experiments/targets.py --quick         # 2 episodes of 4 s (push at 2 s): a look, not the figures

Each folder records the SHA-256 of the policy file it measured (limits/: each policy's "sha256"; cot/,
robustness/, gate/TASK.json and the measured block here: "policy_sha256"; at_target/'s entries and
push_phase/'s results: "sha256"); a row whose folder records another hash than the committed
`experiments/policies/TASK.npz`'s, or none, is stale: not judged (met None), its measured text says to rerun
it.

Writes experiments/results/targets[-quick]/ (or --out): results.json (the measured rows, with the hashes of
the policy files they measured, and the assembled table) and table.md. `report(results_root)` renders the
table for REPORT.md.
"""

from __future__ import annotations

import json
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import common  # noqa: E402

NAME = "targets"
TASKS = ("slope", "stair", "command")
TRAINING = {"slope": "train:slope", "stair": "train:stair", "command": "flat"}
PUSH_N, PUSH_S = 120.0, 0.1
PUSH_DIRECTIONS = {"front": 0.0, "left": 90.0, "right": 270.0}
BAND_SHARE = 0.95  # of live steps inside all four bands
WALK_SHARE = 0.80  # of episodes
SHIFTS = ("mass -15%", "mass +15%", "friction 0.5", "friction 1.2", "delay +5 ms")  # robustness.py's labels
NATIVE = "mujoco"


# ---------------------------------------------------------------------------------------------- measure

def measure(args) -> dict:
    """The torso bands on the training sets and the pushes while walking in place, natively."""
    from mjx_digit import evaluation

    episodes, seconds, push_seconds, at = (2, 4.0, 4.0, 2.0) if args.quick else (16, 20.0, 10.0, 4.0)
    bands, pushes, sha256 = {}, {}, common.policy_sha256s(TASKS)
    for task in TASKS:
        try:
            r = evaluation.run(common.POLICY[task], [evaluation.Scenario(terrain=TRAINING[task])], episodes, seconds,
                               backend=NATIVE, seed=args.seed, workers=max(1, args.workers))
        except (evaluation.EvaluationError, ValueError) as e:
            common.fail(str(e))
        s = r.summaries[0]
        bands[task] = {k: s[k] for k in ("success_rate", "in_band_frac", "in_roll_frac", "in_pitch_frac", "in_yaw_frac",
                                         "in_height_frac", "roll_deg_max", "pitch_deg_max", "yaw_err_deg_max")}
        bands[task]["terrain"] = TRAINING[task]
        scen = [evaluation.Scenario(terrain="flat", speed=0.0, pushes=(f"{PUSH_N:g},{PUSH_S:g},{d:g},{at:g}",))
                for d in PUSH_DIRECTIONS.values()]
        r = evaluation.run(common.POLICY[task], scen, episodes, push_seconds, backend=NATIVE, seed=args.seed,
                           workers=max(1, args.workers))
        pushes[task] = {name: s["success_rate"] for name, s in zip(PUSH_DIRECTIONS, r.summaries)}
        print(f"{task}: in all bands {bands[task]['in_band_frac']:.2f} of live steps; pushes "
              + ", ".join(f"{k} {v:.2f}" for k, v in pushes[task].items()), flush=True)
    return {"episodes": episodes, "seconds": seconds, "push_episode_seconds": push_seconds, "push_at_s": at,
            "push": f"{PUSH_N:g} N for {PUSH_S:g} s", "bands": bands, "pushes": pushes, "backend": NATIVE,
            "policy_sha256": sha256}


# ---------------------------------------------------------------------------------------------- assemble

def _stale(committed: dict, recorded: str | None, task: str, target: str, folder: str, rerun: str) -> dict | None:
    """The row of `task`'s `target` (met None) when `folder` measured it with another policy file than the
    committed one: `recorded`, the SHA-256 the folder records for it, differs from the committed file's
    (`committed[task]`, common.policy_sha256s), or is None (none recorded). None when the folder measured
    the committed file."""
    if recorded == committed[task]:
        return None
    why = f"measured with another policy file (sha256 {recorded[:8]}...)" if recorded else "no policy hash recorded"
    return {"policy": f"pi_{task}", "target": target, "measured": f"stale: {why}; rerun `{rerun}`", "met": None,
            "source": f"{folder}/"}


def _limit(limits, policy: str, kind: str):
    """(value, status) of a native limit, or (None, why) when it was not measured."""
    try:
        cell = limits["policies"][policy]["limits"][kind][NATIVE]
    except (KeyError, TypeError):
        return None, "not measured"
    return cell.get("limit"), cell.get("status")


def _fmt_limit(value, status, unit: str) -> str:
    if value is None:
        return status if status == "not measured" else f"fails at the easy end ({status})"
    v = f"{value:+.3g} {unit}"
    return f">= {v} (the bracket's end)" if status == "at hi" else v


def _at_target(doc: dict | None, policy: str, kind: str, value: float | None) -> dict | None:
    """at_target.py's entry for the committed `policy` at exactly `value` of `kind` under the model's
    dynamics (not an entry measured under `--dynamics`), or None."""
    if doc is None or value is None:
        return None
    for e in doc.get("entries", []):
        if e["policy"] == policy and e["kind"] == kind and abs(e["value"] - value) < 1e-9 and not e.get("dynamics"):
            return e
    return None


def rows(root: pathlib.Path, measured: dict | None) -> list[dict]:
    """The table: one dict per row with target, measured, met (True / False / None: not measured), source."""
    limits, lf = common.load_results(root, "limits")
    cot, cf = common.load_results(root, "cot")
    rob, rf = common.load_results(root, "robustness")
    out = []
    committed = common.policy_sha256s(TASKS)  # each committed file read once, not once per row

    at, af = common.load_results(root, "at_target")

    def limit_row(policy, kind, unit, target, ok, goal=None):
        """The verdict is the limit's (the 16-episode bisection); where at_target.py measured the kind at the
        target value itself (`goal`), its pooled count over several seeds is shown beside it (or that it is
        stale: measured with another policy file)."""
        value, status = _limit(limits, policy, kind)
        if status != "not measured" and (stale := _stale(committed, limits["policies"][policy].get("sha256"), policy, target,
                                                          lf, "python experiments/limits.py")):
            out.append(stale)
            return
        met = None if value is None and status == "not measured" else (value is not None and ok(value, status))
        text, source = _fmt_limit(value, status, unit), f"{lf}/" if lf else "limits/ (missing)"
        e = _at_target(at, policy, kind, goal)
        if e is not None:
            old = _stale(committed, e.get("sha256"), policy, target, af, "python experiments/at_target.py")
            text += f"; at {goal:g} {unit}: " + (old["measured"] if old else f"{e['ok']} of {e['episodes']} ("
                                                 f"{e['rate']:.3f} +- {e['stderr']:.3f}, {len(e['per_seed'])} seeds)")
            source += f", {af}/"
        out.append({"policy": f"pi_{policy}", "target": target, "measured": text, "met": met, "source": source})

    limit_row("slope", "incline", "deg", "incline up to +25 deg", lambda v, s: v >= 25 - 1e-9, 25.0)
    limit_row("slope", "decline", "deg", "decline down to -20 deg (our goal -25 deg)", lambda v, s: v <= -20 + 1e-9, -20.0)
    for group in ("varying slope", "sinusoid"):
        if cot is None or NATIVE not in cot.get("variants", {}):
            out.append({"policy": "pi_slope", "target": f"{group}s, never trained on", "measured": "not measured",
                        "met": None, "source": "cot/ (missing)"})
            continue
        target = f"{group}s, never trained on (each variant >= 80 %)"
        if stale := _stale(committed, cot.get("policy_sha256", {}).get("slope"), "slope", target, cf,
                           "python experiments/sweeps.py cot"):
            out.append(stale)
            continue
        variants = {k: v["success_rate"] for k, v in cot["variants"][NATIVE].items() if v.get("group") == group}
        worst = min(variants.values())
        out.append({"policy": "pi_slope", "target": target,
                    "measured": ", ".join(f"{k}: {v:.2f}" for k, v in variants.items()), "met": worst >= WALK_SHARE,
                    "source": f"{cf}/"})
    limit_row("stair", "stair_up", "m", "steps up to 0.15 m, up", lambda v, s: v >= 0.15 - 1e-9, 0.15)
    limit_row("stair", "stair_down", "m", "steps up to 0.15 m, down", lambda v, s: v <= -0.15 + 1e-9, -0.15)
    limit_row("command", "forward", "m/s", "0.5 m/s forward", lambda v, s: v >= 0.5 - 1e-9, 0.5)
    # the same speed reached as pi_command was trained to change speed (0.2 m/s per 3 s): a row of its own,
    # beside the step from rest above, not instead of it
    limit_row("command", "forward_ramp", "m/s", "0.5 m/s forward, ramped as trained (0 -> v at 0.2 m/s per 3 s)",
              lambda v, s: v >= 0.5 - 1e-9)
    limit_row("command", "backward", "m/s", "0.2 m/s backward", lambda v, s: v <= -0.2 + 1e-9)
    limit_row("command", "sideways", "m/s", "0.2 m/s sideways", lambda v, s: v >= 0.2 - 1e-9)
    limit_row("command", "turn", "deg/s", "turning in place (heading error <= 10 deg)", lambda v, s: v > 0)

    for task in TASKS:
        if measured is None:
            out.append({"policy": f"pi_{task}", "target": "torso in all bands >= 95 % of live steps (training set)",
                        "measured": "not measured", "met": None, "source": "targets/ (run targets.py)"})
            out.append({"policy": f"pi_{task}", "target": "recovers from 120 N, 0.1 s pushes, side and front, in place",
                        "measured": "not measured", "met": None, "source": "targets/ (run targets.py)"})
            continue
        stale = [_stale(committed, measured.get("policy_sha256", {}).get(task), task, t, NAME, "python experiments/targets.py")
                 for t in ("torso in all bands >= 95 % of live steps (training set)",
                           "recovers from 120 N, 0.1 s pushes, side and front, in place")]
        if stale[0]:
            out += stale
            continue
        b = measured["bands"][task]
        out.append({"policy": f"pi_{task}", "target": f"torso in all bands >= 95 % of live steps ({b['terrain']})",
                    "measured": f"{b['in_band_frac']:.2f} (roll {b['in_roll_frac']:.2f}, pitch {b['in_pitch_frac']:.2f}, "
                                f"yaw {b['in_yaw_frac']:.2f}, height {b['in_height_frac']:.2f}; fell-free {b['success_rate']:.2f})",
                    "met": b["in_band_frac"] >= BAND_SHARE, "source": "targets/"})
        p = measured["pushes"][task]
        out.append({"policy": f"pi_{task}", "target": "recovers from 120 N, 0.1 s pushes, side and front, in place (>= 80 % each)",
                    "measured": ", ".join(f"{k} {v:.2f}" for k, v in p.items()), "met": min(p.values()) >= WALK_SHARE,
                    "source": "targets/"})

    phase, phf = common.load_results(root, "push_phase")
    phase = phase or {}
    # the folder's push and directions are the same for every policy in it
    same_push = phase.get("magnitude_n") == PUSH_N and phase.get("push_seconds") == PUSH_S
    names = {d: n for n, d in PUSH_DIRECTIONS.items()}
    missing = [n for d, n in names.items() if d not in {x % 360 for x in phase.get("directions_deg", [])}]
    for task in TASKS:  # the push at every phase of a stride (pushes.py phase): the row above samples one phase
        target = "recovers from 120 N, 0.1 s pushes, side and front, in place, at every phase of a stride"
        res = phase.get("results", {}).get(task, {})
        cell = res.get(NATIVE)
        if cell is None or not same_push:
            out.append({"policy": f"pi_{task}", "target": target, "measured": "not measured", "met": None,
                        "source": "push_phase/ (run pushes.py phase)"})
            continue
        if stale := _stale(committed, res.get("sha256"), task, target, phf, "python experiments/pushes.py phase"):
            out.append(stale)
            continue
        parts = [f"{names.get(d % 360, f'{d:g} deg')} {v:.2f} (worst {w:.2f} at {t:g} s)"
                 for d, v, w, t in zip(phase["directions_deg"], cell["over_stride"], cell["worst"], cell["worst_time_s"])]
        times = phase["push_times_s"]
        out.append({"policy": f"pi_{task}", "target": target + f" ({times[0]:g}-{times[-1]:g} s, {len(times)} times; "
                                                             ">= 80 % each over the stride)",
                    "measured": ", ".join(parts) + (f"; {', '.join(missing)} not measured" if missing else ""),
                    "met": None if missing else min(cell["over_stride"]) >= WALK_SHARE, "source": f"{phf}/"})

    for task in TASKS:  # the sim-to-sim gate (python -m mjx_digit.gate ... --out gate/TASK.json)
        path = root / "gate" / f"{task}.json"
        target = "sim-to-sim gate: training set, MJX and native each >= 80 %, apart <= 0.15"
        if not path.is_file():
            out.append({"policy": f"pi_{task}", "target": target, "measured": "not measured", "met": None,
                        "source": "gate/ (missing)"})
            continue
        v = json.load(open(path))
        if stale := _stale(committed, v.get("policy_sha256"), task, target, "gate",
                           f"python -m mjx_digit.gate POLICY --out gate/{task}.json"):
            out.append(stale)
            continue
        b = v["backends"]
        out.append({"policy": f"pi_{task}", "target": target + f" ({v['gate']['episodes']} x {v['gate']['seconds']:g} s)",
                    "measured": f"MJX {b['mjx']['success_rate']:.2f}, native {b['mujoco']['success_rate']:.2f} on {v['terrain']}",
                    "met": bool(v["passed"]), "source": "gate/"})

    for task in TASKS:
        cells = [r for r in (rob or {}).get("rows", []) if r["policy"] == task and r["backend"] == NATIVE
                 and r["dynamics"] in ("nominal",) + SHIFTS]
        if not cells:
            out.append({"policy": f"pi_{task}", "target": "walks under mass +-15 %, friction 0.5-1.2, +5 ms delay",
                        "measured": "not measured", "met": None, "source": "robustness/ (missing)"})
            continue
        if stale := _stale(committed, rob.get("policy_sha256", {}).get(task), task,
                           "walks under mass +-15 %, friction 0.5-1.2, +5 ms delay", rf, "python experiments/robustness.py"):
            out.append(stale)
            continue
        worst = {}
        for r in cells:
            worst[r["dynamics"]] = min(worst.get(r["dynamics"], 1.0), r["walked_rate"])
        terrains = sorted({r["terrain"] for r in cells})
        out.append({"policy": f"pi_{task}", "target": "walks (>= 80 %, each of its terrains) under mass +-15 %, friction 0.5-1.2, +5 ms delay",
                    "measured": f"worst of {', '.join(terrains)}: " + ", ".join(f"{k} {v:.2f}" for k, v in worst.items()),
                    "met": min(v for k, v in worst.items() if k in SHIFTS) >= WALK_SHARE, "source": f"{rf}/"})
    return out


def table(rows_: list[dict]) -> str:
    mark = {True: "met", False: "not met", None: "not measured"}
    lines = ["| policy | target | measured (native MuJoCo) | | from |", "|---|---|---|---|---|"]
    lines += [f"| {r['policy']} | {r['target']} | {r['measured']} | {mark[r['met']]} | {r['source']} |" for r in rows_]
    met = sum(r["met"] is True for r in rows_)
    lines += ["", f"{met} of {len(rows_)} rows met, {sum(r['met'] is False for r in rows_)} not met, "
                  f"{sum(r['met'] is None for r in rows_)} not measured."]
    return "\n".join(lines) + "\n"


def report(results_root) -> str:
    root = pathlib.Path(results_root)
    doc, _ = common.load_results(root, NAME)
    if doc is None:
        return ""
    text = table(rows(root, doc.get("measured")))  # assembled again: the other folders may be newer
    m = doc.get("measured")
    how = ("" if not m else f" Torso bands: the committed policies on their training sets, {m['episodes']} episodes of "
           f"{m['seconds']:g} s. Pushes: {m['push']} at t = {m['push_at_s']:g} s while walking in place, {m['episodes']} "
           f"episodes of {m['push_episode_seconds']:g} s per direction.")
    return "\n".join([
        "## Issue 15's targets (the committed policies, native MuJoCo)", "",
        "Walking rows: >= 80 % of 16 episodes of 20 s (limits, CoT and robustness experiments)." + how, "",
        text, f"Command: `{doc['command']}` (then `--table-only` after the other folders change)", ""])


def main(argv=None) -> int:
    p = common.parser(NAME, __doc__)
    p.add_argument("--table-only", action="store_true", help="assemble the table from the results folders, measure nothing")
    args = p.parse_args(argv)
    if args.backend != NATIVE:
        common.fail("--backend: the targets are native MuJoCo figures (the robot-side simulator); only mujoco is accepted")
    out = common.out_dir(args, NAME)
    previous = out / "results.json"
    command = ("python experiments/targets.py " + " ".join(argv if argv is not None else sys.argv[1:])).strip()
    if args.table_only:
        old = json.load(open(previous)) if previous.is_file() else {}
        measured, command = old.get("measured"), old.get("command", command)  # the command that measured them
    else:
        measured = measure(args)
    root = out.parent if args.out is None else common.RESULTS
    assembled = rows(root, measured)
    common.write_json(out / "results.json", {"experiment": NAME, "quick": bool(args.quick), "command": command,
                                             "measured": measured, "rows": assembled})
    text = table(assembled)
    common.write_text(out / "table.md", text)
    print(text)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
