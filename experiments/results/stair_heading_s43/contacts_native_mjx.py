"""Stance-foot contact counts, native vs MJX, at the same states of a native episode."""
import sys, numpy as np, mujoco, jax, jax.numpy as jnp
from mujoco import mjx
from mjx_digit import evaluation, rollout
from mjx_digit.config import SIDES
seed, e, terr = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
ne = evaluation.native_setup("experiments/policies/stair.npz", evaluation.Scenario(terrain=terr), 20.0, seed=seed, e=e, ground_name="boxes")
m = ne.m
foot = [m.geom(f"{s}_foot").id for s in SIDES]
states = []
k = [0]
def hook(d):
    k[0] += 1
    if k[0] % 7 == 0 and k[0] < 1400:
        states.append((d.qpos.copy(), d.qvel.copy(), m.geom_pos.copy(), m.geom_quat.copy(), m.geom_size.copy(),
                       [sum(1 for c in d.contact[:d.ncon] if g in (c.geom1, c.geom2) and c.dist < 0) for g in foot]))
rollout.native_episode(m, ne.env, ne.walker, ne.qpos0, ne.terrain, ne.command, ne.command_rate, ne.pushes, on_step=hook, dyn=ne.dyn, command_goal=ne.command_goal)
mx = mjx.put_model(m)
@jax.jit
def coll(mx, qpos, gp, gq, gs):
    mx = mx.replace(geom_pos=gp, geom_quat=gq, geom_size=gs)
    d = mjx.make_data(mx).replace(qpos=qpos)
    d = mjx.kinematics(mx, d)
    d = mjx.collision(mx, d)
    return d
nat, mj = [], []
for qpos, qvel, gp, gq, gs, nc in states:
    d = coll(mx, jnp.asarray(qpos), jnp.asarray(gp), jnp.asarray(gq), jnp.asarray(gs))
    c = d._impl.contact
    dist = np.asarray(c.dist); g1 = np.asarray(c.geom1); g2 = np.asarray(c.geom2)
    mc = [int(np.sum((dist < 0) & ((g1 == g) | (g2 == g)))) for g in foot]
    nat.append(nc); mj.append(mc)
nat, mj = np.array(nat), np.array(mj)
for f in range(2):
    on = (nat[:, f] > 0) | (mj[:, f] > 0)
    print(SIDES[f], "states in contact", on.sum())
    for lab, a in (("native", nat[on, f]), ("mjx", mj[on, f])):
        print("  ", lab, "count histogram 0..8:", np.bincount(a, minlength=9)[:9])
print("pairs (native, mjx) sample:", list(zip(nat[:40, 0], mj[:40, 0])))
# geometric depth of the foot's 4 bottom corners below the top of the box under each, at native 1/2 vs mjx 4 states
shown = 0
for (qpos, qvel, gp, gq, gs, nc), mc in zip(states, mj):
    if shown >= 6: break
    for f in range(2):
        if nc[f] in (1, 2) and mc[f] == 4:
            d = coll(mx, jnp.asarray(qpos), jnp.asarray(gp), jnp.asarray(gq), jnp.asarray(gs))
            c = d._impl.contact
            sel = (np.asarray(c.dist) < 0) & ((np.asarray(c.geom1) == foot[f]) | (np.asarray(c.geom2) == foot[f]))
            g = foot[f]
            R = np.asarray(d.geom_xmat[g]).reshape(3, 3); p = np.asarray(d.geom_xpos[g]); h = m.geom_size[g]
            corners = [p + R @ np.array([sx * h[0], sy * h[1], -h[2]]) for sx in (-1, 1) for sy in (-1, 1)]
            print(SIDES[f], "native", nc[f], "mjx dists", np.round(np.asarray(c.dist)[sel], 4), "corner z", np.round([q[2] for q in corners], 4),
                  "mjx pos z", np.round(np.asarray(c.pos)[sel][:, 2], 4))
            shown += 1
