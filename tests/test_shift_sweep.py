"""experiments/shift_sweep.py: success and distance against the size of a dynamics shift."""

import json
import pathlib
import subprocess
import sys

REPO = pathlib.Path(__file__).resolve().parents[1]
SCRIPT = REPO / "experiments" / "shift_sweep.py"


def _run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, cwd=REPO, timeout=600)


def test_quick_sweep_of_two_policies_writes_the_points_and_the_report(tmp_path, experiment_script):
    out = tmp_path / "shift_sweep"
    p = _run("--quick", "--workers", "1", "--policies", "masked=slope,stair", "--out", str(out))
    assert p.returncode == 0, p.stderr[-2000:]
    doc = json.loads((out / "results.json").read_text())
    assert list(doc["policies"]) == ["masked", "stair"] and doc["policies"]["stair"]["terrain"] == "train:stair"
    for entry in doc["policies"].values():
        per = entry["shifts"]["mujoco"]
        assert {k: [q["value"] for q in v] for k, v in per.items()} == {k: list(v) for k, v in doc["values"].items()}
        assert all(0.0 <= q["success_rate"] <= 1.0 for v in per.values() for q in v)
        nominal = next(q for q in per["mass"] if q["value"] == 1.0)
        assert nominal["success_rate"] == 1.0 and nominal["distance_m_mean"] > 0.3  # 4 s at about 0.3 m/s
    assert (out / "shift_sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len((out / "results.csv").read_text().strip().splitlines()) == 1 + 2 * sum(len(v) for v in doc["values"].values())
    mod = experiment_script("shift_sweep")
    text = mod.report(tmp_path)
    assert "| masked (mujoco) |" in text and "| stair (mujoco) |" in text and "shift_sweep.png" in text
    assert doc["friction_directions"] == mod.FRICTION_DIRECTIONS and "half applied" not in text
    del doc["friction_directions"]  # a run from before the friction fix: its report says so
    (out / "results.json").write_text(json.dumps(doc))
    assert "half applied" in mod.report(tmp_path)
    assert mod.report(tmp_path / "nowhere") == ""


def test_bad_policies_are_exit_2(tmp_path):
    for bad, why in (("masked=nowhere.npz", "no such policy file"), ("a=slope,a=stair", "repeated"), ("", "empty")):
        p = _run("--quick", "--policies", bad, "--out", str(tmp_path / "x"))
        assert p.returncode == 2 and why in p.stderr, (bad, p.stderr)
    assert not (tmp_path / "x" / "results.json").exists()
