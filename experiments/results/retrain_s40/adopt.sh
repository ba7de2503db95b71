#!/usr/bin/env bash
# session 40: every folder with pi_stair in it, rerun with session 40's pi_stair (native, this CPU)
set -x
cd /work/main
PY=.venv/bin/python
R=experiments/results
D=runs/s40/adopt
mkdir -p $D
date -u
# at_target: the previous pi_stair's entries to previous_stair_policy.json (its entries before that under "history")
$PY - <<'PYEOF'
import json
at = json.load(open("experiments/results/at_target/results.json"))
prev = json.load(open("experiments/results/at_target/previous_stair_policy.json"))
old = [e for e in at["entries"] if e["policy"] == "stair"]
new_prev = {"experiment": "at_target",
            "note": "entries of the pi_stair committed until 2026-12-24 (git: experiments/policies/stair.npz at commit e0486ea, session 28's retrain), replaced by session 40's retrain under the soft landing",
            "entries": old, "history": [{"note": prev.get("note"), "entries": prev["entries"]}] + prev.get("history", [])}
json.dump(new_prev, open("experiments/results/at_target/previous_stair_policy.json", "w"), indent=1)
PYEOF
$PY experiments/at_target.py --policy stair --kind stair_up --value 0.15 --seeds 0,1,2,3,4,5 --workers 2
$PY experiments/at_target.py --policy stair --kind stair_down --value -0.15 --seeds 0,1,2,3,4,5,6,7 --workers 2
date -u
$PY experiments/robustness.py --policies stair --workers 2 --out $D/rob
$PY experiments/robustness.py --policies stair --merge-into $R/robustness --merge-from $D/rob
date -u
mkdir -p $D/lim_old
$PY - <<'PYEOF'
import json
d = json.load(open("experiments/results/limits/results.json"))
d["policies"].pop("stair")
json.dump(d, open("runs/s40/adopt/lim_old/results.json", "w"), indent=1)
PYEOF
$PY experiments/limits.py --policies stair --kinds stair_up,stair_down --workers 2 --out $D/lim_stair
$PY experiments/limits.py --merge $D/lim_old $D/lim_stair --out $R/limits
date -u
$PY -m mjx_digit.gate experiments/policies/stair.npz --workers 2 --max-batch 16 --out $R/gate/stair.json
date -u
$PY experiments/stair_bands.py --workers 2
$PY experiments/pushes.py stair-actions --workers 2
date -u
$PY experiments/sweeps.py cot --workers 2
$PY experiments/sweeps.py velocity --workers 2
date -u
$PY experiments/targets.py --workers 2
$PY experiments/report.py
date -u
echo ADOPT_DONE
