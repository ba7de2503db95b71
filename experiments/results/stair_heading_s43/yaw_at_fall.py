import sys, numpy as np
sys.path.insert(0, "experiments/results/stair_heading_s43")
import spin_screen as S
from mjx_digit import evaluation, rollout
sp = float(sys.argv[1]); terr = sys.argv[2]; seeds = [int(s) for s in sys.argv[3].split(",")]; pol = sys.argv[4] if len(sys.argv) > 4 else "experiments/policies/stair.npz"
S.patch(sp)
for seed in seeds:
    for e in range(16):
        ne = evaluation.native_setup(pol, evaluation.Scenario(terrain=terr), 20.0, seed=seed, e=e, ground_name="boxes")
        acc, logs = rollout.native_episode(ne.m, ne.env, ne.walker, ne.qpos0, ne.terrain, ne.command, ne.command_rate, ne.pushes, log=True, dyn=ne.dyn, command_goal=ne.command_goal)
        yaw = np.degrees([l.rpy[2] for l in logs]); x = logs[-1].pos[0]
        fell = not bool(logs[-1].live)
        print(f"spin {sp} seed {seed} ep {e:2d} fell {int(fell)} steps {len(logs)} x {x:5.2f} max|yaw| {np.abs(yaw).max():5.1f} last2s|yaw| {np.abs(yaw[-250:]).mean():5.1f}", flush=True)
