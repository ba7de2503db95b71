"""Trace native stair episodes of the committed pi_stair with the package's own episode code.

Runs evaluation.native_setup + rollout.native_episode (exactly what evaluate --backend mujoco runs for
episode e), with an on_step hook recording per control step the feet's box corners, and mujoco.mj_step
wrapped to record every sim substep's foot-ground contacts (normal, position, force).

usage: python trace.py GROUND SEED E0 E1 OUT.npz
"""
import sys
import time

import mujoco
import numpy as np

from mjx_digit import evaluation, rollout
from mjx_digit.config import SIDES

POLICY = "experiments/policies/stair.npz"
SPEC = "stairs:0.4,0.15"


def run_one(ground, seed, e, seconds=20.0):
    ne = evaluation.native_setup(POLICY, evaluation.Scenario(terrain=SPEC), seconds, seed=seed, e=e,
                                 ground_name=ground)
    m = ne.m
    foot = [m.geom(f"{s}_foot").id for s in SIDES]
    half = m.geom_size[foot[0]].copy()
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    ground_ids = set(range(m.ngeom)) - set(foot)
    rec = {k: [] for k in ("corners", "fvel", "pvel", "xaxis")}
    sub = []  # per control step: list of (foot, nx, ny, nz, px, py, pz, fn)
    cur = []
    orig = mujoco.mj_step
    f6 = np.zeros(6)

    def step(mm, dd, *a):
        orig(mm, dd, *a)
        for i in range(dd.ncon):
            c = dd.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            for fi, fg in enumerate(foot):
                if fg in (g1, g2):
                    mujoco.mj_contactForce(mm, dd, i, f6)
                    n = c.frame[0:3] * (1.0 if g2 == fg else -1.0)  # normal pointing into the foot
                    cur.append((fi, *n, *c.pos, f6[0], dd.time))

    def hook(d):
        rec["corners"].append(np.stack([d.geom_xpos[g] + (signs * half) @ d.geom_xmat[g].reshape(3, 3).T for g in foot]))
        rec["xaxis"].append(np.stack([d.geom_xmat[g].reshape(3, 3)[:, 0] for g in foot]))
        v = np.zeros(6)
        fv = []
        for g in foot:
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_GEOM, g, v, 0)
            fv.append(v[3:].copy())
        rec["fvel"].append(np.stack(fv))
        rec["pvel"].append(d.qvel[0:3].copy())
        sub.append(list(cur))
        cur.clear()

    mujoco.mj_step = step
    try:
        acc, logs = rollout.native_episode(m, ne.env, ne.walker, ne.qpos0, ne.terrain, ne.command, ne.command_rate,
                                           ne.pushes, log=True, on_step=hook, dyn=ne.dyn, command_goal=ne.command_goal)
    finally:
        mujoco.mj_step = orig
    out = {k: np.asarray(v) for k, v in rec.items()}
    for f in ("pos", "height", "rpy", "action", "contact", "touch", "swing", "live"):
        out[f] = np.asarray([getattr(l, f) for l in logs])
    con = [(t, *c) for t, cs in enumerate(sub) for c in cs]
    out["con"] = np.asarray(con, float).reshape(-1, 10)  # t, foot, nx, ny, nz, px, py, pz, fn, time
    out["fell"] = np.array(not bool(out["live"][-1]) and len(logs) < ne.env.n_control or not bool(out["live"][-1]))
    out["n_control"] = np.array(ne.env.n_control)
    out["terrain"] = np.asarray(ne.terrain.params)
    return out


if __name__ == "__main__":
    ground, seed, e0, e1, path = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
    allo = {}
    for e in range(e0, e1):
        t0 = time.time()
        o = run_one(ground, seed, e)
        for k, v in o.items():
            allo[f"e{e}_{k}"] = v
        print(f"{ground} seed {seed} ep {e}: steps {len(o['live'])} fell {bool(o['fell'])} x {o['pos'][-1,0]:.2f} "
              f"({time.time()-t0:.1f}s)", flush=True)
        np.savez_compressed(path, **allo)
