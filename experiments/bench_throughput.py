"""Issue 14's throughput figures in one call (a GPU; small sizes run on a CPU): every stage appends one
JSON line to --out as soon as it is measured, so a call cut short keeps what it measured.

    python experiments/bench_throughput.py --out runs/throughput.jsonl            # GPU: everything
    python experiments/bench_throughput.py --stages bare --batches 16 --seconds 0.2  # CPU: a quick look

Stages (in this order; --stages picks):
- `native`: experiments/bench_native.py with --native-processes processes (default: all cores), the same
  controller and model in native MuJoCo, simulated robot-seconds per second.
- `ars`: one ARS iteration of the training preset, timed over --iterations calls after its compilation,
  for each RUN of --ars (TASK:GROUND:DIRECTIONS:EPISODES, default: the new slope and stair
  configurations on the box ground and the old slope configuration on the heightfield, the baseline);
  simulated robot-seconds per second = rollouts x episode seconds / iteration seconds; the runs compile
  side by side (threads). With --with-bare, bare mjx.step of the same ground and batch beside each
  (`env_over_bare`: the whole training env's steps/s over bare; else compare with the `bare` stage).
- `bare`: bare mjx.step of each ground of --grounds at each batch of --batches, the joints held at the
  stand pose by a joint PD (a few multiply-adds: without it the robot folds up within a second and the
  step then costs what its heap of links costs), every member on its own terrain of the training set
  (boxes: each member's window laid once at the start; hfield: each member's data), steps/s. The compilations run side by side
  (threads), the timings one after another.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import dataclasses
import datetime
import json
import os
import pathlib
import subprocess
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

from mjx_digit.model import mjx as _mjx_module

mjx = _mjx_module()

from mjx_digit import ars, env as envlib, gait, ground, model, rollout, terrain  # noqa: E402
from mjx_digit.config import PRESETS, ARSConfig, StandConfig, TerrainConfig  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_ARS = ("slope:boxes:256:8", "stair:boxes:256:8", "slope:hfield:64:8")
TASK_SET = {"slope": "slope", "stair": "stair", "command": "command"}


def _emit(path, record):
    record = {**record, "device": str(jax.devices()[0].device_kind), "date_utc":
              datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M:%S")}
    line = json.dumps(record)
    print(line, flush=True)
    if path:
        with open(path, "a") as f:
            f.write(line + "\n")


def _bare_fn(gnd: str, batch: int, steps: int, task: str):
    """(compiled-later jit function, its arguments) of `steps` bare mjx.step per member on `gnd`."""
    cfg = TerrainConfig()
    ix = model.indices()
    mx = model.put_mjx(model.load_mj_model(gnd, cfg))
    ters = terrain.sample(jax.random.PRNGKey(0), TASK_SET[task], batch, cfg)
    q0 = jnp.asarray(ix.stand_qpos, jnp.float32)
    hold = gait.stand_command(ix, StandConfig())
    kp, kd, target = (jnp.asarray(x) for x in (hold.kp, hold.kd, hold.q_target))
    limit = jnp.asarray(ix.ctrl_limit)

    def run(mx, ters):
        mxb, axes = ground.batch(mx, ters, gnd, cfg)

        def one(m, t):
            if gnd == "boxes":
                m = ground.window_model(m, t, jnp.asarray(ground.start_foot_x()), cfg)

            def physics(d, _):  # the joints held at the stand pose, so the feet stay on the ground
                u = jnp.clip(kp * (target - d.qpos[ix.act_qpos]) - kd * d.qvel[ix.act_qvel], -limit, limit)
                return mjx.step(m, d.replace(ctrl=jnp.zeros(ix.nu).at[ix.actuator].set(u))), None

            d = jax.lax.scan(physics, rollout.mjx_init(m, ix, q0), None, length=steps)[0]
            return d.qpos[2]

        return jax.vmap(one, in_axes=(axes, 0))(mxb, ters)  # the pelvis height at the end (standing: ~1 m)

    return jax.jit(run), (mx, ters)


def _time_compiled(compiled, args, repeats: int) -> float:
    z = jax.block_until_ready(compiled(*args))  # warm (first run of the executable)
    if not bool(jnp.all(jnp.isfinite(z))):
        raise RuntimeError("bare rollout went non-finite")
    t0 = time.perf_counter()
    for _ in range(repeats):
        jax.block_until_ready(compiled(*args))
    return (time.perf_counter() - t0) / repeats


def stage_bare(a, out):
    jobs = [(g, b) for b in a.batches for g in a.grounds]
    built = {}
    for g, b in jobs:
        task = "command" if g == "flat" else a.bare_task
        built[(g, b)] = _bare_fn(g, b, a.bare_steps, task)

    def compile_one(key):
        fn, args = built[key]
        t0 = time.perf_counter()
        c = fn.lower(*args).compile()
        return key, c, time.perf_counter() - t0

    with concurrent.futures.ThreadPoolExecutor(max_workers=min(len(jobs), a.compile_threads)) as pool:
        compiled = {key: (c, s) for key, c, s in pool.map(compile_one, jobs)}
    for g, b in jobs:
        c, compile_s = compiled[(g, b)]
        t = _time_compiled(c, built[(g, b)][1], a.repeats)
        _emit(out, {"stage": "bare", "ground": g, "task_terrains": "flat" if g == "flat" else a.bare_task, "batch": b,
                    "steps": a.bare_steps, "steps_per_s": round(b * a.bare_steps / t), "compile_s": round(compile_s, 1),
                    "compile_threads": a.compile_threads})


def _ars_run(spec: str):
    task, gnd, k, e = spec.split(":")
    k, e = int(k), int(e)
    rollout_fn, M0, mask, info = envlib.make_task(task, "full", None, ground=gnd)
    cfg = dataclasses.replace(ARSConfig(**PRESETS["full"]), directions=k, top=min(k, max(1, k // 2)),
                              episodes_per_direction=e, episode_seconds=info["episode_seconds"],
                              step_seconds=info["step_seconds"])
    state = ars.init(cfg, M0, mask, jax.random.PRNGKey(0), normalizer_prior=info["normalizer_prior"])
    return task, gnd, cfg, ars.make_iteration(cfg, rollout_fn), state


def stage_ars(a, out):
    runs = [_ars_run(spec) for spec in a.ars]

    def compile_one(i):
        t0 = time.perf_counter()
        c = runs[i][3].lower(runs[i][4]).compile()
        return c, time.perf_counter() - t0

    with concurrent.futures.ThreadPoolExecutor(max_workers=min(len(runs), a.compile_threads)) as pool:
        compiled = list(pool.map(compile_one, range(len(runs))))
    for (task, gnd, cfg, _, state), (fn, compile_s) in zip(runs, compiled):
        t0 = time.perf_counter()
        state, metrics = fn(state)
        jax.block_until_ready(metrics)
        first = time.perf_counter() - t0
        times = []
        for _ in range(a.iterations):
            t0 = time.perf_counter()
            state, metrics = fn(state)
            jax.block_until_ready(metrics)
            times.append(time.perf_counter() - t0)
        it_s = float(np.median(times))
        env = envlib.Env(task, ground=gnd)
        sim_steps = int(round(cfg.episode_seconds / env.ctrl.control_dt)) * env.n_sub
        record = {"stage": "ars", "task": task, "ground": gnd, "directions": cfg.directions,
                  "episodes_per_direction": cfg.episodes_per_direction, "rollouts": cfg.rollouts,
                  "episode_seconds": cfg.episode_seconds, "iteration_s": round(it_s, 3),
                  "first_iteration_s": round(first, 2), "compile_s": round(compile_s, 1),
                  "compiled_side_by_side": len(runs),
                  "robot_s_per_s": round(cfg.rollouts * cfg.episode_seconds / it_s),
                  "env_steps_per_s": round(cfg.rollouts * sim_steps / it_s),
                  "survival_rate": float(metrics["survival_rate"])}
        if a.with_bare:
            fn_b, args = _bare_fn(gnd, cfg.rollouts, a.bare_steps, task)
            t = _time_compiled(fn_b.lower(*args).compile(), args, a.repeats)
            bare = cfg.rollouts * a.bare_steps / t
            record.update(bare_steps_per_s=round(bare), env_over_bare=round(record["env_steps_per_s"] / bare, 3))
        _emit(out, record)


def stage_native(a, out):
    n = a.native_processes or os.cpu_count()
    done = subprocess.run([sys.executable, str(ROOT / "experiments" / "bench_native.py"), str(n), "--episodes",
                           str(a.native_episodes)], capture_output=True, text=True, cwd=ROOT)
    if done.returncode != 0:
        raise RuntimeError(f"bench_native failed: {done.stderr[-2000:]}")
    _emit(out, {"stage": "native", **json.loads(done.stdout.strip().splitlines()[-1])})


STAGES = {"native": stage_native, "ars": stage_ars, "bare": stage_bare}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", help="append the JSON lines to this file too")
    p.add_argument("--stages", default="native,ars,bare", help="comma list of native, ars, bare")
    p.add_argument("--batches", type=int, nargs="+", default=[1024, 4096, 16384])
    p.add_argument("--grounds", nargs="+", default=["hfield", "boxes", "flat"], choices=model.GROUNDS)
    p.add_argument("--bare-task", default="slope", choices=("slope", "stair"), help="whose training terrains the bare stage uses")
    p.add_argument("--bare-steps", type=int, default=250, help="mjx.step calls per timed bare rollout (1 s)")
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--compile-threads", type=int, default=6)
    p.add_argument("--ars", nargs="+", default=list(DEFAULT_ARS), help="TASK:GROUND:DIRECTIONS:EPISODES runs")
    p.add_argument("--iterations", type=int, default=2, help="timed ARS iterations after the first")
    p.add_argument("--with-bare", action=argparse.BooleanOptionalAction, default=False,
                   help="time bare mjx.step at each ARS run's ground and batch too")
    p.add_argument("--native-processes", type=int, default=0)
    p.add_argument("--native-episodes", type=int, default=2)
    a = p.parse_args(argv)
    stages = [s.strip() for s in a.stages.split(",") if s.strip()]
    unknown = [s for s in stages if s not in STAGES]
    if unknown:
        p.error(f"unknown stage(s) {unknown}; expected {', '.join(STAGES)}")
    for spec in a.ars:
        parts = spec.split(":")
        if len(parts) != 4 or parts[0] not in TASK_SET or parts[1] not in model.GROUNDS or not all(x.isdigit() for x in parts[2:]):
            p.error(f"--ars {spec!r}: expected TASK:GROUND:DIRECTIONS:EPISODES, e.g. slope:boxes:256:8")
    for s in stages:
        t0 = time.perf_counter()
        STAGES[s](a, a.out)
        print(f"# stage {s}: {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
