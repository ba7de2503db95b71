"""The baselines' trainers: brax's PPO on the joint-space MLP (Section V-A's baseline) and brax's own ARS
(the peer trainer), both on our environment through brax_env.DigitEnv, run like our ARS
(`python -m mjx_digit.train --algo ppo|brax-ars`): the same run directory with config.json, metrics.csv,
checkpoints and an exported policy.npz.

- PPO: brax checkpoints the parameters (normaliser, policy, value network) at every evaluation
  (checkpoints/SEGMENT/STEP, orbax); the MLP is exported as policy.npz there too (mlp.py). `--resume`
  continues from the newest checkpoint with the parameters and the normaliser restored; brax's PPO does not
  save its optimiser state (Adam's moments start again from zero) nor the environments' states (every
  environment starts a new episode), and its key stream starts from the seed again: a resumed run is not
  bitwise the uninterrupted one. `--max-minutes` stops after the evaluation that passes the budget
  (checkpointed, exported).
- brax-ARS: a dense linear policy from zero on the paper's 12 observations and 5 actions, exported as one
  of our linear policies (export.py: mask all true), so every evaluation and the robot's controller run
  it. brax's ARS returns its parameters only at the end, but hands them to its evaluator at every
  evaluation: `_EvaluatedParams` keeps that copy, so policy.npz is exported at every evaluation (as PPO's)
  and `--max-minutes` stops after the evaluation that passes the budget, like PPO's. It takes no
  parameters to start from, so `--resume` of an unfinished run starts it again from zero (said on stderr;
  the previous run's last export stays until the new run's first evaluation replaces it); a finished run
  is left as it is. Its presets give an evaluation every `eval_every` env steps (brax's num_evals is
  num_timesteps // eval_every), so a time-capped run is evaluated as often as a short one.
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import json
import os
import sys
import time
from typing import Any, Mapping

import jax
import jax.numpy as jnp
import numpy as np

from mjx_digit import brax_env, env as envlib, export, joint_space, mlp, policy, runlog
from mjx_digit.config import BASELINE_PRESETS, StandConfig
from mjx_digit.model import indices, model_sha256

COLUMNS = ("env_steps", "wall_s", "return_mean", "survival_rate", "distance_mean", "episode_length_mean")
POLICY_HIDDEN = (64, 64)  # Section V-A's compact network


def _brax_compat() -> None:
    """brax 0.14.2 (the newest) calls jax.device_put_replicated, which JAX removed in 0.10: the drop-in
    of JAX's pmap migration guide (the value stacked along a new leading axis, one slice per device)."""
    if "device_put_replicated" in getattr(jax, "_deprecations", {}) or not hasattr(jax, "device_put_replicated"):
        from jax.sharding import Mesh, NamedSharding, PartitionSpec

        def device_put_replicated(x, devices):
            sharding = NamedSharding(Mesh(np.array(devices), ("d",)), PartitionSpec("d"))
            n = len(devices)
            return jax.device_put(jax.tree.map(lambda a: jnp.broadcast_to(jnp.asarray(a), (n,) + jnp.shape(a)), x), sharding)

        jax.device_put_replicated = device_put_replicated


class BaselineError(RuntimeError):
    """The request does not fit the run directory or the trainer (exit 2 on the command line)."""


class _OutOfTime(Exception):
    pass


def preset(algo: str, name: str) -> dict[str, Any]:
    if algo not in BASELINE_PRESETS:
        raise BaselineError(f"unknown baseline trainer {algo!r}; expected one of {', '.join(BASELINE_PRESETS)}")
    presets = BASELINE_PRESETS[algo]
    if name not in presets:
        raise BaselineError(f"--algo {algo} has no preset {name!r}; expected one of {', '.join(presets)}")
    return dict(presets[name])


def _read_json(path: str):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as error:
        raise BaselineError(f"{path}: not a readable JSON file ({error})") from None


class _Log:
    """metrics.csv (one row per evaluation) and the progress line."""

    def __init__(self, run_dir: str, step0: int, started: float, max_seconds: float | None, stream):
        self.path = os.path.join(run_dir, "metrics.csv")
        self.step0, self.started, self.max_seconds, self.stream = step0, started, max_seconds, stream
        if step0 == 0 and os.path.exists(self.path):
            os.unlink(self.path)
        # rows logged past the restored checkpoint (a kill between a row and its checkpoint) are redone
        runlog.keep_rows(self.path, COLUMNS, lambda row: float(row["env_steps"]) <= step0)

    def __call__(self, steps: int, metrics: Mapping[str, Any]) -> None:
        if "eval/episode_reward" not in metrics:
            return
        length = float(metrics.get("eval/avg_episode_length", float("nan")))
        row = {"env_steps": self.step0 + int(steps), "wall_s": round(time.perf_counter() - self.started, 3),
               "return_mean": float(metrics["eval/episode_reward"]),
               "survival_rate": 1.0 - float(metrics.get("eval/episode_fell", float("nan"))),
               "distance_mean": float(metrics.get("eval/episode_progress", float("nan"))),
               "episode_length_mean": length}
        new = not os.path.exists(self.path)
        with open(self.path, "a", newline="") as f:
            w = csv.DictWriter(f, COLUMNS)
            if new:
                w.writeheader()
            w.writerow(row)
        self.stream.write(f"steps {row['env_steps']:,}  return {row['return_mean']:.1f}  survival {row['survival_rate']:.0%}  "
                          f"distance {row['distance_mean']:.2f} m  {row['wall_s']:.0f} s\n")
        self.stream.flush()
        if self.max_seconds is not None and row["wall_s"] > self.max_seconds and steps > 0:
            raise _OutOfTime()


def _dense_layers(params) -> list[tuple[np.ndarray, np.ndarray]]:
    """The Dense layers (kernel, bias) of a flax parameter tree, in the network's order (hidden_0, ...)."""
    tree = params["params"] if "params" in params else params
    names = sorted((k for k in tree if isinstance(tree[k], Mapping) and "kernel" in tree[k]),
                   key=lambda k: int(k.rsplit("_", 1)[-1]) if k.rsplit("_", 1)[-1].isdigit() else 0)
    return [(np.asarray(tree[k]["kernel"]), np.asarray(tree[k]["bias"])) for k in names]


def export_mlp(path: str, make_policy, params, env: envlib.Env, task: str, config_json: str, check_obs=None) -> None:
    """Write the PPO policy as an mlp.py file, after checking that the file's NumPy network gives brax's
    deterministic actions (to 1e-4) on `check_obs` (N, 49): the export is the policy that was trained."""
    normalizer, policy_params = params[0], params[1]
    layers = _dense_layers(policy_params)
    mean, std = np.asarray(normalizer.mean, np.float64), np.asarray(normalizer.std, np.float64)
    if check_obs is not None:
        inference = make_policy((normalizer, policy_params), deterministic=True)
        # float32 matrix products at full precision: on an H100/H200 the default runs them in TF32, whose
        # 1e-3 relative rounding (1.5e-4 in the actions, seen on an H200) is the card's, not the export's
        with jax.default_matmul_precision("highest"):
            want = np.asarray(jax.vmap(lambda o: inference(o, jax.random.PRNGKey(0))[0])(jnp.asarray(check_obs)))
        got = mlp.forward([(w.astype(np.float64), b.astype(np.float64)) for w, b in layers], env.joint.activation,
                          mean, std, np.asarray(check_obs, np.float64), np)
        err = float(np.max(np.abs(want - got)))
        if not err < 1e-4:
            raise RuntimeError(f"the exported MLP differs from brax's policy by {err:.2e} (layers {[w.shape for w, _ in layers]})")
    ix = indices()
    kp, kd = joint_space.gains(StandConfig())
    mlp.write(path, weights=layers, activation=env.joint.activation, obs_mean=mean, obs_std=np.maximum(std, 1e-6),
              obs_names=joint_space.OBS_NAMES, q_nominal=joint_space.nominal_q(ix.stand_qpos, ix.act_qpos),
              action_scale=env.joint.action_scale, pd_kp=kp, pd_kd=kd, clock_frequency=env.joint.clock_frequency,
              task=task, model_hash=model_sha256(), config_json=config_json)


def export_linear(path: str, make_policy, params, normalized: bool, env: envlib.Env, offset, task: str, config_json: str,
                  check_obs=None) -> None:
    """Write brax-ARS's linear policy (obs_norm @ W) as one of ours: M = W^T, dense mask. `normalized`: whether
    brax's policy normalised its observations (without, brax still updates the normaliser's statistics but
    does not use them: the export then has mean 0, std 1). Checked against brax's policy on `check_obs`."""
    normalizer, W = params
    W = np.asarray(W, np.float64)
    if W.shape != (policy.OBS_DIM, policy.ACTION_DIM):
        raise RuntimeError(f"brax-ARS's policy is {W.shape}, expected ({policy.OBS_DIM}, {policy.ACTION_DIM})")
    if normalized:
        mean, std = np.asarray(normalizer.mean, np.float64), np.asarray(normalizer.std, np.float64)
    else:
        mean, std = np.zeros(policy.OBS_DIM), np.ones(policy.OBS_DIM)
    if check_obs is not None:
        want = np.asarray(make_policy(params)(jnp.asarray(check_obs), jax.random.PRNGKey(0))[0])
        got = ((np.asarray(check_obs, np.float64) - mean) / std) @ W
        err = float(np.max(np.abs(want - got)))
        if not err < 1e-4 * max(1.0, float(np.max(np.abs(want)))):
            raise RuntimeError(f"the exported linear policy differs from brax's by {err:.2e}")
    export.export_policy(path, M=W.T, mask=np.ones((policy.ACTION_DIM, policy.OBS_DIM), bool), obs_mean=mean,
                         obs_std=np.maximum(std, 1e-6), task=task, config_json=config_json, model_hash=model_sha256(),
                         extras=envlib.export_fields(env, offset))


def _latest_checkpoint(ckpt_dir: str) -> tuple[int, str | None]:
    """(global env steps, path) of the newest finished PPO checkpoint (checkpoints/SEGMENT/STEP)."""
    best, path = 0, None
    if not os.path.isdir(ckpt_dir):
        return best, path
    for seg in os.listdir(ckpt_dir):
        seg_dir = os.path.join(ckpt_dir, seg)
        if not (seg.isdigit() and os.path.isdir(seg_dir)):
            continue
        for step in os.listdir(seg_dir):
            full = os.path.join(seg_dir, step)
            if step.isdigit() and os.path.isdir(full) and os.path.exists(os.path.join(full, "ppo_network_config.json")):
                if int(seg) + int(step) > best:
                    best, path = int(seg) + int(step), full
    return best, path


def _record(algo: str, task: str, preset_name: str, settings: Mapping[str, Any], env: envlib.Env, seed: int) -> dict:
    record = {"algo": algo, "task": task, "preset": preset_name, "seed": seed, "settings": dict(settings),
              "controller": env.controller, "policy_hidden": list(POLICY_HIDDEN) if algo == "ppo" else None,
              "run": {"env": {"control": env.ctrl, "env": env.env, "terrain": env.terrain_cfg, "ground": env.ground,
                              "joint": env.joint if env.controller == "joint" else None},
                      "model_sha256": model_sha256()}}
    return json.loads(json.dumps(record, default=lambda o: dataclasses.asdict(o) if dataclasses.is_dataclass(o) else str(o)))


def run(algo: str, task: str, run_dir: str, preset_name: str, seed: int = 0, resume: bool = False,
        timesteps: int | None = None, episode_seconds: float | None = None, ground: str = "",
        max_seconds: float | None = None, stream=None) -> str:
    """Train with brax's `algo` ("ppo" or "brax-ars") and export run_dir/policy.npz; returns its path.
    Progress lines go to `stream` (default stdout)."""
    stream = sys.stdout if stream is None else stream
    settings = preset(algo, preset_name)
    if timesteps is not None:
        if timesteps < 1:
            raise BaselineError(f"--timesteps must be >= 1, got {timesteps}")
        settings["num_timesteps"] = int(timesteps)
    seconds = settings.pop("episode_seconds")
    seconds = seconds if episode_seconds is None else episode_seconds
    controller = "joint" if algo == "ppo" else "walk"
    benv = brax_env.DigitEnv(task, controller=controller, ground=ground, episode_seconds=seconds)
    env = benv.env
    run_dir = os.path.abspath(run_dir)
    os.makedirs(run_dir, exist_ok=True)
    config_path, status_path = os.path.join(run_dir, "config.json"), os.path.join(run_dir, "status.json")
    policy_path = os.path.join(run_dir, "policy.npz")
    record = _record(algo, task, preset_name, settings, env, seed)
    if os.path.exists(config_path):
        if not resume:
            raise BaselineError(f"{run_dir} already holds a run; pass --resume or use a new run directory")
        saved = _read_json(config_path)
        a, b = dict(saved), dict(record)
        a.get("settings", {}).pop("num_timesteps", None), b["settings"].pop("num_timesteps", None)
        if a != b:
            raise BaselineError(f"{config_path}: the saved run's configuration differs from this one's (other task, "
                                "trainer, preset or settings); use a new run directory")
    elif resume:
        raise BaselineError(f"--resume: {run_dir} holds no run (no config.json)")
    runlog.write_json_atomic(config_path, record)
    with open(config_path) as f:
        config_json = f.read()
    status = _read_json(status_path) if os.path.exists(status_path) else {}
    if status.get("finished") and status.get("num_timesteps", 0) >= settings["num_timesteps"] and os.path.exists(policy_path):
        stream.write(f"{run_dir}: finished already ({status['env_steps']:,} env steps); policy {policy_path}\n")
        return policy_path
    started = time.perf_counter()
    # observations of a few resets: the export checks the file's policy against brax's own on them
    check_obs = np.asarray(jax.vmap(benv.reset)(jax.random.split(jax.random.PRNGKey(seed + 1), 4)).obs)
    if algo == "ppo":
        steps = _run_ppo(benv, settings, run_dir, seed, resume, started, max_seconds, config_json, policy_path, check_obs, stream)
    else:
        if resume and not status.get("finished"):
            print(f"note: {run_dir}: brax's ARS cannot continue a run (it takes no starting parameters): starting it "
                  "again from zero", file=sys.stderr)
        steps = _run_brax_ars(benv, settings, run_dir, seed, started, max_seconds, config_json, policy_path, check_obs,
                              stream)
    finished = steps >= settings["num_timesteps"]
    runlog.write_json_atomic(status_path, {"finished": finished, "env_steps": steps, "num_timesteps": settings["num_timesteps"],
                               "wall_s": round(time.perf_counter() - started, 3)})
    return policy_path


def _run_ppo(benv, settings, run_dir, seed, resume, started, max_seconds, config_json, policy_path, check_obs, stream) -> int:
    _brax_compat()
    from brax.training.agents.ppo import networks as ppo_networks, train as ppo

    ckpt_dir = os.path.join(run_dir, "checkpoints")
    step0, restore = _latest_checkpoint(ckpt_dir) if resume else (0, None)
    remaining = settings["num_timesteps"] - step0
    if remaining <= 0:
        return step0
    done = {"steps": step0}
    log = _Log(run_dir, step0, started, max_seconds, stream)
    factory = functools.partial(ppo_networks.make_ppo_networks, policy_hidden_layer_sizes=POLICY_HIDDEN)

    def on_params(steps, make_policy, params):
        if steps > 0 or restore is None:
            export_mlp(policy_path, make_policy, params, benv.env, benv.env.task, config_json, check_obs)
        done["steps"] = step0 + int(steps)

    kwargs = dict(settings, num_timesteps=remaining)
    try:
        ppo.train(benv, episode_length=benv.episode_length, network_factory=factory, seed=seed + step0,
                  save_checkpoint_path=os.path.join(ckpt_dir, f"{step0:012d}"), restore_checkpoint_path=restore,
                  progress_fn=log, policy_params_fn=on_params, **kwargs)
    except _OutOfTime:
        stream.write(f"stopped after the evaluation past the time budget ({max_seconds:.0f} s); --resume continues\n")
    return done["steps"]


class _EvaluatedParams:
    """While active, keeps the (normaliser, policy) parameters brax's evaluator is given (acting.Evaluator.
    run_evaluation, called by brax's ARS with concrete arrays just before its progress_fn): the only place
    brax's ARS shows its parameters before it ends."""

    def __init__(self):
        self.params = None

    def __enter__(self):
        from brax.training import acting

        self._cls, self._original = acting.Evaluator, acting.Evaluator.run_evaluation
        keep = self

        def run_evaluation(evaluator, policy_params, *args, **kwargs):
            keep.params = policy_params
            return keep._original(evaluator, policy_params, *args, **kwargs)

        self._cls.run_evaluation = run_evaluation
        return self

    def __exit__(self, *exc):
        self._cls.run_evaluation = self._original
        return False


def _run_brax_ars(benv, settings, run_dir, seed, started, max_seconds, config_json, policy_path, check_obs, stream) -> int:
    _brax_compat()
    from brax.training.agents.ars import networks as ars_networks, train as brax_ars

    log = _Log(run_dir, 0, started, max_seconds, stream)
    done = {"steps": 0}
    normalized = settings["normalize_observations"]

    def on_eval(steps, metrics):
        # export first, then log (which stops past the budget): the policy of every logged row is on disk
        if "eval/episode_reward" in metrics and kept.params is not None:
            export_linear(policy_path, make_inference, kept.params, normalized, benv.env, benv.offset, benv.env.task,
                          config_json, check_obs)
            done["steps"] = int(steps)
        log(steps, metrics)

    # brax's inference function for its parameters, built as brax's ARS builds it (the export's check)
    network = ars_networks.make_policy_network(
        observation_size=policy.OBS_DIM, action_size=policy.ACTION_DIM,
        preprocess_observations_fn=_normalize_fn(normalized))
    make_inference = ars_networks.make_inference_fn(network)
    kwargs = dict(settings)  # evaluations at a fixed env-step spacing, whatever the budget
    kwargs["num_evals"] = max(1, kwargs["num_timesteps"] // int(kwargs.pop("eval_every")))
    try:
        with _EvaluatedParams() as kept:
            make_policy, params, _ = brax_ars.train(benv, episode_length=benv.episode_length, seed=seed, progress_fn=on_eval,
                                                    **kwargs)
    except _OutOfTime:
        stream.write(f"stopped after the evaluation past the time budget ({max_seconds:.0f} s); policy of that evaluation "
                     "exported\n")
        return done["steps"]
    export_linear(policy_path, make_policy, params, normalized, benv.env, benv.offset, benv.env.task, config_json, check_obs)
    rows = list(csv.DictReader(open(log.path))) if os.path.exists(log.path) else []
    return int(float(rows[-1]["env_steps"])) if rows else settings["num_timesteps"]


def _normalize_fn(normalized: bool):
    from brax.training.acme import running_statistics

    return running_statistics.normalize if normalized else (lambda x, y: x)
