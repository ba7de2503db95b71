"""experiments/plot_training.py: an SVG with one line per run and metric, drawn from metrics.csv files."""

import pathlib
import subprocess
import sys
import xml.etree.ElementTree as ET

REPO = pathlib.Path(__file__).resolve().parents[1]
SCRIPT = REPO / "experiments" / "plot_training.py"
RESULTS = REPO / "experiments" / "results" / "h200_train_all"


def test_svg_of_the_committed_runs(tmp_path):
    out = tmp_path / "curves.svg"
    paths = [str(RESULTS / f"{t}_metrics.csv") for t in ("slope", "stair", "command")]
    done = subprocess.run([sys.executable, str(SCRIPT), *paths, "--out", str(out)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    root = ET.parse(out).getroot()
    ns = "{http://www.w3.org/2000/svg}"
    lines = root.findall(f"{ns}polyline")
    assert len(lines) == 2 * 3  # two panels (survival, return), three runs
    n_rows = [len(pathlib.Path(p).read_text().strip().splitlines()) - 1 for p in paths]
    assert [len(line.get("points").split()) for line in lines[:3]] == n_rows
    labels = {t.text for t in root.iter(f"{ns}text")}
    assert {"slope", "stair", "command"} <= labels


def test_missing_column_is_named(tmp_path):
    bad = tmp_path / "metrics.csv"
    bad.write_text("iteration,return_mean\n1,2.0\n")
    done = subprocess.run([sys.executable, str(SCRIPT), str(bad), "--out", str(tmp_path / "x.svg")],
                          capture_output=True, text=True)
    assert done.returncode != 0 and "no column 'survival_rate'" in done.stderr
