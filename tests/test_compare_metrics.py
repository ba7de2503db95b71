"""experiments/compare_metrics.py: same-seed runs agree row by row, timings aside; a difference is named."""

import pathlib
import subprocess
import sys

REPO = pathlib.Path(__file__).resolve().parents[1]
SCRIPT = REPO / "experiments" / "compare_metrics.py"
REF = REPO / "experiments" / "results" / "h100_slope" / "slope_metrics.csv"


def _run(*paths):
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, paths)], capture_output=True, text=True)


def _rewrite(src, dst, fn):
    lines = src.read_text().splitlines()
    header = lines[0].split(",")
    rows = [dict(zip(header, line.split(","))) for line in lines[1:]]
    for r in rows:
        fn(r)
    dst.write_text("\n".join([lines[0], *(",".join(r[h] for h in header) for r in rows)]) + "\n")


def test_runs_differing_only_in_timings_are_identical(tmp_path):
    other = tmp_path / "metrics.csv"
    _rewrite(REF, other, lambda r: r.update(iteration_s="1.0", env_steps_per_s="2.0"))
    done = _run(REF, other)
    assert done.returncode == 0, done.stdout + done.stderr
    n_rows = len(REF.read_text().strip().splitlines()) - 1
    assert f"{n_rows} iterations compared: all identical" in done.stdout


def test_a_changed_return_is_named(tmp_path):
    other = tmp_path / "metrics.csv"

    def bump(r):
        if r["iteration"] == "3":
            r["return_mean"] = str(float(r["return_mean"]) * 1.001)

    _rewrite(REF, other, bump)
    done = _run(REF, other)
    assert done.returncode == 1
    lines = [line for line in done.stdout.splitlines() if "return_mean" in line]
    assert len(lines) == 1 and lines[0].startswith("iteration 3:") and "(0.001)" in lines[0]


def test_not_a_metrics_file(tmp_path):
    bad = tmp_path / "x.csv"
    bad.write_text("a,b\n1,2\n")
    done = _run(REF, bad)
    assert done.returncode != 0 and "not a metrics.csv" in done.stderr
