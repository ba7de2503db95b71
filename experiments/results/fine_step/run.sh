#!/usr/bin/env bash
# The targets' cells at the 0.5 ms step of Digit's motor loop, natively (session 45, 2026-12-25): the cells of
# at_target/ on the same seeds, under the step alone and with the public Digit model's 0.005 s contact (which
# the model's 4 ms step cannot simulate: MuJoCo takes it as 0.008 s, the model's own), and the thinnest
# robustness cell (the 8.5 cm climb at friction 0.5) at both steps. Run from the repository root:
#   bash experiments/results/fine_step/run.sh [WORKERS]
set -euo pipefail
W=${1:-2}
OUT=experiments/results/fine_step
PY=${PY:-.venv/bin/python}
for dyn in timestep_ms=0.5 timestep_ms=0.5,contact_s=0.005; do
  $PY experiments/at_target.py --policy stair --kind stair_up --value 0.15 --seeds 0,1,2,3 --dynamics $dyn --workers $W --out $OUT
  $PY experiments/at_target.py --policy stair --kind stair_down --value -0.15 --seeds 0,1,2,3 --dynamics $dyn --workers $W --out $OUT
  $PY experiments/at_target.py --policy slope --kind incline --value 25 --seeds 0,1 --dynamics $dyn --workers $W --out $OUT
  $PY experiments/at_target.py --policy slope --kind decline --value -20 --seeds 0,1 --dynamics $dyn --workers $W --out $OUT
  $PY experiments/at_target.py --policy command --kind forward --value 0.5 --seeds 0,1 --dynamics $dyn --workers $W --out $OUT
done
for dyn in friction=0.5 friction=0.5,timestep_ms=0.5 friction=0.5,timestep_ms=0.5,contact_s=0.005; do
  $PY experiments/at_target.py --policy stair --kind stair_up --value 0.085 --seeds 0,1,2,3 --dynamics $dyn --workers $W --out $OUT
done
# the model's 4 ms beside the -20 deg cell (at_target/ has none; its other cells are at_target/'s, same seeds)
$PY experiments/at_target.py --policy slope --kind decline --value -20 --seeds 0,1 --workers $W --out $OUT
# the cost: native robot-seconds per second, one process
for dyn in "" timestep_ms=0.5 timestep_ms=0.5,contact_s=0.005; do
  $PY experiments/bench_native.py 1 --task stair --episodes 2 --seconds 20 ${dyn:+--dynamics $dyn}
done
# the sim-to-sim gate's episodes (gate/: 32 x 20 s of the training set, seed 0) at 0.5 ms with the 0.005 s contact
for t in slope stair command; do
  ter=train:$t; [ $t = command ] && ter=flat
  $PY -m mjx_digit.evaluate --policy experiments/policies/$t.npz --terrain $ter --seconds 20 --episodes 32 --backend mujoco \
    --workers $W --json --dynamics timestep_ms=0.5,contact_s=0.005 > $OUT/gate_$t.json
done
# the targets' push rows (120 N, 0.1 s at 4 s, walking in place, 16 x 10 s) at 0.5 ms with the 0.005 s contact
# (collected into pushes.json), then stronger side pushes at both steps (push_strength.json, its "command")
for t in slope stair command; do for d in 0 90 270; do
  $PY -m mjx_digit.evaluate --policy experiments/policies/$t.npz --terrain flat --speed 0 --seconds 10 --episodes 16 \
    --push 120,0.1,$d,4 --backend mujoco --workers $W --json --dynamics timestep_ms=0.5,contact_s=0.005
done; done
