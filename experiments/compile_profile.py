"""What the first ARS iteration's compilation is made of (issue 14): trace, lower and XLA-compile time and
the optimised HLO's size of each layer of the training computation, from bare physics up to the whole
iteration, for one task and ground. Prints one JSON line per layer.

    python experiments/compile_profile.py --task slope --ground boxes --batch 8    # CPU
    python experiments/compile_profile.py --task slope --ground hfield --batch 1024 # GPU

Layers: `step` (one mjx.step, batched), `physics` (a scan of mjx.step: what bare throughput compiles),
`control_step` (one env.step: controller + n_sub physics steps), `episode` (env.episode: the scan of
control steps with metrics), `iteration` (ars.make_iteration of the full preset's shape at this batch).
The persistent compilation cache is off here, so every figure is a cold compile.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time

import jax
import jax.numpy as jnp

from mjx_digit.model import mjx as _mjx_module

mjx = _mjx_module()

from mjx_digit import ars, env as envlib, ground, model, policy, rollout, terrain  # noqa: E402
from mjx_digit.config import PRESETS, ARSConfig, EnvConfig  # noqa: E402


def profile(name, fn, *args):
    t0 = time.perf_counter()
    traced = jax.jit(fn).trace(*args)
    t1 = time.perf_counter()
    lowered = traced.lower()
    t2 = time.perf_counter()
    compiled = lowered.compile()
    t3 = time.perf_counter()
    text = compiled.as_text() or ""
    lines = [ln for ln in text.splitlines() if "=" in ln and not ln.lstrip().startswith(("//", "HloModule"))]
    return {"layer": name, "trace_s": round(t1 - t0, 2), "lower_s": round(t2 - t1, 2), "compile_s": round(t3 - t2, 2),
            "hlo_instructions": len(lines), "while_loops": text.count(" while("), "device": jax.devices()[0].device_kind}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--task", default="slope", choices=policy.TASKS)
    p.add_argument("--ground", default="", help="model.GROUNDS; default the task's")
    p.add_argument("--batch", type=int, default=8)
    p.add_argument("--layers", default="step,physics,control_step,episode,iteration")
    a = p.parse_args(argv)
    jax.config.update("jax_enable_compilation_cache", False)
    env = envlib.Env(a.task, env=EnvConfig(episode_seconds=1.0), ground=a.ground)
    cfg = env.terrain_cfg
    ix = model.indices()
    mx = model.put_mjx(env.mj_model())
    B = a.batch
    ters = terrain.sample(jax.random.PRNGKey(0), terrain.training_distribution(a.task), B, cfg)
    keys = jax.random.split(jax.random.PRNGKey(1), B)
    M = jnp.broadcast_to(jnp.asarray(policy.hand_tuned(a.task, env.ctrl)), (B, policy.ACTION_DIM, policy.OBS_DIM))
    zeros, ones = jnp.zeros(policy.OBS_DIM), jnp.ones(policy.OBS_DIM)
    offset = jnp.asarray(policy.action_offset(a.task, env.ctrl, env.env.terrain_speed))
    q0 = jnp.asarray(ix.stand_qpos, jnp.float32)

    def members(fn):
        def run(mx, ters, keys, M):
            mxb, axes = ground.batch(mx, ters, env.ground, cfg)
            return jax.vmap(fn, in_axes=(axes, 0, 0, 0))(mxb, ters, keys, M)
        return run

    def one_step(m, t, k, Mi):
        return mjx.step(m, rollout.mjx_init(m, ix, q0)).qpos

    def physics(m, t, k, Mi):
        d = rollout.mjx_init(m, ix, q0)
        return jax.lax.scan(lambda d, _: (mjx.step(m, d), None), d, None, length=env.n_control * env.n_sub)[0].qpos

    def control_step(m, t, k, Mi):
        s = envlib.reset(env, m, k, t)
        return envlib.step(env, m, s, envlib.act(env, s, Mi, s.obs, zeros, ones, offset)).data.qpos

    def episode(m, t, k, Mi):
        return envlib.episode(env, m, Mi, zeros, ones, offset, k, t).ret

    layers = {"step": one_step, "physics": physics, "control_step": control_step, "episode": episode}
    for name in [x.strip() for x in a.layers.split(",") if x.strip()]:
        if name == "iteration":
            rollout_fn, M0, mask, info = envlib.make_task(a.task, "full", 1.0, ground=env.ground)
            k = max(1, B // 2)
            c = dataclasses.replace(ARSConfig(**PRESETS["full"]), directions=k, top=k, episodes_per_direction=1,
                                    episode_seconds=1.0, step_seconds=info["step_seconds"])
            state = ars.init(c, M0, mask, jax.random.PRNGKey(0), normalizer_prior=info["normalizer_prior"])
            it = ars.make_iteration(c, rollout_fn)
            t0 = time.perf_counter()
            compiled = it.lower(state).compile()
            rec = {"layer": "iteration", "trace_lower_compile_s": round(time.perf_counter() - t0, 2),
                   "hlo_instructions": len([ln for ln in (compiled.as_text() or "").splitlines() if "=" in ln]),
                   "device": jax.devices()[0].device_kind}
        elif name in layers:
            rec = profile(name, members(layers[name]), mx, ters, keys, M)
        else:
            p.error(f"unknown layer {name!r}")
        print(json.dumps({"task": a.task, "ground": env.ground, "batch": B, **rec}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
