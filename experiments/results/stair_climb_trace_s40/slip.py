"""Stance slips: a foot carrying > 300 N whose centre moves horizontally faster than 0.3 m/s (onsets, >= 3 control
steps apart); where the foot was (heel rel. the edge behind it, toe gap to the riser ahead), direction.  usage: slip.py G:FILE ..."""
import os
import sys
import numpy as np
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from analyze import episodes, analyse, tread, riser_x, DT
W = 125
for arg in sys.argv[1:]:
    g, path = arg.split(":")
    ok_n, ok_T, f_n, nf, pre, back, over, toe, allsl = 0, 0.0, 0, 0, 0, 0, 0, 0, 0
    for e, o in episodes(path):
        a = analyse(o); n = a["info"]["n"]; fell = a["info"]["fell"]
        sp = np.linalg.norm(a["fvel"][:, :, :2], axis=-1)
        s = (a["fn"] > 300) & (sp > 0.3)
        ons = [(t, f) for f in range(2) for t in range(n) if s[t, f] and not s[max(0, t - 3):t, f].any()]
        for t, f in ons:
            allsl += 1
            back += a["fvel"][t, f, 0] < 0
            ctr = 0.5 * (a["toe"][t, f] + a["heel"][t, f]); k = int(tread(ctr))
            over += k >= 1 and a["heel"][t, f] < riser_x(k) - 0.02
            toe += riser_x(k + 1) - a["toe"][t, f] < 0.01
        if fell:
            nf += 1; f_n += sum(t >= n - W for t, _ in ons); pre += any(t >= n - W for t, _ in ons)
        else:
            ok_n += len(ons); ok_T += n * DT
    print(f"{g} {path.split('/')[-1]}: slip onsets per 10 s walked eps {10*ok_n/max(ok_T,1e-9):.2f}; falls {nf} with a slip in last 1 s {pre}"
          f" ({10*f_n/max(nf,1):.1f} per 10 s); of all {allsl} slips: backward {back/allsl:.2f}, heel >2 cm over edge {over/allsl:.2f}, toe at riser ahead {toe/allsl:.2f}")
