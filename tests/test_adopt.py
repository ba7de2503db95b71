"""experiments/adopt.py: the one adoption recipe per task, its saved results and its resume."""

import json

import pytest


def _results(tmp_path):
    """A results root with at_target entries of two policies and limits of two, as the committed files hold them."""
    (tmp_path / "at_target").mkdir(parents=True)
    (tmp_path / "limits").mkdir()
    at = {"experiment": "at_target", "entries": [
        {"policy": "stair", "kind": "stair_up", "value": 0.15, "ok": 67, "episodes": 96},
        {"policy": "slope", "kind": "incline", "value": 25.0, "ok": 32, "episodes": 32},
        {"policy": "stair", "kind": "stair_down", "value": -0.15, "ok": 127, "episodes": 128}]}
    (tmp_path / "at_target" / "results.json").write_text(json.dumps(at))
    (tmp_path / "at_target" / "previous_stair_policy.json").write_text(json.dumps(
        {"experiment": "at_target", "note": "older", "entries": [{"policy": "stair", "ok": 38}], "history": [{"note": "oldest"}]}))
    lim = {"experiment": "limits", "policies": {"stair": {"stair_up": 0.145}, "slope": {"incline": 28.1}}}
    (tmp_path / "limits" / "results.json").write_text(json.dumps(lim))
    return tmp_path


def test_plan_per_task(experiment_script, tmp_path):
    ad = experiment_script("adopt")
    for task in ad.TASKS:
        names = [s.name for s in ad.plan(task, tmp_path)]
        assert names[0] == "save" and names.index("limits") < names.index("limits_merge") < names.index("targets")
        assert names.index("robustness") < names.index("robustness_merge") and names[-1].startswith("render_")
        assert names.index("targets") < names.index("report") and len(set(names)) == len(names)
        no_render = [s.name for s in ad.plan(task, tmp_path, render=False)]
        assert no_render[-1] == "report" and not any(n.startswith("render_") for n in no_render)
        argv = {s.name: s.argv for s in ad.plan(task, tmp_path)}
        assert f"experiments/policies/{task}.npz" in argv["gate"] and argv["limits"][argv["limits"].index("--policies") + 1] == task
    stair = [s.name for s in ad.plan("stair", tmp_path)]
    assert {"stair_bands", "stair_actions", "at_target_stair_up", "at_target_stair_down"} <= set(stair)
    assert "slope_sweep" in [s.name for s in ad.plan("slope", tmp_path)] and "slope_sweep" not in stair
    with pytest.raises(ad.AdoptError, match="unknown task 'walk'"):
        ad.plan("walk", tmp_path)


def test_save_moves_the_entries_and_keeps_the_history(experiment_script, tmp_path):
    ad = experiment_script("adopt")
    res, work = _results(tmp_path / "results"), tmp_path / "work"
    moved = ad.save_previous("stair", res, work, "replaced by X")
    assert moved == {"entries": 2, "history": 2}
    at = json.loads((res / "at_target" / "results.json").read_text())
    assert [e["policy"] for e in at["entries"]] == ["slope"]
    prev = json.loads((res / "at_target" / "previous_stair_policy.json").read_text())
    assert prev["note"] == "replaced by X" and [e["ok"] for e in prev["entries"]] == [67, 127]
    assert [h["note"] for h in prev["history"]] == ["older", "oldest"] and prev["history"][0]["entries"] == [{"policy": "stair", "ok": 38}]
    assert json.loads((work / "lim_old" / "results.json").read_text())["policies"] == {"slope": {"incline": 28.1}}
    assert json.loads((work / "limits_before.json").read_text())["policies"]["stair"] == {"stair_up": 0.145}
    with pytest.raises(ad.AdoptError, match="--note"):
        ad.save_previous("stair", res, work, "  ")
    (res / "limits" / "results.json").write_text("{not json")
    with pytest.raises(ad.AdoptError, match="not a results file"):
        ad.save_previous("slope", res, work, "n")


def test_a_failed_step_stops_and_the_same_command_resumes(experiment_script, tmp_path):
    ad = experiment_script("adopt")
    res, work = _results(tmp_path / "results"), tmp_path / "work"
    calls, fail_at = [], {"gate"}

    def runner(argv):
        name = next(s.name for s in ad.plan("stair", work, render=False) if s.argv == tuple(argv))
        calls.append(name)
        return 1 if name in fail_at else 0

    with pytest.raises(ad.AdoptError, match="step gate exited with status 1"):
        ad.run("stair", "n", work, res, render=False, runner=runner, log=lambda *a: None)
    assert calls[-1] == "gate" and "report" not in calls
    done = json.loads((work / "done.json").read_text())["done"]
    assert done[0] == "save" and done[-1] == "limits_merge"
    fail_at.clear()
    calls.clear()
    ran = ad.run("stair", "n", work, res, render=False, runner=runner, log=lambda *a: None)
    assert ran[0] == "gate" and ran[-1] == "report" and calls == ran  # save and the finished steps not rerun
    # the entries were moved once: the resumed run did not move the (now empty) stair entries again
    assert len(json.loads((res / "at_target" / "previous_stair_policy.json").read_text())["entries"]) == 2
    # --restart measures everything again but does not save again (that would move this run's new entries)
    calls.clear()
    again = ad.run("stair", "n", work, res, render=False, restart=True, runner=runner, log=lambda *a: None)
    assert again[0] == "at_target_stair_up" and "save" not in again and again == calls
    assert len(json.loads((res / "at_target" / "previous_stair_policy.json").read_text())["entries"]) == 2
    with pytest.raises(ad.AdoptError, match="holds an adoption of 'stair'"):
        ad.run("slope", "n", work, res, render=False, runner=runner, log=lambda *a: None)
    (work / "done.json").write_text("[]")
    with pytest.raises(ad.AdoptError, match="not this script's state file"):
        ad.run("stair", "n", work, res, render=False, runner=runner, log=lambda *a: None)


def test_cli_dry_run_and_bad_input(experiment_script, capsys):
    ad = experiment_script("adopt")
    assert ad.main(["command", "--dry-run", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert rows[0] == {"name": "save", "argv": []} and any(r["name"] == "push_recovery" for r in rows)
    assert ad.main(["walk", "--dry-run"]) == 2
    assert "unknown task 'walk'" in capsys.readouterr().err
    assert ad.main(["slope"]) == 2  # no --note: nothing is moved
    assert "--note" in capsys.readouterr().err
