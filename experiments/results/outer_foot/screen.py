"""Screen the lateral foot shift's upper limit (ControlConfig.action_high[3], y') on side pushes, natively.

    SETS="action_high=(0.40,0.35,0.25,0.30,0.06)" TASK=command \\
        python experiments/results/outer_foot/screen.py PUSH DYNAMICS [EPISODES] [SEED] [POLICY]

PUSH: a push spec N,SECONDS,DIRECTION_DEG,AT_S (disturbance.py); DYNAMICS: a --dynamics spec ("" for the
model's). Walking in place on flat ground, 10 s episodes. SETS overrides the task's controller constants
(KEY=PYTHON_EXPR;...) at import, so that the worker processes see them too; the policy is then re-exported
under them into a temporary file (export.recontrol) and evaluated there. Prints one line per cell.
"""
import os
import sys
import tempfile

import numpy as np

from mjx_digit import config, evaluation, export

SETS = os.environ.get("SETS", "")
TASK = os.environ.get("TASK", "command")
for kv in filter(None, SETS.split(";")):
    key, value = kv.split("=", 1)
    config.TASK_CONTROL[TASK][key] = eval(value)  # a screen's own constants, typed by whoever runs it

if __name__ == "__main__":
    push, dyn = sys.argv[1], sys.argv[2]
    n = int(sys.argv[3]) if len(sys.argv) > 3 else 16
    seed = int(sys.argv[4]) if len(sys.argv) > 4 else 0
    src = sys.argv[5] if len(sys.argv) > 5 else f"experiments/policies/{TASK}.npz"
    pol = src
    if SETS:
        pol = os.path.join(tempfile.mkdtemp(), "screen.npz")
        try:
            export.recontrol(src, pol, config.control_config(TASK), "screen " + SETS)
        except export.PolicyFileError:  # the file carries these constants already
            pol = src
    sc = evaluation.Scenario(terrain="flat", speed=0.0, pushes=(push,), dynamics=dyn)
    r = evaluation.run(pol, [sc], n, 10.0, backend="mujoco", seed=seed, workers=2)
    s = r.summaries[0]
    print(f"{TASK} [{SETS}] push {push} dyn {dyn or '-'} seed {seed}: {int(np.sum(r.episodes['success']))}/{n} "
          f"dist {s['distance_m_mean']:.2f} band {s['in_band_frac']:.3f} vy {s['vy_mean_mps']:.3f}", flush=True)
