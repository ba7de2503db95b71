import sys, numpy as np, mujoco
from mjx_digit import evaluation, rollout
from mjx_digit.config import SIDES
seed, e, s0, s1 = map(int, sys.argv[1:5])
ne = evaluation.native_setup("experiments/policies/stair.npz", evaluation.Scenario(terrain="stairs:0.4,0.15"), 20.0, seed=seed, e=e, ground_name="boxes")
m = ne.m
foot = [m.geom(f"{s}_foot").id for s in SIDES]
k = [0]; f6 = np.zeros(6)
def hook(d):
    i = k[0]; k[0] += 1
    if not (s0 <= i < s1) or i % 2: return
    out = []
    for fi, g in enumerate(foot):
        R = d.geom_xmat[g].reshape(3, 3); p = d.geom_xpos[g]
        pts = []
        for c in d.contact[:d.ncon]:
            if g in (c.geom1, c.geom2):
                ci = list(d.contact).index(c) if False else None
                pts.append(((c.pos - p) @ R)[:2])
        yaw = np.degrees(np.arctan2(R[1, 0], R[0, 0]))
        out.append(f"{SIDES[fi][0]} yaw{yaw:6.1f} z{p[2]:5.3f} n{len(pts)} " + " ".join(f"({a:+.2f},{b:+.2f})" for a, b in pts))
    print(f"{i:5d} torso yaw {np.degrees(2*np.arctan2(d.qpos[6], d.qpos[3])):6.1f} | " + " | ".join(out))
rollout.native_episode(m, ne.env, ne.walker, ne.qpos0, ne.terrain, ne.command, ne.command_rate, ne.pushes, on_step=hook, dyn=ne.dyn, command_goal=ne.command_goal)
print("terrain", ne.terrain.params)
