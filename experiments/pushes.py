"""Experiment 5 of Section V, disturbance rejection: push recovery, the joint phase portrait under a
lateral push, and pi_stair's actions on stairs of the hardware testbed's heights.

Subcommands (each writes under experiments/results/<name>[-quick]/, or --out):

- `recovery`: success rate over push magnitude x direction (0.1 s pushes on the torso at t = 4 s) while
  walking in place (pi_command, v_x^d = 0) and at 0.3 m/s; all magnitude x direction scenarios of one
  condition are one `evaluation.run` call. -> push_recovery/: results.json, results.csv, push_recovery.png
- `phase`: success rate against the push's time, a 120 N 0.1 s push to the front, left and right at ten times
  0.1 s apart (3.0 ... 3.9 s: the event-timed steps last 0.44-0.46 s, so the times cover every phase of a
  stride) while each committed policy walks in place; the share over the stride per direction is issue 15's
  phase-resolved push row (targets.py). One `evaluation.run` call per policy.
  -> push_phase/: results.json, results.csv, push_phase.png
- `portrait`: phase portraits (q vs qdot) of the left hip roll, hip pitch and knee of pi_command walking in
  place, pushed sideways, coloured before / the 2 s after / later; and whether the orbit returned to the
  pre-push limit cycle. -> phase_portrait/: results.json, timeseries[_<backend>].csv, phase_portrait.png
- `stair-actions`: pi_stair's actions over time on stairs 0.4 m deep and 0.04, 0.05, 0.08, -0.04 m high.
  -> stair_actions/: results.json, results.csv, stair_actions.png

Each results.json names the policy it played ("policy"; phase: per label) and, for a policy file, the
file's SHA-256 beside it ("policy_sha256"; phase: each label's "sha256"; None for a hand-tuned policy).

`report(results_root)` renders the three as markdown for the lead's report.
"""

from __future__ import annotations

import math
import pathlib
import sys
import warnings

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import common  # noqa: E402
from mjx_digit import cli_args  # noqa: E402

NAME = "pushes"
RECOVERY, PHASE, PORTRAIT, STAIRS = "push_recovery", "push_phase", "phase_portrait", "stair_actions"
PHASE_TIMES = tuple(round(3.0 + 0.1 * i, 1) for i in range(10))  # s: every phase of a stride
PHASE_DIRECTIONS = (0.0, 90.0, 270.0)  # deg: front, left, right (issue 15: to the side and to the front)
JOINTS = ("hip_roll", "hip_pitch", "knee")  # left leg, model.ACTUATED names
AFTER_S = 2.0  # s: the "during/after" colour window of the portrait
RETURN_TOL = 0.10  # relative orbit distance under which the portrait counts as back on the limit cycle ...
FLOOR_FACTOR = 1.5  # ... or under this multiple of the pre-push cycle-to-cycle distance, if larger


# ---------------------------------------------------------------------------------------------- helpers

def _floats(text: str, what: str, lo: float = -math.inf, hi: float = math.inf) -> list[float]:
    words = [w.strip() for w in str(text).split(",") if w.strip()]
    if not words:
        common.fail(f"--{what}: empty list")
    out = []
    for w in words:
        try:
            v = float(w)
        except ValueError:
            common.fail(f"--{what}: {w!r} is not a number")
        if not math.isfinite(v) or not lo <= v <= hi:
            common.fail(f"--{what}: {w!r} is outside [{lo:g}, {hi:g}]")
        out.append(v)
    if len(set(out)) != len(out):
        common.fail(f"--{what}: repeated values in {text!r}")
    return out


def _positive(v, what: str) -> float:
    if v is None or not math.isfinite(v) or v <= 0:
        common.fail(f"--{what} must be a finite number > 0, got {v}")
    return float(v)


def _policy(name: str | None, task: str) -> str:
    """A task name (slope|stair|command), hand-tuned/stand name or .npz path; the task's policy if None."""
    from mjx_digit import evaluation

    if name is None:
        return common.POLICY[task]
    if name in common.POLICY:
        return common.POLICY[name]
    if name.endswith(".npz"):
        if not pathlib.Path(name).is_file():
            common.fail(f"--policy: no such file {name!r}")
        return name
    if name not in evaluation.POLICIES:
        common.fail(f"--policy: unknown policy {name!r}; expected a task ({'|'.join(common.POLICY)}), "
                    f"one of {', '.join(evaluation.POLICIES)} or a .npz file")
    return name


def _push_spec(spec: str) -> np.ndarray:
    from mjx_digit import disturbance

    try:
        return disturbance.parse_push(spec)
    except disturbance.PushSpecError as e:
        common.fail(str(e))


def _run(policy, scenarios, episodes, seconds, backend, args, log=False):
    from mjx_digit import evaluation

    try:
        return evaluation.run(policy, scenarios, episodes, seconds, backend=backend, seed=args.seed, log=log,
                              workers=max(1, args.workers))
    except (evaluation.EvaluationError, ValueError) as e:
        common.fail(str(e))


def _control_dt(policy: str) -> float:
    from mjx_digit import evaluation

    return float(evaluation.load_policy(policy).ctrl.control_dt)


def _command_line(argv) -> str:
    return "python experiments/pushes.py " + " ".join(argv)


def _fmt(x: float) -> str:
    return f"{x:g}"


# ------------------------------------------------------------------------------------------- recovery

def _recovery_conditions(speeds):
    return [{"name": "in_place" if s == 0 else f"walking_{s:g}mps", "speed_mps": s} for s in speeds]


def recovery(args, argv) -> dict:
    from mjx_digit import evaluation

    mags = _floats(args.magnitudes if args.magnitudes is not None else ("0,100,200" if args.quick else ",".join(str(25 * i) for i in range(9))),
                   "magnitudes", 0.0, 2000.0)
    dirs = _floats(args.directions if args.directions is not None else ("0,90,180,270" if args.quick else ",".join(str(45 * i) for i in range(8))),
                   "directions", -360.0, 360.0)
    speeds = _floats("0,0.3" if args.speeds is None else args.speeds, "speeds", -1.0, 1.0)
    episodes = args.episodes if args.episodes is not None else (1 if args.quick else 16)
    seconds = _positive(args.seconds if args.seconds is not None else (6.0 if args.quick else 10.0), "seconds")
    at = args.push_at if args.push_at is not None else 4.0
    if not (math.isfinite(at) and 0 <= at < seconds):
        common.fail(f"--push-at {at} must lie in [0, --seconds {seconds:g})")
    dur = _positive(args.push_seconds, "push-seconds")
    policy = _policy(args.policy, "command")
    sha256 = common.policy_file_sha256(policy)  # of the file the episodes play
    specs = [[f"{m:g},{dur:g},{d:g},{at:g}" for d in dirs] for m in mags]
    for row in specs:
        for s in row:
            _push_spec(s)
    conditions = _recovery_conditions(speeds)
    dt = _control_dt(policy)
    out = common.out_dir(args, RECOVERY)

    results, rows = {}, []
    for cond in conditions:
        scen = [evaluation.Scenario(terrain="flat", speed=cond["speed_mps"], pushes=(s,)) for row in specs for s in row]
        results[cond["name"]] = {}
        for backend in common.backends(args):
            r = _run(policy, scen, episodes, seconds, backend, args)
            shape = (len(mags), len(dirs))
            succ = np.asarray([s["success_rate"] for s in r.summaries]).reshape(shape)
            fall_t = np.where(r.episodes["success"] > 0.5, np.nan, r.episodes["steps"] * dt)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # cells where no episode fell: NaN
                fall_mean = np.nanmean(fall_t, axis=1) if np.isfinite(fall_t).any() else np.full(len(scen), np.nan)
            fall_mean = np.asarray(fall_mean).reshape(shape)
            dist = np.asarray([s["distance_m_mean"] for s in r.summaries]).reshape(shape)
            results[cond["name"]][backend] = {"success_rate": succ, "fall_time_s_mean": fall_mean,
                                              "distance_m_mean": dist, "wall_s": r.wall_s,
                                              "max_force_all_directions_n": _max_all_dirs(mags, succ)}
            for i, m in enumerate(mags):
                for j, d in enumerate(dirs):
                    rows.append({"condition": cond["name"], "speed_mps": cond["speed_mps"], "backend": backend,
                                 "magnitude_n": m, "direction_deg": d, "success_rate": float(succ[i, j]),
                                 "fall_time_s_mean": float(fall_mean[i, j]), "distance_m_mean": float(dist[i, j]),
                                 "episodes": episodes})
            print(f"{cond['name']} {backend}: success {succ.mean():.2f} overall, {r.wall_s:.1f} s", flush=True)
    doc = {"experiment": RECOVERY, "quick": bool(args.quick), "policy": policy, "policy_sha256": sha256,
           "command": _command_line(argv),
           "magnitudes_n": mags, "directions_deg": dirs, "push_seconds": dur, "push_at_s": at,
           "episodes": episodes, "seconds": seconds, "seed": args.seed, "backends": list(common.backends(args)),
           "conditions": conditions, "results": results}
    common.write_json(out / "results.json", doc)
    common.write_csv(out / "results.csv", rows)
    _recovery_figure(doc, out / "push_recovery.png")
    print(f"wrote {out}")
    return doc


def _max_all_dirs(mags, succ, threshold: float = 1.0):
    """The largest magnitude up to which (every magnitude <= it) every direction succeeded at >= threshold."""
    best = None
    for i in np.argsort(mags):
        if np.all(np.asarray(succ[i]) >= threshold - 1e-9):
            best = float(mags[i])
        else:
            break
    return best


def _recovery_figure(doc, path):
    conds, backs = doc["conditions"], doc["backends"]
    fig, axes = common.figure(len(conds), len(backs), figsize=(4.2 * len(backs) + 0.8, 3.4 * len(conds)), squeeze=False)
    im = None
    for i, c in enumerate(conds):
        for j, b in enumerate(backs):
            ax = axes[i][j]
            g = np.asarray(doc["results"][c["name"]][b]["success_rate"], float)
            im = ax.imshow(g, origin="lower", vmin=0, vmax=1, cmap="RdYlGn", aspect="auto")
            ax.set_xticks(range(len(doc["directions_deg"])), [_fmt(d) for d in doc["directions_deg"]])
            ax.set_yticks(range(len(doc["magnitudes_n"])), [_fmt(m) for m in doc["magnitudes_n"]])
            for (y, x), v in np.ndenumerate(g):
                ax.text(x, y, f"{v:.2f}" if len(doc["directions_deg"]) * len(doc["magnitudes_n"]) <= 80 else "",
                        ha="center", va="center", fontsize=7)
            ax.set_xlabel("push direction (deg; 0 fwd, 90 left)")
            ax.set_ylabel("push force (N)")
            ax.set_title(f"{c['name']} (v={c['speed_mps']:g} m/s), {b}", fontsize=9)
    fig.colorbar(im, ax=[a for row in axes for a in row], label="success rate", shrink=0.8)
    fig.suptitle(f"push recovery: {doc['push_seconds']:g} s pushes at t={doc['push_at_s']:g} s, "
                 f"{doc['episodes']} ep x {doc['seconds']:g} s", fontsize=9)
    common.save_figure(fig, path, tight_layout=False)  # a colorbar over several axes does not mix with tight_layout


# ------------------------------------------------------------------------------------------- phase

def _phase_policies(text: str | None) -> dict[str, str]:
    """{label: policy}: the label is the task name (slope|stair|command) or the file's stem."""
    words = [w.strip() for w in (text or ",".join(common.POLICY)).split(",") if w.strip()]
    if not words:
        common.fail("--policies: empty list")
    out = {}
    for w in words:
        label = w if w in common.POLICY else pathlib.Path(w).stem
        if label in out:
            common.fail(f"--policies: {w!r} is named twice")
        out[label] = _policy(w, "command")
    return out


def phase(args, argv) -> dict:
    from mjx_digit import evaluation

    times = _floats(args.push_times if args.push_times is not None else ("2.0,2.2" if args.quick else ",".join(f"{t:g}" for t in PHASE_TIMES)),
                    "push-times", 0.0, 3600.0)
    dirs = _floats(args.directions if args.directions is not None else ",".join(f"{d:g}" for d in PHASE_DIRECTIONS),
                   "directions", -360.0, 360.0)
    mags = _floats(args.magnitudes if args.magnitudes is not None else "120", "magnitudes", 0.0, 2000.0)
    if len(mags) != 1:
        common.fail(f"--magnitudes: phase pushes with one force, got {len(mags)}")
    episodes = args.episodes if args.episodes is not None else (1 if args.quick else 16)
    seconds = _positive(args.seconds if args.seconds is not None else (4.0 if args.quick else 10.0), "seconds")
    late = [t for t in times if t >= seconds]
    if late:
        common.fail(f"--push-times {', '.join(_fmt(t) for t in late)} must lie before --seconds {seconds:g}")
    dur = _positive(args.push_seconds, "push-seconds")
    policies = _phase_policies(args.policies)
    specs = [(d, t, f"{mags[0]:g},{dur:g},{d:g},{t:g}") for d in dirs for t in times]
    for _, _, spec in specs:
        _push_spec(spec)
    out = common.out_dir(args, PHASE)
    results, rows = {}, []
    for label, policy in policies.items():
        scen = [evaluation.Scenario(terrain="flat", speed=0.0, pushes=(spec,)) for _, _, spec in specs]
        results[label] = {"policy": policy, "sha256": common.policy_file_sha256(policy)}
        for backend in common.backends(args):
            r = _run(policy, scen, episodes, seconds, backend, args)
            succ = np.asarray([s["success_rate"] for s in r.summaries]).reshape(len(dirs), len(times))
            results[label][backend] = {
                "success_rate": succ,  # (directions, times)
                "over_stride": succ.mean(axis=1),  # per direction: a push at a time drawn uniformly over the stride
                "worst_time_s": [times[int(np.argmin(row))] for row in succ], "worst": succ.min(axis=1),
                "wall_s": r.wall_s}
            for (d, t, _), v in zip(specs, succ.ravel()):
                rows.append({"policy": label, "backend": backend, "direction_deg": d, "push_at_s": t,
                             "success_rate": float(v), "episodes": episodes})
            print(f"{label} {backend}: over the stride " + ", ".join(
                f"{_fmt(d)} deg {v:.2f}" for d, v in zip(dirs, succ.mean(axis=1))) + f", {r.wall_s:.1f} s", flush=True)
    doc = {"experiment": PHASE, "quick": bool(args.quick), "command": _command_line(argv), "magnitude_n": mags[0],
           "push_seconds": dur, "directions_deg": dirs, "push_times_s": times, "episodes": episodes, "seconds": seconds,
           "seed": args.seed, "backends": list(common.backends(args)), "results": results}
    common.write_json(out / "results.json", doc)
    common.write_csv(out / "results.csv", rows)
    _phase_figure(doc, out / "push_phase.png")
    print(f"wrote {out}")
    return doc


def _phase_figure(doc, path):
    dirs, backs = doc["directions_deg"], doc["backends"]
    fig, axes = common.figure(len(backs), len(dirs), figsize=(3.6 * len(dirs) + 0.6, 3.4 * len(backs) + 0.5), squeeze=False,
                              sharey=True)
    styles = ({"ls": "--", "marker": "s", "ms": 8}, {"ls": ":", "marker": "o"}, {"ls": "-", "marker": "^"},
              {"ls": "-.", "marker": "v"})
    names = {0.0: "front", 90.0: "left", 270.0: "right", 180.0: "back"}
    for i, b in enumerate(backs):
        for j, d in enumerate(dirs):
            ax = axes[i][j]
            shares = []
            for k, (label, res) in enumerate(doc["results"].items()):
                ax.plot(doc["push_times_s"], np.asarray(res[b]["success_rate"], float)[j], label=label,
                        **styles[k % len(styles)])
                shares.append(f"{label} {res[b]['over_stride'][j]:.2f}")
            ax.axhline(0.8, color="grey", lw=0.8, ls="--")
            ax.set_ylim(-0.05, 1.05)
            ax.set_title(f"{_fmt(d)} deg {names.get(d % 360, '')}, {b}\nover the stride: {', '.join(shares)}", fontsize=8)
            ax.set_xlabel("push at (s)")
        axes[i][0].set_ylabel(f"recovered ({doc['episodes']} x {doc['seconds']:g} s)")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8)
    fig.suptitle(f"{doc['magnitude_n']:g} N, {doc['push_seconds']:g} s pushes while walking in place, against the push's time",
                 fontsize=9)
    fig.tight_layout(rect=(0, 0.08, 1, 1))  # the space for the figure legend, which save_figure's own layout would undo
    common.save_figure(fig, path, tight_layout=False)


# ------------------------------------------------------------------------------------------- portrait

def _cycles(swing, live):
    """Indices where a gait cycle starts (the left leg begins a swing), over live steps."""
    sw = np.asarray(swing)
    idx = np.nonzero((sw[1:] == 0) & (sw[:-1] == 1) & np.asarray(live)[1:])[0] + 1
    return idx


def orbit_distance(z_ref, z_test, scale):
    """Mean over z_test's points of the distance to the nearest z_ref point, coordinates divided by scale
    (the reference orbit's range per coordinate): 0 on the reference orbit, ~1 an orbit's size away."""
    a = np.asarray(z_ref) / scale
    b = np.asarray(z_test) / scale
    d = np.sqrt(((b[:, None, :] - a[None, :, :]) ** 2).sum(-1)).min(axis=1)
    return float(d.mean())


def limit_cycle_return(t, q, qd, swing, live, at, dur):
    """Per joint and overall: the last gait cycle's (q, qdot) orbit distance from the last pre-push cycle
    (relative to that orbit's size), the same for the cycle before the push (the cycle-to-cycle noise
    floor) and the worst cycle right after the push; `returned` if, for every joint, the last cycle is
    within max(RETURN_TOL, FLOOR_FACTOR x the noise floor) and the robot did not fall."""
    starts = _cycles(swing, live)
    pre = [(a, b) for a, b in zip(starts[:-1], starts[1:]) if t[b] <= at]
    n_live = int(np.sum(live))
    post = [(a, b) for a, b in zip(starts[:-1], starts[1:]) if t[a] >= at + dur and b < n_live]
    out = {"cycles_before_push": len(pre), "cycles_after_push": len(post), "fell": bool(n_live < len(t)),
           "tolerance": RETURN_TOL}
    if len(pre) < 1 or len(post) < 1:
        out.update(returned=False, relative_distance=None, reason="too few complete gait cycles before/after the push")
        return out
    a, b = pre[-1]
    out["cycle_period_s"] = float(t[b] - t[a])
    per_joint = {}
    for k, name in enumerate(JOINTS):
        z = np.stack([q[:, k], qd[:, k]], axis=1)
        ref = z[a:b]
        scale = np.maximum(ref.max(0) - ref.min(0), 1e-6)
        last = z[post[-1][0]:post[-1][1]]
        first = z[post[0][0]:post[0][1]]
        floor = orbit_distance(ref, z[pre[-2][0]:pre[-2][1]], scale) if len(pre) >= 2 else None
        per_joint[name] = {"last_cycle": orbit_distance(ref, last, scale), "first_cycle_after": orbit_distance(ref, first, scale),
                           "pre_push_cycle_to_cycle": floor,
                           "max_during_after_window": orbit_distance(ref, z[(t >= at) & (t < at + AFTER_S) & live], scale)}
    for v in per_joint.values():  # back on the cycle: within the tolerance, or within the pre-push cycle-to-cycle spread
        v["threshold"] = max(RETURN_TOL, FLOOR_FACTOR * (v["pre_push_cycle_to_cycle"] or 0.0))
        v["returned"] = bool(v["last_cycle"] <= v["threshold"])
    worst = max(v["last_cycle"] for v in per_joint.values())
    back = all(v["returned"] for v in per_joint.values())
    out.update(per_joint=per_joint, relative_distance=worst, returned=bool(back and not out["fell"]),
               max_during_after_window=max(v["max_during_after_window"] for v in per_joint.values()))
    return out


def portrait(args, argv) -> dict:
    from mjx_digit import evaluation, model

    spec = args.push if args.push is not None else ("80,0.1,90,3" if args.quick else "120,0.1,90,6")
    push = _push_spec(spec)
    seconds = _positive(args.seconds if args.seconds is not None else (7.0 if args.quick else 14.0), "seconds")
    force_n, dur, direction, at = (float(x) for x in push)
    if at >= seconds:
        common.fail(f"--push {spec!r} starts at {at:g} s, after the {seconds:g} s episode")
    speed = args.speed if args.speed is not None else 0.0
    if not math.isfinite(speed):
        common.fail("--speed must be finite")
    policy = _policy(args.policy, "command")
    sha256 = common.policy_file_sha256(policy)  # of the file the episodes play
    out = common.out_dir(args, PORTRAIT)
    cols = [model.ACTUATED.index(j) for j in JOINTS]
    dt = _control_dt(policy)
    res, series = {}, {}
    for backend in common.backends(args):
        r = _run(policy, [evaluation.Scenario(speed=speed, pushes=(spec,))], 1, seconds, backend, args, log=True)
        lg = r.logs
        live = np.asarray(lg.live[0, 0], bool)
        T = live.shape[0]
        t = np.arange(T) * dt
        q = np.asarray(lg.q[0, 0][:, 0, cols], float)  # (T, 3): left leg
        qd = np.asarray(lg.qd[0, 0][:, 0, cols], float)
        fnorm = np.linalg.norm(np.asarray(lg.force[0, 0], float), axis=-1)
        swing = np.asarray(lg.swing[0, 0]).astype(int)
        lc = limit_cycle_return(t, q, qd, swing, live, at, dur)
        on = np.nonzero(fnorm > 0)[0]
        lc["push_logged_s"] = [float(t[on[0]]), float(t[on[-1]] + dt)] if len(on) else None
        lc["success"] = bool(r.episodes["success"][0, 0] > 0.5)
        res[backend] = lc
        phase = np.where(t < at, "before", np.where(t < at + AFTER_S, "after", "later"))
        rows = []
        for i in range(T):
            row = {"t_s": round(float(t[i]), 4), "phase": str(phase[i]), "live": bool(live[i]), "swing": int(swing[i]),
                   "force_x_n": float(lg.force[0, 0, i, 0]), "force_y_n": float(lg.force[0, 0, i, 1]),
                   "pelvis_y_m": float(lg.pos[0, 0, i, 1]), "height_m": float(lg.height[0, 0, i])}
            for k, name in enumerate(JOINTS):
                row[f"{name}_q_rad"] = q[i, k]
                row[f"{name}_qd_rad_s"] = qd[i, k]
            rows.append(row)
        common.write_csv(out / ("timeseries.csv" if len(common.backends(args)) == 1 else f"timeseries_{backend}.csv"), rows)
        series[backend] = (t, q, qd, live)
        print(f"{backend}: success {lc['success']}, returned {lc.get('returned')}, "
              f"relative distance {lc.get('relative_distance')}", flush=True)
    doc = {"experiment": PORTRAIT, "quick": bool(args.quick), "policy": policy, "policy_sha256": sha256,
           "command": _command_line(argv),
           "push": spec, "push_n": force_n, "push_seconds": dur, "push_direction_deg": direction, "push_at_s": at,
           "seconds": seconds, "speed_mps": speed, "seed": args.seed, "joints": [f"left_{j}" for j in JOINTS],
           "after_window_s": AFTER_S, "backends": list(common.backends(args)), "results": res}
    common.write_json(out / "results.json", doc)
    _portrait_figure(doc, series, out / "phase_portrait.png")
    print(f"wrote {out}")
    return doc


def _portrait_figure(doc, series, path):
    backs = doc["backends"]
    fig, axes = common.figure(len(backs), len(JOINTS), figsize=(12, 3.6 * len(backs)), squeeze=False)
    at = doc["push_at_s"]
    for i, b in enumerate(backs):
        t, q, qd, live = series[b]
        for k, name in enumerate(JOINTS):
            ax = axes[i][k]
            for mask, colour, label in (((t < at) & live, "0.6", "before push"),
                                        ((t >= at) & (t < at + AFTER_S) & live, "tab:red", f"push + {AFTER_S:g} s"),
                                        ((t >= at + AFTER_S) & live, "tab:blue", "later")):
                x, y = np.where(mask, q[:, k], np.nan), np.where(mask, qd[:, k], np.nan)
                ax.plot(x, y, color=colour, lw=0.8, label=label)
            ax.set_xlabel(f"left {name} q (rad)")
            ax.set_ylabel("qdot (rad/s)")
            lc = doc["results"][b]
            rd = lc.get("per_joint", {}).get(name, {}).get("last_cycle")
            ax.set_title(f"{b}: left {name}" + (f" (last cycle {rd:.3f})" if rd is not None else ""), fontsize=9)
        axes[i][0].legend(fontsize=7, loc="best")
    fig.suptitle(f"phase portraits, push {doc['push']} (N,s,deg,at), v={doc['speed_mps']:g} m/s", fontsize=9)
    common.save_figure(fig, path)


# -------------------------------------------------------------------------------------- stair actions

PLOTTED = ("step_length", "x_shift", "y_shift", "z_shift")


def stair_actions(args, argv) -> dict:
    from mjx_digit import evaluation, policy as pol

    heights = _floats("0.04,0.05,0.08,-0.04" if args.heights is None else args.heights, "heights", -0.25, 0.25)
    tread = _positive(args.tread, "tread")
    seconds = _positive(args.seconds if args.seconds is not None else (5.0 if args.quick else 10.0), "seconds")
    policy = _policy(args.policy, "stair")
    sha256 = common.policy_file_sha256(policy)  # of the file the episodes play
    settle = args.settle
    if not (math.isfinite(settle) and 0 <= settle < seconds):
        common.fail(f"--settle {settle} must lie in [0, --seconds {seconds:g})")
    out = common.out_dir(args, STAIRS)
    specs = [f"stairs:{tread:g},{h:g}" for h in heights]
    dt = _control_dt(policy)
    scen = [evaluation.Scenario(terrain=s) for s in specs]
    res, rows, series = {}, [], {}
    for backend in common.backends(args):
        r = _run(policy, scen, 1, seconds, backend, args, log=True)
        per = {}
        for s, (h, spec) in enumerate(zip(heights, specs)):
            live = np.asarray(r.logs.live[s, 0], bool)
            act = np.asarray(r.logs.action[s, 0], float)
            t = np.arange(len(live)) * dt
            use = live & (t >= settle) if np.any(live & (t >= settle)) else live
            a_live = act[use] if use.any() else act[:1] * np.nan
            entry = {"terrain": spec, "height_m": h, "success": bool(r.episodes["success"][s, 0] > 0.5),
                     "steps": int(r.episodes["steps"][s, 0]), "distance_m": float(r.episodes["distance_m"][s, 0]),
                     "actions": {}}
            for k, name in enumerate(pol.ACTION_NAMES):
                v = a_live[:, k]
                entry["actions"][name] = {"mean": float(np.mean(v)), "min": float(np.min(v)), "max": float(np.max(v)),
                                          "range": float(np.max(v) - np.min(v))}
                rows.append({"backend": backend, "terrain": spec, "height_m": h, "success": entry["success"],
                             "action": name, "mean": entry["actions"][name]["mean"], "min": entry["actions"][name]["min"],
                             "max": entry["actions"][name]["max"], "range": entry["actions"][name]["range"]})
            per[f"{h:g}"] = entry
            series[(backend, s)] = (np.arange(len(live)) * dt, np.where(live[:, None], act, np.nan),
                                    np.where(live, np.asarray(r.logs.pos[s, 0, :, 0], float), np.nan))
            print(f"{backend} {spec}: success {entry['success']}, distance {entry['distance_m']:.2f} m", flush=True)
        res[backend] = per
    doc = {"experiment": STAIRS, "quick": bool(args.quick), "policy": policy, "policy_sha256": sha256,
           "command": _command_line(argv),
           "tread_m": tread, "heights_m": heights, "seconds": seconds, "seed": args.seed, "stats_from_s": settle,
           "action_names": list(pol.ACTION_NAMES), "backends": list(common.backends(args)), "results": res}
    common.write_json(out / "results.json", doc)
    common.write_csv(out / "results.csv", rows)
    _stairs_figure(doc, series, out / "stair_actions.png")
    print(f"wrote {out}")
    return doc


def _stairs_figure(doc, series, path):
    names = doc["action_names"]
    fig, axes = common.figure(len(PLOTTED), 1, figsize=(8, 2.2 * len(PLOTTED)), sharex=True, squeeze=False)
    styles = {"mujoco": "-", "mjx": "--"}
    for b in doc["backends"]:
        for s, h in enumerate(doc["heights_m"]):
            t, act, _ = series[(b, s)]
            for k, name in enumerate(PLOTTED):
                ax = axes[k][0]
                ax.plot(t, act[:, names.index(name)], styles.get(b, "-"), color=f"C{s}", lw=1,
                        label=f"h={h:+g} m" + (f" ({b})" if len(doc["backends"]) > 1 else ""))
                ax.set_ylabel(name + (" (m)" if name != "varphi" else ""))
    axes[0][0].legend(fontsize=7, ncol=2)
    axes[-1][0].set_xlabel("time (s)")
    fig.suptitle(f"pi_stair actions on stairs {doc['tread_m']:g} m deep (left-equivalent)", fontsize=9)
    common.save_figure(fig, path)


# --------------------------------------------------------------------------------------------- report

def _pick(results_root: pathlib.Path, name: str):
    import json

    for d in (results_root / name, results_root / f"{name}-quick"):
        if (d / "results.json").is_file():
            try:
                return d, json.loads((d / "results.json").read_text())
            except (OSError, ValueError):
                continue
    return None, None


def _rel(d: pathlib.Path, results_root: pathlib.Path, file: str) -> str:
    try:
        return str((d / file).relative_to(results_root))
    except ValueError:
        return str(d / file)


def report(results_root: pathlib.Path) -> str:
    """Markdown sections for push recovery, the phase portrait and the stair actions (the full run's
    folder if present, else the -quick one; a line saying so if neither)."""
    results_root = pathlib.Path(results_root)
    parts = []

    d, doc = _pick(results_root, RECOVERY)
    parts.append("### Push recovery\n")
    if doc is None:
        parts.append("No results yet: run `python experiments/pushes.py recovery [--quick]`.\n")
    else:
        parts.append(f"{doc['push_seconds']:g} s pushes on the torso at t = {doc['push_at_s']:g} s, "
                     f"{doc['episodes']} episode(s) of {doc['seconds']:g} s per cell, policy `{pathlib.Path(doc['policy']).name}`"
                     f"{' (quick)' if doc['quick'] else ''}. Success rate per push force (rows, N) and direction "
                     f"(columns, deg from the heading: 0 forward, 90 left, 180 back, 270 right).\n")
        for c in doc["conditions"]:
            for b in doc["backends"]:
                cell = doc["results"][c["name"]][b]
                g = np.asarray(cell["success_rate"], float)
                parts.append(f"\n**{c['name']}** (v_x^d = {c['speed_mps']:g} m/s), {b}:\n")
                parts.append("| force (N) | " + " | ".join(_fmt(x) for x in doc["directions_deg"]) + " |")
                parts.append("|---" * (len(doc["directions_deg"]) + 1) + "|")
                for i, m in enumerate(doc["magnitudes_n"]):
                    parts.append(f"| {_fmt(m)} | " + " | ".join(f"{v:.2f}" for v in g[i]) + " |")
                parts.append("\n" + _recovery_line(doc, g))
        parts.append(f"\n![push recovery]({_rel(d, results_root, 'push_recovery.png')})\n")
        parts.append(f"Made by `{doc['command']}`.\n")

    d, doc = _pick(results_root, PHASE)
    parts.append("\n### Push recovery against the push's time\n")
    if doc is None:
        parts.append("No results yet: run `python experiments/pushes.py phase [--quick]`.\n")
    else:
        times = doc["push_times_s"]
        parts.append(f"{doc['magnitude_n']:g} N, {doc['push_seconds']:g} s pushes while walking in place, at "
                     f"{', '.join(_fmt(t) for t in times)} s, {doc['episodes']} episode(s) of {doc['seconds']:g} s per "
                     f"cell{' (quick)' if doc['quick'] else ''}. Share recovered over the push times (a push at a time "
                     f"drawn over the stride), and the worst time, per direction (deg: 0 forward, 90 left, 270 right):\n")
        for b in doc["backends"]:
            parts.append(f"\n{b}:\n")
            parts.append("| policy | " + " | ".join(f"{_fmt(x)} deg" for x in doc["directions_deg"]) + " |")
            parts.append("|---" * (len(doc["directions_deg"]) + 1) + "|")
            for label, res in doc["results"].items():
                c = res[b]
                parts.append(f"| {label} | " + " | ".join(f"{v:.2f} (worst {w:.2f} at {_fmt(t)} s)" for v, w, t in
                                                         zip(c["over_stride"], c["worst"], c["worst_time_s"])) + " |")
        parts.append(f"\n![push recovery against the push's time]({_rel(d, results_root, 'push_phase.png')})\n")
        parts.append(f"Made by `{doc['command']}`.\n")

    d, doc = _pick(results_root, PORTRAIT)
    parts.append("\n### Phase portrait under a lateral push\n")
    if doc is None:
        parts.append("No results yet: run `python experiments/pushes.py portrait [--quick]`.\n")
    else:
        parts.append(f"![phase portrait]({_rel(d, results_root, 'phase_portrait.png')})\n")
        for b in doc["backends"]:
            parts.append(_portrait_line(doc, b))
        parts.append(f"\nMade by `{doc['command']}`.\n")

    d, doc = _pick(results_root, STAIRS)
    parts.append("\n### pi_stair's actions on stairs\n")
    if doc is None:
        parts.append("No results yet: run `python experiments/pushes.py stair-actions [--quick]`.\n")
    else:
        for b in doc["backends"]:
            parts.append(f"\n{b}, {doc['seconds']:g} s per stair (tread {doc['tread_m']:g} m); action mean [min, max] "
                         f"over live steps from t = {doc.get('stats_from_s', 0):g} s:\n")
            parts.append("| riser (m) | success | distance (m) | " + " | ".join(PLOTTED) + " |")
            parts.append("|---" * (len(PLOTTED) + 3) + "|")
            for h in doc["heights_m"]:
                e = doc["results"][b][f"{h:g}"]
                cells = [f"{e['actions'][n]['mean']:.3f} [{e['actions'][n]['min']:.3f}, {e['actions'][n]['max']:.3f}]" for n in PLOTTED]
                parts.append(f"| {h:+g} | {'yes' if e['success'] else 'no'} | {e['distance_m']:.2f} | " + " | ".join(cells) + " |")
            parts.append("\n" + _stairs_line(doc, b))
        parts.append(f"\n![stair actions]({_rel(d, results_root, 'stair_actions.png')})\n")
        parts.append(f"Made by `{doc['command']}`.\n")
    return "\n".join(parts) + "\n"


def _recovery_line(doc, g) -> str:
    mags, dirs = doc["magnitudes_n"], doc["directions_deg"]
    best = _max_all_dirs(mags, g)
    nd = f"all {len(dirs)} directions tested" if len(dirs) > 1 else f"the one direction tested ({_fmt(dirs[0])} deg)"
    if best is None:
        i = int(np.argmin(mags))
        return (f"Fails already at the smallest force, {_fmt(mags[i])} N, in some direction "
                f"(mean success {np.mean(g[i]):.2f} over {nd}).")
    order = np.argsort(mags)
    bigger = [i for i in order if mags[i] > best]
    if not bigger:
        return f"Recovers from every push tested: up to {_fmt(max(mags))} N in {nd}."
    i = bigger[0]
    worst = [_fmt(dirs[j]) for j in range(len(dirs)) if g[i][j] < 1]
    top = int(np.argmax(mags))
    tail = "" if top == i else f", and at {_fmt(mags[top])} N its mean success is {np.mean(g[top]):.2f}"
    return (f"Recovers from up to {_fmt(best)} N in {nd}; at {_fmt(mags[i])} N it fails in direction(s) "
            f"{', '.join(worst)} deg (mean success {np.mean(g[i]):.2f}){tail}.")


def _portrait_line(doc, b) -> str:
    lc = doc["results"][b]
    if lc.get("relative_distance") is None:
        return f"{b}: no verdict ({lc.get('reason', 'fell' if lc.get('fell') else '?')})."
    floor = [v["pre_push_cycle_to_cycle"] for v in lc["per_joint"].values() if v["pre_push_cycle_to_cycle"] is not None]
    return (f"{b}: after the {doc['push_n']:g} N, {doc['push_seconds']:g} s push at {doc['push_direction_deg']:g} deg, the "
            f"orbit is up to {lc['max_during_after_window']:.2f} orbit sizes off in the {doc['after_window_s']:g} s after "
            f"the push and its last gait cycle is {lc['relative_distance']:.3f} from the pre-push cycle "
            f"(noise floor {max(floor) if floor else float('nan'):.3f}): "
            + ("it **returns** to the limit cycle." if lc["returned"] else
               ("it **falls**." if lc["fell"] else "it does **not** return within the episode.")))


def _stairs_line(doc, b) -> str:
    res = doc["results"][b]
    ok = [h for h in doc["heights_m"] if res[f"{h:g}"]["success"]]
    sl = {h: res[f"{h:g}"]["actions"]["step_length"]["mean"] for h in doc["heights_m"]}
    zs = {h: res[f"{h:g}"]["actions"]["z_shift"]["mean"] for h in sorted(doc["heights_m"])}
    order = sorted(zs, key=zs.get)
    mono = order == sorted(zs)
    return (f"{b}: walks {len(ok)}/{len(doc['heights_m'])} stairs without falling; mean step length "
            f"{min(sl.values()):.3f}-{max(sl.values()):.3f} m over the risers; mean z shift "
            + ", ".join(f"{zs[h]:+.3f} m ({h:+g})" for h in zs)
            + (" rises with the riser height." if mono else " (not monotonic in the riser height)."))


# ------------------------------------------------------------------------------------------------ CLI

def build_parser():
    p = common.parser(NAME, __doc__)
    sub_names = ("recovery", "phase", "portrait", "stair-actions")
    p.add_argument("command", help=f"one of {', '.join(sub_names)}")
    p.add_argument("--policy", default=None, help="slope|stair|command, a hand-tuned name or a .npz (default: the task's)")
    p.add_argument("--seconds", type=cli_args.positive, default=None, help="episode length (s)")
    g = p.add_argument_group("recovery")
    g.add_argument("--magnitudes", default=None, help="push forces, N (comma list; default 0,25,...,200; quick 0,100,200)")
    g.add_argument("--directions", default=None, help="push directions, deg (default 0,45,...,315; quick 0,90,180,270)")
    g.add_argument("--speeds", default=None, help="v_x^d of the conditions, m/s (default 0,0.3)")
    g.add_argument("--episodes", type=cli_args.positive_int, default=None, help="episodes per cell (default 16; quick 1)")
    g.add_argument("--push-at", type=float, default=None, help="push start, s (default 4)")
    g.add_argument("--push-seconds", type=float, default=0.1, help="push duration, s (default 0.1)")
    g = p.add_argument_group("phase (also --directions, default 0,90,270; --magnitudes, one force, default 120; --episodes; --push-seconds)")
    g.add_argument("--policies", default=None, help="comma list of tasks (slope|stair|command) or .npz files (default the three)")
    g.add_argument("--push-times", default=None, help="push starts, s (default 3.0,3.1,...,3.9; quick 2.0,2.2)")
    g = p.add_argument_group("portrait")
    g.add_argument("--push", default=None, help="push spec N,SECONDS,DIRECTION_DEG[,AT_S] (default 120,0.1,90,6; quick 80,0.1,90,3)")
    g.add_argument("--speed", type=float, default=None, help="v_x^d, m/s (default 0)")
    g = p.add_argument_group("stair-actions")
    g.add_argument("--heights", default=None, help="stair risers, m (negative descends; default 0.04,0.05,0.08,-0.04)")
    g.add_argument("--tread", type=float, default=0.4, help="stair depth, m (default 0.4)")
    g.add_argument("--settle", type=float, default=1.5, help="action statistics over live steps from this time on, s (default 1.5: "
                   "after the start-up transient, which is the same on every stair)")
    return p, sub_names


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    p, subs = build_parser()
    try:
        args = p.parse_args(argv)
    except SystemExit as e:
        return int(e.code or 0) and common.EXIT_BAD_INPUT
    if args.command not in subs:
        common.fail(f"unknown subcommand {args.command!r}: expected one of {', '.join(subs)}")
    {"recovery": recovery, "phase": phase, "portrait": portrait, "stair-actions": stair_actions}[args.command](args, argv)
    return 0


if __name__ == "__main__":
    sys.exit(main())
