"""Per-episode and aggregate numbers from trace.py outputs.  usage: python analyze.py tr_*.npz"""
import sys

import numpy as np

DT, X0, L, H = 0.008, 0.5, 0.4, 0.15


def riser_x(k):  # world x of riser k (k >= 1), top at k H
    return X0 + L * (k - 1)


def tread(x):
    x = np.asarray(x, float)
    return np.where(x >= X0, np.floor((x - X0) / L) + 1, 0).astype(int)


def episodes(path):
    z = np.load(path)
    es = sorted({int(k.split("_")[0][1:]) for k in z.files})
    for e in es:
        yield e, {k.split("_", 1)[1]: z[k] for k in z.files if k.startswith(f"e{e}_")}


def analyse(o):
    n = len(o["live"])
    fell = not bool(o["live"][-1])
    C = o["corners"]  # (n, 2, 8, 3)
    con = o["con"]
    toe, heel, low = C[..., 0].max(-1), C[..., 0].min(-1), C[..., 2].min(-1)  # (n, 2)
    centre = C[..., 0].mean(-1)
    order = np.argsort(C[..., 0], axis=-1)  # corners by world x
    srt = np.take_along_axis(C, order[..., None], axis=-2)
    front, rear = srt[..., 4:, :].mean(-2), srt[..., :4, :].mean(-2)
    front_low = srt[..., 4:, 2].min(-1)  # lowest of the 4 front-most corners (toe end)
    pitch = np.degrees(np.arctan2(front[..., 2] - rear[..., 2], np.linalg.norm(front[..., :2] - rear[..., :2], axis=-1)))  # + toe up
    swing = o["swing"].astype(int)
    incontact = np.zeros((n, 2), bool)
    fn = np.zeros((n, 2))
    for row in con:
        if row[8] > 1.0:
            incontact[int(row[0]), int(row[1])] = True
            fn[int(row[0]), int(row[1])] += row[8]
    # riser contacts: contact point strictly between two tread levels (face of a box, hfield ramp)
    pz, px = con[:, 7], con[:, 5]
    frac = pz / H - np.floor(pz / H)
    on_riser = (frac > 0.07) & (frac < 0.93) & (con[:, 8] > 1.0) & (px > X0 - 0.05)  # 1 cm from both levels
    rc_t, rc_f = con[on_riser, 0].astype(int), con[on_riser, 1].astype(int)
    rc_swing = swing[rc_t] == rc_f
    # touchdowns: first control step with contact after >= 5 steps without
    tds = []
    for f in range(2):
        off = 0
        for t in range(n):
            if incontact[t, f]:
                if off >= 5:
                    k = int(tread(centre[t, f]))
                    rows = con[(con[:, 0] == t) & (con[:, 1] == f) & (con[:, 8] > 1.0)]
                    tds.append(dict(t=t, f=f, k=k, heel_rel=heel[t, f] - riser_x(k) if k >= 1 else np.nan,
                                    toe_gap=riser_x(k + 1) - toe[t, f], pitch=pitch[t, f],
                                    cx_rel=rows[:, 5].mean() - riser_x(k) if k >= 1 else np.nan,
                                    dz=low[t, f] - k * H))
                off = 0
            else:
                off += 1
    tds.sort(key=lambda d: d["t"])
    # swing passes over a riser edge: toe x crosses riser x while that foot is airborne
    passes = []
    for f in range(2):
        for t in range(1, n):
            k0, k1 = tread(toe[t - 1, f]), tread(toe[t, f])
            if k1 > k0 and k1 >= 1:
                air = not incontact[t, f]
                passes.append(dict(t=t, f=f, k=int(k1), clear=front_low[t, f] - k1 * H, air=air,
                                   # lowest clearance while the foot straddles the riser (heel behind, toe beyond)
                                   ))
    # straddle clearance: min over steps where heel < x_r < toe of (low - top), airborne only
    px_ = o["pos"][:, 0]
    vx = o["pvel"][:, 0]
    info = dict(n=n, fell=fell, t_end=n * DT, x_end=px_[-1], k_pelvis=int(tread(px_[-1])),
                k_rear=int(tread(centre[-1].min())), k_max_td=max([d["k"] for d in tds] + [0]),
                pitch_end=np.degrees(o["rpy"][-1, 1]), roll_end=np.degrees(o["rpy"][-1, 0]),
                yaw_end=np.degrees(o["rpy"][-1, 2]), height_end=o["height"][-1])
    return dict(info=info, tds=tds, passes=passes, rc=(rc_t, rc_f, rc_swing, con[on_riser]), vx=vx, rpy=o["rpy"],
                toe=toe, heel=heel, low=low, incontact=incontact, swing=swing, fvel=o["fvel"], fn=fn,
                height=o["height"], pos=o["pos"], action=o["action"], pitch=pitch)


def window_stats(a, t0, t1):
    """numbers over control steps [t0, t1)"""
    t0 = max(t0, 0)
    rc_t, rc_f, rc_sw, _ = a["rc"]
    sel = (rc_t >= t0) & (rc_t < t1)
    pos = a["pos"]
    v = (pos[min(t1, len(pos)) - 1, 0] - pos[t0, 0]) / ((min(t1, len(pos)) - 1 - t0) * DT)
    # stance slip: foot in contact with >= 200 N, horizontal speed
    st = a["fn"][t0:t1] > 200
    sp = np.linalg.norm(a["fvel"][t0:t1, :, 0:2], axis=-1)
    slip = sp[st].max() if st.any() else np.nan
    return dict(v=v, vmax=a["vx"][t0:t1].max(), pitch_max=np.degrees(a["rpy"][t0:t1, 1]).max(),
                pitch_min=np.degrees(a["rpy"][t0:t1, 1]).min(), yaw_absmax=np.degrees(np.abs(a["rpy"][t0:t1, 2])).max(),
                rc_swing=int(len(np.unique(rc_t[sel & rc_sw]))), rc_stance=int(len(np.unique(rc_t[sel & ~rc_sw]))),
                slip=slip, hmin=a["height"][t0:t1].min())


if __name__ == "__main__":
    for path in sys.argv[1:]:
        print(f"== {path}")
        for e, o in episodes(path):
            a = analyse(o)
            i = a["info"]
            n = i["n"]
            w = window_stats(a, n - 125, n)
            print(f"ep {e:2d} fell {int(i['fell'])} t {i['t_end']:5.2f} x {i['x_end']:.2f} kpel {i['k_pelvis']} "
                  f"krear {i['k_rear']} ktd {i['k_max_td']} pitch {i['pitch_end']:6.1f} roll {i['roll_end']:6.1f} "
                  f"yaw {i['yaw_end']:6.1f} h {i['height_end']:.2f} | last1s v {w['v']:.2f} vmax {w['vmax']:.2f} "
                  f"rcSw {w['rc_swing']} rcSt {w['rc_stance']} slip {w['slip']:.2f}")


def fall_cause(a):
    i = a["info"]
    if not i["fell"]:
        return "-"
    if i["height_end"] < 0.6:
        return "height"
    return "tilt"
