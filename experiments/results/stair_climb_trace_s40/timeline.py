"""Print the last S seconds of an episode, every k-th control step.  usage: timeline.py FILE EP [S] [k]"""
import os
import sys
import numpy as np
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from analyze import episodes, analyse, tread, riser_x, DT, H
path, ep = sys.argv[1], int(sys.argv[2])
S = float(sys.argv[3]) if len(sys.argv) > 3 else 1.5
k = int(sys.argv[4]) if len(sys.argv) > 4 else 3
for e, o in episodes(path):
    if e != ep: continue
    a = analyse(o); n = a["info"]["n"]
    rc_t, rc_f, rc_sw, rcc = a["rc"]
    print(a["info"])
    for t in range(max(0, n - int(S / DT)), n, k):
        s = f"{(t+1)*DT:6.3f} x {a['pos'][t,0]:.3f} vx {a['vx'][t]:5.2f} h {a['height'][t]:.2f} p {np.degrees(a['rpy'][t,1]):5.1f} y {np.degrees(a['rpy'][t,2]):6.1f} sw {'LR'[a['swing'][t]]} |"
        for f in range(2):
            kk = tread(0.5*(a['toe'][t,f]+a['heel'][t,f]))
            rr = set()
            for tt in range(t, min(t+k, n)):
                sel = (rc_t == tt) & (rc_f == f)
                if sel.any(): rr.add(f"R{int(rcc[sel][0,7]/H+1)}@{rcc[sel][:,5].mean():.2f}n{rcc[sel][:,4].mean():+.1f}")
            s += f" {'LR'[f]} k{kk} h{a['heel'][t,f]-riser_x(kk):+.2f} t{riser_x(kk+1)-a['toe'][t,f]:+.2f} z{a['low'][t,f]-kk*H:+.3f} pf{a['pitch'][t,f]:+4.0f} F{a['fn'][t,f]:4.0f} {','.join(rr)} |"
        print(s)
