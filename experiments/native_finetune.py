"""ARS fine-tuning of an exported linear policy in native MuJoCo on the CPU (issue 15, for sessions in which
no GPU can be started).

The GPU trainer (`python -m mjx_digit.train`) runs its rollouts in MJX; on this project's 2-core CPU machine
MJX's CPU backend fine-tuned pi_stair at about 23 simulated robot-s/s and bought nothing in 100 iterations of
64 rollouts (BENCHMARKS.md "Fine-tuning pi_stair under randomisation on the CPU"). This script runs the same
algorithm, ARS V2-t (Mania et al.; Section IV of the paper), with its rollouts in native MuJoCo through the
robot-side controller (`rollout.native_episode`, float64): the simulator and controller the targets are
measured with, under the controller constants the policy now runs with (a matrix carried over from other
constants by `export.recontrol` is adapted to them).

- Starts from an exported `.npz` (`--policy`); the normaliser (obs_mean, obs_std), action offset, mask and
  controller fields stay the file's; only the mask's entries of M move.
- Each iteration draws K directions (masked Gaussian), plays each sign on the same E episodes (each a terrain
  of the `--terrain` specs, drawn, and its start noise: common random numbers across the 2 K policies), scores each episode with the
  training reward (`env.reward`, r_tp of Section IV-A, summed over the live steps; the terrain tasks only:
  the command task's r_ccp needs the velocity estimate, which the step log does not carry), and takes the V2-t
  step M += alpha / (b sigma_R) sum over the b best directions of (r+ - r-) delta.
- Deterministic by `--seed` (directions from NumPy's generator seeded by (seed, iteration), episodes from
  `evaluation.native_setup`'s keys), whatever `--workers`.
- `--randomize`: every episode also under its own draw of the training's dynamics randomisation and push
  (`config.RandomizationConfig`, `randomize.sample`), the same draw for all perturbations of the iteration,
  as the MJX trainer's antithetic pairs share theirs. Without it the dynamics are the model's: a policy
  fine-tuned so loses the robustness the randomised GPU training gave it (BENCHMARKS.md).
- After every iteration the state (M, iteration, the metrics rows) is written atomically to `state.json`, the
  metrics to `metrics.csv` and the current policy to `policy.npz` (`export.export_policy`: loadable by
  `evaluate`, `deploy.Controller.from_npz`; its config JSON records the fine-tune: arguments, source file's
  SHA-256, iterations); `--resume` continues from `state.json` (the same arguments required).

    python experiments/native_finetune.py --policy experiments/policies/stair.npz --terrain train:stair-wide \\
        --seconds 12 --directions 8 --top 4 --episodes 2 --iterations 200 --max-minutes 60 --out runs/nft_stair

Judge the result with the evaluation commands (`experiments/at_target.py`, `evaluate --backend mujoco`) before
it replaces a committed policy.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import json
import multiprocessing
import pathlib
import sys
import time
import types

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import common  # noqa: E402
from mjx_digit import cli_args  # noqa: E402

NAME = "native_finetune"
ARG_KEYS = ("policy", "terrain", "seconds", "directions", "top", "episodes", "step_size", "noise", "seed", "randomize")


def episode_return(env, logs, qpos0) -> float:
    """The training reward (env.reward) of a native episode's step log, summed over its steps up to the
    fall (the falling step counts, as in env.step; a non-finite step and the rest do not)."""
    from mjx_digit import env as envlib

    prev, total = np.asarray(qpos0, np.float64)[0:3], 0.0
    for lg in logs:
        if lg.nan:
            break
        pos = np.asarray(lg.pos, np.float64)
        total += float(envlib.reward(env, types.SimpleNamespace(rpy=np.asarray(lg.rpy)), np.asarray(lg.command, np.float64),
                                     pos - prev, float(lg.height) - env.nominal_height, None, np))
        prev = pos
        if not lg.live:
            break
    return total


def randomized(m, episode_seed: int, e: int):
    """(model, dynamics, pushes) of episode e under the training's randomisation (config.RandomizationConfig:
    randomize.draw, one draw, as the MJX trainer's rollouts make theirs), from a key of the
    episode's own: every perturbation of an iteration meets the same draw."""
    import jax

    from mjx_digit import env as envlib, randomize
    from mjx_digit.config import RandomizationConfig

    key = jax.random.fold_in(jax.random.PRNGKey(episode_seed), envlib.DYNAMICS_STREAM + e)
    dyn, pushes = jax.device_get(randomize.draw(key, 1, RandomizationConfig(), m.nbody, m.nv, envlib.OBS_SCALE_PRIOR))
    dyn, pushes = randomize.Dynamics(*(np.asarray(x)[0] for x in dyn)), np.asarray(pushes)[0]
    return randomize.apply_native(m, dyn), dyn, pushes


def play(job) -> tuple[float, float, bool, float]:
    """One native episode of a perturbed matrix: (return, live steps, survived, distance). Top level for
    the process pool."""
    from mjx_digit import evaluation, rollout

    policy_path, terrain_spec, seconds, episode_seed, e, M, randomize = job
    ne = evaluation.native_setup(policy_path, evaluation.Scenario(terrain=terrain_spec), seconds, seed=episode_seed, e=e)
    m, dyn, pushes = randomized(ne.m, episode_seed, e) if randomize else (ne.m, ne.dyn, ne.pushes)
    walker = ne.walker._replace(M=np.asarray(M, np.float32))
    acc, logs = rollout.native_episode(m, ne.env, walker, ne.qpos0, ne.terrain, ne.command, ne.command_rate, pushes,
                                       log=True, dyn=dyn, command_goal=ne.command_goal)
    survived = not bool(acc.fell) and int(acc.steps) == ne.env.n_control
    return episode_return(ne.env, logs, ne.qpos0), float(acc.steps), survived, float(acc.distance)


def directions(seed: int, iteration: int, mask: np.ndarray, k: int) -> np.ndarray:
    """(k, 5, 12) masked standard-normal directions of one iteration."""
    rng = np.random.default_rng([seed, iteration])
    return rng.standard_normal((k,) + mask.shape) * mask


def episode_terrains(seed: int, iteration: int, specs: list[str], e: int) -> list[str]:
    """The terrain spec of each of an iteration's e episodes (drawn uniformly from `specs`)."""
    rng = np.random.default_rng([seed, iteration, 1])
    return [specs[i] for i in rng.integers(0, len(specs), e)]


def ars_step(M, deltas, r_plus, r_minus, top: int, step_size: float):
    """V2-t: M + alpha / (b sigma_R) sum over the b directions of largest max(r+, r-) of (r+ - r-) delta.
    Returns (new M, sigma_R, norm of the step). sigma_R is the std of the 2b returns used (a batch of equal
    returns moves nothing)."""
    order = np.argsort(-np.maximum(r_plus, r_minus), kind="stable")[:top]
    used = np.concatenate([r_plus[order], r_minus[order]])
    sigma = float(used.std())
    if not sigma > 0:
        return M.copy(), sigma, 0.0
    step = step_size / (top * sigma) * np.tensordot(r_plus[order] - r_minus[order], deltas[order], axes=1)
    return M + step, sigma, float(np.linalg.norm(step))


def _export(path: pathlib.Path, source: dict, M: np.ndarray, record: dict) -> None:
    from mjx_digit import export

    config = json.loads(str(source["config"]))
    config["native_finetune"] = record
    export.export_policy(str(path), M=np.asarray(M, np.float32), mask=source["mask"], obs_mean=source["obs_mean"],
                         obs_std=source["obs_std"], task=str(source["task"]), config_json=json.dumps(config),
                         model_hash=str(source["model_sha256"]),
                         extras={k: source[k] for k in (*export.EXTRA_FIELDS, *export.OPTIONAL_FIELDS) if k in source})


def _check(args) -> dict:
    """The source policy's arrays, after checking every argument; exits with a clear error otherwise."""
    from mjx_digit import evaluation, export

    try:
        pol = evaluation.load_policy(args.policy)
    except (ValueError, OSError) as error:
        common.fail(str(error))
    if not args.policy.endswith(".npz") or pol.controller != "walk":
        common.fail(f"{args.policy}: a linear policy's .npz is needed (the walk controller)")
    if pol.task == "command":
        common.fail("the command task's reward (r_ccp) needs the velocity estimate, which native step logs do not carry; "
                    "fine-tune a terrain policy (slope, stair)")
    args.terrain = args.terrain or [f"train:{pol.task}-wide"]
    for spec in args.terrain:
        try:
            evaluation.Scenario(terrain=spec).check()
        except ValueError as error:
            common.fail(f"--terrain {spec!r}: {error}")
    if args.top > args.directions:
        common.fail(f"--top {args.top} exceeds --directions {args.directions}")
    return export.read_npz(args.policy)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog=f"python experiments/{NAME}.py", description=__doc__.split("\n\n")[0])
    p.add_argument("--policy", required=True, help="the exported linear policy to start from (.npz)")
    p.add_argument("--terrain", action="append", default=None,
                   help="terrain spec of the episodes (terrain.parse_spec, train:...); repeated: each iteration's E "
                        "episodes each draw one of them (default: the task's wide training set, train:TASK-wide)")
    p.add_argument("--seconds", type=cli_args.positive, default=12.0, help="simulated seconds per episode")
    p.add_argument("--directions", type=cli_args.positive_int, default=8)
    p.add_argument("--top", type=cli_args.positive_int, default=4)
    p.add_argument("--episodes", type=cli_args.positive_int, default=2, help="episodes per perturbed policy")
    p.add_argument("--step-size", type=cli_args.positive, default=0.02)
    p.add_argument("--noise", type=cli_args.positive, default=0.03)
    p.add_argument("--iterations", type=cli_args.positive_int, default=100)
    p.add_argument("--max-minutes", type=cli_args.positive, default=None, help="stop after the iteration that passes this")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--randomize", action="store_true",
                   help="each episode under its own draw of the training's dynamics randomisation and push "
                        "(config.RandomizationConfig), shared by all perturbations of the iteration")
    p.add_argument("--workers", type=cli_args.positive_int, default=2)
    p.add_argument("--out", type=pathlib.Path, required=True)
    p.add_argument("--resume", action="store_true", help="continue from OUT/state.json (same arguments)")
    p.add_argument("--json", action="store_true", help="print only the final summary, as JSON, on stdout")
    args = p.parse_args(argv)
    log = (lambda *a: print(*a, file=sys.stderr)) if args.json else print
    source = _check(args)
    mask = np.asarray(source["mask"], bool)
    arg_record = {k: getattr(args, k) for k in ARG_KEYS}
    state_path = args.out / "state.json"
    if args.resume:
        try:
            state = json.loads(state_path.read_text())
        except (OSError, ValueError) as error:
            common.fail(f"--resume: {state_path} unreadable ({error})")
        if state.get("args") != arg_record:
            common.fail(f"--resume: {state_path} was written with other arguments: {state.get('args')}")
        M, start, rows = np.asarray(state["M"], np.float64), int(state["iteration"]), state["rows"]
        if M.shape != mask.shape or not np.isfinite(M).all():
            common.fail(f"--resume: {state_path} holds no finite {mask.shape} matrix")
        log(f"resuming at iteration {start}")
    else:
        if state_path.exists():
            common.fail(f"{state_path} exists: pass --resume to continue it, or another --out")
        M, start, rows = np.asarray(source["M"], np.float64), 0, []
    args.out.mkdir(parents=True, exist_ok=True)
    source_sha = hashlib.sha256(pathlib.Path(args.policy).read_bytes()).hexdigest()
    t_start = time.perf_counter()
    K, E = args.directions, args.episodes
    pool = multiprocessing.get_context("spawn").Pool(args.workers) if args.workers > 1 else contextlib.nullcontext()
    with pool:
        pmap = pool.map if args.workers > 1 else lambda f, xs, chunksize: list(map(f, xs))
        for it in range(start, args.iterations):
            t0 = time.perf_counter()
            deltas = directions(args.seed, it, mask, K)
            episode_seed = args.seed * 1_000_003 + it
            specs = episode_terrains(args.seed, it, args.terrain, E)
            jobs = [(args.policy, specs[e], args.seconds, episode_seed, e, M + sign * args.noise * deltas[k], args.randomize)
                    for k in range(K) for sign in (1.0, -1.0) for e in range(E)]
            out = pmap(play, jobs, chunksize=1)
            ret = np.array([o[0] for o in out]).reshape(K, 2, E)
            if not np.isfinite(ret).all():
                raise FloatingPointError(f"iteration {it}: a non-finite return; state.json keeps iteration {it}")
            M, sigma, step_norm = ars_step(M, deltas, ret[:, 0].mean(1), ret[:, 1].mean(1), args.top, args.step_size)
            row = {"iteration": it + 1, "return_mean": float(ret.mean()), "return_max": float(ret.max()),
                   "survival_rate": float(np.mean([o[2] for o in out])), "distance_mean": float(np.mean([o[3] for o in out])),
                   "sigma_r": sigma, "step_norm": step_norm, "wall_s": time.perf_counter() - t0}
            rows.append(row)
            record = {**arg_record, "iterations_done": it + 1, "source_sha256": source_sha}
            _export(args.out / "policy.npz", source, M, record)
            common.write_csv(args.out / "metrics.csv", rows)
            common.write_json(state_path, {"args": arg_record, "iteration": it + 1, "M": M.tolist(), "rows": rows})
            log(f"iteration {it + 1}: return {row['return_mean']:.1f} (max {row['return_max']:.1f}), survived "
                f"{row['survival_rate']:.2f}, distance {row['distance_mean']:.2f} m, sigma {sigma:.1f}, step {step_norm:.4f}, "
                f"{row['wall_s']:.1f} s")
            if args.max_minutes is not None and time.perf_counter() - t_start > 60 * args.max_minutes:
                log(f"--max-minutes {args.max_minutes} passed after iteration {it + 1}")
                break
    summary = {"out": str(args.out), "iterations": len(rows), "policy": str(args.out / "policy.npz"),
               "last": rows[-1] if rows else None, "M": M.tolist()}
    if args.json:
        print(json.dumps(common._clean(summary)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
