"""Train a linear walking policy with ARS V2-t: ``python -m mjx_digit.train --task slope``.

A run directory holds ``config.json`` (the full configuration, written at the start), ``metrics.csv``
and TensorBoard events (one row / point per iteration), ``checkpoints/`` (orbax, every
``checkpoint_every`` iterations and at the end) and, from the command line, ``policy.npz`` (the
exported policy, see export.py). ``--resume`` continues from the newest finished checkpoint.

The loop itself is :func:`run_training`; it knows nothing about the robot and takes the rollout
function, warm start and mask from the caller (the command line gets them from
``mjx_digit.env.make_task``).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import os
import sys
import time
from typing import Any, Callable, Mapping, Sequence, TextIO

import jax
import numpy as np

from mjx_digit import ars, cli_args, runlog, terrain
from mjx_digit.config import ALGOS, BASELINE_PRESETS, PRESETS, ARSConfig, EnvConfig, RandomizationConfig
from mjx_digit.policy import TASKS, offset_with_bias
EXPORT_KEYS = ("model_sha256", "export_fields")  # what make_task's extra_info must carry
ENV_TIMING_KEYS = ("episode_seconds", "step_seconds")  # extra_info values that override the preset
METRIC_COLUMNS = ("iteration", "return_mean", "return_max", "return_best_dir", "episode_length_mean",
                  "survival_rate", "nan_count", "sigma_r", "update_norm", "update_skipped",
                  "normalizer_skipped", "iteration_s", "env_steps_per_s")

DEFAULT_COMPILE_CACHE = os.path.join("~", ".cache", "mjx_digit", "jax")

Progress = Callable[[int, Mapping[str, float]], None]


class RunDirError(RuntimeError):
    """The run directory does not fit the request (existing run without --resume, other config)."""


def _json_value(obj: Any) -> Any:
    """JSON form of the values a configuration holds besides plain types: dataclasses, arrays."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return dataclasses.asdict(obj)
    if isinstance(obj, (np.ndarray, np.generic, jax.Array)):
        return np.asarray(obj).tolist()
    raise TypeError(f"cannot save a {type(obj).__name__} in config.json")


def _config_record(cfg: ARSConfig, M0: np.ndarray, mask: np.ndarray,
                   run_info: Mapping[str, Any]) -> dict[str, Any]:
    """What config.json holds, as plain JSON values (so it compares equal to the file's content)."""
    record = {"ars": cfg, "M0": M0, "mask": mask, "run": dict(run_info)}
    return json.loads(json.dumps(record, default=_json_value))


def _check_same_run(saved: dict[str, Any], current: dict[str, Any], path: str) -> None:
    """A resumed run must use the configuration it was started with (``iterations`` may grow; the ``--init``
    policy is the same file by its sha256 wherever it now lies: a run carried to another machine resumes)."""
    saved, current = json.loads(json.dumps(saved)), json.loads(json.dumps(current))
    # a field added to ARSConfig or EnvConfig since the run was saved counts as saved at its default
    saved_env = saved.get("run", {}).get("env", {})
    for section, cls in ((saved.get("ars"), ARSConfig),
                         (saved_env.get("env") if isinstance(saved_env, dict) else None, EnvConfig)):
        if isinstance(section, dict):
            for name, value in json.loads(json.dumps(dataclasses.asdict(cls()), default=_json_value)).items():
                section.setdefault(name, value)
    for record in (saved, current):
        record["ars"].pop("iterations", None)
        init = record.get("run", {}).get("init")
        if isinstance(init, dict):
            init.pop("policy", None)
    if saved != current:
        diff = sorted(key for key in set(saved["ars"]) | set(current["ars"])
                      if saved["ars"].get(key) != current["ars"].get(key))
        other = [key for key in ("M0", "mask", "run") if saved.get(key) != current.get(key)]
        raise RunDirError(f"{path} was written by a run with another configuration "
                          f"(differs in {diff + other}); use a new --run-dir")


def read_config(path: str) -> dict[str, Any]:
    """A run directory's config.json; RunDirError naming the file if it is not a JSON object."""
    try:
        with open(path) as f:
            saved = json.load(f)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise RunDirError(f"{path} cannot be read as a run's configuration ({error}); "
                          "repair or delete it, or use a new --run-dir") from None
    if not isinstance(saved, dict) or not {"ars", "M0", "mask", "run"} <= set(saved):
        raise RunDirError(f"{path} is not a run's configuration (expected a JSON object with the keys "
                          "ars, M0, mask, run); repair or delete it, or use a new --run-dir")
    return saved


def enable_compilation_cache(path: str | None) -> str | None:
    """Turn on JAX's persistent compilation cache in directory `path` (created); "" or None: off.
    A second launch of the same configuration then loads its compiled iteration instead of compiling."""
    if not path:
        return None
    path = os.path.abspath(os.path.expanduser(path))
    os.makedirs(path, exist_ok=True)
    jax.config.update("jax_compilation_cache_dir", path)
    # XLA's own caches (the GPU autotune cache) would live under `path`, and their directory is part of the
    # compile options, so of every entry's key: a cache moved or unpacked elsewhere (a training chained over
    # device calls) would never hit. Off, the key does not depend on where the cache lies.
    jax.config.update("jax_persistent_cache_enable_xla_caches", "none")
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 1.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    return path


def run_training(
    cfg: ARSConfig,
    rollout_fn: ars.RolloutFn,
    M0,
    mask,
    run_dir: str,
    resume: bool = False,
    progress: Progress | None = None,
    run_info: Mapping[str, Any] | None = None,
    devices: Sequence[jax.Device] | None = None,
    normalizer_prior: Mapping[str, Any] | None = None,
    max_seconds: float | None = None,
    on_checkpoint: Callable[[ars.ARSState], None] | None = None,
    bias0=None,
) -> ars.ARSState:
    """Run ARS until ``cfg.iterations`` iterations are done and return the final state.

    ``run_info`` (task, preset, environment settings; JSON values, dataclasses or arrays) is saved in ``config.json``
    beside the ARS configuration, M0 and the mask. Without ``resume`` the run directory must hold no
    checkpoint; with it, training continues from the newest finished checkpoint (or from the start if
    there is none yet) and the configuration must equal the saved one except for ``iterations``. The
    result is bitwise that of an uninterrupted run on the same devices. ``progress(iteration,
    metrics)`` is called after every iteration with the iteration's metrics (floats) plus
    ``iteration_s`` and ``env_steps_per_s`` (batched env steps, ``rollouts * episode_steps``, per
    second of that iteration, compile included in the first). With ``max_seconds``, training stops
    (checkpointed) after the first iteration that ends past that wall-clock budget; ``--resume`` with the
    same configuration continues it. ``on_checkpoint(state)`` is called after every checkpoint is saved,
    and once with the restored state when a resumed run has nothing left to do (``main`` exports the
    policy there, so a run cut at any moment leaves a usable ``policy.npz``).
    """
    import orbax.checkpoint as ocp
    from tensorboardX import SummaryWriter

    run_dir = os.path.abspath(run_dir)
    os.makedirs(run_dir, exist_ok=True)
    config_path = os.path.join(run_dir, "config.json")
    csv_path = os.path.join(run_dir, "metrics.csv")
    state = ars.init(cfg, M0, mask, jax.random.PRNGKey(cfg.seed), devices, normalizer_prior, bias0)
    record = _config_record(cfg, np.asarray(state.M), np.asarray(state.mask), run_info or {})
    if os.path.exists(config_path):
        _check_same_run(read_config(config_path), record, config_path)

    manager = ocp.CheckpointManager(
        os.path.join(run_dir, "checkpoints"),
        options=ocp.CheckpointManagerOptions(max_to_keep=cfg.checkpoints_kept,
                                             cleanup_tmp_directories=True, create=True))
    try:
        latest = manager.latest_step()
        if latest is not None and not resume:
            raise RunDirError(f"{run_dir} already holds checkpoints (up to iteration {latest}); "
                              "pass resume=True (--resume) or use a new run directory")
        if latest is not None:
            abstract = jax.tree.map(ocp.utils.to_shape_dtype_struct, state)
            try:
                state = manager.restore(latest, args=ocp.args.StandardRestore(abstract))
            except ValueError as error:  # orbax: the saved tree is not this trainer's state
                raise RunDirError(f"{run_dir}: the checkpoint of iteration {latest} does not hold this trainer's "
                                  f"state (written by another version of mjx_digit?): {str(error)[:400]}") from error
        runlog.write_json_atomic(config_path, record)  # a kill leaves the old file or the new one
        start = int(state.iteration)
        # rows logged past the restored checkpoint (a kill between a row and its checkpoint) are redone
        runlog.keep_rows(csv_path, METRIC_COLUMNS, lambda row: int(row["iteration"]) <= start)
        new_csv = not os.path.exists(csv_path)
        iteration_fn = ars.make_iteration(cfg, rollout_fn, devices, anchor=M0)
        env_steps = cfg.rollouts * cfg.episode_steps
        started = time.perf_counter()
        if start >= cfg.iterations and on_checkpoint is not None:
            on_checkpoint(state)
        with open(csv_path, "a", newline="") as csv_file, \
                SummaryWriter(os.path.join(run_dir, "tensorboard"), purge_step=start + 1) as tb:
            writer = csv.DictWriter(csv_file, METRIC_COLUMNS)
            if new_csv:
                writer.writeheader()
            for it in range(start + 1, cfg.iterations + 1):
                tic = time.perf_counter()
                state, metrics = iteration_fn(state)
                metrics = {name: float(value) for name, value in jax.device_get(metrics).items()}
                seconds = time.perf_counter() - tic
                metrics.update(iteration_s=seconds, env_steps_per_s=env_steps / seconds)
                writer.writerow({"iteration": it, **metrics})
                csv_file.flush()
                for name, value in metrics.items():
                    tb.add_scalar(f"ars/{name}", value, it)
                out_of_time = max_seconds is not None and time.perf_counter() - started > max_seconds
                if it % cfg.checkpoint_every == 0 or it == cfg.iterations or out_of_time:
                    manager.save(it, args=ocp.args.StandardSave(state))
                    if on_checkpoint is not None:
                        on_checkpoint(state)
                if progress is not None:
                    progress(it, metrics)
                if out_of_time:
                    break
        manager.wait_until_finished()
    finally:
        manager.close()
    return state


class ProgressBar:
    """One ``\\r``-refreshed line on a terminal, one line per iteration otherwise (logs, CI)."""

    def __init__(self, total: int, stream: TextIO | None = None, width: int = 24):
        self.total, self.width = total, width
        self.stream = sys.stdout if stream is None else stream
        self.tty = self.stream.isatty()

    def __call__(self, iteration: int, metrics: Mapping[str, float]) -> None:
        text = (f"it {iteration}/{self.total}  return mean {metrics['return_mean']:.3f} "
                f"best {metrics['return_best_dir']:.3f}  length {metrics['episode_length_mean']:.0f}  "
                f"survival {metrics['survival_rate']:.0%}  nan {metrics['nan_count']:.0f}  "
                f"{metrics['env_steps_per_s']:,.0f} env-steps/s")
        if self.tty:
            done = round(self.width * iteration / max(self.total, 1))
            end = "\n" if iteration >= self.total else ""
            self.stream.write(f"\r[{'#' * done}{'.' * (self.width - done)}] {text}{end}")
        else:
            self.stream.write(text + "\n")
        self.stream.flush()


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m mjx_digit.train",
        description="Train a linear walking policy (5x12 matrix) with ARS V2-t in MJX and export it "
                    "as policy.npz. Options not given come from the preset, then ARSConfig defaults.")
    parser.add_argument("--task", default="slope", choices=TASKS, help="which policy to train (default slope)")
    parser.add_argument("--algo", default="ars", choices=ALGOS,
                        help="ars: ours (the linear task-space policy); ppo: brax's PPO on the joint-space MLP "
                             "baseline; brax-ars: brax's ARS, a dense linear policy from zero (baselines.py)")
    parser.add_argument("--timesteps", type=cli_args.positive_int,
                        help="--algo ppo|brax-ars: environment steps to train (default: the preset's)")
    parser.add_argument("--preset", choices=sorted(set(PRESETS).union(*BASELINE_PRESETS.values())),
                        help="named settings of the trainer and environment (smoke: a few minutes "
                             "on a CPU; full: the paper's setting for a GPU); default: smoke on a CPU, "
                             "full on an accelerator")
    parser.add_argument("--iterations", type=int, help="ARS iterations (total, also when resuming)")
    parser.add_argument("--directions", type=int, help="perturbation directions K per iteration")
    parser.add_argument("--top", type=int, help="best directions b used in the update")
    parser.add_argument("--episodes-per-direction", type=int,
                        help="episodes E per perturbed policy (terrains / initial states)")
    parser.add_argument("--step-size", type=float, help="ARS step size alpha")
    parser.add_argument("--noise", type=float, help="exploration noise nu")
    parser.add_argument("--anchor-decay", type=float, metavar="LAMBDA",
                        help="proximal pull towards the start matrix per iteration (config.ARSConfig.anchor_decay; "
                             "default 0, plain ARS)")
    parser.add_argument("--optimizer", choices=("sgd", "adam"), help="sgd = plain ARS")
    parser.add_argument("--normalize-observations", action=argparse.BooleanOptionalAction,
                        help="running mean/std normaliser of ARS V2 (default on); off keeps the "
                             "policy in the raw units of the hand-tuned start")
    parser.add_argument("--checkpoint-every", type=int, help="iterations between checkpoints")
    parser.add_argument("--seed", type=int, help="PRNG seed (same seed, same device: same result)")
    parser.add_argument("--run-dir", help="run directory (default runs/<task>-<preset>-seed<S>)")
    parser.add_argument("--resume", action="store_true",
                        help="continue the run in --run-dir from its newest checkpoint")
    parser.add_argument("--episode-seconds", type=cli_args.positive,
                        help="simulated seconds per episode (default: the preset's, else 7.5)")
    parser.add_argument("--ground", choices=("flat", "hfield", "boxes"),
                        help="the ground the terrains are made of (default: the task's: command a plane, "
                             "slope and stair the box ground; see mjx_digit/ground.py)")
    parser.add_argument("--terrain-set", choices=terrain.TERRAIN_SETS, default="paper",
                        help="the training terrains of slope and stair: the paper's sets (default), our wider "
                             "ones (slopes to -22 / +25 deg, risers to 15 cm up and down) or, for stair, the set "
                             "weighted to tall risers (tall; terrain.py)")
    parser.add_argument("--command-step", type=cli_args.positive, metavar="M/S",
                        help="command task: the bound on each change of v_x^d, the first one from rest included "
                             "(default config.EnvConfig.command_dvx, 0.2; 0.5 trains the step from standing to "
                             "0.5 m/s that the default never shows)")
    parser.add_argument("--in-place-share", type=cli_args.share, metavar="P",
                        help="command task: the share of training rollouts whose command is zero all episode, "
                             "walking in place (config.EnvConfig.command_in_place_share, default 0); with pushes "
                             "in the randomisation, the in-place push recovery of issue 15")
    parser.add_argument("--progress-cap-speed", type=cli_args.positive, metavar="M/S",
                        help="slope and stair: the speed above which progress earns no more reward "
                             "(config.EnvConfig.progress_cap_speed, default 0.4, twice their 0.2 m/s command: "
                             "pi_slope learned to walk 1.25 times its command, BENCHMARKS.md \"pi_slope's overspeed\")")
    parser.add_argument("--randomize", action=argparse.BooleanOptionalAction, default=None,
                        help="dynamics randomisation of the rollouts (masses, friction, motor strength, damping, "
                             "command delay, observation noise, pushes, the robot's contact and motor limits; "
                             "config.RandomizationConfig). ARS: on unless --no-randomize (the committed policies "
                             "are trained with it; off trained no better, BENCHMARKS.md)")
    parser.add_argument("--randomization", action="append", default=[], metavar="FIELD=VALUE",
                        help="override one field of config.RandomizationConfig for this run, repeatable (a range "
                             "as LO,HI; e.g. push_probability=1.0 push_force=50,150); recorded in the run's config")
    parser.add_argument("--compile-cache", default=os.environ.get("MJX_DIGIT_COMPILE_CACHE", DEFAULT_COMPILE_CACHE),
                        help="directory of JAX's persistent compilation cache (a second launch of the same "
                             "configuration does not recompile); '' turns it off (default: "
                             "$MJX_DIGIT_COMPILE_CACHE, else %(default)s)")
    parser.add_argument("--max-minutes", type=cli_args.positive,
                        help="wall-clock budget: stop (checkpointed, exported) after the iteration "
                             "that passes it")
    parser.add_argument("--init", metavar="POLICY.npz",
                        help="start from this exported policy of the task (fine-tuning it, e.g. with --randomize) "
                             "instead of the hand-tuned start; its model and controller constants must be this "
                             "package's")
    parser.add_argument("--keep-exports", action="store_true",
                        help="also keep every checkpoint's export as RUN_DIR/exports/policy_itNNNN.npz (policy.npz "
                             "is the newest), so that earlier iterations can be judged too")
    parser.add_argument("--dense", action="store_true",
                        help="search every entry of the 5x12 matrix instead of the task's mask (issue 15: the "
                             "paper's claim that sparse masks transfer where dense matrices overfit)")
    parser.add_argument("--gate", action="store_true",
                        help="when the training ends, hold the exported policy to the sim-to-sim gate (gate.py: "
                             "the same episodes of the training set in MJX and native MuJoCo) and write "
                             "RUN_DIR/gate.json")
    return parser


def randomization_from_args(overrides: Sequence[str], parser: argparse.ArgumentParser) -> RandomizationConfig:
    """RandomizationConfig(enabled=True) with train's ``--randomization FIELD=VALUE`` overrides; a field that
    does not exist, a value of the wrong kind or out of range is a usage error naming it."""
    defaults = RandomizationConfig(enabled=True)
    values: dict[str, Any] = {}
    for item in overrides:
        name, sep, text = item.partition("=")
        name = name.strip()
        current = getattr(defaults, name, None)
        if not sep or name == "enabled" or current is None:
            fields = sorted(f.name for f in dataclasses.fields(RandomizationConfig) if f.name != "enabled")
            parser.error(f"--randomization {item!r}: expected FIELD=VALUE with FIELD one of {fields}")
        try:
            if isinstance(current, bool):
                if text.lower() not in ("true", "false", "1", "0"):
                    raise ValueError("expected true or false")
                value: Any = text.lower() in ("true", "1")
            elif isinstance(current, tuple):
                value = tuple(cli_args.finite(part) for part in text.split(","))
                if len(value) != len(current) or value[0] > value[1] or value[0] < 0:
                    raise ValueError(f"expected LO,HI with 0 <= LO <= HI, like {current}")
            elif isinstance(current, int):
                value = int(text)
                if value < 0:
                    raise ValueError("must be >= 0")
            else:
                value = cli_args.finite(text)
                if value < 0 or (name.endswith("probability") and value > 1):
                    raise ValueError("must be in [0, 1]" if name.endswith("probability") else "must be >= 0")
        except (ValueError, argparse.ArgumentTypeError) as error:
            parser.error(f"--randomization {item!r}: {error}")
        values[name] = value
    return dataclasses.replace(defaults, **values)


def _config_from_args(args: argparse.Namespace, parser: argparse.ArgumentParser,
                      env_timing: Mapping[str, float]) -> ARSConfig:
    values = dict(PRESETS[args.preset])
    values.update(env_timing)
    for field in dataclasses.fields(ARSConfig):
        given = getattr(args, field.name, None)
        if given is not None:
            values[field.name] = given
    try:
        return ARSConfig(**values)
    except ValueError as error:
        parser.error(str(error))


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.preset is None:
        args.preset = "smoke" if jax.default_backend() == "cpu" else "full"
    enable_compilation_cache(args.compile_cache)
    if args.algo != "ars":
        return _main_baseline(args, parser)
    if args.timesteps is not None:
        parser.error("--timesteps is for --algo ppo|brax-ars (ARS counts --iterations)")
    if args.randomization and args.randomize is False:
        parser.error("--randomization overrides the randomisation that --no-randomize turns off")
    from mjx_digit.env import make_task  # the only link to the robot
    from mjx_digit.export import export_policy

    try:
        rollout_fn, M0, mask, extra_info = make_task(args.task, args.preset, args.episode_seconds,
                                                     **({"ground": args.ground} if args.ground else {}),
                                                     **({"randomization": randomization_from_args(
                                                            args.randomization, parser)}
                                                        if args.randomize is not False else {}),
                                                     terrain_set=args.terrain_set,
                                                     **({"command_step": args.command_step}
                                                        if args.command_step is not None else {}),
                                                     **({"in_place_share": args.in_place_share}
                                                        if args.in_place_share is not None else {}),
                                                     **({"progress_cap_speed": args.progress_cap_speed}
                                                        if args.progress_cap_speed is not None else {}))
    except ValueError as error:
        parser.error(f"--task {args.task} --preset {args.preset}: {error}")
    if args.dense:  # the same start (the hand-tuned M0 lies inside the mask), every entry searched
        mask = np.ones_like(np.asarray(mask), dtype=bool)
    bias0, normalizer_prior, init_info = None, extra_info.get("normalizer_prior"), None
    if args.init:
        M0, normalizer_prior, bias0, init_info = _start_from(args.init, args.task, extra_info, mask, parser)
    missing = [key for key in EXPORT_KEYS if key not in extra_info]
    if missing:
        raise RuntimeError(f"mjx_digit.env.make_task's extra_info lacks {missing} (needed to export)")
    cfg = _config_from_args(args, parser,
                            {key: extra_info[key] for key in ENV_TIMING_KEYS if key in extra_info})
    run_dir = os.path.abspath(args.run_dir or os.path.join(
        "runs", f"{args.task}-{args.preset}-seed{cfg.seed}"))
    if args.resume and not os.path.exists(os.path.join(run_dir, "config.json")):
        print(f"error: --resume: {run_dir} holds no run (no config.json); check the directory, or drop "
              "--resume to start a new run", file=sys.stderr)
        return 2
    run_info = {"task": args.task, "preset": args.preset,
                "env": extra_info.get("config", {}), "model_sha256": extra_info["model_sha256"]}
    # only when asked for: the records of earlier runs (without these keys) still resume
    run_info.update({"mask": "dense"} if args.dense else {})
    run_info.update({"init": init_info} if init_info else {})
    print(json.dumps({"run_dir": run_dir, "ars": dataclasses.asdict(cfg), "run": run_info,
                      "devices": [str(device) for device in jax.devices()]},
                     indent=2, default=_json_value))
    policy_path = os.path.join(run_dir, "policy.npz")

    def write_policy(state: ars.ARSState) -> None:
        obs_mean, obs_std = ars.normalizer_mean_std(cfg, state.normalizer)
        with open(os.path.join(run_dir, "config.json")) as f:
            config_json = f.read()
        extras = dict(extra_info["export_fields"])
        extras["action_offset"] = offset_with_bias(extras["action_offset"], extras["action_scale"],
                                                   np.asarray(state.bias))
        paths = [policy_path]
        if args.keep_exports:
            os.makedirs(os.path.join(run_dir, "exports"), exist_ok=True)
            paths.append(os.path.join(run_dir, "exports", f"policy_it{int(state.iteration):04d}.npz"))
        for path in paths:
            export_policy(path, M=np.asarray(state.M), mask=np.asarray(state.mask),
                          obs_mean=np.asarray(obs_mean), obs_std=np.asarray(obs_std), task=args.task,
                          config_json=config_json, model_hash=extra_info["model_sha256"], extras=extras)

    try:
        run_training(cfg, rollout_fn, M0, mask, run_dir, resume=args.resume,
                     progress=ProgressBar(cfg.iterations), run_info=run_info,
                     normalizer_prior=normalizer_prior,
                     max_seconds=None if args.max_minutes is None else 60.0 * args.max_minutes,
                     on_checkpoint=write_policy, bias0=bias0)
    except RunDirError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    print(f"policy written to {policy_path}")
    if args.gate:
        _gate(policy_path, run_dir, cfg.seed)
    return 0


def _start_from(path: str, task: str, extra_info: Mapping[str, Any], mask, parser: argparse.ArgumentParser):
    """(M0, normalizer prior, bias0, record) that start ARS exactly at the exported policy `path`
    (ars.start_from_export); a policy of another task, model or controller is a usage error (exit 2)."""
    import hashlib

    from mjx_digit import evaluation, export

    try:
        pol, _ = evaluation.checked_policy(path)
    except (export.PolicyFileError, OSError, ValueError) as error:
        parser.error(f"--init: {error}")
    if pol.task != task:
        parser.error(f"--init: {path} is a {pol.task} policy, not one of --task {task}")
    outside = np.argwhere((np.asarray(pol.M) != 0) & ~np.asarray(mask, bool))
    if outside.size:
        parser.error(f"--init: {path} has non-zero entries outside this run's mask at (row, col) {outside.tolist()[:4]}"
                     " (a dense policy: add --dense)")
    fields = extra_info["export_fields"]
    M0, mean, std, bias0 = ars.start_from_export(pol.M, pol.obs_mean, pol.obs_std, pol.action_offset,
                                                 fields["action_offset"], fields["action_scale"])
    prior = {"count": float(extra_info.get("normalizer_prior", {}).get("count", 1.0e6)), "mean": mean, "std": std}
    with open(path, "rb") as f:
        digest = hashlib.sha256(f.read()).hexdigest()
    return M0, prior, bias0, {"policy": os.path.abspath(path), "sha256": digest}


def _gate(policy_path: str, run_dir: str, seed: int) -> None:
    """The sim-to-sim gate of the exported policy, its verdict in RUN_DIR/gate.json (the training's exit
    code stays 0: the policy was trained; whether it passed is the verdict's)."""
    from mjx_digit import gate

    verdict = gate.check(policy_path, seed=seed, workers=os.cpu_count() or 1)
    runlog.write_json_atomic(os.path.join(run_dir, "gate.json"), verdict)
    print(gate.line(verdict))


# ARS options the baselines' trainers do not take (their settings are config.BASELINE_PRESETS)
_ARS_ONLY = ("iterations", "directions", "top", "episodes_per_direction", "step_size", "noise", "optimizer",
             "normalize_observations", "checkpoint_every", "anchor_decay")


def _main_baseline(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from mjx_digit import baselines

    given = [f"--{name.replace('_', '-')}" for name in _ARS_ONLY if getattr(args, name) is not None]
    given += [flag for flag, on in (("--randomize", args.randomize is True), ("--no-randomize", args.randomize is False),
                                     ("--dense", args.dense), ("--init", args.init),
                                     ("--randomization", bool(args.randomization)),
                                     ("--command-step", args.command_step is not None),
                                     ("--in-place-share", args.in_place_share is not None),
                                     ("--progress-cap-speed", args.progress_cap_speed is not None),
                                     ("--terrain-set", args.terrain_set != "paper")) if on]
    if given:
        parser.error(f"{' '.join(given)}: ARS options, not taken by "
                     f"--algo {args.algo} (its settings: config.BASELINE_PRESETS)")
    seed = 0 if args.seed is None else args.seed
    run_dir = os.path.abspath(args.run_dir or os.path.join("runs", f"{args.task}-{args.algo}-{args.preset}-seed{seed}"))
    print(json.dumps({"run_dir": run_dir, "algo": args.algo, "task": args.task, "preset": args.preset, "seed": seed,
                      "devices": [str(device) for device in jax.devices()]}, indent=2))
    try:
        path = baselines.run(args.algo, args.task, run_dir, args.preset, seed=seed, resume=args.resume,
                             timesteps=args.timesteps, episode_seconds=args.episode_seconds, ground=args.ground or "",
                             max_seconds=None if args.max_minutes is None else 60.0 * args.max_minutes)
    except (baselines.BaselineError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    print(f"policy written to {path}")
    if args.gate:
        _gate(path, run_dir, seed)
    return 0


if __name__ == "__main__":
    sys.exit(main())
