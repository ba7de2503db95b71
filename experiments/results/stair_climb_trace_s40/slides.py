"""Slide-back events: a foot that touched down on tread k and whose centre goes back to a lower tread while it
carries load (contact force > 100 N within +-3 control steps).  usage: slides.py GROUND:FILE ..."""
import os
import sys
import numpy as np
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from analyze import episodes, analyse, tread, riser_x, DT, H
for arg in sys.argv[1:]:
    g, path = arg.split(":")
    tot = dict(ev=0, eps_fell=0, fell_with=0, ok_with=0, eps_ok=0, within1=0, ups=0)
    print(f"\n### {g}")
    for e, o in episodes(path):
        a = analyse(o); n = a["info"]["n"]; fell = a["info"]["fell"]
        ctr = 0.5 * (a["toe"] + a["heel"])
        k = tread(ctr)
        ev = []
        for f in range(2):
            for t in range(1, n):
                if k[t, f] < k[t - 1, f]:
                    lo, hi = max(0, t - 3), min(n, t + 4)
                    if a["fn"][lo:hi, f].max() > 100:
                        ev.append((t, f, int(k[t - 1, f])))
        ups = sum(1 for f in range(2) for t in range(1, n) if k[t, f] > k[t-1, f])
        tot["ev"] += len(ev); tot["ups"] += ups
        if fell:
            tot["eps_fell"] += 1; tot["fell_with"] += bool(ev); tot["within1"] += any(t >= n - 125 for t, _, _ in ev)
        else:
            tot["eps_ok"] += 1; tot["ok_with"] += bool(ev)
        print(f"ep {e} fell {int(fell)} t_end {n*DT:.2f} ups {ups} slide-backs {len(ev)}: " +
              ", ".join(f"{(t+1)*DT:.2f}s {'LR'[f]} off tread {kk} (vx 0.5s later {a['vx'][min(n-1,t+62)]:.2f})" for t, f, kk in ev))
    print(tot)
