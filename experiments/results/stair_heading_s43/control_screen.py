"""Screen stair controller constants: python ctl.py 'key=expr;key=expr' TERRAIN SEEDS [N] [DYN] [POLICY]"""
import sys, os, tempfile, numpy as np
from mjx_digit import config, evaluation, export
if __name__ == "__main__":
    sets, terr, seeds = sys.argv[1], sys.argv[2], [int(s) for s in sys.argv[3].split(",")]
    n = int(sys.argv[4]) if len(sys.argv) > 4 else 16
    dyn = sys.argv[5] if len(sys.argv) > 5 else ""
    src = sys.argv[6] if len(sys.argv) > 6 else "experiments/policies/stair.npz"
    task = export.load_policy(src).task
    pol = src
    if sets:
        for kv in sets.split(";"):
            k, v = kv.split("=", 1)
            config.TASK_CONTROL[task][k] = eval(v)
        pol = os.path.join(tempfile.mkdtemp(), "p.npz")
        export.recontrol(src, pol, config.control_config(task), "screen " + sets)
    tot, dist, yawf = 0, [], []
    for s in seeds:
        sc = evaluation.Scenario(terrain=terr, dynamics=dyn)
        r = evaluation.run(pol, [sc], n, 20.0, backend="mujoco", seed=s, workers=1)
        k = int(np.sum(r.episodes["success"])); tot += k; dist.append(r.summaries[0]["distance_m_mean"]); yawf.append(r.summaries[0]["in_yaw_frac"])
        print(f"[{sets}] {terr} {dyn} seed {s}: {k}/{n} dist {dist[-1]:.2f} in_yaw {yawf[-1]:.2f}", flush=True)
    print(f"TOTAL [{sets}] {terr} {dyn}: {tot}/{n*len(seeds)} dist {np.mean(dist):.2f} in_yaw {np.mean(yawf):.2f}", flush=True)
