"""experiments/plot_training.py: a PNG with one line per run and metric, drawn from metrics.csv files."""

import pathlib
import subprocess
import sys

REPO = pathlib.Path(__file__).resolve().parents[1]
SCRIPT = REPO / "experiments" / "plot_training.py"
RESULTS = REPO / "experiments" / "results" / "h200_train_all"
sys.path.insert(0, str(REPO / "experiments"))


def test_png_of_the_committed_runs(tmp_path, monkeypatch):
    import matplotlib.axes

    import plot_training

    lines = []
    real_plot = matplotlib.axes.Axes.plot
    monkeypatch.setattr(matplotlib.axes.Axes, "plot", lambda ax, x, y, **kw: lines.append((list(x), list(y), kw["label"])) or real_plot(ax, x, y, **kw))
    paths = [str(RESULTS / f"{t}_metrics.csv") for t in ("slope", "stair", "command")]
    out = tmp_path / "curves.png"
    plot_training.plot(paths, str(out))
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(lines) == 2 * 3  # two panels (survival, return), three runs
    n_rows = [len(pathlib.Path(p).read_text().strip().splitlines()) - 1 for p in paths]
    assert [len(x) for x, _, _ in lines[:3]] == n_rows
    assert [lab for _, _, lab in lines[:3]] == ["slope", "stair", "command"]
    assert all(0 <= v <= 100 for _, y, _ in lines[:3] for v in y)  # survival in percent


def test_missing_column_is_named(tmp_path):
    bad = tmp_path / "metrics.csv"
    bad.write_text("iteration,return_mean\n1,2.0\n")
    done = subprocess.run([sys.executable, str(SCRIPT), str(bad), "--out", str(tmp_path / "x.png")],
                          capture_output=True, text=True)
    assert done.returncode == 2 and "no column 'survival_rate'" in done.stderr
    assert not (tmp_path / "x.png").exists()
