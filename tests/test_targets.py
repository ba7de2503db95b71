"""experiments/targets.py: issue 15's targets table from the results folders and its own two rows."""

import hashlib
import json
import pathlib
import subprocess
import sys

import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]
SCRIPT = REPO / "experiments" / "targets.py"
# the committed policy files' hashes: what a folder measured with them records
SHA = {t: hashlib.sha256((REPO / "experiments" / "policies" / f"{t}.npz").read_bytes()).hexdigest()
       for t in ("slope", "stair", "command")}


def _limit(value, status="bracketed"):
    return {"mujoco": {"limit": value, "status": status}}


def _folders(root):
    limits = {"policies": {
        "slope": {"sha256": SHA["slope"], "limits": {"incline": _limit(25.0, "at hi"), "decline": _limit(-9.8)}},
        "stair": {"sha256": SHA["stair"], "limits": {"stair_up": _limit(0.09), "stair_down": _limit(-0.16)}},
        "command": {"sha256": SHA["command"], "limits": {"forward": _limit(0.65), "forward_ramp": _limit(1.0, "at hi"),
                                                         "backward": _limit(-0.1), "sideways": _limit(None, "below lo"),
                                                         "turn": _limit(20.0)}}}}
    cot = {"policy_sha256": {"slope": SHA["slope"], "stair": SHA["stair"]},
           "variants": {"mujoco": {"varying:a": {"group": "varying slope", "success_rate": 0.9},
                                   "varying:b": {"group": "varying slope", "success_rate": 0.5},
                                   "sine:a": {"group": "sinusoid", "success_rate": 1.0}}}}
    rob = {"policy_sha256": {"command": SHA["command"]},
           "rows": [{"policy": "command", "backend": "mujoco", "terrain": "flat", "dynamics": d, "walked_rate": w}
                    for d, w in (("nominal", 1.0), ("mass -15%", 1.0), ("mass +15%", 0.9), ("friction 0.5", 0.8),
                                 ("friction 1.2", 1.0), ("delay +5 ms", 0.85), ("robot-like", 0.0))]}
    for name, doc in (("limits", limits), ("cot", cot), ("robustness", rob)):
        (root / name).mkdir(parents=True)
        (root / name / "results.json").write_text(json.dumps(doc))


def _measured(tasks):
    band = {"success_rate": 1.0, "in_band_frac": 0.96, "in_roll_frac": 0.97, "in_pitch_frac": 1.0, "in_yaw_frac": 1.0,
            "in_height_frac": 0.99, "terrain": "flat"}
    return {"bands": {t: dict(band, in_band_frac=0.96 if t == "command" else 0.4) for t in tasks},
            "pushes": {t: {"front": 1.0, "left": 0.75 if t == "stair" else 0.9, "right": 1.0} for t in tasks},
            "policy_sha256": dict(SHA)}


def test_rows_judge_each_target_from_the_folders(tmp_path, experiment_script):
    mod = experiment_script("targets")
    _folders(tmp_path)
    measured = _measured(mod.TASKS)
    rows = {(r["policy"], r["target"].split(" (")[0]): r for r in mod.rows(tmp_path, measured)}
    met = {k: r["met"] for k, r in rows.items()}
    assert met[("pi_slope", "incline up to +25 deg")] is True  # ">= hi" passes
    assert rows[("pi_slope", "incline up to +25 deg")]["measured"].endswith("(the bracket's end)")
    assert met[("pi_slope", "decline down to -20 deg")] is False
    assert met[("pi_slope", "varying slopes, never trained on")] is False  # the worst variant decides
    assert met[("pi_slope", "sinusoids, never trained on")] is True
    assert met[("pi_stair", "steps up to 0.15 m, up")] is False and met[("pi_stair", "steps up to 0.15 m, down")] is True
    assert met[("pi_command", "0.5 m/s forward")] is True and met[("pi_command", "0.2 m/s backward")] is False
    assert met[("pi_command", "0.2 m/s sideways")] is False  # failing at the easy end is measured, not missing
    assert met[("pi_command", "0.5 m/s forward, ramped as trained")] is True
    assert met[("pi_command", "torso in all bands >= 95 % of live steps")] is True
    assert met[("pi_slope", "torso in all bands >= 95 % of live steps")] is False
    assert met[("pi_stair", "recovers from 120 N, 0.1 s pushes, side and front, in place")] is False
    dyn = [r for r in rows.values() if "mass +-15 %" in r["target"]]
    by = {r["policy"]: r for r in dyn}
    assert by["pi_command"]["met"] is True  # robot-like is not one of the shifts
    assert by["pi_slope"]["met"] is None and by["pi_slope"]["measured"] == "not measured"
    gates = {r["policy"]: r for r in rows.values() if r["target"].startswith("sim-to-sim gate")}
    assert all(r["met"] is None for r in gates.values())  # no gate/ folder here
    (tmp_path / "gate").mkdir()
    (tmp_path / "gate" / "stair.json").write_text(json.dumps({"passed": False, "terrain": "train:stair", "policy_sha256": SHA["stair"],
        "gate": {"episodes": 32, "seconds": 20.0}, "backends": {"mjx": {"success_rate": 0.9}, "mujoco": {"success_rate": 0.7}}}))
    stair = [r for r in mod.rows(tmp_path, measured) if r["policy"] == "pi_stair" and r["target"].startswith("sim-to-sim")]
    assert stair[0]["met"] is False and stair[0]["measured"] == "MJX 0.90, native 0.70 on train:stair"
    text = mod.table(list(rows.values()))
    assert "| pi_command | 0.5 m/s forward | +0.65 m/s | met | limits/ |" in text and "not measured." in text

    # at_target.py's pooled count at the target value is shown beside the limit; the verdict stays the limit's
    (tmp_path / "at_target").mkdir()
    (tmp_path / "at_target" / "results.json").write_text(json.dumps({"entries": [
        {"policy": "stair", "sha256": SHA["stair"], "kind": "stair_down", "value": -0.15, "ok": 51, "episodes": 64,
         "rate": 51 / 64, "stderr": 0.05, "per_seed": [{}] * 4},
        {"policy": "stair", "sha256": SHA["stair"], "kind": "stair_up", "value": 0.12, "ok": 64, "episodes": 64,
         "rate": 1.0, "stderr": 0.0, "per_seed": [{}] * 4}]}))  # not the target value: not shown
    again = {(r["policy"], r["target"].split(" (")[0]): r for r in mod.rows(tmp_path, measured)}
    down, up = again[("pi_stair", "steps up to 0.15 m, down")], again[("pi_stair", "steps up to 0.15 m, up")]
    assert down["measured"] == "-0.16 m; at -0.15 m: 51 of 64 (0.797 +- 0.050, 4 seeds)" and down["met"] is True
    assert down["source"] == "limits/, at_target/"
    assert up["measured"] == rows[("pi_stair", "steps up to 0.15 m, up")]["measured"] and up["source"] == "limits/"

    # without the measured rows they are "not measured", never met
    unmeasured = [r for r in mod.rows(tmp_path, None) if "torso" in r["target"] or "pushes" in r["target"]]
    assert len(unmeasured) == 9 and all(r["met"] is None for r in unmeasured)  # 3 x bands, pushes, phase pushes


def test_the_phase_row_judges_each_direction_over_the_stride(tmp_path, experiment_script):
    """pushes.py phase's folder: met when every direction's share over the push times is >= 80 %, whatever the
    worst single time; a folder measured with another policy file than the committed one is stale."""
    mod = experiment_script("targets")
    times = [3.0, 3.1, 3.2, 3.3, 3.4]
    grid = {"slope": [[1] * 5, [1, 1, 1, 1, 0], [1] * 5],  # left 0.80 over the stride: met
            "stair": [[1] * 5, [1] * 5, [0, 1, 1, 0.5, 1]],  # right 0.70: not met
            "command": [[1] * 5] * 3}
    results = {t: {"policy": mod.common.POLICY[t], "sha256": SHA[t] if t != "command" else "0" * 64,
                   "mujoco": {"success_rate": g, "over_stride": [sum(r) / 5 for r in g],
                              "worst": [min(r) for r in g], "worst_time_s": [times[r.index(min(r))] for r in g]}}
               for t, g in grid.items()}
    (tmp_path / "push_phase").mkdir()
    (tmp_path / "push_phase" / "results.json").write_text(json.dumps(
        {"magnitude_n": 120.0, "push_seconds": 0.1, "directions_deg": [0.0, 90.0, 270.0], "push_times_s": times,
         "results": results}))
    rows = {r["policy"]: r for r in mod.rows(tmp_path, None) if "every phase of a stride" in r["target"]}
    assert rows["pi_slope"]["met"] is True and rows["pi_slope"]["source"] == "push_phase/"
    assert rows["pi_slope"]["measured"] == "front 1.00 (worst 1.00 at 3 s), left 0.80 (worst 0.00 at 3.4 s), right 1.00 (worst 1.00 at 3 s)"
    assert "(3-3.4 s, 5 times; >= 80 % each over the stride)" in rows["pi_slope"]["target"]
    assert rows["pi_stair"]["met"] is False and "right 0.70 (worst 0.00 at 3 s)" in rows["pi_stair"]["measured"]
    assert rows["pi_command"]["met"] is None and rows["pi_command"]["source"] == "push_phase/"
    assert rows["pi_command"]["measured"].startswith("stale: measured with another policy file (sha256 00000000...)")
    # a folder measured with another push than the row's 120 N, 0.1 s is not measured
    doc = json.loads((tmp_path / "push_phase" / "results.json").read_text())
    (tmp_path / "push_phase" / "results.json").write_text(json.dumps(dict(doc, magnitude_n=100.0)))
    assert all(r["measured"] == "not measured" for r in mod.rows(tmp_path, None) if "every phase of a stride" in r["target"])
    # a folder without the front push (the "side and front") gives no verdict
    doc["directions_deg"] = [90.0, 270.0]
    for t in doc["results"].values():
        t["mujoco"] = {k: v[1:] for k, v in t["mujoco"].items()}
    (tmp_path / "push_phase" / "results.json").write_text(json.dumps(doc))
    rows = {r["policy"]: r for r in mod.rows(tmp_path, None) if "every phase of a stride" in r["target"]}
    assert rows["pi_slope"]["met"] is None and rows["pi_slope"]["measured"].endswith("; front not measured")


def test_a_folder_measured_with_another_policy_file_is_stale(tmp_path, experiment_script, monkeypatch):
    """A row whose folder records another hash than the committed policy file's, or none, is not judged
    (met None) and says to rerun it; an at_target count of another file is not shown, marked stale instead."""
    mod = experiment_script("targets")
    _folders(tmp_path)
    measured = _measured(mod.TASKS)
    doc = json.loads((tmp_path / "limits" / "results.json").read_text())
    doc["policies"]["slope"]["sha256"] = "ab" * 32
    (tmp_path / "limits" / "results.json").write_text(json.dumps(doc))
    doc = json.loads((tmp_path / "robustness" / "results.json").read_text())
    del doc["policy_sha256"]
    (tmp_path / "robustness" / "results.json").write_text(json.dumps(doc))
    (tmp_path / "at_target").mkdir()
    (tmp_path / "at_target" / "results.json").write_text(json.dumps({"entries": [
        {"policy": "stair", "sha256": "cd" * 32, "kind": "stair_down", "value": -0.15, "ok": 51, "episodes": 64,
         "rate": 51 / 64, "stderr": 0.05, "per_seed": [{}] * 4}]}))
    rows = {(r["policy"], r["target"].split(" (")[0]): r for r in mod.rows(tmp_path, dict(measured, policy_sha256={}))}
    incline = rows[("pi_slope", "incline up to +25 deg")]
    assert incline["met"] is None and incline["source"] == "limits/"
    assert incline["measured"] == ("stale: measured with another policy file (sha256 abababab...); "
                                   "rerun `python experiments/limits.py`")
    rob = rows[("pi_command", "walks under mass +-15 %, friction 0.5-1.2, +5 ms delay")]
    assert rob["met"] is None and rob["measured"].startswith("stale: no policy hash recorded") and rob["source"] == "robustness/"
    down = rows[("pi_stair", "steps up to 0.15 m, down")]  # the limit's verdict, the stale count not shown
    assert down["met"] is True and "51 of 64" not in down["measured"] and down["source"] == "limits/, at_target/"
    assert down["measured"].startswith("-0.16 m; at -0.15 m: stale: measured with another policy file (sha256 cdcdcdcd...)")
    bands = [r for k, r in rows.items() if "torso" in k[1] or k[1] == "recovers from 120 N, 0.1 s pushes, side and front, in place"]
    assert len(bands) == 6 and all(r["met"] is None and r["measured"].startswith("stale: no policy hash recorded")
                                   and r["source"] == "targets/" for r in bands)
    assert rows[("pi_stair", "steps up to 0.15 m, up")]["met"] is False  # a fresh entry is judged as before
    # the committed pi_command replaced by another file: every row measured with the old one goes stale
    _folders(tmp_path / "fresh")
    fresh = mod.rows(tmp_path / "fresh", measured)
    other = tmp_path / "command.npz"
    other.write_bytes(b"another policy")
    monkeypatch.setitem(mod.common.POLICY, "command", str(other))
    now = mod.rows(tmp_path / "fresh", measured)
    assert len(now) == len(fresh)
    for r, was in zip(now, fresh):  # the same rows in the same order
        if r["policy"] != "pi_command":
            assert r == was  # the other policies' rows as they were
        elif was["met"] is not None:  # every judged pi_command row (limits, robustness, bands, pushes) goes stale
            assert r["met"] is None and r["measured"].startswith(
                f"stale: measured with another policy file (sha256 {SHA['command'][:8]}...)"), was["target"]
    assert sum(r["measured"].startswith("stale") for r in now) == 8  # 5 limits, bands, pushes, robustness


def test_file_sha256_is_the_hash_of_the_bytes(tmp_path, experiment_script):
    common = experiment_script("targets").common
    f = tmp_path / "p.npz"
    f.write_bytes(b"\x00policy\xff" * 1000)
    assert common.file_sha256(f) == hashlib.sha256(f.read_bytes()).hexdigest() == common.file_sha256(str(f))
    assert common.policy_sha256s(["slope", "command"]) == {t: SHA[t] for t in ("slope", "command")}
    assert common.policy_file_sha256(str(f)) == common.file_sha256(f) and common.policy_file_sha256("hand-tuned-slope") is None


def test_quick_run_measures_the_two_rows_and_table_only_keeps_them(tmp_path):
    out = tmp_path / "targets"
    p = subprocess.run([sys.executable, str(SCRIPT), "--quick", "--workers", "1", "--out", str(out)],
                       capture_output=True, text=True, cwd=REPO, timeout=600)
    assert p.returncode == 0, p.stderr
    doc = json.loads((out / "results.json").read_text())
    m = doc["measured"]
    assert set(m["bands"]) == set(m["pushes"]) == {"slope", "stair", "command"}
    for task in m["bands"]:
        assert 0.0 <= m["bands"][task]["in_band_frac"] <= m["bands"][task]["in_roll_frac"] <= 1.0
        assert set(m["pushes"][task]) == {"front", "left", "right"}
    assert "| pi_slope | torso in all bands" in (out / "table.md").read_text()
    p = subprocess.run([sys.executable, str(SCRIPT), "--table-only", "--out", str(out)], capture_output=True, text=True,
                       cwd=REPO, timeout=300)
    assert p.returncode == 0, p.stderr
    again = json.loads((out / "results.json").read_text())
    assert again["measured"] == m and again["command"] == doc["command"] and "--quick" in again["command"]
    p = subprocess.run([sys.executable, str(SCRIPT), "--backend", "mjx", "--out", str(tmp_path / "x")],
                       capture_output=True, text=True, cwd=REPO, timeout=300)
    assert p.returncode == 2 and "native" in p.stderr and not (tmp_path / "x" / "results.json").exists()
