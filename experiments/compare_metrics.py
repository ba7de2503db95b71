"""Do ARS runs of the same seed give the same training? Compares metrics.csv files row by row.

    python experiments/compare_metrics.py runs/a/metrics.csv runs/b/metrics.csv [more.csv ...]

Every column except the timings (iteration_s, env_steps_per_s) is compared, as written, over the
iterations that all files have; the first file is the reference. Prints one line per iteration and file
(``identical`` or the columns that differ with their largest relative difference) and exits 1 when any
row differs, 0 when all agree.
"""

from __future__ import annotations

import argparse
import csv

TIMINGS = ("iteration_s", "env_steps_per_s")


def read(path: str) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or "iteration" not in rows[0]:
        raise SystemExit(f"error: {path} is not a metrics.csv (no rows or no 'iteration' column)")
    return rows


def differences(ref: dict[str, str], row: dict[str, str]) -> dict[str, float]:
    """Column -> relative difference (inf where a value is not a number), for the columns that differ."""
    out = {}
    for key in ref.keys() - set(TIMINGS):
        a, b = ref[key], row.get(key)
        if a == b:
            continue
        try:
            x, y = float(a), float(b)
            out[key] = abs(x - y) / max(abs(x), abs(y), 1e-30)
        except (TypeError, ValueError):
            out[key] = float("inf")
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("csv", nargs="+", help="metrics.csv files; the first is the reference")
    args = p.parse_args(argv)
    if len(args.csv) < 2:
        p.error("give at least two metrics.csv files")
    runs = [read(path) for path in args.csv]
    n = min(len(r) for r in runs)
    agree = True
    for i in range(n):
        for path, rows in zip(args.csv[1:], runs[1:]):
            diff = differences(runs[0][i], rows[i])
            agree &= not diff
            text = "identical" if not diff else ", ".join(f"{k} ({v:.2g})" for k, v in sorted(diff.items()))
            print(f"iteration {runs[0][i]['iteration']}: {path}: {text}")
    print(f"{n} iterations compared: {'all identical' if agree else 'runs differ'}")
    return 0 if agree else 1


if __name__ == "__main__":
    raise SystemExit(main())
