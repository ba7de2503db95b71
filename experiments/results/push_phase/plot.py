"""push_phase.png from results.jsonl (run.sh): success against the push's time, one panel per direction."""
import json
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

here = pathlib.Path(__file__).resolve().parent
rows = [json.loads(line) for line in (here / "results.jsonl").read_text().splitlines() if line.strip()]
fig, axes = plt.subplots(1, 2, figsize=(9, 3.2), sharey=True)
for ax, (direction, name) in zip(axes, ((90, "left (90 deg)"), (270, "right (270 deg)"))):
    for policy, style in (("slope", dict(ls="--", marker="s", ms=8)), ("stair", dict(ls=":", marker="o")),
                          ("command", dict(ls="-", marker="^"))):
        pts = sorted((r["at_s"], r["success"]) for r in rows if r["policy"] == policy and r["direction_deg"] == direction)
        if pts:
            ax.plot(*zip(*pts), label=f"pi_{policy}", **style)
    ax.axhline(0.8, color="grey", lw=0.8, ls="--")
    ax.set_title(f"120 N, 0.1 s, {name}, walking in place")
    ax.set_xlabel("push at (s)")
axes[0].set_ylabel("recovered (16 x 10 s)")
axes[0].set_ylim(-0.05, 1.05)
axes[1].legend(loc="lower left")
fig.tight_layout()
fig.savefig(here / "push_phase.png", dpi=120)
