"""Step-by-step analysis of trace41 files: runaway falls' last 2 s vs walked stretches.
usage: python analyze41.py tr_s0.npz tr_s1.npz  -> prints tables, writes steps.csv
"""
import sys

import numpy as np

DT, MASS, G = 0.008, 47.926, 9.81
X0, RUN, RISE = 0.5, 0.4, 0.15
LIM = np.array([126.7, 79.2, 216.9, 231.3, 80.0, 25.0])


def tread_of(zbottom):
    return np.maximum(np.round(zbottom / RISE), 0).astype(int)


def tread_x(xc):  # tread under a foot centre x
    return 0 if xc < X0 else int(np.floor((xc - X0) / RUN)) + 1


def edges(k):  # tread k spans [lo, hi)
    lo = -np.inf if k == 0 else X0 + RUN * (k - 1)
    return lo, X0 + RUN * k


def steps_of(z, e, label_fn):
    """Per-step records of episode e (z: npz, keys e{e}_...)."""
    g = lambda k: z[f"e{e}_{k}"]
    n = len(g("live"))
    sw, tau = g("gswing"), g("tau")
    grf, pv, cor, rpy, pos = g("grf"), g("pvel"), g("corners"), g("rpy"), g("pos")
    act, obs, um, ua, sat = g("act"), g("obs"), g("u_mean"), g("u_absmax"), g("sat")
    gvel = g("gvel")
    bot = cor[:, :, 0::2, :]  # bottom corners (sz = -1), (n, 2, 4, 3)
    resets = [t for t in range(1, n) if sw[t] != sw[t - 1]]
    fell = bool(g("fell"))
    out = []
    for a, b in zip(resets[:-1], resets[1:]):
        st = 1 - int(sw[a])  # stance foot during this step (swing 0: left swings, stance right)
        swf = int(sw[a])
        td_foot = int(sw[a - 1])  # the foot that just touched down (= stance of this step)
        sl = slice(a, b)
        Fx = grf[sl, :, 0]
        Fz = grf[sl, :, 2]
        # touchdown geometry of the foot that landed at a (its state at control step a)
        fb = bot[a, td_foot]
        toe, heel, zb = fb[:, 0].max(), fb[:, 0].min(), fb[:, 2].min()
        k = tread_x(fb[:, 0].mean())
        lo, hi = edges(k)
        other = bot[a, 1 - td_foot]
        k_prev = tread_x(other[:, 0].mean())
        # stance heel/toe over the step (stance = td_foot)
        sfb = bot[sl, st]
        s_heel, s_toe = sfb[:, :, 0].min(1), sfb[:, :, 0].max(1)
        foot_c = sfb[:, :, 0].mean(1)
        rec = dict(
            ep=e, fell=fell, t0=a * DT, t_end_rel=(a - (n - 1)) * DT, dur=(b - a) * DT,
            tau_td=float(tau[a - 1]) + 0.02,  # the phase the step that ended at a had reached
            early=float(tau[a - 1]) + 0.02 < 0.98,
            v_start=pv[a, 0], v_end=pv[b - 1, 0], v_mean=pv[sl, 0].mean(),
            imp_st=Fx[:, st].sum() * DT, imp_sw=Fx[:, swf].sum() * DT,
            dv_grf=Fx.sum() * DT / MASS,
            fz_st=Fz[:, st].mean(), fz_sw=Fz[:, swf].mean(),
            flight=float(((Fz < 20).all(1)).mean()),
            sw_loaded=float((Fz[:, swf] > 20).mean()),
            l=act[a, 0], varphi=act[a, 1], xs=act[a, 2], ys=act[a, 3], zs=act[a, 4],
            l_m=np.nanmean(act[sl, 0]), xs_m=np.nanmean(act[sl, 2]), zs_m=np.nanmean(act[sl, 4]),
            evx=obs[a, 8], evx_m=obs[sl, 8].mean(), gvx=gvel[sl, 0].mean(),
            pitch=np.rad2deg(rpy[sl, 1]).mean(), yaw=np.rad2deg(rpy[sl, 2]).mean(),
            st_h=(pos[sl, 2] - sfb[:, :, 2].min(1)).mean(),
            st_h_end=pos[b - 1, 2] - sfb[-1, :, 2].min(),
            hip_x_rel_foot_td=pos[a, 0] - foot_c[0], hip_x_rel_foot_lo=pos[b - 1, 0] - foot_c[-1],
            tq_hp=um[sl, st, 2].mean(), tq_kn=um[sl, st, 3].mean(), tq_tp=um[sl, st, 4].mean(),
            tqmax_hp=ua[sl, st, 2].max(), tqmax_kn=ua[sl, st, 3].max(), tqmax_tp=ua[sl, st, 4].max(),
            sat_st=float(sat[sl, st, :].max()), sat_any=float(sat[sl].max()),
            sat_st_frac=float(sat[sl, st, 2:5].mean()),
            stepup=int(k > k_prev), td_tread=k, toe_gap=hi - toe, heel_over=lo - heel,
            st_heel_over=(lo - s_heel).max(),  # stance heel behind its tread edge (max over step), tread fixed at TD
            td_toe_rel_hip=toe - pos[a, 0],
            sat_kn_frac=float(sat[sl, st, 3].mean()), sat_hp_frac=float(sat[sl, st, 2].mean()),
            sat_tp_frac=float(sat[sl, st, 4].mean()), sat_sw_frac=float(sat[sl, swf, :].max(1).mean()),
            land_tgt=0.006 + act[a, 2] + 0.5 * act[a, 0] * np.cos(act[a, 1]),
            land_tgt_end=0.006 + act[b - 1, 2] + 0.5 * act[b - 1, 0] * np.cos(act[b - 1, 1]),
            slide=sfb[-1, :, 0].mean() - sfb[0, :, 0].mean(),
        )
        out.append(rec)
    return out, fell, n


def main(paths):
    import csv
    allrecs = []
    eps = []
    for pi, p in enumerate(paths):
        z = np.load(p)
        ne = len({k.split("_")[0] for k in z.files})
        for e in range(ne):
            recs, fell, n = steps_of(z, e, None)
            pv = z[f"e{e}_pvel"][:, 0]
            vlast = pv[max(0, n - 125):max(1, n - 37)].mean() if fell else np.nan
            kind = "walked" if not fell else ("runaway" if vlast > 0.45 else "slow")
            for r in recs:
                r["seed"] = pi
                r["kind"] = kind
            allrecs += recs
            eps.append((pi, e, fell, n * DT, vlast, kind, pv[max(0, n - 125):].max()))
    print("episodes: seed ep fell t_end v[-1,-0.3] kind peakv_last1s")
    for x in eps:
        print("  %d %2d %d %5.2f %5.2f %-8s %5.2f" % x)
    keys = list(allrecs[0].keys())
    with open("/tmp/trace41/steps.csv", "w") as f:
        w = csv.DictWriter(f, keys)
        w.writeheader()
        w.writerows(allrecs)
    R = {k: np.array([r[k] for r in allrecs]) for k in keys}
    kind = R["kind"]
    win = {
        "walked (t>3s)": (kind == "walked") & (R["t0"] > 3.0),
        "runaway [-2,-1]s": (kind == "runaway") & (R["t_end_rel"] >= -2.0) & (R["t_end_rel"] < -1.0),
        "runaway [-1,0]s": (kind == "runaway") & (R["t_end_rel"] >= -1.0),
        "slow falls [-2,0]s": (kind == "slow") & (R["t_end_rel"] >= -2.0),
    }
    cols = ["dur", "tau_td", "early", "v_mean", "dv_grf", "imp_st", "imp_sw", "flight", "sw_loaded", "fz_st",
            "l", "varphi", "xs", "ys", "zs", "evx", "gvx", "pitch", "st_h", "st_h_end", "hip_x_rel_foot_td",
            "hip_x_rel_foot_lo", "td_toe_rel_hip",
            "tq_hp", "tq_kn", "tq_tp", "tqmax_hp", "tqmax_kn", "tqmax_tp", "sat_st", "sat_any", "sat_kn_frac", "sat_hp_frac", "sat_tp_frac", "sat_sw_frac", "land_tgt", "land_tgt_end", "stepup", "toe_gap",
            "heel_over", "st_heel_over", "slide"]
    print("\nmedian (mean for fractions/flags) per step;  n steps:", {k: int(v.sum()) for k, v in win.items()})
    print("%-18s" % "quantity" + "".join("%20s" % k for k in win))
    for c in cols:
        vals = []
        for k, msk in win.items():
            x = R[c][msk].astype(float)
            if c in ("early", "flight", "sw_loaded", "sat_st", "sat_any", "sat_kn_frac", "sat_hp_frac", "sat_tp_frac", "sat_sw_frac", "land_tgt", "land_tgt_end", "stepup"):
                vals.append("%20s" % ("%.2f" % np.nanmean(x)))
            else:
                vals.append("%20s" % ("%.3f [%.3f,%.3f]" % (np.nanmedian(x), np.nanpercentile(x, 10), np.nanpercentile(x, 90))))
        print("%-18s" % c + "".join(vals))
    # step-ups only
    print("\nstep-up touchdowns only (td onto a higher tread):")
    for c in ("tau_td", "dur", "toe_gap", "heel_over", "dv_grf", "hip_x_rel_foot_td", "td_toe_rel_hip", "l", "xs"):
        vals = []
        for k, msk in win.items():
            x = R[c][msk & (R["stepup"] == 1)].astype(float)
            vals.append("%20s" % ("%.3f n%d" % (np.nanmedian(x), len(x)) if len(x) else "-"))
        print("%-18s" % c + "".join(vals))
    print("frac toe_gap<0.01 (toe at riser) on step-ups:",
          {k: round(float((R["toe_gap"][m & (R["stepup"] == 1)] < 0.01).mean()), 2) for k, m in win.items()})
    print("frac heel_over>0.05 on step-ups:",
          {k: round(float((R["heel_over"][m & (R["stepup"] == 1)] > 0.05).mean()), 2) for k, m in win.items()})


if __name__ == "__main__":
    main(sys.argv[1:])
