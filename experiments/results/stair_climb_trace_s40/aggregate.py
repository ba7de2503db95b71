"""Aggregate tables over trace.py outputs.  usage: aggregate.py GROUND:FILE ..."""
import os
import sys
import numpy as np
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from analyze import episodes, analyse, window_stats, fall_cause, riser_x, tread, DT, H

W = int(1.0 / DT)
for arg in sys.argv[1:]:
    g, path = arg.split(":")
    rows, tdup, passes, win_f, win_ok, pre = [], [], [], [], [], []
    print(f"\n### {g} {path}")
    print("ep | fell | t_fall s | cause | risers climbed (rear foot tread) | max tread stepped | x m | v(-1..-0.3 s) | vx max | |yaw| max | torso pitch min/max | swing-riser contacts (steps) last 1 s | last step-up TD: heel rel edge, toe gap, foot pitch")
    for e, o in episodes(path):
        a = analyse(o); i = a["info"]; n = i["n"]
        # step-up touchdowns: tread higher than that foot's previous touchdown
        last = {0: 0, 1: 0}
        ups = []
        for d in a["tds"]:
            if d["k"] > last[d["f"]]:
                ups.append(d)
            last[d["f"]] = d["k"]
        for d in ups:
            d["ep"] = e; d["pre_fall"] = i["fell"] and d["t"] >= n - W; d["fell_ep"] = i["fell"]
        tdup += ups
        for p in a["passes"]:
            p["ep"] = e; p["pre_fall"] = i["fell"] and p["t"] >= n - W; p["fell_ep"] = i["fell"]
        passes += a["passes"]
        w = window_stats(a, n - W, n)
        wv = window_stats(a, n - W, n - int(0.3 / DT))
        lu = [d for d in ups if d["t"] < n]
        lu = lu[-1] if lu else None
        if i["fell"]:
            win_f.append(dict(e=e, **w, v7=wv["v"]))
        else:  # sliding 1 s windows of successful episodes, t > 3 s
            for t0 in range(375, n - W, W):
                win_ok.append(window_stats(a, t0, t0 + W) | {"v7": window_stats(a, t0, t0 + int(0.7 / DT))["v"]})
        print(f"{e} | {int(i['fell'])} | {i['t_end']:.2f} | {fall_cause(a)} | {i['k_rear']} | {i['k_max_td']} | {i['x_end']:.2f} | "
              f"{wv['v']:.2f} | {w['vmax']:.2f} | {w['yaw_absmax']:.0f} | {w['pitch_min']:.0f}/{w['pitch_max']:.0f} | {w['rc_swing']} | "
              + (f"{lu['heel_rel']:+.3f}, {lu['toe_gap']:+.3f}, {lu['pitch']:+.0f} (t {(lu['t']+1)*DT:.2f})" if lu else "-"))
    # aggregates
    fe = [r for r in win_f]
    print(f"falls {len(fe)}; fall windows: swing-foot riser contact in last 1 s: {sum(r['rc_swing']>0 for r in fe)}/{len(fe)};"
          f" median v(-1..-0.3) {np.median([r['v7'] for r in fe]) if fe else np.nan:.2f}; median vmax {np.median([r['vmax'] for r in fe]) if fe else np.nan:.2f};"
          f" median |yaw|max {np.median([r['yaw_absmax'] for r in fe]) if fe else np.nan:.0f}")
    print(f"success 1-s windows (t>3 s): {len(win_ok)}; with swing-riser contact {np.mean([r['rc_swing']>0 for r in win_ok]):.2f}; "
          f"median v {np.median([r['v7'] for r in win_ok]):.2f}; 90th pct v {np.percentile([r['v7'] for r in win_ok],90):.2f}; "
          f"median vmax {np.median([r['vmax'] for r in win_ok]):.2f}; median |yaw|max {np.median([r['yaw_absmax'] for r in win_ok]):.0f}")
    for label, sel in (("all step-ups", lambda d: True), ("in fall eps", lambda d: d["fell_ep"]),
                       ("in walked eps", lambda d: not d["fell_ep"]), ("last 1 s before falls", lambda d: d["pre_fall"])):
        ds = [d for d in tdup if sel(d)]
        if not ds: continue
        hr = np.array([d["heel_rel"] for d in ds]); tg = np.array([d["toe_gap"] for d in ds]); pf = np.array([d["pitch"] for d in ds])
        print(f"step-up TDs {label}: n {len(ds)}; heel rel edge median {np.median(hr):+.3f} m, frac heel behind edge >2 cm {np.mean(hr<-0.02):.2f}, >5 cm {np.mean(hr<-0.05):.2f};"
              f" toe gap to next riser <1 cm {np.mean(tg<0.01):.2f}; foot pitch median {np.median(pf):+.1f} deg, |pitch|>10 {np.mean(np.abs(pf)>10):.2f}")
    for label, sel in (("all", lambda p: True), ("walked eps", lambda p: not p["fell_ep"]), ("fall eps", lambda p: p["fell_ep"]), ("last 1 s before falls", lambda p: p["pre_fall"])):
        ps = [p for p in passes if sel(p) and p["air"]]
        if not ps: continue
        c = np.array([p["clear"] for p in ps])
        print(f"airborne toe crossings of an edge, {label}: n {len(ps)}; clearance median {np.median(c):+.3f} m, 10th pct {np.percentile(c,10):+.3f}, frac <0 {np.mean(c<0):.2f}, <2 cm {np.mean(c<0.02):.2f}")
