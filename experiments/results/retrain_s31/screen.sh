# Screen a pi_command candidate against issue 15's pi_command rows (native MuJoCo, 16 episodes per line):
#   bash experiments/results/retrain_s31/screen.sh POLICY.npz OUTDIR
# OUTDIR/screen.jsonl: one evaluate --json summary per line; OUTDIR/at_target_KIND/: at_target.py's results.
cd "$(git rev-parse --show-toplevel)"
P=${1:?policy}; O=${2:?outdir}; mkdir -p "$O"
ev() { .venv/bin/python -m mjx_digit.evaluate --policy "$P" --backend mujoco --workers 2 --json "$@" 2>/dev/null | python3 -c "import json,sys; d=json.load(sys.stdin); s=d['summary']; print(json.dumps({'args': sys.argv[1:], 'success': s['success_rate'], 'bands': s.get('in_band_frac')}))" "$@" >> "$O/screen.jsonl"; }
at() { .venv/bin/python experiments/at_target.py --policy "$P" --kind "$1" --value "$2" --seeds "$3" --workers 2 --out "$O/at_target_$1" 2>&1 | tail -2 | head -1; }
at forward 0.5 0,1,2,3,4,5,6,7
at sideways 0.2 0,1,2,3
at backward -0.2 0,1
at forward_ramp 0.5 0,1
ev --terrain flat --seconds 20 --episodes 16
for d in 0 90 270; do ev --terrain flat --speed 0 --seconds 10 --episodes 16 --push 120,0.1,$d,4; done
for s in mass=0.85 mass=1.15 friction=0.5 friction=1.2 delay_ms=5 mass=1.15,friction=0.5,delay_ms=5 torque_speed=1,toe_coupling=1 contact_s=0.005 torque_speed=1,toe_coupling=1,contact_s=0.005,delay_ms=3; do
  ev --terrain flat --seconds 20 --episodes 16 --dynamics $s
done
