"""Physics throughput of bare `mjx.step`, batched: `jit(vmap(scan(mjx.step)))`, timed after compilation.

Measures our Digit-class model (`mjx_digit.model.load_mj_model`, flat ground) beside MJX's own
`humanoid.xml` test model in the same process, so the ratio shows what our model costs against a known
reference. Controls are zero (passive dynamics): this is the cost of the physics alone, no controller.

    python experiments/bench_physics.py                    # CPU: batch 64; GPU: 1024 4096 16384
    python experiments/bench_physics.py 16 128 --model digit --steps 200
    python experiments/bench_physics.py --out bench.json   # also write the JSON record to a file

For each model and batch size it prints the compile time (trace + lower + XLA compile, persistent
compilation cache off) and steps/s (batch x steps / wall time) over `--repeats` calls of the compiled
rollout, each continuing from the previous state. The last line printed is one JSON object.
Our model runs with the solver settings of its MJCF (override with --iterations / --ls-iterations);
the humanoid always runs with the settings MJX ships in its file (timestep 0.005, Newton, iterations 1,
ls_iterations 4, eulerdamp disabled), the same as `mjx.benchmark`'s defaults.
"""

from __future__ import annotations

import argparse
import datetime
import importlib.metadata
import json
import pathlib
import sys
import time

import jax
import jax.numpy as jnp
import mujoco
from mjx_digit import cli_args
from mjx_digit.model import mjx as _mjx_module

mjx = _mjx_module()

GPU_BATCHES = (1024, 4096, 16384)
CPU_BATCHES = (64,)
QVEL_NOISE = 0.01  # rad/s or m/s: makes the batch members differ, as mjx.benchmark does


def parse_args(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        description="Time bare batched mjx.step for our model and MJX's humanoid test model.")
    parser.add_argument("batch_sizes", nargs="*", type=cli_args.positive_int, metavar="BATCH",
                        help=f"batch sizes (default: {' '.join(map(str, GPU_BATCHES))} on a GPU, "
                             f"{' '.join(map(str, CPU_BATCHES))} on the CPU)")
    parser.add_argument("--model", choices=("both", "digit", "humanoid"), default="both",
                        help="which model(s) to time (default: both)")
    parser.add_argument("--steps", type=cli_args.positive_int, default=None,
                        help="mjx.step calls per scan (default: 200 on a GPU, 100 on the CPU)")
    parser.add_argument("--repeats", type=cli_args.positive_int, default=3,
                        help="timed calls of the compiled rollout after one warm-up call (default: 3)")
    parser.add_argument("--iterations", type=cli_args.positive_int, default=None,
                        help="override our model's opt.iterations (the humanoid keeps its own)")
    parser.add_argument("--ls-iterations", type=cli_args.positive_int, default=None,
                        help="override our model's opt.ls_iterations (the humanoid keeps its own)")
    parser.add_argument("--out", type=pathlib.Path, default=None,
                        help="also write the JSON record to this file (rewritten after every result)")
    return parser.parse_args(argv)


def load_digit(iterations: int | None, ls_iterations: int | None) -> tuple[mujoco.MjModel, mujoco.MjData, str]:
    """Our model on flat ground, at keyframe `stand` if it has one (else qpos0)."""
    try:
        from mjx_digit.model import load_mj_model
    except ImportError as err:
        sys.exit(f"bench_physics: cannot import mjx_digit.model.load_mj_model ({err}).\n"
                 "Run `make install` first (or set PYTHONPATH to the repository root), "
                 "or time only the reference with --model humanoid.")
    m = load_mj_model()
    if iterations is not None:
        m.opt.iterations = iterations
    if ls_iterations is not None:
        m.opt.ls_iterations = ls_iterations
    d = mujoco.MjData(m)
    key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "stand")
    if key >= 0:
        mujoco.mj_resetDataKeyframe(m, d, key)
        return m, d, "keyframe 'stand'"
    return m, d, "qpos0 (no keyframe 'stand')"


def load_humanoid() -> tuple[mujoco.MjModel, mujoco.MjData, str]:
    """MJX's own humanoid test model, with the solver settings its file ships."""
    path = pathlib.Path(mjx.__file__).parent / "test_data" / "humanoid" / "humanoid.xml"
    if not path.is_file():
        sys.exit(f"bench_physics: MJX's humanoid test model is not shipped with this mujoco-mjx "
                 f"(looked for {path}); time only our model with --model digit.")
    m = mujoco.MjModel.from_xml_path(str(path))
    return m, mujoco.MjData(m), "qpos0"


def solver_settings(m: mujoco.MjModel) -> dict:
    return {
        "timestep": float(m.opt.timestep),
        "integrator": mujoco.mjtIntegrator(m.opt.integrator).name,
        "solver": mujoco.mjtSolver(m.opt.solver).name,
        "iterations": int(m.opt.iterations),
        "ls_iterations": int(m.opt.ls_iterations),
        "eulerdamp_disabled": bool(m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_EULERDAMP),
    }


def model_sizes(m: mujoco.MjModel) -> dict:
    return {"nq": m.nq, "nv": m.nv, "nu": m.nu, "nbody": m.nbody, "ngeom": m.ngeom,
            "npair": m.npair, "neq": m.neq, "total_mass_kg": round(float(m.body_subtreemass[0]), 3)}


def time_model(name: str, m: mujoco.MjModel, d: mujoco.MjData, batch: int, nstep: int,
               repeats: int) -> dict:
    mx = mjx.put_model(m, impl="jax")
    dx = mjx.put_data(m, d, impl="jax")

    def perturb(key):
        return dx.replace(qvel=dx.qvel + QVEL_NOISE * jax.random.normal(key, (m.nv,)))

    data = jax.jit(jax.vmap(perturb))(jax.random.split(jax.random.key(0), batch))
    jax.block_until_ready(data)

    def rollout(model, state):
        def body(s, _):
            return mjx.step(model, s), None

        state, _ = jax.lax.scan(body, state, None, length=nstep)
        return state

    start = time.perf_counter()
    compiled = jax.jit(jax.vmap(rollout, in_axes=(None, 0))).lower(mx, data).compile()
    compile_s = time.perf_counter() - start

    data = jax.block_until_ready(compiled(mx, data))  # warm-up: first execution
    start = time.perf_counter()
    for _ in range(repeats):
        data = compiled(mx, data)
    data = jax.block_until_ready(data)
    run_s = time.perf_counter() - start

    finite = jnp.all(jnp.isfinite(data.qpos), axis=1) & jnp.all(jnp.isfinite(data.qvel), axis=1)
    steps = batch * nstep * repeats
    return {
        "model": name,
        "batch": batch,
        "steps_per_scan": nstep,
        "repeats": repeats,
        "compile_s": round(compile_s, 2),
        "run_s": round(run_s, 4),
        "steps_per_s": round(steps / run_s),
        "ms_per_batched_step": round(1e3 * run_s / (nstep * repeats), 4),
        "realtime_factor": round(steps * float(m.opt.timestep) / run_s, 1),
        "nonfinite_members": int(batch - jnp.sum(finite)),
    }


def main(argv: list[str]) -> None:
    args = parse_args(argv)
    jax.config.update("jax_enable_compilation_cache", False)  # compile times must be real
    device = jax.devices()[0]
    on_gpu = jax.default_backend() == "gpu"
    batches = args.batch_sizes or list(GPU_BATCHES if on_gpu else CPU_BATCHES)
    nstep = args.steps or (200 if on_gpu else 100)

    models = []
    if args.model in ("both", "digit"):
        models.append(("digit", *load_digit(args.iterations, args.ls_iterations)))
    if args.model in ("both", "humanoid"):
        models.append(("humanoid", *load_humanoid()))

    record = {
        "bench": "physics",
        "date_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "device": {"platform": device.platform, "kind": device.device_kind, "count": jax.device_count()},
        "versions": {pkg: importlib.metadata.version(pkg)
                     for pkg in ("jax", "jaxlib", "mujoco", "mujoco-mjx")},
        "python": sys.version.split()[0],
        "controls": "zero (passive dynamics)",
        "models": {},
        "results": [],
    }
    print(f"device: {device.platform} / {device.device_kind} (x{jax.device_count()}); "
          + ", ".join(f"{k} {v}" for k, v in record["versions"].items()), flush=True)

    for name, m, _, init in models:
        record["models"][name] = {"init": init, "solver": solver_settings(m), "sizes": model_sizes(m)}
        print(f"{name}: init {init}; solver {solver_settings(m)}; sizes {model_sizes(m)}", flush=True)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)

    # Batch outermost, so that a run cut short still has both models at the batches it reached.
    for batch in batches:
        for name, m, d, _ in models:
            result = time_model(name, m, d, batch, nstep, args.repeats)
            record["results"].append(result)
            print(f"  {name:8s} batch {batch:6d}: compile {result['compile_s']:6.1f} s, "
                  f"{result['steps_per_s']:>11,} steps/s, {result['ms_per_batched_step']:.3f} ms "
                  f"per batched step, non-finite members {result['nonfinite_members']}", flush=True)
            if args.out is not None:
                args.out.write_text(json.dumps(record) + "\n")
    print(json.dumps(record))


if __name__ == "__main__":
    main(sys.argv[1:])
