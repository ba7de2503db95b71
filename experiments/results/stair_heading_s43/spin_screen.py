"""Screen: foot-ground pairs with condim 4 (torsional friction `spin` m), native."""
import sys, json, numpy as np
from mjx_digit import evaluation, model

def patch(spin):
    orig = model.load_mj_model
    def load(ground="flat", terrain_cfg=None):
        m = orig(ground, terrain_cfg)
        if spin > 0:
            m.pair_dim[:] = 4
            m.pair_friction[:, 2] = spin
        return m
    model.load_mj_model = load
    evaluation.load_mj_model = load

if __name__ == "__main__":
    spin = float(sys.argv[1]); pol = sys.argv[2]; terr = sys.argv[3]; seeds = [int(s) for s in sys.argv[4].split(",")]
    n = int(sys.argv[5]) if len(sys.argv) > 5 else 16
    dyn = sys.argv[6] if len(sys.argv) > 6 else ""
    patch(spin)
    tot = 0; dist = []
    for s in seeds:
        sc = evaluation.Scenario(terrain=terr, dynamics=dyn) if dyn else evaluation.Scenario(terrain=terr)
        r = evaluation.run(pol, [sc], n, 20.0, backend="mujoco", seed=s, workers=1)
        ep = r.episodes
        k = int(np.sum(ep["success"])); tot += k; dist += list(np.asarray(ep["distance_m"]).ravel())
        print(f"spin {spin} {terr} seed {s}: {k}/{n} dist {np.mean(ep['distance_m']):.2f}", flush=True)
    print(f"TOTAL spin {spin} {pol} {terr} {dyn}: {tot}/{n*len(seeds)} mean dist {np.mean(dist):.2f}")
