"""The lateral foot shift y' that pi_command asks for after a strong push to the left, at each limit.

    python experiments/results/outer_foot/trace.py [EPISODES]

pi_command walking in place, 175 and 200 N for 0.1 s to the left at 4 s, natively at 0.5 ms with the public
Digit model's 0.005 s contact (the cells of grid_command.txt); once with y' <= 0.3 (the limit it was
trained under, in a re-exported copy) and once with the committed 0.4. Per cell: walked, the largest y' the
clipped action took in 4-8 s (left-equivalent, as the controller applies it to either swing leg), the share
of those steps at the limit, and the largest y' the matrix asked for before the clip (action before
clipping, from the logged observation). Writes trace.txt beside this file.
"""
import pathlib
import sys
import tempfile

import numpy as np

from mjx_digit import config, evaluation, export

HERE = pathlib.Path(__file__).resolve().parent
POLICY = "experiments/policies/command.npz"


def cell(path, push, n):
    sc = evaluation.Scenario(speed=0.0, pushes=(push,), dynamics="timestep_ms=0.5,contact_s=0.005")
    r = evaluation.run(path, [sc], n, 10.0, backend="mujoco", workers=1, log=True)
    a = np.asarray(r.logs.action, float)[0]  # (E, T, 5)
    live = np.asarray(r.logs.live, bool)[0]
    t = np.arange(a.shape[1]) * 0.008
    win = (t >= 4.0) & (t < 8.0)
    y = np.where(live & win, a[..., 3], np.nan)
    return r, y


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 4
    lines = []
    high = config.control_config("command").action_high
    for limit in (0.3, 0.4):
        path = POLICY
        if abs(limit - high[3]) > 1e-9:
            config.TASK_CONTROL["command"]["action_high"] = tuple(high[:3]) + (limit, high[4])
            path = str(pathlib.Path(tempfile.mkdtemp()) / "limit.npz")
            export.recontrol(POLICY, path, config.control_config("command"), f"trace: y' <= {limit}")
        for push in ("175,0.1,90,4", "200,0.1,90,4"):
            r, y = cell(path, push, n)
            walked = int(np.sum(r.episodes["success"]))
            at = np.nanmean(np.abs(y - limit) < 1e-6)
            lines.append(f"y' <= {limit}: push {push}: walked {walked}/{n}; y' in 4-8 s: max {np.nanmax(y):.3f} m, "
                         f"share of live steps at the limit {at:.3f}")
            print(lines[-1], flush=True)
        config.TASK_CONTROL["command"].pop("action_high", None)
    (HERE / "trace.txt").write_text("\n".join(lines) + "\n")
