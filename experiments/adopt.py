"""Adopt a replaced policy: rerun every results folder that has the task's policy in it (native, this CPU).

Sessions 40-42 each wrote their own adoption script (`results/retrain_s40/adopt3.sh`, `retrain_s41/adopt.sh`,
`retrain_s42/adopt.sh`): near-copies that differed in the task, in a path or two, and in which earlier results
they saved first. This is the one recipe, per task, as those scripts and provenance.md ran it:

1. `save`: the task's `at_target/` entries move to `at_target/previous_<task>_policy.json` (the entries
   already there go down its `history` list, newest first), `limits/results.json` is copied into the work
   folder as it was, and a copy without the task's cells is written for the merge (`lim_old/`);
2. the task's `at_target.py` cells, `robustness.py` (measured into the work folder, then its rows merged),
   `limits.py` on the task's kinds (merged with `lim_old/`), the sim-to-sim gate, the task's own folders
   (stair: `stair_bands.py`, `pushes.py stair-actions`; slope: `sweeps.py slope-sweep`; command:
   `pushes.py recovery` and `portrait`), `sweeps.py cot` and `velocity`, `pushes.py phase`, `targets.py`, `report.py`;
3. the task's videos (`render`; skipped with --no-render: rendering needs an OpenGL library, libosmesa6).

    python experiments/adopt.py stair --note "pi_stair recontrolled under ... (session 43)"
    python experiments/adopt.py stair --note "..." --dry-run     # the steps, nothing run

A step that fails stops the run with its name and exit status; the steps done are recorded in the work folder
(`--work`, default runs/adopt_<task>/done.json, written atomically), so the same command again resumes after
the last finished step (`--restart` runs every step again but `save`, which would otherwise move this run's own
new entries into previous_<task>_policy.json). Write the provenance.md entry by hand: what was replaced, why,
and the code's commit.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import subprocess
import sys
import time
from typing import Callable, NamedTuple, Sequence

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import common  # noqa: E402

TASKS = ("slope", "stair", "command")

# each task's at_target cells (kind, value, seeds), as the committed at_target/results.json holds them
AT_TARGET = {
    "slope": (("incline", 25.0, "0,1"),),
    "stair": (("stair_up", 0.15, "0,1,2,3,4,5,6,7,8,9,10,11"), ("stair_down", -0.15, "0,1,2,3,4,5,6,7")),
    "command": (("forward", 0.5, "0,1,2,3,4,5,6,7"),),
}
LIMIT_KINDS = {"slope": "incline,decline", "stair": "stair_up,stair_down",
               "command": "forward,forward_ramp,backward,sideways,turn"}
OWN_FOLDERS = {  # the folders only this task's policy is in
    "slope": (("slope_sweep", ["experiments/sweeps.py", "slope-sweep", "--angles=-25,25,2.5", "--workers", "2"]),),
    "stair": (("stair_bands", ["experiments/stair_bands.py", "--workers", "2"]),
              ("stair_actions", ["experiments/pushes.py", "stair-actions", "--workers", "2"])),
    "command": (("push_recovery", ["experiments/pushes.py", "recovery", "--workers", "2"]),
                ("phase_portrait", ["experiments/pushes.py", "portrait"])),
}
RENDERS = {  # (terrain, seconds, video name, extra render arguments): README's videos of the task
    "slope": (("slope:13", 10, "slope13_trained", []), ("slope:25", 15, "slope25_trained", ["--ground", "hfield"])),
    "stair": (("stairs:0.4,0.085", 10, "stair_trained", []),
              ("stairs:0.4,0.15", 15, "stair15_climb", ["--ground", "hfield", "--seed", "1"]),
              ("slope:22", 15, "stair_policy_slope22", [])),
    "command": (("flat", 10, "command_trained", ["--speed", "0.4", "--heading-deg", "30"]),
                ("flat", 10, "command_push120", ["--speed", "0", "--push", "120,0.1,90,4"])),
}


class Step(NamedTuple):
    name: str
    argv: tuple[str, ...]  # a Python script or module and its arguments (run with this interpreter); () = `save`


class AdoptError(Exception):
    pass


def plan(task: str, work: pathlib.Path, render: bool = True) -> list[Step]:
    """The steps that adopt `task`'s policy, in order; `work`: the folder of the run's own files."""
    if task not in TASKS:
        raise AdoptError(f"unknown task {task!r}; expected one of {', '.join(TASKS)}")
    w, r = str(work), "experiments/results"
    steps = [Step("save", ())]
    for kind, value, seeds in AT_TARGET[task]:
        steps.append(Step(f"at_target_{kind}", ("experiments/at_target.py", "--policy", task, "--kind", kind,
                                                "--value", f"{value:g}", "--seeds", seeds, "--workers", "2")))
    steps += [
        Step("robustness", ("experiments/robustness.py", "--policies", task, "--workers", "2", "--out", f"{w}/rob")),
        Step("robustness_merge", ("experiments/robustness.py", "--policies", task, "--merge-into", f"{r}/robustness",
                                  "--merge-from", f"{w}/rob")),
        Step("limits", ("experiments/limits.py", "--policies", task, "--kinds", LIMIT_KINDS[task], "--workers", "2",
                        "--out", f"{w}/lim_{task}")),
        Step("limits_merge", ("experiments/limits.py", "--merge", f"{w}/lim_old", f"{w}/lim_{task}", "--out", f"{r}/limits")),
        Step("gate", ("-m", "mjx_digit.gate", f"experiments/policies/{task}.npz", "--workers", "2", "--max-batch", "16",
                      "--out", f"{r}/gate/{task}.json")),
    ]
    steps += [Step(name, tuple(argv)) for name, argv in OWN_FOLDERS[task]]
    steps += [
        Step("cot", ("experiments/sweeps.py", "cot", "--workers", "2")),
        Step("velocity", ("experiments/sweeps.py", "velocity", "--workers", "2")),
        Step("push_phase", ("experiments/pushes.py", "phase", "--workers", "2")),
        Step("targets", ("experiments/targets.py", "--workers", "2")),
        Step("report", ("experiments/report.py",)),
    ]
    if render:
        for terr, seconds, video, extra in RENDERS[task]:
            steps.append(Step(f"render_{video}", ("-m", "mjx_digit.render", "--policy", f"experiments/policies/{task}.npz",
                                                  "--terrain", terr, "--seconds", str(seconds), *extra,
                                                  "--out", f"experiments/media/{video}.mp4",
                                                  "--snapshot", f"experiments/media/{video}.png")))
    return steps


def save_previous(task: str, results: pathlib.Path, work: pathlib.Path, note: str) -> dict:
    """Step `save`: the task's at_target entries into at_target/previous_<task>_policy.json (the previous
    ones pushed onto its history), limits/results.json copied to work/limits_before.json, and work/lim_old/
    results.json: the limits without the task's cells. Returns what was moved ({"entries": n, "history": n})."""
    if not note.strip():
        raise AdoptError("give --note: what replaced the policy whose entries are being moved, and why")
    at_path, lim_path = results / "at_target" / "results.json", results / "limits" / "results.json"
    for p in (at_path, lim_path):
        if not p.is_file():
            raise AdoptError(f"{p} does not exist: nothing to save (run from the repository root)")
    try:
        at = json.loads(at_path.read_text())
        lim = json.loads(lim_path.read_text())
        entries, policies = at["entries"], lim["policies"]
    except (ValueError, KeyError, TypeError) as error:
        raise AdoptError(f"{at_path} or {lim_path} is not a results file of its experiment ({error})") from None
    keep = [e for e in entries if e.get("policy") != task]
    moved = [e for e in entries if e.get("policy") == task]
    prev_path = results / "at_target" / f"previous_{task}_policy.json"
    prev = json.loads(prev_path.read_text()) if prev_path.is_file() else {}
    history = list(prev.get("history", []))
    if prev.get("entries"):
        history.insert(0, {"note": prev.get("note", ""), "entries": prev["entries"]})
    work.mkdir(parents=True, exist_ok=True)
    common.write_json(work / "limits_before.json", lim)
    common.write_json(work / "lim_old" / "results.json", {**lim, "policies": {k: v for k, v in policies.items() if k != task}})
    if moved:  # an adoption with no entries of the task yet keeps previous_* as it is
        common.write_json(prev_path, {"experiment": "at_target", "note": note, "entries": moved, "history": history})
        common.write_json(at_path, {**at, "entries": keep})
    return {"entries": len(moved), "history": len(history)}


def _state(work: pathlib.Path) -> dict:
    path = work / "done.json"
    if not path.is_file():
        return {"done": []}
    try:
        state = json.loads(path.read_text())
        if not isinstance(state, dict) or not isinstance(state.get("done"), list):
            raise ValueError("no list 'done'")
        return state
    except ValueError as error:
        raise AdoptError(f"{path} is not this script's state file ({error}); remove it or pass --restart") from None


def run(task: str, note: str, work: pathlib.Path, results: pathlib.Path, render: bool = True, restart: bool = False,
        runner: Callable[[Sequence[str]], int] | None = None, log=print) -> list[str]:
    """Run (or resume) the adoption; returns the names of the steps run now. `runner(argv)` runs one command
    step and returns its exit status (default: this interpreter, from the repository root)."""
    runner = runner or (lambda argv: subprocess.call([sys.executable, *argv], cwd=common.ROOT))
    steps = plan(task, work, render)
    state = _state(work)
    if restart:  # every measurement again; `save` only if it never ran: it would take this run's new entries
        state = {"task": task, "done": ["save"] if "save" in state["done"] and state.get("task") == task else []}
        common.write_json(work / "done.json", state)
    if state.get("task", task) != task:
        raise AdoptError(f"{work} holds an adoption of {state['task']!r}, not {task!r}: use another --work or --restart")
    ran = []
    for step in steps:
        if step.name in state["done"]:
            continue
        t0 = time.time()
        log(f"adopt {task}: {step.name} {' '.join(step.argv)}".rstrip())
        if not step.argv:
            log(f"  {save_previous(task, results, work, note)}")
        else:
            rc = runner(step.argv)
            if rc != 0:
                raise AdoptError(f"step {step.name} exited with status {rc}; fix it and run the same command again "
                                 f"to resume there ({len(state['done'])} of {len(steps)} steps done)")
        state = {"task": task, "done": state["done"] + [step.name]}
        common.write_json(work / "done.json", state)
        ran.append(step.name)
        log(f"  {step.name} done in {time.time() - t0:.0f} s")
    return ran


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("task", help=", ".join(TASKS))
    p.add_argument("--note", default="", help="why the previous at_target entries were replaced (kept with them)")
    p.add_argument("--work", type=pathlib.Path, default=None, help="the run's own folder (default runs/adopt_TASK)")
    p.add_argument("--no-render", action="store_true", help="skip the videos (rendering needs libosmesa6)")
    p.add_argument("--restart", action="store_true", help="run every step again (but `save`, if it ran) instead of resuming")
    p.add_argument("--dry-run", action="store_true", help="print the steps and run nothing")
    p.add_argument("--json", action="store_true", help="with --dry-run: the steps as one JSON list")
    args = p.parse_args(argv)
    work = args.work or common.ROOT / "runs" / f"adopt_{args.task}"
    try:
        steps = plan(args.task, work, not args.no_render)
        if args.dry_run:
            rows = [{"name": s.name, "argv": list(s.argv)} for s in steps]
            print(json.dumps(rows) if args.json else "\n".join(f"{r['name']}: {' '.join(r['argv'])}" for r in rows))
            return 0
        if not args.note.strip():
            raise AdoptError("give --note: what replaced the policy whose at_target entries are being moved, and why")
        run(args.task, args.note, work, common.RESULTS, render=not args.no_render, restart=args.restart)
    except AdoptError as error:
        print(f"adopt: {error}", file=sys.stderr)
        return common.EXIT_BAD_INPUT
    return 0


if __name__ == "__main__":
    sys.exit(main())
