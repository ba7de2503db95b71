"""experiments/sweeps.py: tiny native runs of the Section V sweeps, bad input, and report()."""

from __future__ import annotations

import json
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "experiments" / "sweeps.py"
TINY = ["--backend", "mujoco", "--workers", "1", "--episodes", "1", "--seconds", "2"]


def sweep(*args, check=True):
    proc = subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, cwd=ROOT, timeout=300)
    if check:
        assert proc.returncode == 0, proc.stderr
    return proc


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """A results root holding a tiny slope sweep (0 and 5 deg), velocity run and CoT table."""
    root = tmp_path_factory.mktemp("results")
    sweep("slope-sweep", "--quick", "--angles", "0,5,5", *TINY, "--out", str(root / "slope_sweep"))
    sweep("velocity", "--quick", "--velocities", "0.2", *TINY[:-1], "1", "--out", str(root / "velocity-quick"))
    sweep("cot", "--quick", *TINY, "--out", str(root / "cot-quick"))
    return root


def test_slope_sweep_files(results):
    d = results / "slope_sweep"
    for name in ("results.json", "results.csv", "slope_sweep.png"):
        assert (d / name).is_file(), name
    assert (d / "slope_sweep.png").read_bytes().startswith(b"\x89PNG")
    res = json.loads((d / "results.json").read_text())
    assert res["angles_deg"] == [0.0, 5.0]
    sys.path.insert(0, str(ROOT / "experiments"))
    import common

    assert res["policy_sha256"] == common.file_sha256(res["policy"])  # the file measured, beside its path
    assert res["backends"] == ["mujoco"] and res["episodes"] == 1 and res["seconds"] == 2.0
    assert "slope-sweep" in res["command"] and res["wall_s"]["mujoco"] > 0
    per = res["per_backend"]["mujoco"]
    assert [r["angle_deg"] for r in per] == [0.0, 5.0]
    for r in per:
        assert 0.0 <= r["success_rate"] <= 1.0
        assert 0 < r["steps_mean"] <= 2.0 / 0.008 + 1
        assert 0.0 <= r["in_band_frac"] <= 1.0
    assert per[0]["distance_m_mean"] > 0
    assert len(res["episode_metrics"]["mujoco"]["success"]) == 2  # (S, E) = (2, 1)
    lines = (d / "results.csv").read_text().splitlines()
    assert len(lines) == 3 and lines[0].startswith("backend,angle_deg")


def test_velocity_files(results):
    d = results / "velocity-quick"
    assert (d / "velocity.png").read_bytes().startswith(b"\x89PNG")
    res = json.loads((d / "results.json").read_text())
    assert res["velocities_mps"] == [0.2]
    per = res["per_backend"]["mujoco"]
    assert {r["terrain_name"] for r in per} == {"incline", "decline", "varying slope", "sinusoid", "stairs"}
    assert all(r["target_mps"] == 0.2 and 0 <= r["success_rate"] <= 1 for r in per)


def test_cot_files(results):
    d = results / "cot-quick"
    assert (d / "cot.png").read_bytes().startswith(b"\x89PNG")
    res = json.loads((d / "results.json").read_text())
    assert set(res["policy_sha256"]) == set(res["policies"]) == {"slope", "stair"}
    pooled = res["per_backend"]["mujoco"]
    assert list(pooled) == ["slope", "varying slope", "sinusoid", "stairs"]
    assert pooled["slope"]["episodes"] == 5 and pooled["stairs"]["episodes"] == 3
    for g in pooled.values():
        assert 0 <= g["success_rate"] <= 1
        assert g["cot_mean"] is None or g["cot_mean"] > 0
    header = (d / "cot.csv").read_text().splitlines()[0]
    assert "paper_cot_mean" in header and "cot_mean_mujoco" in header and "cot_pos_mean_mujoco" in header


@pytest.mark.parametrize("argv", [
    ["slope-sweep", "--angles", "5,0,1"],  # empty range
    ["slope-sweep", "--angles", "0,5,0"],  # no step
    ["slope-sweep", "--angles", "0,40,10"],  # beyond the terrain's limit
    ["no-such-experiment"],
    ["velocity", "--velocities", ","],
    ["cot", "--episodes", "0"],
])
def test_bad_input_exits_2_and_writes_nothing(tmp_path, argv):
    out = tmp_path / "out"
    proc = sweep(*TINY, *argv, "--out", str(out), check=False)  # argv last: its options win
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    assert "error" in proc.stderr
    assert not out.exists()


def test_report(results):
    sys.path.insert(0, str(ROOT / "experiments"))
    import sweeps

    md = sweeps.report(results)
    assert "| angle (deg) | success (native)" in md
    assert "| 0 | " in md and "| 5 | " in md
    assert "![slope sweep](slope_sweep/slope_sweep.png)" in md
    assert "![terrain vs target velocity](velocity-quick/velocity.png)" in md
    assert "Interpretation: success >= 80% from" in md or "no angle reaches" in md
    assert "Command: `python experiments/sweeps.py slope-sweep" in md
    assert "| slope | 0.1704 ± 0.0339 | 0.2594 ± 0.0176 |" in md and "![cost of transport](cot-quick/cot.png)" in md
    assert "Not run yet" not in md
    empty = sweeps.report(results / "nothing-here")
    assert empty.count("Not run yet") == 3
