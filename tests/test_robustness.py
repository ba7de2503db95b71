"""experiments/robustness.py --merge-into: one policy's rows re-measured replace its old ones, the others stay."""

import json

import pytest


def _rows(policy, terrain, rate, mod):
    return [{"policy": policy, "terrain": terrain, "backend": "mujoco", "dynamics": d, "walked_rate": rate} for d in mod.SHIFTS]


def test_merge_into_replaces_only_the_policies_measured(tmp_path, experiment_script):
    mod = experiment_script("robustness")
    old = _rows("slope", "slope:13", 0.5, mod) + _rows("stair", "stairs:0.4,0.085", 0.25, mod)
    (tmp_path / "results.json").write_text(json.dumps({"episodes": 16, "seconds": 20.0, "rows": old, "command": "first",
                                                       "policy_sha256": {"slope": "a" * 64, "stair": "b" * 64}}))
    new = [dict(r, settled_frac=0.9) for r in _rows("stair", "stairs:0.4,0.085", 1.0, mod)]  # a metric the old run lacks
    rows, command, sha256 = mod._merged(tmp_path, new, ["stair"], 16, 20.0, "second", {"stair": "c" * 64})
    assert [r["walked_rate"] for r in rows if r["policy"] == "slope"] == [0.5] * len(mod.SHIFTS)
    assert [r["walked_rate"] for r in rows if r["policy"] == "stair"] == [1.0] * len(mod.SHIFTS)
    assert command.startswith("first ; second")
    assert sha256 == {"slope": "a" * 64, "stair": "c" * 64}  # the kept rows' hash kept, the re-measured one's new
    mod._write(tmp_path, 16, 20.0, rows, command, sha256)
    again = json.loads((tmp_path / "results.json").read_text())
    assert again["rows"] == rows and again["policy_sha256"] == sha256 and (tmp_path / "robustness.png").stat().st_size > 0
    assert "settled_frac" in (tmp_path / "results.csv").read_text().splitlines()[0]
    with pytest.raises(SystemExit) as e:  # another protocol does not merge
        mod._merged(tmp_path, new, ["stair"], 4, 5.0, "quick", {})
    assert e.value.code == 2


def _full(policy, rate, mod):
    return [r for ter in mod.TERRAINS[policy] for r in _rows(policy, ter, rate, mod)]


def test_merge_from_takes_an_earlier_runs_rows_without_measuring(tmp_path, experiment_script, capsys):
    mod = experiment_script("robustness")
    into, run = tmp_path / "into", tmp_path / "run"
    into.mkdir(), run.mkdir()
    (into / "results.json").write_text(json.dumps(
        {"episodes": 16, "seconds": 20.0, "rows": _full("slope", 0.5, mod) + _full("stair", 0.25, mod), "command": "first",
         "policy_sha256": {"slope": "a" * 64, "stair": "b" * 64}}))
    (run / "results.json").write_text(json.dumps(
        {"episodes": 16, "seconds": 20.0, "rows": _full("slope", 0.9, mod) + _full("command", 0.1, mod), "command": "second",
         "policy_sha256": {"slope": "c" * 64, "command": "d" * 64}}))
    assert mod.main(["--policies", "slope", "--merge-into", str(into), "--merge-from", str(run)]) == 0
    merged = json.loads((into / "results.json").read_text())
    by = {p: sorted({r["walked_rate"] for r in merged["rows"] if r["policy"] == p}) for p in ("slope", "stair", "command")}
    assert by == {"slope": [0.9], "stair": [0.25], "command": []}  # the run's other policy is not taken
    assert merged["policy_sha256"] == {"stair": "b" * 64, "slope": "c" * 64}  # each row's hash comes with it
    assert merged["command"].startswith("first ; second (from ") and (into / "robustness.png").stat().st_size > 0
    for argv, word in ((["--policies", "stair", "--merge-into", str(into), "--merge-from", str(run)], "lacks"),
                       (["--policies", "slope", "--merge-from", str(run)], "needs --merge-into"),
                       (["--policies", "slope", "--merge-into", str(into), "--merge-from", str(tmp_path)], "cannot read"),
                       (["--policies", "slope", "--merge-into", str(tmp_path), "--merge-from", str(run)], "--merge-into: cannot read")):
        with pytest.raises(SystemExit) as e:
            mod.main(argv)
        assert e.value.code == 2 and word in capsys.readouterr().err


def test_merge_into_a_folder_it_cannot_merge_is_refused_before_measuring(tmp_path, experiment_script, capsys, monkeypatch):
    mod = experiment_script("robustness")
    import mjx_digit.evaluation as evaluation

    monkeypatch.setattr(evaluation, "run", lambda *a, **k: pytest.fail("measured before checking --merge-into"))
    with pytest.raises(SystemExit) as e:
        mod.main(["--policies", "command", "--merge-into", str(tmp_path)])
    assert e.value.code == 2 and "--merge-into: cannot read" in capsys.readouterr().err


def test_the_finer_step_shifts_run_natively_only_and_the_report_marks_their_mjx_cells(tmp_path, experiment_script,
                                                                                       monkeypatch):
    """--backend both: the MJX evaluation gets no timestep_ms shift (evaluation refuses it there), the native one
    every shift; the report shows '-' where MJX has no row."""
    import types

    import numpy as np

    mod = experiment_script("robustness")
    import mjx_digit.evaluation as evaluation

    assert mod.NATIVE_ONLY and all("timestep_ms" in mod.SHIFTS[lab] for lab in mod.NATIVE_ONLY)
    seen = []

    def fake_run(policy, scenarios, episodes, seconds, backend="mjx", **kw):
        seen.append((backend, [sc.dynamics for sc in scenarios]))
        s = len(scenarios)
        return types.SimpleNamespace(episodes={"success": np.ones((s, episodes)), "distance_m": np.full((s, episodes), 9.0)},
                                     summaries=[{"success_rate": 1.0}] * s, ground="flat")

    monkeypatch.setattr(evaluation, "run", fake_run)
    out = tmp_path / "robustness"
    assert mod.main(["--policies", "command", "--backend", "both", "--out", str(out)]) == 0
    by = dict(seen)
    assert by["mujoco"] == list(mod.SHIFTS.values())
    assert by["mjx"] == [spec for lab, spec in mod.SHIFTS.items() if lab not in mod.NATIVE_ONLY]
    line = next(l for l in mod.report(tmp_path).splitlines() if l.startswith("| command | flat | mjx |"))
    assert line.count(" - ") == len(mod.NATIVE_ONLY) and "1.00" in line
