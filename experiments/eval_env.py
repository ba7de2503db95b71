"""A policy in its training environment: unperturbed episodes of `mjx_digit.env` (the task's terrain
distribution, initial noise, command schedule and terminations), batched in MJX. Prints one JSON object.

    python experiments/eval_env.py --task command --policy runs/RUN/policy.npz --episodes 64
    python experiments/eval_env.py --task slope --policy hand-tuned --episodes 32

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
from mjx_digit import evaluate as evaluate_cli
from mjx_digit import export, gait, policy, terrain
from mjx_digit.config import ARSConfig, EnvConfig
from mjx_digit.model import put_mjx


def _walker(task: str, path: str, env: envlib.Env):
    """(M, mean, std, offset) of the hand-tuned start or of an exported policy of this task."""
    if path == "hand-tuned":
        M = policy.hand_tuned(task, env.ctrl)
        offset = policy.action_offset(task, env.ctrl, env.env.terrain_speed)
        return M, np.zeros(policy.OBS_DIM, np.float32), np.ones(policy.OBS_DIM, np.float32), offset
    try:
        pol, _ = evaluate_cli.checked_policy(path)  # also refuses constants other than this controller's
    except export.PolicyFileError as error:
        raise SystemExit(f"error: {error}") from None
    if pol.task != task:
        raise SystemExit(f"error: {path} is a {pol.task!r} policy, not {task!r}")
    return pol.M, pol.obs_mean, pol.obs_std, pol.action_offset


def evaluate(task: str, path: str, episodes: int, seed: int, seconds: float | None) -> dict:
    env_cfg = EnvConfig() if seconds is None else EnvConfig(episode_seconds=seconds)
    env = envlib.Env(task, env=env_cfg)
    M, mean, std, offset = (jnp.asarray(x) for x in _walker(task, path, env))
    mx = put_mjx(env.mj_model())
    k_ter, k_ep = jax.random.split(jax.random.PRNGKey(seed))
    ters = terrain.sample(k_ter, envlib.TASK_TERRAIN[task], episodes, env.terrain_cfg)
    mxb, axes = (mx, None) if env.ground == "flat" else terrain.batch_model(mx, ters, env.terrain_cfg)

    def one(m, key, ter):
        def body(s, _):
            s2 = envlib.step(env, m, s, policy.act(M, s.obs, mean, std, offset, env.ctrl, jnp))
            live = ~s.done
            e_v = jnp.linalg.norm(s2.command[0:2] - s2.gait.vel[0:2])
            e_yaw = jnp.abs(gait.heading_error(s2.command, s2.robot.rpy[2], jnp))
            along = jnp.dot(s2.data.qpos[0:2], envlib._heading(s2.command))  # episodes start at the origin
            return s2, (s2.reward, e_v, e_yaw, live, s.obs * live, along)

        s0 = envlib.reset(env, m, key, ter)
        s, (r, e_v, e_yaw, live, obs, along) = jax.lax.scan(body, s0, None, length=env.n_control)
        n = jnp.maximum(live.sum(), 1)
        # distance at the last live step: a fallen robot is still simulated (and may fly off) after its end
        last = jnp.max(jnp.where(live, jnp.arange(env.n_control), 0))
        return ((live.sum() == env.n_control) & ~s.nan, r.sum(), (e_v * live).sum() / n, (e_yaw * live).sum() / n,
                along[last] - jnp.dot(s0.data.qpos[0:2], envlib._heading(s0.command)), s.nan,
                jnp.where(s.nan, 0.0, live.sum()), jnp.where(s.nan, 0.0, obs.sum(0)), jnp.where(s.nan, 0.0, (obs**2).sum(0)))

    t0 = time.perf_counter()
    out = jax.jit(jax.vmap(one, in_axes=(axes, 0, 0)))(mxb, jax.random.split(k_ep, episodes), ters)
    survived, ret, e_v, e_yaw, dist, nan, n_obs, obs_sum, obs_sumsq = (np.asarray(x, np.float64) for x in jax.device_get(out))
    survived, nan = survived.astype(bool), nan.astype(bool)
    obs_mean = obs_sum.sum(0) / n_obs.sum()
    obs_std = np.sqrt(np.maximum(obs_sumsq.sum(0) / n_obs.sum() - obs_mean**2, 0.0))
    result = {"task": task, "policy": path, "episodes": episodes, "seed": seed, "seconds": env.env.episode_seconds,
              "survival": float(survived.mean()), "return_mean": float(ret.mean()), "distance_m_mean": float(dist.mean()),
              "nan_episodes": int(nan.sum()), "wall_s": round(time.perf_counter() - t0, 1), "device": str(jax.devices()[0]),
              # statistics of the observations of live steps, beside the ARS normaliser's prior (env.OBS_SCALE_PRIOR)
              "obs_mean": np.round(obs_mean, 4).tolist(), "obs_std": np.round(obs_std, 4).tolist(),
              "obs_std_prior_over_std": np.round(envlib.OBS_SCALE_PRIOR / np.maximum(obs_std, ARSConfig().obs_std_floor), 2).tolist()}
    if task == "command":
        result |= {"vel_err_mps_mean": float(e_v.mean()), "yaw_err_deg_mean": float(np.rad2deg(e_yaw.mean()))}
    else:  # per terrain of the training set
        values = np.asarray(ters.params)[:, 1]
        result["survival_by_terrain"] = {f"{v:g}": float(survived[values == v].mean()) for v in np.unique(values)}
    return result


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--task", required=True, choices=policy.TASKS)
    p.add_argument("--policy", default="hand-tuned", help="hand-tuned or PATH.npz")
    p.add_argument("--episodes", type=int, default=32)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--seconds", type=float, default=None, help="episode length (default: the environment's, 7.5)")
    a = p.parse_args()
    if a.episodes < 1:
        p.error("--episodes must be >= 1")
    print(json.dumps(evaluate(a.task, a.policy, a.episodes, a.seed, a.seconds)))


if __name__ == "__main__":
    main()
