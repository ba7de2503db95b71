"""Cost of the controller: batched episodes of the full pipeline (state, contact, support plane, linear
policy, trajectory, IK, ankle/torso regulation, PD, rewards) against bare `mjx.step` of the same model,
batch and number of simulation steps. Prints one JSON line per batch size.

    python experiments/bench_controller.py 1024 4096 --task slope --seconds 2

`--task slope|stair` runs on the per-member heightfield, `command` on the plane.
"""

from __future__ import annotations

import argparse
import json
import time

import jax
import jax.numpy as jnp
import numpy as np
from mjx_digit.model import mjx as _mjx_module

mjx = _mjx_module()

from mjx_digit import env as envlib
from mjx_digit import cli_args, ground, policy, rollout, terrain
from mjx_digit.config import EnvConfig
from mjx_digit.model import indices, put_mjx


def _time(fn, *args, repeats=3):
    t0 = time.perf_counter()
    jax.block_until_ready(fn(*args))
    compile_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    for _ in range(repeats):
        jax.block_until_ready(fn(*args))
    return compile_s, (time.perf_counter() - t0) / repeats


def bench(task: str, batch: int, seconds: float) -> dict:
    env = envlib.Env(task, env=EnvConfig(episode_seconds=seconds))
    ix = indices()
    mx = put_mjx(env.mj_model())
    sim_steps = env.n_control * env.n_sub
    ters = terrain.sample(jax.random.PRNGKey(0), terrain.training_distribution(task), batch, env.terrain_cfg)
    mxb, axes = ground.batch(mx, ters, env.ground, env.terrain_cfg)
    keys = jax.random.split(jax.random.PRNGKey(1), batch)

    def bare(mxb, keys):
        def one(m, key):
            d = rollout.mjx_init(m, ix, jnp.asarray(ix.stand_qpos, jnp.float32))
            d = jax.lax.scan(lambda d, _: (mjx.step(m, d), None), d, None, length=sim_steps)[0]
            return d.qpos[2]

        return jax.vmap(one, in_axes=(axes, 0))(mxb, keys)

    offset = jnp.asarray(policy.action_offset(task, env.ctrl, env.env.terrain_speed))
    M = jnp.asarray(policy.hand_tuned(task, env.ctrl))
    ones, zeros = jnp.ones(policy.OBS_DIM), jnp.zeros(policy.OBS_DIM)

    def full(mxb, keys):
        run = lambda m, k, t: envlib.episode(env, m, M, zeros, ones, offset, k, t)  # noqa: E731
        return jax.vmap(run, in_axes=(axes, 0, 0))(mxb, keys, ters)

    full = jax.jit(full)
    c_bare, t_bare = _time(jax.jit(bare), mxb, keys)
    c_full, t_full = _time(full, mxb, keys)
    stats = full(mxb, keys)
    return {
        "task": task,
        "ground": env.ground,
        "batch": batch,
        "sim_steps": sim_steps,
        "bare_steps_per_s": batch * sim_steps / t_bare,
        "controller_steps_per_s": batch * sim_steps / t_full,
        "controller_overhead_pct": 100.0 * (t_full / t_bare - 1.0),
        "bare_compile_s": c_bare,
        "controller_compile_s": c_full,
        "survived": float(np.mean(np.asarray(stats.length) == env.n_control)),
        "device": str(jax.devices()[0]),
    }


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("batches", nargs="*", type=int, default=[16])
    p.add_argument("--task", default="slope", choices=policy.TASKS)
    p.add_argument("--seconds", type=cli_args.positive, default=2.0)
    a = p.parse_args()
    for b in a.batches:
        print(json.dumps(bench(a.task, b, a.seconds)), flush=True)
