"""Per-step time course of the last 3.5 s of each runaway fall (from steps.csv)."""
import csv, numpy as np
R = list(csv.DictReader(open('/tmp/trace41/steps.csv')))
cols = ["t_end_rel","dur","tau_td","stepup","toe_gap","heel_over","v_start","dv_grf","imp_st","imp_sw","flight","l","xs","land_tgt","td_toe_rel_hip","hip_x_rel_foot_td","hip_x_rel_foot_lo","st_h","pitch","evx","sat_kn_frac"]
eps = sorted({(r['seed'], r['ep']) for r in R if r['kind']=='runaway'})
for s,e in eps:
    rs = [r for r in R if r['seed']==s and r['ep']==e and float(r['t_end_rel'])>=-3.5]
    print(f"--- seed {s} ep {e}")
    print(" ".join("%7s"%c[:7] for c in cols))
    for r in rs:
        print(" ".join("%7.3f"%float(r[c]) if c not in ('stepup',) else "%7s"%r[c] for c in cols))
