"""Training curves of ARS runs as one SVG (no plotting library needed): one panel per metric, one line
per run, x = iteration.

    python experiments/plot_training.py experiments/results/h200_train_all/{slope,stair,command}_metrics.csv \
        --out experiments/media/training_h200.svg

Each CSV is a run's metrics.csv (mjx_digit.train); a run is labelled by its file name without
"_metrics.csv" / ".csv" (or its folder name for a plain metrics.csv).
"""

from __future__ import annotations

import argparse
import csv
import os

COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")
PANEL_W, PANEL_H, MARGIN = 360, 220, 48


def _label(path: str) -> str:
    name = os.path.basename(path)
    if name == "metrics.csv":
        return os.path.basename(os.path.dirname(os.path.abspath(path)))
    return name.removesuffix(".csv").removesuffix("_metrics")


def _read(path: str, metric: str) -> list[tuple[float, float]]:
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or metric not in rows[0]:
        raise SystemExit(f"error: {path} has no column {metric!r}")
    return [(float(r["iteration"]), float(r[metric])) for r in rows]


def _panel(x0: float, title: str, runs: list[tuple[str, list[tuple[float, float]]]], scale: float) -> list[str]:
    xs = [x for _, pts in runs for x, _ in pts]
    ys = [y * scale for _, pts in runs for _, y in pts]
    x_lo, x_hi = min(xs), max(max(xs), min(xs) + 1)
    y_lo, y_hi = min(ys), max(ys)
    pad = 0.05 * (y_hi - y_lo or 1.0)
    y_lo, y_hi = y_lo - pad, y_hi + pad

    def px(x, y):
        return (x0 + MARGIN + (x - x_lo) / (x_hi - x_lo) * (PANEL_W - 1.5 * MARGIN),
                PANEL_H - MARGIN + (y_lo - y) / (y_hi - y_lo) * (PANEL_H - 1.6 * MARGIN))

    left, bottom = px(x_lo, y_lo)
    right, top = px(x_hi, y_hi)
    out = [f'<rect x="{left:.1f}" y="{top:.1f}" width="{right - left:.1f}" height="{bottom - top:.1f}" '
           'fill="none" stroke="#888"/>',
           f'<text x="{(left + right) / 2:.1f}" y="{top - 8:.1f}" text-anchor="middle">{title}</text>',
           f'<text x="{(left + right) / 2:.1f}" y="{bottom + 32:.1f}" text-anchor="middle">iteration</text>']
    for y in (y_lo + pad, y_hi - pad):
        _, yy = px(x_lo, y)
        out.append(f'<text x="{left - 4:.1f}" y="{yy + 4:.1f}" text-anchor="end">{y:.4g}</text>')
    for x in (x_lo, x_hi):
        xx, _ = px(x, y_lo)
        out.append(f'<text x="{xx:.1f}" y="{bottom + 16:.1f}" text-anchor="middle">{x:g}</text>')
    for i, (_, pts) in enumerate(runs):
        line = " ".join(f"{a:.1f},{b:.1f}" for a, b in (px(x, y * scale) for x, y in pts))
        out.append(f'<polyline points="{line}" fill="none" stroke="{COLOURS[i % len(COLOURS)]}" stroke-width="2"/>')
    return out


def svg(paths: list[str], metrics: list[tuple[str, str, float]]) -> str:
    runs = {m: [(_label(p), _read(p, m)) for p in paths] for m, _, _ in metrics}
    width, height = PANEL_W * len(metrics), PANEL_H + 24 * len(paths)
    body = []
    for k, (metric, title, scale) in enumerate(metrics):
        body += _panel(k * PANEL_W, title, runs[metric], scale)
    for i, path in enumerate(paths):
        y = PANEL_H + 18 * i + 8
        colour = COLOURS[i % len(COLOURS)]
        body.append(f'<line x1="{MARGIN}" y1="{y}" x2="{MARGIN + 24}" y2="{y}" stroke="{colour}" stroke-width="3"/>')
        body.append(f'<text x="{MARGIN + 30}" y="{y + 4}">{_label(path)}</text>')
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
            f'font-family="sans-serif" font-size="12"><rect width="100%" height="100%" fill="white"/>'
            + "".join(body) + "</svg>\n")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("csv", nargs="+", help="metrics.csv files of runs")
    p.add_argument("--out", required=True, help="SVG file to write")
    a = p.parse_args()
    metrics = [("survival_rate", "perturbed rollouts surviving (%)", 100.0),
               ("return_mean", "mean return of the rollouts", 1.0)]
    text = svg(a.csv, metrics)
    tmp = a.out + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, a.out)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
