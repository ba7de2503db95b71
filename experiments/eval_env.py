"""A policy in its training environment: unperturbed episodes of `mjx_digit.env` (the task's terrain
distribution, initial noise, command schedule and terminations), batched in MJX. Prints one JSON line per policy.

    python experiments/eval_env.py --task command --policy runs/RUN/policy.npz --episodes 64
    python experiments/eval_env.py --task slope --policy hand-tuned --episodes 32
    python experiments/eval_env.py --task slope --policy hand-tuned a/policy.npz b/policy.npz --terrain-set wide

`survival` is the share of episodes alive at every control step (what the ARS metric `survival_rate`
measures on the perturbed policies of an iteration); for the command task, `vel_err_mps_mean` is the mean
over live control steps of |(v_x, v_y) - (v_x^d, v_y^d)| (heading-frame velocity, filtered as the
controller sees it) and `yaw_err_deg_mean` the mean |e_phi|. `obs_mean` / `obs_std` are the statistics of
the observations of live steps (the order of policy.OBS_NAMES), and `obs_std_prior_over_std` the ARS
normaliser's prior std over them (under the trainer's std floor).
"""

from __future__ import annotations

import argparse
import json
import time

import jax
import jax.numpy as jnp
import numpy as np

from mjx_digit import env as envlib
from mjx_digit import cli_args, evaluation
from mjx_digit import export, ground, policy, terrain
from mjx_digit.config import ARSConfig, EnvConfig
from mjx_digit.model import put_mjx


def _walker(task: str, path: str, env: envlib.Env):
    """(M, mean, std, offset) of the hand-tuned start or of an exported policy of this task."""
    if path == "hand-tuned":
        M = policy.hand_tuned(task, env.ctrl)
        offset = policy.action_offset(task, env.ctrl, env.env.terrain_speed)
        return M, np.zeros(policy.OBS_DIM, np.float32), np.ones(policy.OBS_DIM, np.float32), offset
    try:
        pol, _ = evaluation.checked_policy(path)  # also refuses constants other than this controller's
    except export.PolicyFileError as error:
        raise SystemExit(f"error: {error}") from None
    if pol.task != task:
        raise SystemExit(f"error: {path} is a {pol.task!r} policy, not {task!r}")
    return pol.M, pol.obs_mean, pol.obs_std, pol.action_offset


def evaluate(task: str, path: str, episodes: int, seed: int, seconds: float | None, terrain_set: str = "paper") -> dict:
    """One policy (`hand-tuned` or PATH.npz) on `episodes` episodes of the task's training environment."""
    return evaluate_many(task, [path], episodes, seed, seconds, terrain_set)[0]


def evaluate_many(task: str, paths, episodes: int, seed: int, seconds: float | None, terrain_set: str = "paper") -> list:
    """Several policies of one task on the same episodes, one compilation for all of them (the policy's
    matrix, normaliser and offset are arguments of the compiled batch, not constants of it)."""
    env_cfg = EnvConfig() if seconds is None else EnvConfig(episode_seconds=seconds)
    env = envlib.Env(task, env=env_cfg)
    walkers = [tuple(jnp.asarray(x, jnp.float32) for x in _walker(task, path, env)) for path in paths]
    mx = put_mjx(env.mj_model())
    k_ter, k_ep = jax.random.split(jax.random.PRNGKey(seed))
    ters = terrain.sample(k_ter, terrain.training_distribution(task, terrain_set), episodes, env.terrain_cfg)
    mxb, axes = ground.batch(mx, ters, env.ground, env.terrain_cfg)

    def one(m, key, ter, M, mean, std, offset):
        return envlib.episode(env, m, M, mean, std, offset, key, ter)

    batch = jax.jit(jax.vmap(one, in_axes=(axes, 0, 0, None, None, None, None)))
    return [_summary(task, path, terrain_set, episodes, seed, env, ters,
                     batch, (mxb, jax.random.split(k_ep, episodes), ters) + walker)
            for path, walker in zip(paths, walkers)]


def _summary(task, path, terrain_set, episodes, seed, env, ters, batch, args) -> dict:
    t0 = time.perf_counter()
    st = jax.tree_util.tree_map(lambda x: np.asarray(x, np.float64), jax.device_get(batch(*args)))
    nan = st.nan.astype(bool)
    survived = (st.length == env.n_control) & ~nan
    n_obs = np.where(nan, 0.0, st.obs_count).sum()  # a NaN episode's statistics are left out, as in training
    obs_mean = np.where(nan[:, None], 0.0, st.obs_sum).sum(0) / n_obs
    obs_std = np.sqrt(np.maximum(np.where(nan[:, None], 0.0, st.obs_sumsq).sum(0) / n_obs - obs_mean**2, 0.0))
    result = {"task": task, "policy": path, "terrain_set": terrain_set, "episodes": episodes, "seed": seed, "seconds": env.env.episode_seconds,
              "survival": float(survived.mean()), "return_mean": float(st.ret.mean()),
              "distance_m_mean": float(st.metrics.distance.mean()),
              "nan_episodes": int(nan.sum()), "wall_s": round(time.perf_counter() - t0, 1), "device": str(jax.devices()[0]),
              # statistics of the observations of live steps, beside the ARS normaliser's prior (env.OBS_SCALE_PRIOR)
              "obs_mean": np.round(obs_mean, 4).tolist(), "obs_std": np.round(obs_std, 4).tolist(),
              "obs_std_prior_over_std": np.round(envlib.OBS_SCALE_PRIOR / np.maximum(obs_std, ARSConfig().obs_std_floor), 2).tolist()}
    if task == "command":  # per episode over its live steps, then over the episodes
        m = st.metrics
        live = np.maximum(m.steps, 1.0)
        result |= {"vel_err_mps_mean": float((m.vel_err_sum / live).mean()),
                   "yaw_err_deg_mean": float(np.rad2deg((m.heading_err_sum / live).mean()))}
    else:  # per terrain of the training set
        values = np.asarray(ters.params)[:, 1]
        result["survival_by_terrain"] = {f"{v:g}": float(survived[values == v].mean()) for v in np.unique(values)}
    return result


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--task", required=True, choices=policy.TASKS)
    p.add_argument("--policy", nargs="+", default=["hand-tuned"],
                   help="hand-tuned or PATH.npz; several: the same episodes, one JSON line each, one compilation")
    p.add_argument("--episodes", type=cli_args.positive_int, default=32)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--seconds", type=cli_args.positive, default=None, help="episode length (default: the environment's, 7.5)")
    p.add_argument("--terrain-set", default="paper", choices=terrain.TERRAIN_SETS,
                   help="the task's training terrains: the paper's set or our wider one (terrain.py)")
    a = p.parse_args()
    try:
        terrain.training_distribution(a.task, a.terrain_set)  # the command task has no wide set
    except ValueError as error:
        p.error(f"--terrain-set {a.terrain_set}: {error}")
    for result in evaluate_many(a.task, a.policy, a.episodes, a.seed, a.seconds, a.terrain_set):
        print(json.dumps(result), flush=True)


if __name__ == "__main__":
    main()
