"""Mean and std of the 12 observations under each task's hand-tuned policy, on its training terrains.

These are the priors of the ARS running normaliser (policy.OBS_PRIOR): with them, and the action offset
shifted by M0 @ mean, the first ARS iteration runs exactly the hand-tuned policy and the running
statistics barely move it. Rerun after changing the controller or the hand-tuned matrices:

    python experiments/measure_obs_stats.py --episodes 16 --seconds 7.5
"""

import argparse
import json

import jax
import jax.numpy as jnp
import numpy as np

from mjx_digit import env as envlib
from mjx_digit import policy
from mjx_digit.config import EnvConfig


def measure(task: str, episodes: int, seconds: float, seed: int) -> dict:
    cfg = EnvConfig(episode_seconds=seconds)
    env = envlib.Env(task, env=cfg)
    offset = policy.action_offset(task, env.ctrl, cfg.terrain_speed)
    fn = jax.jit(envlib.make_rollout_fn(env, offset))
    M = jnp.tile(jnp.asarray(policy.hand_tuned(task, env.ctrl))[None], (2 * episodes, 1, 1))
    r = jax.device_get(fn(M, jnp.zeros(12), jnp.ones(12), jax.random.PRNGKey(seed)))
    n = r.obs_count[:episodes].sum()
    mean = r.obs_sum[:episodes].sum(0) / n
    std = np.sqrt(np.maximum(r.obs_sumsq[:episodes].sum(0) / n - mean**2, 0.0))
    return {"mean": mean.round(4).tolist(), "std": std.round(4).tolist(),
            "survived": float(np.mean(r.lengths[:episodes] == env.n_control))}


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--tasks", nargs="+", default=list(policy.TASKS))
    p.add_argument("--episodes", type=int, default=8)
    p.add_argument("--seconds", type=float, default=7.5)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    print(json.dumps({t: measure(t, a.episodes, a.seconds, a.seed) for t in a.tasks}, indent=1))
