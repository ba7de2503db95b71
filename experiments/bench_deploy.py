"""Latency of the robot-side controller (mjx_digit.deploy) on one CPU core: one control step
(Controller.step) and one PD step (Controller.torques), median and 99th percentile over N calls, against
the baseline measured in the same run: the shared NumPy control step fed from a MuJoCo MjData (the
simulator's frames, state.from_mujoco_frames, then gait.observe, policy.act, gait.joint_command) and its
PD step (gait.joint_torques on MjData's arrays). Prints one JSON object.

    python experiments/bench_deploy.py --steps 10000 --core 0

The measurements are those of a native episode of the committed command policy (2 s, flat, 0.3 m/s), cycled.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import pathlib
import platform
import time

import mujoco
import numpy as np

from mjx_digit import deploy, evaluation, gait, policy, rollout, state
from mjx_digit.model import indices

POLICY = pathlib.Path(__file__).resolve().parents[1] / "experiments" / "policies" / "command.npz"


def _record(seconds: float):
    """Measurements and MjData snapshots (frames recomputed) of a native episode."""
    ne = evaluation.native_setup(str(POLICY), evaluation.Scenario(speed=0.3), seconds)
    ix = indices()
    meas, datas = [], []

    def on_step(d):
        meas.append(state.measurement_from_mujoco(ix, d))
        c = mujoco.MjData(ne.m)
        c.qpos[:], c.qvel[:] = d.qpos, d.qvel
        mujoco.mj_kinematics(ne.m, c)
        datas.append(c)

    rollout.native_episode(ne.m, ne.env, ne.walker, ne.qpos0, ne.terrain, ne.command, on_step=on_step)
    return ne, meas, datas


def _stats(ns) -> dict:
    us = np.asarray(ns, np.float64) / 1e3
    return {"median_us": round(float(np.median(us)), 2), "p99_us": round(float(np.percentile(us, 99)), 2),
            "mean_us": round(float(us.mean()), 2)}


def _time(fn, n: int, warmup: int = 200):
    for i in range(warmup):
        fn(i)
    out = np.empty(n, np.int64)
    clock = time.perf_counter_ns
    for i in range(n):
        t0 = clock()
        fn(i)
        out[i] = clock() - t0
    return _stats(out)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=10_000)
    p.add_argument("--core", type=int, default=0, help="CPU core to pin the process to")
    args = p.parse_args(argv)
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {args.core})
    ne, meas, datas = _record(2.0)
    n = len(meas)
    command = np.array([0.3, 0.0, 0.0])

    ctl = deploy.Controller.from_npz(str(POLICY))
    ctl.step(meas[0], command)

    def control(i):
        ctl.step(meas[i % n], command)

    def pd(i):
        ctl.torques(meas[i % n])

    ix, cfg = indices(), ne.env.ctrl
    w = rollout.Walker(*(np.asarray(a, np.float64) for a in ne.walker))
    robot = state.from_mujoco_frames(ix, datas[0])
    base = {"gs": gait.init_gait(robot, np), "jc": None}

    def control_mjdata(i):
        robot = state.from_mujoco_frames(ix, datas[i % n])
        gs, obs = gait.observe(base["gs"], robot, command, cfg, np)
        a = policy.act(w.M, obs, w.mean, w.std, w.offset, cfg, np, gait.lateral_command(gs, command, np))
        base["gs"], base["jc"] = gs, gait.joint_command(gs, robot, a, cfg, np)

    control_mjdata(0)

    def pd_mjdata(i):
        d = datas[i % n]
        gait.joint_torques(base["jc"], d.qpos[ix.act_qpos], d.qvel[ix.act_qvel], d.qpos[3:7], d.qvel[3:6], ix.ctrl_limit, cfg, np)

    out = {
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, {platform.python_version()}, "
                   f"numpy {np.__version__}",
        "cpu": _cpu_name(),
        "steps": args.steps,
        "deploy_control_step": _time(control, args.steps),
        "deploy_pd_step": _time(pd, args.steps),
        "baseline_mjdata_control_step": _time(control_mjdata, args.steps),
        "baseline_mjdata_pd_step": _time(pd_mjdata, args.steps),
    }
    print(json.dumps(out))
    return 0


def _cpu_name() -> str:
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


if __name__ == "__main__":
    raise SystemExit(main())
