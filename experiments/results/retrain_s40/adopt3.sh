#!/usr/bin/env bash
# NOTE (session 40): as run, the lim_old block below wrote runs/s40/adopt/lim_old (its path is fixed in the
# heredoc), so the merge line failed and was run by hand: limits.py --merge runs/s40/adopt/lim_old
# runs/s40/adopt3/lim_stair --out experiments/results/limits (that lim_old: limits/ of c8dd6f0 without stair).
# session 40: every folder with pi_stair in it, rerun with session 40's pi_stair (native, this CPU)
set -x
cd /work/main
PY=.venv/bin/python
R=experiments/results
D=runs/s40/adopt3
mkdir -p $D
date -u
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
echo ADOPT3A_DONE
$PY experiments/pushes.py phase --workers 2
$PY experiments/targets.py --table-only
$PY experiments/report.py
$PY -m mjx_digit.render --policy experiments/policies/stair.npz --terrain stairs:0.4,0.085 --seconds 10 --out experiments/media/stair_trained.mp4 --snapshot experiments/media/stair_trained.png &
$PY -m mjx_digit.render --policy experiments/policies/stair.npz --terrain slope:22 --seconds 15 --out experiments/media/stair_policy_slope22.mp4 --snapshot experiments/media/stair_policy_slope22.png &
wait
date -u
echo ADOPT3_DONE
