import sys, time, numpy as np
from mjx_digit import evaluation
seed = int(sys.argv[1]); terr = sys.argv[2]
t = time.time()
r = evaluation.run("experiments/policies/stair.npz", [evaluation.Scenario(terrain=terr)], 16, 20.0, backend="mjx", seed=seed, log=True)
lg = r.logs
yaw = np.degrees(np.asarray(lg.rpy)[0, :, :, 2]); live = np.asarray(lg.live)[0]
succ = np.asarray(r.episodes["success"])[0]
for e in range(16):
    y = yaw[e][live[e]]
    print(f"mjx seed {seed} ep {e:2d} success {int(succ[e])} live {live[e].sum()} max|yaw| {np.abs(y).max():5.1f} mean|yaw| {np.abs(y).mean():5.1f}")
print("success", succ.sum(), "of 16; mean max|yaw|", np.mean([np.abs(yaw[e][live[e]]).max() for e in range(16)]), "time", time.time() - t)
