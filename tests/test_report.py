"""experiments/report.py: REPORT.md from the committed Section V results, every section present."""

import pathlib
import subprocess
import sys

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "experiments"))


def test_report_of_the_committed_results(tmp_path):
    out = tmp_path / "REPORT.md"
    done = subprocess.run([sys.executable, str(REPO / "experiments" / "report.py"), "--out", str(out)],
                          capture_output=True, text=True, cwd=REPO, timeout=120)
    assert done.returncode == 0, done.stderr
    text = out.read_text()
    for heading in ("Slope sweep", "Terrain vs target velocity", "Cost of transport", "Limits", "Push recovery",
                    "Phase portrait", "stair", "Unseen dynamics", "Videos"):
        assert heading in text, heading
    assert "could not be rendered" not in text and "No results" not in text
    # every figure the report shows exists
    import re

    for link in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text):
        assert (REPO / "experiments" / "results" / link).is_file(), link


def test_missing_results_folder_is_bad_input(tmp_path):
    done = subprocess.run([sys.executable, str(REPO / "experiments" / "report.py"), "--results", str(tmp_path / "no")],
                          capture_output=True, text=True, cwd=REPO, timeout=60)
    assert done.returncode == 2 and "no results folder" in done.stderr
