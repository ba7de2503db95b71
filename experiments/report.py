"""Write `experiments/results/REPORT.md`: Section V of the paper, measured on our model and policies.

    python experiments/report.py            # from whatever results exist under experiments/results/
    make report                             # runs every experiment (GPU: minutes), then this
    make report-quick                       # the CPU variants, then this

Each experiment module (sweeps.py, limits.py, pushes.py, robustness.py, shift_sweep.py, targets.py,
stair_bands.py, baselines.py) renders its own section from its results
folder (the full run's if present, else the quick one's); this script puts them in the paper's order
under a header that says where the numbers come from. The report is written atomically.
"""

from __future__ import annotations

import argparse
import datetime
import json
import pathlib
import subprocess
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

import baselines  # noqa: E402
import common  # noqa: E402
import limits  # noqa: E402
import pushes  # noqa: E402
import robustness  # noqa: E402
import shift_sweep  # noqa: E402
import stair_bands  # noqa: E402
import sweeps  # noqa: E402
import targets  # noqa: E402

HEADER = """# Section V, measured: the committed policies on our Digit-class model

The evaluations of Section V of Krishna et al. (RA-L 2022, `../shared/paper/linear_policies_digit.tex` in
the project's workspace), run by `make report` on the committed policies (`experiments/policies/*.npz`)
through `mjx_digit.evaluation` (metrics: `mjx_digit/metrics.py`). Where a table has an `mjx` and a
`mujoco` column, the same episodes (same terrains, commands and initial joint noise) ran in MJX (float32,
batched) and in native MuJoCo (float64): that is the sim-to-sim check (experiment 6). Every number below
is measured; nothing is tuned to this report. Success means the robot walked the whole episode without a
fall (pelvis below 0.6 m above the terrain, torso tilt beyond 0.6 rad, or a non-finite state).

How much a success rate of 16 episodes says: near a policy's limit the outcome of an episode is chaotic.
The same native (float64) slope sweep, same code and inputs, run on this project's 2-core CPU machine and
on the GPU host's CPU gave at -11 deg 0.81 and 0.44, at -10 deg 0.88 and 0.69, at +15 deg 0.56 and 0.81
(the last digits of MuJoCo's arithmetic differ between the two processors); well inside the limits both
gave 1.00. Read a limit as good to about one or two degrees (or the equivalent), not to the bisection's
resolution.
"""


def _provenance(root: pathlib.Path) -> str:
    """Where the numbers come from: `provenance.md` beside the results (written by whoever ran them: which
    machine and code made which folder), the GPU card of `card.txt`, and the commit the report is written at."""
    lines = []
    note = root / "provenance.md"
    if note.exists():
        lines.append(note.read_text().strip())
    card = root / "card.txt"
    if card.exists():
        lines.append(f"GPU run: {' / '.join(l.strip() for l in card.read_text().splitlines() if l.strip())}.")
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                cwd=root, check=True).stdout.strip()
        lines.append(f"Report written {datetime.date.today().isoformat()} at commit {commit}.")
    except (OSError, subprocess.CalledProcessError):
        pass
    return "\n\n".join(lines)


def _videos(root: pathlib.Path) -> str:
    """The committed videos of native episodes (python -m mjx_digit.render), linked relative to the report."""
    media = root.parent / "media"
    films = sorted(media.glob("*.mp4")) if media.is_dir() else []
    if not films:
        return ""
    lines = ["## Videos", "", "One native MuJoCo episode each (`python -m mjx_digit.render`, commands in the README):", ""]
    lines += [f"- [{f.stem}](../media/{f.name})" for f in films]
    return "\n".join(lines) + "\n"


def build(root: pathlib.Path) -> str:
    parts = [HEADER, _provenance(root)]
    for section in (sweeps.report, limits.report, pushes.report, robustness.report, shift_sweep.report, targets.report, stair_bands.report, baselines.report, _videos):
        try:
            parts.append(section(root))
        except (OSError, KeyError, ValueError, json.JSONDecodeError) as error:
            parts.append(f"\n(this section could not be rendered from {root}: {type(error).__name__}: {error})\n")
    return "\n\n".join(p.strip() + "\n" for p in parts if p.strip())


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--results", type=pathlib.Path, default=common.RESULTS, help="the results folder")
    p.add_argument("--out", type=pathlib.Path, default=None, help="default RESULTS/REPORT.md")
    args = p.parse_args(argv)
    if not args.results.is_dir():
        common.fail(f"no results folder {args.results}")
    text = build(args.results)
    out = args.out or args.results / "REPORT.md"
    common.write_text(out, text)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
