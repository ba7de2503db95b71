"""Step-up sequences (step before, the step-up, the step after): walked episodes vs the runaway's onset step-up
(the first step-up in the last 2 s of a runaway fall after which v_start of the next step > 0.45)."""
import csv, numpy as np
R = list(csv.DictReader(open('/tmp/trace41/steps.csv')))
cols = ["dur","tau_td","v_start","dv_grf","imp_st","imp_sw","flight","l","xs","land_tgt","td_toe_rel_hip","hip_x_rel_foot_td","hip_x_rel_foot_lo","st_h","st_h_end","sat_kn_frac","tq_hp","pitch","evx","toe_gap","heel_over","slide"]
by = {}
for (s, e) in sorted({(r['seed'], r['ep']) for r in R}):
    rs = [r for r in R if r['seed']==s and r['ep']==e]
    kind = rs[0]['kind']
    for i in range(1, len(rs)-1):
        if rs[i]['stepup'] != '1': continue
        if kind == 'walked' and float(rs[i]['t0']) > 3:
            by.setdefault('walked', []).append(rs[i-1:i+2])
        if kind == 'runaway' and -2.2 <= float(rs[i]['t_end_rel']) and float(rs[i+1]['v_start']) > 0.45 and float(rs[i]['v_start']) < 0.7:
            if e in [x[0] for x in by.get('onset_ids', []) if x[1]==s]: continue
            by.setdefault('onset_ids', []).append((e, s))
            by.setdefault('runaway onset', []).append(rs[i-1:i+2])
print('n sequences:', {k: len(v) for k, v in by.items() if k!='onset_ids'})
for c in cols:
    line = "%-18s" % c
    for k in ('walked', 'runaway onset'):
        for j in range(3):
            x = np.array([float(seq[j][c]) for seq in by[k]])
            line += "%9.3f" % np.median(x)
        line += "   |"
    print(line)
print("columns: walked (before, step-up, after) | runaway onset (before, step-up, after); medians")
# fraction of walked step-ups whose previous step has flight>0.1 or hip_rel_foot_lo>0.3
for k in ('walked', 'runaway onset'):
    pf = np.array([float(s[0]['flight']) > 0.1 for s in by[k]]); ph = np.array([float(s[0]['hip_x_rel_foot_lo']) > 0.3 for s in by[k]])
    dv = np.array([float(s[1]['dv_grf']) for s in by[k]])
    print(k, 'prev flight>0.1: %.2f  prev hip-foot at lift-off>0.3: %.2f  step-up dv>0.2: %.2f' % (pf.mean(), ph.mean(), (dv > 0.2).mean()))
