"""Cost of the controller: batched episodes of the full pipeline (state, contact, support plane, linear
policy, trajectory, IK, ankle/torso regulation, PD, rewards) against bare `mjx.step` of the same model,
batch and number of simulation steps. Prints one JSON line per batch size (with --compare-climb-frequency one
per timing: six per batch size).

    python experiments/bench_controller.py 1024 4096 --task slope --seconds 2
    python experiments/bench_controller.py 1024 --task stair --compare-climb-frequency   # with and without

`--task slope|stair` runs on the task's box ground, `command` on the plane (`ground.py`). `--compare-climb-frequency`
(stair) times the task's controller and the same with `ControlConfig.climb_frequency` off (session 43's
climbing frequency), each compiled once, alternately three times in one process, bare `mjx.step` beside.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

import jax
import jax.numpy as jnp
import numpy as np
from mjx_digit.model import mjx as _mjx_module

mjx = _mjx_module()

from mjx_digit import env as envlib
from mjx_digit import cli_args, ground, policy, rollout, terrain
from mjx_digit.config import EnvConfig, control_config
from mjx_digit.model import indices, put_mjx


def _time(fn, *args, repeats=3):
    t0 = time.perf_counter()
    jax.block_until_ready(fn(*args))
    compile_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    for _ in range(repeats):
        jax.block_until_ready(fn(*args))
    return compile_s, (time.perf_counter() - t0) / repeats if repeats else float("nan")


def _setup(task: str, batch: int, seconds: float, with_climb_frequency: bool = True):
    """The jitted bare-physics and full-controller batches of `task` and their arguments."""
    ctrl = control_config(task)
    if not with_climb_frequency:
        ctrl = dataclasses.replace(ctrl, climb_frequency=None)
    env = envlib.Env(task, env=EnvConfig(episode_seconds=seconds), ctrl=ctrl)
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

    return env, sim_steps, jax.jit(bare), jax.jit(full), (mxb, keys)


def _row(task: str, env, batch: int, sim_steps: int, t_bare: float, t_full: float, c_bare: float, c_full: float,
         **extra) -> dict:
    """One JSON row: the controller's and bare physics' steps per second, their ratio and compile times."""
    return {"task": task, **extra, "ground": env.ground, "batch": batch, "sim_steps": sim_steps,
            "bare_steps_per_s": batch * sim_steps / t_bare, "controller_steps_per_s": batch * sim_steps / t_full,
            "controller_overhead_pct": 100.0 * (t_full / t_bare - 1.0), "bare_compile_s": c_bare,
            "controller_compile_s": c_full, "device": str(jax.devices()[0])}


def bench(task: str, batch: int, seconds: float) -> dict:
    env, sim_steps, bare, full, args = _setup(task, batch, seconds)
    c_bare, t_bare = _time(bare, *args)
    c_full, t_full = _time(full, *args)
    stats = full(*args)
    return {**_row(task, env, batch, sim_steps, t_bare, t_full, c_bare, c_full),
            "survived": float(np.mean(np.asarray(stats.length) == env.n_control))}


def compare_climb_frequency(task: str, batch: int, seconds: float, rounds: int = 3) -> list[dict]:
    """The task's controller with and without its climbing frequency, each compiled once, then timed
    alternately `rounds` times (with / without / with / ...), one row per timing, bare `mjx.step` beside."""
    env_on, sim_steps, bare, full_on, args = _setup(task, batch, seconds)
    _, _, _, full_off, _ = _setup(task, batch, seconds, with_climb_frequency=False)
    c_bare = _time(bare, *args, repeats=0)[0]
    variants = [(env_on.ctrl.climb_frequency, full_on, _time(full_on, *args, repeats=0)[0]),
                (None, full_off, _time(full_off, *args, repeats=0)[0])]
    rows = []
    for r in range(rounds):
        t_bare = _time(bare, *args)[1]
        for freq, fn, c_full in variants:
            rows.append(_row(task, env_on, batch, sim_steps, t_bare, _time(fn, *args)[1], c_bare, c_full,
                             round=r, climb_frequency=freq))
    return rows


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("batches", nargs="*", type=int, default=[16])
    p.add_argument("--task", default="slope", choices=policy.TASKS)
    p.add_argument("--seconds", type=cli_args.positive, default=2.0)
    p.add_argument("--compare-climb-frequency", action="store_true",
                   help="the task's controller with and without ControlConfig.climb_frequency, alternately, three "
                        "times each (a task that has one)")
    a = p.parse_args()
    if a.compare_climb_frequency and control_config(a.task).climb_frequency is None:
        p.error(f"--compare-climb-frequency: task {a.task!r} has no climbing frequency (config.TASK_CONTROL)")
    for b in a.batches:
        for row in (compare_climb_frequency(a.task, b, a.seconds) if a.compare_climb_frequency else [bench(a.task, b, a.seconds)]):
            print(json.dumps(row), flush=True)
