"""Screen a climbing reach: the landing x moves forward by REACH x the climbing ramp (lead's ramp)."""
import sys, numpy as np
from mjx_digit import trajectory, evaluation, kinematics
REACH = float(sys.argv[1])
orig = trajectory.swing_parts
def patched(tau, start, land, cfg, xp, climb=0.0):
    if cfg.climb_lead < cfg.swing_lead and REACH != 0.0:
        lo, hi = cfg.climb_rise
        f = xp.clip((climb - lo) / (hi - lo), 0.0, 1.0)
        e = kinematics.components(land)
        land = (e[0] + REACH * f, e[1], e[2])
    return orig(tau, start, land, cfg, xp, climb)
trajectory.swing_parts = patched
if __name__ == "__main__":
    terr, seeds = sys.argv[2], [int(s) for s in sys.argv[3].split(",")]
    n = int(sys.argv[4]) if len(sys.argv) > 4 else 16
    dyn = sys.argv[5] if len(sys.argv) > 5 else ""
    pol = "experiments/policies/stair.npz"
    tot, dist = 0, []
    for s in seeds:
        r = evaluation.run(pol, [evaluation.Scenario(terrain=terr, dynamics=dyn)], n, 20.0, backend="mujoco", seed=s, workers=1)
        k = int(np.sum(r.episodes["success"])); tot += k; dist.append(r.summaries[0]["distance_m_mean"])
        print(f"reach {REACH} {terr} {dyn} seed {s}: {k}/{n} dist {dist[-1]:.2f} in_yaw {r.summaries[0]['in_yaw_frac']:.2f}", flush=True)
    print(f"TOTAL reach {REACH} {terr} {dyn}: {tot}/{n*len(seeds)} dist {np.mean(dist):.2f}", flush=True)
