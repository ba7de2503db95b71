cd "$(git rev-parse --show-toplevel)"
P=experiments/results/baselines/policies/ars.npz
ev() { .venv/bin/python -m mjx_digit.evaluate --policy $P --backend mujoco --workers 2 --json "$@" 2>/dev/null | python3 -c "import json,sys; d=json.load(sys.stdin); s=d['summary']; print(json.dumps({'args': sys.argv[1:], 'success': s['success_rate'], 'bands': s.get('in_band_frac')}))" "$@"; }
ev --terrain train:slope --seconds 20 --episodes 16
for d in 0 90 270; do ev --terrain flat --speed 0 --seconds 10 --episodes 16 --push 120,0.1,$d,4; done
for t in slope:13 slope:-13 varying:10,-10,5,-5; do
 for s in mass=0.85 mass=1.15 friction=0.5 friction=1.2 delay_ms=5 mass=1.15,friction=0.5,delay_ms=5 torque_speed=1,toe_coupling=1 contact_s=0.005 torque_speed=1,toe_coupling=1,contact_s=0.005,delay_ms=3; do
  ev --terrain $t --seconds 20 --episodes 16 --dynamics $s
 done
done
