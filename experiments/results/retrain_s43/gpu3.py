"""session 43, GPU call 3: MJX readings of pi_stair with and without the climbing frequency in one process (the
same card, the same compile), 64 x 20 s per cell, box ground: 8.5 cm up at friction 0.5 (seed 0) and the 15 cm
climb (seed 0). Without: config.TASK_CONTROL's climb_frequency set to None and the committed file recontrolled to
a temporary copy. Each reading is written to $OUT/gpu3.jsonl as it arrives."""
import json, os, sys, tempfile, time
from mjx_digit import config, evaluation, export

out = os.path.join(os.environ.get("OUT", "runs/gpu"), "gpu3.jsonl")
cells = [("stairs:0.4,0.085", "friction=0.5"), ("stairs:0.4,0.15", "")]
src = "experiments/policies/stair.npz"
old = os.path.join(tempfile.mkdtemp(), "stair_no_frequency.npz")
for label in ("with", "without"):
    if label == "without":
        config.TASK_CONTROL["stair"]["climb_frequency"] = None
        export.recontrol(src, old, config.control_config("stair"), "GPU call 3: the climbing frequency off")
    pol = src if label == "with" else old
    for terr, dyn in cells:
        t0 = time.time()
        r = evaluation.run(pol, [evaluation.Scenario(terrain=terr, dynamics=dyn)], 64, 20.0, backend="mjx", seed=0)
        row = {"climb_frequency": label, "terrain": terr, "dynamics": dyn, "episodes": 64, "seed": 0,
               "success_rate": float(r.summaries[0]["success_rate"]), "distance_m_mean": float(r.summaries[0]["distance_m_mean"]),
               "wall_s": round(time.time() - t0, 1)}
        with open(out, "a") as f:
            f.write(json.dumps(row) + "\n")
        print(json.dumps(row), flush=True)
