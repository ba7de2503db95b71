"""Flight phases (both feet < 20 N of contact force for >= 4 control steps = 32 ms), stance-leg height (pelvis z
minus the loaded foot's lowest point), and speed onset.  usage: flight.py GROUND:FILE ..."""
import os
import sys
import numpy as np
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from analyze import episodes, analyse, DT
W = 125
for arg in sys.argv[1:]:
    g, path = arg.split(":")
    fl_ok, T_ok, fl_f, nf, pre_fl, sh_ok, sh_f, run = 0, 0.0, 0, 0, 0, [], [], 0
    for e, o in episodes(path):
        a = analyse(o); n = a["info"]["n"]; fell = a["info"]["fell"]
        air = (a["fn"] < 20).all(1)
        starts = []
        c = 0
        for t in range(n):
            c = c + 1 if air[t] else 0
            if c == 4: starts.append(t - 3)
        loaded = a["fn"] > 200
        sh = [a["pos"][t, 2] - a["low"][t][loaded[t]].min() for t in range(n) if loaded[t].any()]
        if fell:
            nf += 1
            pre_fl += any(s >= n - int(1.5 / DT) for s in starts)
            fl_f += sum(s >= n - W for s in starts)
            v = (a["pos"][n - 1 - int(0.3/DT), 0] - a["pos"][n - W, 0]) / (0.7)
            run += v > 0.45
            sh_f += sh[-W:]
        else:
            fl_ok += len(starts); T_ok += n * DT; sh_ok += sh[375:]
    print(f"{g} {path.split('/')[-1]}: flights per 10 s in walked eps {10*fl_ok/max(T_ok,1e-9):.2f}; falls {nf}, runaway (v>0.45 m/s over -1..-0.3 s) {run};"
          f" falls with a flight in last 1.5 s {pre_fl}; flights in last 1 s of falls {fl_f} ({10*fl_f/max(nf,1):.1f} per 10 s);"
          f" stance height median walked {np.median(sh_ok):.3f} m, last 1 s of falls {np.median(sh_f) if sh_f else np.nan:.3f} m")
