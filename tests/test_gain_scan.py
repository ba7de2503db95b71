"""experiments/gain_scan.py: a scaled copy changes exactly one matrix entry; a tiny native scan writes its
rows; a bad entry exits 2 with nothing written."""

import json
import pathlib
import subprocess
import sys

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[1]
SCRIPT = REPO / "experiments" / "gain_scan.py"
POLICY = REPO / "experiments" / "policies" / "command.npz"
sys.path.insert(0, str(SCRIPT.parent))

import gain_scan  # noqa: E402

from mjx_digit import policy  # noqa: E402


def test_scaled_copy_changes_one_entry(tmp_path):
    path = gain_scan.scaled_copy(str(POLICY), "y_shift", "e_vy", 2.0, tmp_path)
    a, b = np.load(POLICY), np.load(path)
    i, j = policy.ACTION_NAMES.index("y_shift"), policy.OBS_NAMES.index("e_vy")
    diff = np.argwhere(a["M"] != b["M"])
    assert diff.tolist() == [[i, j]] and b["M"][i, j] == 2.0 * a["M"][i, j]
    assert all(np.array_equal(a[k], b[k]) for k in a.files if k != "M")


def test_tiny_scan_and_bad_entry(tmp_path):
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, str(SCRIPT), "--policy", str(POLICY), "--entry", "y_shift/e_vy", "--scales", "0", "1",
                        "--speed", "0", "--lateral", "0.1", "--episodes", "1", "--seconds", "1", "--workers", "1",
                        "--out", str(out)], capture_output=True, text=True, cwd=REPO, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    doc = json.loads((out / "results.json").read_text())
    assert [row["scale"] for row in doc["rows"]] == [0.0, 1.0] and all(row["success_rate"] == 1.0 for row in doc["rows"])
    assert "| 1 | 0 | 0.1 | 1.00 |" in (out / "table.md").read_text()
    bad = subprocess.run([sys.executable, str(SCRIPT), "--policy", str(POLICY), "--entry", "y_shift/roll",
                          "--out", str(tmp_path / "bad")], capture_output=True, text=True, cwd=REPO, timeout=300)
    assert bad.returncode == 2 and "y_shift/roll" in bad.stderr and not (tmp_path / "bad" / "results.json").exists()
