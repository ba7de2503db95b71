#!/usr/bin/env bash
# session 42: every folder with pi_stair in it, rerun with the stair task's climbing lead (climb_lead 0.75, climb_rise (0.08, 0.15);
# the committed matrix recontrolled, experiments/recontrol.py; native, this CPU). Session 40's adopt3.sh with
# its lim_old path fixed and the previous at_target stair entries saved first.
# The first run (D=runs/s42/adopt, climb_rise (0.05, 0.10)) was stopped after the limits: adopt_partial/.
set -x
cd /work/main
PY=.venv/bin/python
R=experiments/results
D=runs/s42/adopt2
mkdir -p $D/lim_old
date -u
D=$D $PY - <<'PYEOF'
import json, os
D = os.environ["D"]
d = json.load(open("experiments/results/at_target/results.json"))
keep = [e for e in d["entries"] if e.get("policy") == "stair"]
json.dump({"note": "at_target entries of pi_stair before session 42's climbing lead", "entries": keep},
          open(f"{D}/at_target_stair_before.json", "w"), indent=1)
d = json.load(open("experiments/results/limits/results.json"))
json.dump(d, open(f"{D}/limits_before.json", "w"), indent=1)
d["policies"].pop("stair")
json.dump(d, open(f"{D}/lim_old/results.json", "w"), indent=1)
PYEOF
$PY experiments/at_target.py --policy stair --kind stair_up --value 0.15 --seeds 0,1,2,3,4,5 --workers 2
$PY experiments/at_target.py --policy stair --kind stair_down --value -0.15 --seeds 0,1,2,3,4,5,6,7 --workers 2
date -u
$PY experiments/robustness.py --policies stair --workers 2 --out $D/rob
$PY experiments/robustness.py --policies stair --merge-into $R/robustness --merge-from $D/rob
date -u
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
echo ADOPT_A_DONE
$PY experiments/pushes.py phase --workers 2
$PY experiments/targets.py --table-only
$PY experiments/report.py
# the three renders were run by hand after (this machine lacked libosmesa6 when the script ran); the 15 cm one
# on the heightfield: the box ground's seed-0 episode falls, and its video shows only the boxes under the feet
$PY -m mjx_digit.render --policy experiments/policies/stair.npz --terrain stairs:0.4,0.085 --seconds 10 --out experiments/media/stair_trained.mp4 --snapshot experiments/media/stair_trained.png &
$PY -m mjx_digit.render --policy experiments/policies/stair.npz --terrain stairs:0.4,0.15 --ground hfield --seconds 15 --out experiments/media/stair15_climb.mp4 --snapshot experiments/media/stair15_climb.png &
$PY -m mjx_digit.render --policy experiments/policies/stair.npz --terrain slope:22 --seconds 15 --out experiments/media/stair_policy_slope22.mp4 --snapshot experiments/media/stair_policy_slope22.png &
wait
date -u
echo ADOPT_DONE
