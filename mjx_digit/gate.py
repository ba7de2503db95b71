"""The sim-to-sim gate (issue 15): a trained policy is held in both simulators before it is called one.

The exported policy plays the same episodes (terrains drawn from its task's training set, the same
initial joint noise and command: one `evaluation.run` seed) in MJX (float32, batched: the trainer's
simulator) and in native MuJoCo (float64: the simulator of the robot-side controller, `deploy`). It
passes when each backend walks at least GateConfig.min_success of them without a fall and their success
rates differ by GateConfig.max_gap at most: a policy that walks only in the simulator it was trained in
has learned that simulator's arithmetic, not walking. The episodes are 20 s, longer than training's 7.5 s,
so a policy that fails with time fails here too.

    python -m mjx_digit.gate runs/slope-full-seed0/policy.npz          # exit 0 passed, 1 failed, 2 bad input
    python -m mjx_digit.gate POLICY.npz --episodes 4 --seconds 2 --json   # a quick look on a CPU

`python -m mjx_digit.train --gate` runs it on the exported policy when a training ends and writes the
verdict beside the policy as gate.json.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
from typing import Any

from mjx_digit import cli_args, evaluation, export, runlog
from mjx_digit.config import GateConfig

BACKENDS = ("mjx", "mujoco")
KEYS = ("success_rate", "distance_m_mean", "in_band_frac", "cot_mean")


def _finite_or_none(x):
    return float(x) if x is not None and math.isfinite(float(x)) else None  # JSON has no NaN


def terrain_of(task: str) -> str:
    """The evaluation terrain of a task's training set (the command task trains on flat ground)."""
    return "flat" if task == "command" else f"train:{task}"


def check(policy_path: str, cfg: GateConfig = GateConfig(), seed: int = 0, workers: int = 1,
          max_batch: int = 4096) -> dict[str, Any]:
    """The gate's verdict as a JSON-able dict: the policy's path and `policy_sha256` (of the file's bytes),
    per backend the summary's KEYS, `gap` (|MJX - native| success), `passed` and `why` (the reasons it
    failed; empty when it passed). Raises export.PolicyFileError / evaluation.EvaluationError for a policy
    that cannot be evaluated."""
    if cfg.episodes < 1 or not 0 < cfg.seconds < math.inf or not 0 <= cfg.min_success <= 1 or not 0 <= cfg.max_gap <= 1:
        raise evaluation.EvaluationError(f"gate settings out of range: {cfg}")
    task = evaluation.load_policy(policy_path).task
    sha256 = export.file_sha256(policy_path)
    scenario = evaluation.Scenario(terrain=terrain_of(task))
    per, wall = {}, {}
    for backend in BACKENDS:
        r = evaluation.run(policy_path, [scenario], cfg.episodes, cfg.seconds, backend=backend, seed=seed,
                           workers=workers, max_batch=max_batch)
        per[backend] = {k: _finite_or_none(r.summaries[0].get(k)) for k in KEYS}
        wall[backend] = round(r.wall_s, 1)
    gap = abs(per["mjx"]["success_rate"] - per["mujoco"]["success_rate"])
    why = [f"{b}: {per[b]['success_rate']:.2f} of the episodes walked, under {cfg.min_success:.2f}"
           for b in BACKENDS if per[b]["success_rate"] < cfg.min_success]
    if gap > cfg.max_gap + 1e-12:
        why.append(f"MJX and native success differ by {gap:.2f}, over {cfg.max_gap:.2f}")
    return {"policy": os.path.abspath(policy_path), "policy_sha256": sha256, "task": task, "terrain": scenario.terrain,
            "seed": seed, "gate": dataclasses.asdict(cfg), "backends": per, "gap": gap, "passed": not why, "why": why, "wall_s": wall}


def line(verdict: dict[str, Any]) -> str:
    """One line for a person."""
    b = verdict["backends"]
    head = "passed" if verdict["passed"] else "FAILED: " + "; ".join(verdict["why"])
    return (f"gate {head} (MJX {b['mjx']['success_rate']:.2f}, native {b['mujoco']['success_rate']:.2f} of "
            f"{verdict['gate']['episodes']} x {verdict['gate']['seconds']:g} s on {verdict['terrain']})")


def main(argv=None) -> int:
    d = GateConfig()
    p = argparse.ArgumentParser(prog="python -m mjx_digit.gate", description=__doc__.split("\n\n")[0])
    p.add_argument("policy", help="an exported policy .npz (linear or the joint-space MLP)")
    p.add_argument("--episodes", type=cli_args.positive_int, default=d.episodes)
    p.add_argument("--seconds", type=cli_args.positive, default=d.seconds)
    p.add_argument("--min-success", type=float, default=d.min_success)
    p.add_argument("--max-gap", type=float, default=d.max_gap)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=cli_args.positive_int, default=os.cpu_count() or 1,
                   help="native episodes on this many processes")
    p.add_argument("--max-batch", type=cli_args.positive_int, default=4096, help="MJX members per batch")
    p.add_argument("--out", help="also write the verdict here (JSON, atomically)")
    p.add_argument("--json", action="store_true", help="print one JSON object (and nothing else) on stdout")
    args = p.parse_args(argv)
    if not os.path.isfile(args.policy):
        print(f"error: no policy file {args.policy!r}", file=sys.stderr)
        return 2
    if args.out:  # its folder made (or refused) before the minutes of measurement, not after them
        try:
            os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
        except OSError as error:
            print(f"error: --out {args.out!r}: cannot make its folder ({error})", file=sys.stderr)
            return 2
        if os.path.isdir(args.out):
            print(f"error: --out {args.out!r} is a folder; give a file name (e.g. {os.path.join(args.out, 'gate.json')})",
                  file=sys.stderr)
            return 2
    cfg = GateConfig(args.episodes, args.seconds, args.min_success, args.max_gap)
    try:
        verdict = check(args.policy, cfg, seed=args.seed, workers=args.workers, max_batch=args.max_batch)
    except (export.PolicyFileError, evaluation.EvaluationError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    if args.out:
        runlog.write_json_atomic(args.out, verdict)
    print(json.dumps(verdict) if args.json else line(verdict))
    return 0 if verdict["passed"] else 1


if __name__ == "__main__":
    sys.exit(main())
