"""Native MuJoCo throughput of the same controller and model the GPU trainer runs: N processes, each
playing whole episodes (no early stop at a fall, as the trainer's batch steps every member to the end)
of a committed policy on its training terrains through the robot-side controller (rollout.native_episode,
float64). Reports simulated robot-seconds per wall-clock second, summed over the processes, so the GPU
trainer's advantage (BENCHMARKS.md, issue 14) is a measured ratio. Prints one JSON object.

    python experiments/bench_native.py 16                      # 16 processes (the GPU host's cores)
    python experiments/bench_native.py 2 --episodes 2 --seconds 2   # a quick look on a 2-core machine
    python experiments/bench_native.py 1 --task stair --dynamics timestep_ms=0.5   # at Digit's motor-loop step

The clock runs from a barrier every process passes after its set-up (imports, model, first episode's
compilation-free warm-up of 0.1 s) to the last process's end; set-up time is reported beside it.
"""

from __future__ import annotations

import argparse
import datetime
import json
import multiprocessing
import os
import pathlib
import platform
import sys
import time

from mjx_digit import cli_args

ROOT = pathlib.Path(__file__).resolve().parents[1]
# Native simulation only: the terrain draws that go through JAX stay on the CPU, so N processes on a GPU host
# do not each open the accelerator (16 of them beside a trainer ran it out of memory).
os.environ.setdefault("JAX_PLATFORMS", "cpu")
TERRAINS = {"slope": "train:slope", "stair": "train:stair", "command": "flat"}


def _worker(args):
    rank, policy_path, task, episodes, seconds, dynamics, barrier = args
    t_setup = time.perf_counter()
    from mjx_digit import evaluation, rollout

    scenario = evaluation.Scenario(terrain=TERRAINS[task], dynamics=dynamics)
    setups = [evaluation.native_setup(policy_path, scenario, seconds, e=rank * episodes + j) for j in range(episodes)]
    warm = evaluation.native_setup(policy_path, scenario, 0.1)
    rollout.native_episode(warm.m, warm.env, warm.walker, warm.qpos0, warm.terrain, warm.command)
    setup_s = time.perf_counter() - t_setup
    barrier.wait()
    t0 = time.perf_counter()
    simulated = 0.0
    for ne in setups:
        acc, _ = rollout.native_episode(ne.m, ne.env, ne.walker, ne.qpos0, ne.terrain, ne.command, ne.command_rate, ne.pushes,
                                        stop_on_fall=False, dyn=ne.dyn, command_goal=ne.command_goal)
        simulated += ne.env.n_control * ne.env.ctrl.control_dt
    return {"rank": rank, "simulated_s": simulated, "wall_s": time.perf_counter() - t0, "setup_s": setup_s,
            "t_end": time.time()}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("processes", type=cli_args.positive_int, help="number of worker processes (one per core)")
    p.add_argument("--task", default="slope", choices=sorted(TERRAINS))
    p.add_argument("--episodes", type=cli_args.positive_int, default=4, help="episodes per process")
    p.add_argument("--seconds", type=cli_args.positive, default=7.5, help="simulated seconds per episode (training: 7.5)")
    p.add_argument("--dynamics", type=cli_args.dynamics_spec, default="",
                   help="a dynamics shift the episodes run under (evaluate --dynamics), e.g. timestep_ms=0.5")
    args = p.parse_args(argv)
    policy_path = str(ROOT / "experiments" / "policies" / f"{args.task}.npz")
    ctx = multiprocessing.get_context("spawn")
    with ctx.Manager() as manager:
        barrier = manager.Barrier(args.processes)
        with ctx.Pool(args.processes) as pool:
            t0 = time.time()
            out = pool.map(_worker, [(r, policy_path, args.task, args.episodes, args.seconds, args.dynamics, barrier)
                                     for r in range(args.processes)], chunksize=1)
    wall = max(o["wall_s"] for o in out)
    simulated = sum(o["simulated_s"] for o in out)
    import mujoco
    import numpy as np

    result = {
        "processes": args.processes, "task": args.task, "episodes_per_process": args.episodes,
        "episode_seconds": args.seconds, "dynamics": args.dynamics, "simulated_robot_s": round(simulated, 3), "wall_s": round(wall, 3),
        "robot_s_per_s": round(simulated / wall, 2),
        "robot_s_per_s_per_process": round(simulated / wall / args.processes, 3),
        "setup_s_max": round(max(o["setup_s"] for o in out), 2), "launch_to_end_s": round(max(o["t_end"] for o in out) - t0, 2),
        "cpu": platform.processor() or platform.machine(), "cores": os.cpu_count(), "python": sys.version.split()[0],
        "mujoco": mujoco.__version__, "numpy": np.__version__,
        "date_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M"),
    }
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
