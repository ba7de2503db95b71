#!/usr/bin/env bash
# The grids of this folder (session 46). Run from the repository root: bash experiments/results/outer_foot/run.sh
# (the clip at 0.4 is the committed controller's since session 46: screen.py then evaluates the committed file)
set -euo pipefail
PY=${PY:-.venv/bin/python}
S=experiments/results/outer_foot/screen.py
H='(0.40,0.35,0.25,Y,0.06)'
cell() { TASK=$1 SETS="action_high=${H/Y/$2}" $PY $S $3 $4 16 ${5:-0} experiments/policies/$1.npz | tail -1; }
for dyn in timestep_ms=0.5,contact_s=0.005 timestep_ms=4; do for y in 0.30 0.35 0.40 0.50; do
  for p in 175,0.1,90,4 200,0.1,90,4 175,0.1,270,4 200,0.1,270,4; do cell command $y $p $dyn; done; done; done
for task in slope stair; do for dyn in timestep_ms=4 timestep_ms=0.5,contact_s=0.005; do for y in 0.30 0.40; do
  for p in 175,0.1,90,4 200,0.1,90,4 175,0.1,270,4 200,0.1,270,4; do cell $task $y $p $dyn; done; done; done; done
cell command 0.30 200,0.1,90,4 timestep_ms=0.5,contact_s=0.005 1; cell command 0.40 200,0.1,90,4 timestep_ms=0.5,contact_s=0.005 1
cell slope 0.30 175,0.1,270,4 timestep_ms=4 1; cell slope 0.40 175,0.1,270,4 timestep_ms=4 1
