# Held-out pushes (not the target's 4 s, not its seed): 120 N, 0.1 s, left (90) and right (270), walking in
# place, at 3.0 / 3.5 / 4.5 / 5.0 s, 16 x 10 s, --seed 1, native MuJoCo; one JSON line per cell.
#   bash experiments/results/retrain_s31/validate_pushes.sh POLICY.npz OUT.jsonl
cd "$(git rev-parse --show-toplevel)"
P=${1:?policy}; O=${2:?out.jsonl}
for d in 90 270; do for t in 3.0 3.5 4.5 5.0; do
  .venv/bin/python -m mjx_digit.evaluate --policy "$P" --backend mujoco --workers 2 --json --seed 1 --terrain flat --speed 0 \
    --seconds 10 --episodes 16 --push 120,0.1,$d,$t 2>/dev/null | python3 -c "import json,sys; s=json.load(sys.stdin)['summary']; print(json.dumps({'direction': $d, 'at_s': $t, 'success': s['success_rate']}))" >> "$O"
done; done
