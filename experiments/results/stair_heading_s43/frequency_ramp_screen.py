"""Screen: the climbing frequency over its own ramp (LO, HI) instead of climb_rise (monkeypatched gait.step_rate)."""
import sys, numpy as np
from mjx_digit import gait, evaluation
LO, HI = float(sys.argv[1]), float(sys.argv[2])
def rate(climb, cfg, xp):
    if cfg.climb_frequency is None:
        return cfg.step_frequency
    return cfg.step_frequency + (cfg.climb_frequency - cfg.step_frequency) * xp.clip((climb - LO) / (HI - LO), 0.0, 1.0)
gait.step_rate = rate
if __name__ == "__main__":
    terr, seeds, dyn = sys.argv[3], [int(s) for s in sys.argv[4].split(",")], (sys.argv[5] if len(sys.argv) > 5 else "")
    tot = 0
    for s in seeds:
        r = evaluation.run("experiments/policies/stair.npz", [evaluation.Scenario(terrain=terr, dynamics=dyn)], 16, 20.0, backend="mujoco", seed=s, workers=1)
        k = int(np.sum(r.episodes["success"])); tot += k
        print(f"ramp ({LO}, {HI}) {terr} {dyn} seed {s}: {k}/16", flush=True)
    print(f"TOTAL ramp ({LO}, {HI}) {terr} {dyn}: {tot}/{16*len(seeds)}", flush=True)
