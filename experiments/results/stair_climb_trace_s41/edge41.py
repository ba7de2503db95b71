"""Toe height vs tread at touchdowns with toe_gap < 0.01 on the same tread (toe at / over the next riser)."""
import numpy as np, csv
R = list(csv.DictReader(open('/tmp/trace41/steps.csv')))
Z = [np.load('/tmp/trace41/tr_s0.npz'), np.load('/tmp/trace41/tr_s1.npz')]
DT=0.008
out = {}
for r in R:
    if r['stepup']=='1' or float(r['toe_gap'])>0.01: continue
    z = Z[int(r['seed'])]; e = int(r['ep'])
    a = int(round(float(r['t0'])/DT)); b = a + int(round(float(r['dur'])/DT))
    sw = z[f'e{e}_gswing']; st = 1-int(sw[a])
    cor = z[f'e{e}_corners'][:, st, 0::2, :]
    x = cor[:, :, 0]; zz = cor[:, :, 2]
    i = np.argmax(x[a]); k = int(np.floor((x[a].mean()-0.5)/0.4))+1 if x[a].mean()>=0.5 else 0
    toe_above = zz[a, i] - 0.15*k  # toe height above its own tread
    grf = z[f'e{e}_grf'][a:b, st]
    kind = r['kind'] if not (r['kind']=='runaway' and float(r['t_end_rel'])<-2.5) else 'runaway_early'
    key = kind if kind!='walked' or float(r['t0'])>3 else 'walked_t<3'
    out.setdefault(key, []).append((float(r['toe_gap']), toe_above, float(r['slide']), float(r['flight']), float(r['hip_x_rel_foot_lo']), float(r['imp_st']), float(r['dv_grf']), float(r['t_end_rel'])))
for k, v in out.items():
    v = np.array(v)
    print(k, 'n', len(v), 'median toe_gap %.3f toe_above_own_tread %.3f slide %.3f flight %.2f hip_rel_foot_lo %.3f imp_st %.1f dv %.3f' % tuple(np.median(v[:, :7], 0)))
    print('   frac toe above 0.15 (on upper tread): %.2f; frac slide<-0.05: %.2f; frac dv>0.1: %.2f' % ((v[:,1]>0.13).mean(), (v[:,2]<-0.05).mean(), (v[:,6]>0.1).mean()))
# rates: such steps per walked step, and per runaway last 2 s
n = {}
for r in R:
    kind = r['kind']; w = (kind=='walked' and float(r['t0'])>3) or (kind=='runaway' and float(r['t_end_rel'])>=-2)
    if not w: continue
    key = kind
    n.setdefault(key, [0, 0]); n[key][0] += 1
    n[key][1] += (r['stepup']=='0' and float(r['toe_gap'])<0.01)
print('steps with stance toe at/over next riser (same tread, toe_gap<1cm):', {k: '%d/%d' % tuple(v[::-1]) for k, v in n.items()})
