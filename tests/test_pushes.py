"""experiments/pushes.py (push recovery, phase portrait, stair actions) and the push itself, natively,
at tiny sizes (a few seconds of simulated walking each)."""

from __future__ import annotations

import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "experiments" / "pushes.py"
COMMAND = str(ROOT / "experiments" / "policies" / "command.npz")


def _run(*args, timeout=120):
    return subprocess.run([sys.executable, str(SCRIPT), *args, "--backend", "mujoco", "--workers", "1"],
                          capture_output=True, text=True, timeout=timeout, cwd=ROOT)


def test_recovery_tiny(tmp_path):
    out = tmp_path / "push_recovery-quick"  # where report() looks when there is no full run
    p = _run("recovery", "--magnitudes", "0,150", "--directions", "90", "--episodes", "1", "--seconds", "3",
             "--push-at", "1", "--speeds", "0", "--out", str(out))
    assert p.returncode == 0, p.stderr
    doc = json.loads((out / "results.json").read_text())
    assert doc["magnitudes_n"] == [0.0, 150.0] and doc["directions_deg"] == [90.0]
    assert doc["policy"] == COMMAND and len(doc["policy_sha256"]) == 64
    grid = np.asarray(doc["results"]["in_place"]["mujoco"]["success_rate"], float)
    assert grid.shape == (2, 1)
    assert np.all((grid >= 0) & (grid <= 1))
    assert (out / "results.csv").read_text().count("\n") == 3  # header + 2 cells
    assert (out / "push_recovery.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    sys.path.insert(0, str(ROOT / "experiments"))
    import pushes

    md = pushes.report(tmp_path)
    assert "| 150 |" in md and "![push recovery](push_recovery-quick/push_recovery.png)" in md
    assert md.count("No results yet") == 3  # phase, portrait and stair actions not run here


def test_phase_tiny_a_hard_push_fails_at_every_time_and_none_recovers(tmp_path):
    """pi_command in place, pushed left at two times: 400 N throws it over at both, 0 N at neither; the
    share over the stride is the mean of the times, the worst time named."""
    common = ("phase", "--policies", "command", "--directions", "90", "--push-times", "1.0,1.2", "--episodes", "1",
              "--seconds", "3")
    hard, none = tmp_path / "push_phase-quick", tmp_path / "zero"
    p = _run(*common, "--magnitudes", "400", "--out", str(hard))
    assert p.returncode == 0, p.stderr
    doc = json.loads((hard / "results.json").read_text())
    cell = doc["results"]["command"]["mujoco"]
    assert doc["push_times_s"] == [1.0, 1.2] and cell["success_rate"] == [[0.0, 0.0]]
    assert cell["over_stride"] == [0.0] and cell["worst_time_s"] == [1.0]
    sys.path.insert(0, str(ROOT / "experiments"))
    import common as experiments_common

    assert doc["results"]["command"]["sha256"] == experiments_common.file_sha256(COMMAND)  # the file measured
    assert (hard / "results.csv").read_text().count("\n") == 3  # header + 2 cells
    assert (hard / "push_phase.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    p = _run(*common, "--magnitudes", "0", "--out", str(none))
    assert p.returncode == 0, p.stderr
    assert json.loads((none / "results.json").read_text())["results"]["command"]["mujoco"]["over_stride"] == [1.0]
    sys.path.insert(0, str(ROOT / "experiments"))
    import pushes

    md = pushes.report(tmp_path)
    assert "| command | 0.00 (worst 0.00 at 1 s) |" in md and "push_phase-quick/push_phase.png" in md


def test_portrait_tiny(tmp_path):
    out = tmp_path / "pp"
    p = _run("portrait", "--push", "80,0.1,90,2", "--seconds", "4.5", "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert (out / "phase_portrait.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    doc = json.loads((out / "results.json").read_text())
    r = doc["results"]["mujoco"]
    assert r["push_logged_s"] is not None and abs(r["push_logged_s"][0] - 2.0) < 1e-6
    assert isinstance(r["returned"], bool)
    lines = (out / "timeseries.csv").read_text().splitlines()
    assert len(lines) == 1 + round(4.5 / 0.008)
    assert "hip_roll_q_rad" in lines[0] and "knee_qd_rad_s" in lines[0]


def test_big_lateral_push_knocks_over_and_force_is_logged_in_window():
    from mjx_digit import evaluation

    at, dur = 1.0, 0.2
    r = evaluation.run(COMMAND, [evaluation.Scenario(speed=0.0),
                                 evaluation.Scenario(speed=0.0, pushes=(f"600,{dur},90,{at}",))],
                       1, 3.0, backend="mujoco", log=True, workers=1)
    assert r.episodes["success"][0, 0] == 1.0  # unpushed: stays up
    assert r.episodes["success"][1, 0] == 0.0  # pushed: falls
    f = np.linalg.norm(np.asarray(r.logs.force, float), axis=-1)  # (S, E, T)
    assert np.all(f[0, 0] == 0)
    on = np.nonzero(f[1, 0] > 0)[0]
    dt = 0.008
    assert on[0] == round(at / dt)  # starts exactly at the push
    assert np.all(np.diff(on) == 1)  # one contiguous window
    # ends at at + dur; the log may hold one extra control step (t = 1.2 s vs the float32 end 1.2000000477)
    assert round(dur / dt) <= len(on) <= round(dur / dt) + 1
    np.testing.assert_allclose(f[1, 0, on], 600.0, rtol=1e-5)
    # pointing to the robot's left (heading ~ 0 at the start): +y in the world
    assert np.all(np.asarray(r.logs.force)[1, 0, on, 1] > 500)
    # the push moved the pelvis leftwards before the fall
    y = np.asarray(r.logs.pos)[:, 0, :, 1]
    k = round((at + dur) / dt) + 10
    assert y[1, k] - y[0, k] > 0.05


def test_room_for_the_outer_foot_recovers_a_side_push_the_old_limit_loses(monkeypatch, tmp_path):
    """ControlConfig.action_high's y' (the lateral foot shift) at 0.4 m: pi_command walking in place takes a
    200 N, 0.1 s push to the left under the public Digit model's 0.005 s contact (at 0.5 ms, which simulates
    it); with the outer foot held to y' <= 0.3, the limit it was trained under, it sidesteps until it falls
    (outer_foot/: 0 of 16 on seeds 0 and 1 at 0.3, 16 of 16 at 0.4)."""
    from mjx_digit import config, evaluation

    assert config.control_config("command").action_high[3] == pytest.approx(0.4)
    sc = evaluation.Scenario(speed=0.0, pushes=("200,0.1,90,4",), dynamics="timestep_ms=0.5,contact_s=0.005")
    now = evaluation.run(COMMAND, [sc], 2, 8.0, backend="mujoco", workers=1)
    assert np.all(now.episodes["success"] == 1.0)
    high = config.control_config("command").action_high
    monkeypatch.setitem(config.TASK_CONTROL["command"], "action_high", (*high[:3], 0.3, high[4]))
    # the committed file carries 0.4: evaluate a copy carrying the old limit (the controller checks the file)
    from mjx_digit import export

    path = tmp_path / "old_limit.npz"
    export.recontrol(COMMAND, str(path), config.control_config("command"), "test: the limit before session 46")
    then = evaluation.run(str(path), [sc], 2, 8.0, backend="mujoco", workers=1)
    assert np.all(then.episodes["success"] == 0.0)
    assert then.summaries[0]["vy_mean_mps"] > now.summaries[0]["vy_mean_mps"] + 0.2  # it ran away to the left


@pytest.mark.parametrize("args, message", [
    (["recovery", "--magnitudes", ""], "empty list"),
    (["recovery", "--magnitudes", "0,abc"], "not a number"),
    (["portrait", "--push", "80,0.1"], "push spec"),
    (["portrait", "--push=-5,0.1,90,3"], "force"),
    (["jump"], "unknown subcommand"),
    (["phase", "--push-times", "3,11"], "must lie before --seconds 10"),
    (["phase", "--magnitudes", "100,120"], "one force"),
    (["phase", "--policies", "command,command"], "named twice"),
    (["phase", "--policies", "nope.npz"], "no such file"),
])
def test_bad_input_exit_2_nothing_written(tmp_path, args, message):
    out = tmp_path / "out"
    p = _run(*args, "--out", str(out), timeout=60)
    assert p.returncode == 2, (p.stdout, p.stderr)
    assert message in p.stderr
    assert not out.exists()
