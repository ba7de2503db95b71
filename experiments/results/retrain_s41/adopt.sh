#!/usr/bin/env bash
# session 41: every folder with pi_slope in it, rerun with pi_slope carried over to the stair task's landing
# (soft landing, stance toe-pitch kd 5; native, this CPU). Session 37's recipe (provenance.md).
set -x
cd /work/main
PY=.venv/bin/python
R=experiments/results
D=runs/s41/adopt
mkdir -p $D/lim_old
date -u
$PY experiments/robustness.py --policies slope --workers 2 --out $D/rob
$PY experiments/robustness.py --policies slope --merge-into $R/robustness --merge-from $D/rob
date -u
$PY - <<'PYEOF'
import json
d = json.load(open("experiments/results/at_target/results.json"))
keep = [e for e in d["entries"] if e.get("policy") == "slope"]
json.dump({"note": "at_target entries of pi_slope before session 41's landing", "entries": keep}, open("runs/s41/adopt/at_target_slope_before.json", "w"), indent=1)
d = json.load(open("experiments/results/limits/results.json"))
d["policies"].pop("slope")
json.dump(d, open("runs/s41/adopt/lim_old/results.json", "w"), indent=1)
PYEOF
$PY experiments/at_target.py --policy slope --kind incline --value 25 --seeds 0,1 --workers 2
$PY experiments/limits.py --policies slope --kinds incline,decline --workers 2 --out $D/lim_slope
$PY experiments/limits.py --merge $D/lim_old $D/lim_slope --out $R/limits
date -u
$PY -m mjx_digit.gate experiments/policies/slope.npz --workers 2 --max-batch 16 --out $R/gate/slope.json
date -u
$PY experiments/targets.py --workers 2
date -u
$PY experiments/sweeps.py cot --workers 2
$PY experiments/pushes.py phase --workers 2
date -u
$PY experiments/sweeps.py slope-sweep --angles=-25,25,2.5 --workers 2
$PY experiments/sweeps.py velocity --workers 2
date -u
$PY experiments/targets.py --table-only
$PY experiments/report.py
$PY -m mjx_digit.render --policy experiments/policies/slope.npz --terrain slope:13 --seconds 10 --out experiments/media/slope13_trained.mp4 --snapshot experiments/media/slope13_trained.png &
$PY -m mjx_digit.render --policy experiments/policies/slope.npz --terrain slope:25 --ground hfield --seconds 15 --out experiments/media/slope25_trained.mp4 --snapshot experiments/media/slope25_trained.png &
wait
date -u
echo ADOPT_DONE
