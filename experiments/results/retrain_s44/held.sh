P=runs/s44/gpu1/state/stair_tall_init_long/policy.npz
for s in 4 5 6 7 8 9 10 11; do
 for p in $P experiments/policies/stair.npz; do
  r=$(.venv/bin/python -m mjx_digit.evaluate --policy $p --terrain stairs:0.4,0.15 --seconds 20 --episodes 16 --backend mujoco --workers 2 --json --seed $s 2>/dev/null | python3 -c 'import json,sys; print(json.load(sys.stdin)["summary"]["success_rate"])')
  echo "{\"policy\": \"$p\", \"terrain\": \"stairs:0.4,0.15\", \"seed\": $s, \"dynamics\": \"\", \"success\": $r}" >> runs/s44/held1.jsonl
 done
done
for s in 2 3 4 5; do for p in $P experiments/policies/stair.npz; do
  r=$(.venv/bin/python -m mjx_digit.evaluate --policy $p --terrain stairs:0.4,0.085 --seconds 20 --episodes 16 --backend mujoco --workers 2 --json --seed $s --dynamics friction=0.5 2>/dev/null | python3 -c 'import json,sys; print(json.load(sys.stdin)["summary"]["success_rate"])')
  echo "{\"policy\": \"$p\", \"terrain\": \"stairs:0.4,0.085\", \"seed\": $s, \"dynamics\": \"friction=0.5\", \"success\": $r}" >> runs/s44/held1.jsonl
done; done
