"""Training curves of ARS runs as one PNG (matplotlib, the `figures` extra): one panel per metric, one
line per run, x = iteration.

    python experiments/plot_training.py experiments/results/h200_train_all/{slope,stair,command}_metrics.csv \
        --out experiments/media/training_h200.png

Each CSV is a run's metrics.csv (mjx_digit.train); a run is labelled by its file name without
"_metrics.csv" / ".csv" (or its folder name for a plain metrics.csv).
"""

from __future__ import annotations

import argparse
import csv
import os
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

import common  # noqa: E402

METRICS = (("survival_rate", "perturbed rollouts surviving (%)", 100.0), ("return_mean", "mean return of the rollouts", 1.0))


def label(path: str) -> str:
    name = os.path.basename(path)
    if name == "metrics.csv":
        return os.path.basename(os.path.dirname(os.path.abspath(path)))
    return name.removesuffix(".csv").removesuffix("_metrics")


def read(path: str, metric: str) -> tuple[list[float], list[float]]:
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or metric not in rows[0]:
        common.fail(f"{path} has no column {metric!r}")
    return [float(r["iteration"]) for r in rows], [float(r[metric]) for r in rows]


def plot(paths: list[str], out: str) -> None:
    curves = {m: [read(p, m) for p in paths] for m, _, _ in METRICS}  # every file checked before drawing
    fig, axes = common.figure(1, len(METRICS), figsize=(5 * len(METRICS), 3.6))
    for ax, (metric, title, scale) in zip(axes, METRICS):
        for path, (x, y) in zip(paths, curves[metric]):
            ax.plot(x, [v * scale for v in y], label=label(path), linewidth=1.8)
        ax.set_title(title)
        ax.set_xlabel("iteration")
        ax.grid(alpha=0.3)
    axes[0].legend()
    common.save_figure(fig, out)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("csv", nargs="+", help="metrics.csv files of runs")
    p.add_argument("--out", required=True, help="PNG file to write")
    a = p.parse_args()
    plot(a.csv, a.out)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
