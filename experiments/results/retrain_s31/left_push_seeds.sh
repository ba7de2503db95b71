# The target's left push (120 N, 0.1 s, 90 deg, at 4 s, walking in place, 16 x 10 s) on four seeds instead of
# one, for the candidate and the committed pi_command; one JSON line per (policy, seed).
#   bash experiments/results/retrain_s31/left_push_seeds.sh OUT.jsonl CANDIDATE.npz COMMITTED.npz
cd "$(git rev-parse --show-toplevel)"
O=${1:?out.jsonl}; shift
for P in "$@"; do for s in 0 1 2 3; do
  .venv/bin/python -m mjx_digit.evaluate --policy "$P" --terrain flat --speed 0 --seconds 10 --episodes 16 --seed $s \
    --push 120,0.1,90,4 --backend mujoco --workers 2 --json 2>/dev/null | python3 -c "import json,sys; s=json.load(sys.stdin)['summary']; print(json.dumps({'policy': '$P', 'seed': $s, 'success': s['success_rate']}))" >> "$O"
done; done
