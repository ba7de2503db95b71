"""runlog: atomic run-directory writes and the metrics CSV cut back to a checkpoint."""

import json
import os

import pytest

from mjx_digit import runlog


def test_atomic_write_replaces_whole_files_and_leaves_no_temporaries(tmp_path):
    path = str(tmp_path / "config.json")
    runlog.write_json_atomic(path, {"a": 1})
    runlog.write_json_atomic(path, {"a": 2, "b": [1, 2]})
    assert json.loads(open(path).read()) == {"a": 2, "b": [1, 2]}
    assert os.listdir(tmp_path) == ["config.json"]


def test_a_failed_write_keeps_the_old_file(tmp_path):
    path = str(tmp_path / "status.json")
    runlog.write_json_atomic(path, {"finished": False})
    with pytest.raises(TypeError):
        runlog.write_json_atomic(path, {"bad": object()})  # not JSON: fails before anything is renamed
    assert json.loads(open(path).read()) == {"finished": False}
    assert os.listdir(tmp_path) == ["status.json"]


def test_keep_rows_drops_rows_past_the_checkpoint(tmp_path):
    path = str(tmp_path / "metrics.csv")
    cols = ["iteration", "reward"]
    with open(path, "w") as f:
        f.write("iteration,reward\n1,0.5\n2,0.7\n3,0.9\n")
    assert runlog.keep_rows(path, cols, lambda row: int(row["iteration"]) <= 2) == 2
    assert open(path).read().splitlines() == ["iteration,reward", "1,0.5", "2,0.7"]
    assert runlog.keep_rows(str(tmp_path / "missing.csv"), cols, lambda row: True) == 0
    assert not (tmp_path / "missing.csv").exists()
