"""fine_step/: pi_command, 175 N left push at 4 s, walking in place: per stance (touch sensor on), the stance foot's lateral
slide and the landing foot's lateral offset from the pelvis, at the 0.008 s and 0.005 s contacts (0.5 ms step).
Run from the repository root: .venv/bin/python experiments/results/fine_step/push_slip.py > experiments/results/fine_step/push_slip.txt"""
import numpy as np
from mjx_digit import evaluation, rollout
from mjx_digit.model import indices

ix = indices()
for dyn in ("timestep_ms=0.5", "timestep_ms=0.5,contact_s=0.005"):
    sc = evaluation.Scenario(terrain="flat", speed=0.0, pushes=("175,0.1,90,4",), dynamics=dyn)
    ep = evaluation.native_setup("experiments/policies/command.npz", sc, 8.0)
    rec = []
    def on_step(d):
        rec.append((d.time, d.xpos[ix.foot_body, :2].copy(), d.qpos[:2].copy(), d.qvel[1], d.sensordata[ix.touch_adr].copy()))
    acc, _ = rollout.native_episode(ep.m, ep.env, ep.walker, ep.qpos0, ep.terrain, ep.command, ep.command_rate, ep.pushes,
                                    dyn=ep.dyn, command_goal=ep.command_goal, on_step=on_step)
    print(dyn, "fell" if acc.fell else "walked", "steps", int(acc.steps))
    t = np.array([r[0] for r in rec]); foot = np.array([r[1] for r in rec]); pel = np.array([r[2] for r in rec])
    vy = np.array([r[3] for r in rec]); touch = np.array([r[4] for r in rec]) > 1.0
    for s, name in ((0, "left"), (1, "right")):
        on = touch[:, s]
        starts = np.flatnonzero(on & ~np.r_[False, on[:-1]]); ends = np.flatnonzero(on & ~np.r_[on[1:], False])
        for a, b in zip(starts, ends):
            if t[a] < 3.9 or t[a] > 7.8 or b - a < 3:
                continue
            print(f"  {name} stance {t[a]:.2f}-{t[b]:.2f}s: lands {foot[a, s, 1] - pel[a, 1]:+.3f} m from pelvis (y), "
                  f"slides {foot[b, s, 1] - foot[a, s, 1]:+.3f} m, pelvis vy {vy[a]:+.2f} -> {vy[b]:+.2f}")
