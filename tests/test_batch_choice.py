"""experiments/batch_choice.py: each batch's export at each time since launch, evaluated natively (a tiny
run on two copies of the committed slope policy), and bad archives refused (exit 2)."""

import io
import json
import pathlib
import shutil
import subprocess
import sys
import tarfile

REPO = pathlib.Path(__file__).resolve().parents[1]
SCRIPT = REPO / "experiments" / "batch_choice.py"
SLOPE = REPO / "experiments" / "policies" / "slope.npz"


def _archive(path: pathlib.Path, exports):
    with tarfile.open(path, "w:gz") as tar:
        index = []
        for i, (s, it) in enumerate(exports):
            name = f"policy_{i:04d}.npz"
            tar.add(SLOPE, arcname=name)
            index.append({"file": name, "s": s, "iteration": it})
        data = json.dumps(index).encode()
        info = tarfile.TarInfo("snapshots.json")
        info.size = len(data)
        tar.addfile(info, io.BytesIO(data))


def test_picks_the_last_export_before_each_time_and_evaluates_it(tmp_path):
    _archive(tmp_path / "snaps_64x8.tar.gz", [(40.0, 1), (50.0, 2)])
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, str(SCRIPT), str(tmp_path / "snaps_64x8.tar.gz"), "--at", "30", "45", "60",
                        "--seconds", "1", "--episodes", "2", "--workers", "1", "--out", str(out)],
                       capture_output=True, text=True, cwd=REPO, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    doc = json.loads((out / "results.json").read_text())
    assert json.loads(r.stdout) == doc
    (b,) = doc["batches"]
    assert (b["directions"], b["episodes_per_direction"], b["rollouts"]) == (64, 8, 1024)
    rows = b["rows"]
    assert rows[0]["success_rate"] is None and rows[0]["iteration"] == 0  # nothing exported by 30 s
    assert [r["iteration"] for r in rows[1:]] == [1, 2] and [r["export_s"] for r in rows[1:]] == [40.0, 50.0]
    assert all(r["success_rate"] == 1.0 for r in rows[1:])  # the committed policy stands 1 s
    assert doc["start"]["success_rate"] == 1.0
    assert "| 64 x 8 | 1024 | - | 1.00 (it 1) | 1.00 (it 2) | 2 in 50 s |" in (out / "table.md").read_text()


def test_bad_archives_are_refused(tmp_path):
    _archive(tmp_path / "snaps_64x8.tar.gz", [(40.0, 1)])
    shutil.copy(tmp_path / "snaps_64x8.tar.gz", tmp_path / "exports.tar.gz")
    (tmp_path / "snaps_8x8.tar.gz").write_bytes(b"not a tar file")
    for name, why in (("exports.tar.gz", "snaps_DxE"), ("snaps_8x8.tar.gz", "not a readable")):
        r = subprocess.run([sys.executable, str(SCRIPT), str(tmp_path / name), "--out", str(tmp_path / "o")],
                           capture_output=True, text=True, cwd=REPO, timeout=300)
        assert r.returncode == 2 and why in r.stderr, r.stderr
        assert not (tmp_path / "o" / "results.json").exists()
