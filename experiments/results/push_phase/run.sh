# Push recovery against the push's time (issue 15's push row measures one time, 4 s): each committed policy
# walking in place, 120 N for 0.1 s to the left (90 deg) and to the right (270 deg), the push at 3.0, 3.1, ...,
# 3.9 s (about two steps of 0.44-0.46 s: every phase of a stride), 16 x 10 s each, native MuJoCo, seed 0.
#   bash experiments/results/push_phase/run.sh            # writes experiments/results/push_phase/results.jsonl
cd "$(git rev-parse --show-toplevel)"
O=experiments/results/push_phase/results.jsonl
rm -f "$O.part"
for P in slope stair command; do for d in 90 270; do for t in 3.0 3.1 3.2 3.3 3.4 3.5 3.6 3.7 3.8 3.9; do
  .venv/bin/python -m mjx_digit.evaluate --policy "experiments/policies/$P.npz" --terrain flat --speed 0 --seconds 10 --episodes 16 \
    --push 120,0.1,$d,$t --backend mujoco --workers 2 --json 2>/dev/null | python3 -c "import json,sys; s=json.load(sys.stdin)['summary']; print(json.dumps({'policy': '$P', 'direction_deg': $d, 'at_s': $t, 'success': s['success_rate']}))" >> "$O.part" || exit 1
done; done; done
mv "$O.part" "$O"
