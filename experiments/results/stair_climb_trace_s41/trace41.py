"""Trace native stair episodes (box ground) with controller internals.

Same episode code as evaluate --backend mujoco (evaluation.native_setup + rollout.native_episode), with
  - deploy.Controller.motor_command patched to record the gait state it acts on (tau, swing, filtered vel,
    the mirrored observation) and the action,
  - deploy.Controller.torques patched to record every substep's motor torques (before the dyn strength),
  - mujoco.mj_step wrapped to record the foot-ground contact forces in world frame (force on the foot),
  - on_step recording the feet's box corners, foot velocities, pelvis velocity.
usage: python trace41.py SEED E0 E1 OUT.npz
"""
import sys
import time

import mujoco
import numpy as np

from mjx_digit import deploy, evaluation, rollout
from mjx_digit.config import MOTOR_TORQUE_LIMIT, SIDES

POLICY = "experiments/policies/stair.npz"
SPEC = "stairs:0.4,0.15"
LIM = np.tile(np.asarray(MOTOR_TORQUE_LIMIT), (2, 1))


def run_one(seed, e, seconds=20.0, ground="boxes"):
    ne = evaluation.native_setup(POLICY, evaluation.Scenario(terrain=SPEC), seconds, seed=seed, e=e, ground_name=ground)
    m = ne.m
    foot = [m.geom(f"{s}_foot").id for s in SIDES]
    half = m.geom_size[foot[0]].copy()
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    rec = {k: [] for k in ("corners", "fvel", "pvel", "xaxis", "grf", "grf_max_n", "ncon", "u_mean", "u_absmax", "sat",
                           "tau", "gswing", "gvel", "obs", "act", "qpos_free")}
    acc_sub = {"grf": [], "u": []}
    orig = mujoco.mj_step
    f6 = np.zeros(6)
    o_mc, o_tq = deploy.Controller.motor_command, deploy.Controller.torques

    def mc(self):
        r = o_mc(self)
        g = self.gait
        rec["tau"].append(float(g.tau) if g is not None else np.nan)
        rec["gswing"].append(int(g.swing) if g is not None else -1)
        rec["gvel"].append(np.asarray(g.vel, float).copy() if g is not None else np.full(3, np.nan))
        rec["obs"].append(np.asarray(self.obs, float).copy() if self.obs is not None else np.full(12, np.nan))
        rec["act"].append(np.asarray(self.action, float).copy() if self.action is not None and not self.fault else np.full(5, np.nan))
        return r

    def tq(self, meas):
        u = o_tq(self, meas)
        acc_sub["u"].append(np.asarray(u, float).copy())
        return u

    def step(mm, dd, *a):
        orig(mm, dd, *a)
        F = np.zeros((2, 3))
        for i in range(dd.ncon):
            c = dd.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            for fi, fg in enumerate(foot):
                if fg in (g1, g2):
                    mujoco.mj_contactForce(mm, dd, i, f6)
                    fw = c.frame.reshape(3, 3).T @ f6[0:3]  # force of geom1 on geom2, world frame
                    F[fi] += fw if g2 == fg else -fw
        acc_sub["grf"].append(F)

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
        rec["qpos_free"].append(d.qpos[0:7].copy())
        G = np.asarray(acc_sub["grf"])
        rec["grf"].append(G.mean(0))
        U = np.asarray(acc_sub["u"])
        rec["u_mean"].append(U.mean(0))
        rec["u_absmax"].append(np.abs(U).max(0))
        rec["sat"].append((np.abs(U) >= LIM - 1e-6).mean(0))
        acc_sub["grf"].clear()
        acc_sub["u"].clear()

    mujoco.mj_step = step
    deploy.Controller.motor_command, deploy.Controller.torques = mc, tq
    try:
        acc, logs = rollout.native_episode(m, ne.env, ne.walker, ne.qpos0, ne.terrain, ne.command, ne.command_rate,
                                           ne.pushes, log=True, on_step=hook, dyn=ne.dyn, command_goal=ne.command_goal)
    finally:
        mujoco.mj_step = orig
        deploy.Controller.motor_command, deploy.Controller.torques = o_mc, o_tq
    out = {k: np.asarray(v) for k, v in rec.items()}
    for f in ("pos", "height", "rpy", "action", "contact", "touch", "swing", "live", "q", "qd", "command"):
        out[f] = np.asarray([getattr(l, f) for l in logs])
    out["fell"] = np.array(not bool(out["live"][-1]))
    out["n_control"] = np.array(ne.env.n_control)
    out["terrain"] = np.asarray(ne.terrain.params)
    out["has_dyn"] = np.array(ne.dyn is not None)
    if ne.dyn is not None:
        out["strength"] = np.asarray(ne.dyn.strength, float)
    return out


if __name__ == "__main__":
    seed, e0, e1, path = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    allo = {}
    for e in range(e0, e1):
        t0 = time.time()
        o = run_one(seed, e)
        for k, v in o.items():
            allo[f"e{e}_{k}"] = v
        print(f"seed {seed} ep {e}: steps {len(o['live'])} fell {bool(o['fell'])} x {o['pos'][-1,0]:.2f} dyn {bool(o['has_dyn'])} "
              f"({time.time()-t0:.1f}s)", flush=True)
    np.savez_compressed(path, **allo)
