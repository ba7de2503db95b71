#!/usr/bin/env bash
# session 44: native screen (box ground, 16 x 20 s per cell) of gpu1.sh's exports beside the committed pi_stair:
# the 15 cm climb (seeds 0-3), 8.5 cm up at friction 0.5 (seeds 0-1), the 15 cm descent (seed 0).
# usage: screen.sh OUT.jsonl POLICY...   (one JSON line per policy and cell, appended)
set -u
out=$1; shift
for p in "$@"; do
  for cell in "stairs:0.4,0.15 0" "stairs:0.4,0.15 1" "stairs:0.4,0.15 2" "stairs:0.4,0.15 3" \
              "stairs:0.4,0.085 0 friction=0.5" "stairs:0.4,0.085 1 friction=0.5" "stairs:0.4,-0.15 0"; do
    set -- $cell
    dyn=${3:+--dynamics $3}
    r=$(.venv/bin/python -m mjx_digit.evaluate --policy "$p" --terrain "$1" --seconds 20 --episodes 16 --backend mujoco \
        --workers 2 --json --seed "$2" $dyn 2>/dev/null | python3 -c 'import json,sys; d=json.load(sys.stdin); print(d["summary"]["success_rate"])')
    echo "{\"policy\": \"$p\", \"terrain\": \"$1\", \"seed\": $2, \"dynamics\": \"${3:-}\", \"success\": $r}" >> "$out"
  done
done
