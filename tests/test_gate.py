"""The sim-to-sim gate (gate.py): one verdict from the same episodes in MJX and native MuJoCo."""

import hashlib
import json
import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from mjx_digit import evaluation, gate, train
from mjx_digit.config import GateConfig

REPO = pathlib.Path(__file__).resolve().parents[1]
COMMAND = str(REPO / "experiments" / "policies" / "command.npz")


def _fake_run(rates):
    """evaluation.run returning the given success rate per backend."""
    def run(policy, scenarios, episodes, seconds, backend="mjx", **kw):
        s = {"success_rate": rates[backend], "distance_m_mean": 1.0, "in_band_frac": 0.4, "cot_mean": float("nan")}
        return evaluation.Result(tuple(scenarios), {}, [s], None, 0.5, "boxes")
    return run


@pytest.mark.parametrize("rates, passed, why", [
    ({"mjx": 0.9, "mujoco": 0.85}, True, None),
    ({"mjx": 1.0, "mujoco": 0.7}, False, "mujoco: 0.70 of the episodes walked"),  # and the gap 0.30
    ({"mjx": 1.0, "mujoco": 0.8}, False, "differ by 0.20"),  # both walk, but not alike
    ({"mjx": 0.5, "mujoco": 0.5}, False, "mjx: 0.50"),  # alike, but neither walks
])
def test_verdict(monkeypatch, rates, passed, why):
    monkeypatch.setattr(evaluation, "run", _fake_run(rates))
    v = gate.check(COMMAND, GateConfig(episodes=4, seconds=1.0))
    assert v["passed"] is passed and v["task"] == "command" and v["terrain"] == "flat"
    assert v["policy_sha256"] == hashlib.sha256(pathlib.Path(COMMAND).read_bytes()).hexdigest()  # the file measured
    assert v["gap"] == pytest.approx(abs(rates["mjx"] - rates["mujoco"]))
    assert v["backends"]["mjx"]["cot_mean"] is None  # NaN -> null: the verdict is valid JSON
    json.loads(json.dumps(v, allow_nan=False))
    if why:
        assert any(why in w for w in v["why"]) and "FAILED" in gate.line(v)
    else:
        assert v["why"] == [] and gate.line(v).startswith("gate passed")


def test_train_gate_writes_the_verdict_into_the_run_dir(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(evaluation, "run", _fake_run({"mjx": 1.0, "mujoco": 0.25}))
    train._gate(COMMAND, str(tmp_path), seed=3)
    v = json.loads((tmp_path / "gate.json").read_text())
    assert v["passed"] is False and v["seed"] == 3 and v["backends"]["mujoco"]["success_rate"] == 0.25
    assert "gate FAILED" in capsys.readouterr().out


def test_the_committed_command_policy_passes_a_short_gate_in_both_simulators(tmp_path):
    out = tmp_path / "not_yet" / "gate.json"  # --out's folder is made (session 28 lost a gate's minutes to it)
    p = subprocess.run([sys.executable, "-m", "mjx_digit.gate", COMMAND, "--episodes", "2", "--seconds", "1.5",
                        "--workers", "1", "--max-batch", "16", "--json", "--out", str(out)],
                       capture_output=True, text=True, cwd=REPO, timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    v = json.loads(p.stdout)  # the whole stdout is the one JSON object
    assert v == json.loads(out.read_text())
    for b in gate.BACKENDS:
        assert v["backends"][b]["success_rate"] == 1.0 and v["backends"][b]["distance_m_mean"] > 0.05
    assert np.isclose(v["backends"]["mjx"]["distance_m_mean"], v["backends"]["mujoco"]["distance_m_mean"], atol=0.1)


def test_an_out_that_is_a_folder_is_refused_before_measuring(monkeypatch, tmp_path, capsys):
    def measured(*a, **k):
        raise AssertionError("measured although --out cannot be written")
    monkeypatch.setattr(evaluation, "run", measured)
    assert gate.main([COMMAND, "--episodes", "1", "--seconds", "0.5", "--out", str(tmp_path)]) == 2
    assert "is a folder" in capsys.readouterr().err
    (tmp_path / "file").write_text("x")
    assert gate.main([COMMAND, "--episodes", "1", "--seconds", "0.5", "--out", str(tmp_path / "file" / "g.json")]) == 2
    assert "cannot make its folder" in capsys.readouterr().err


@pytest.mark.parametrize("make, message", [
    (lambda d: str(d / "missing.npz"), "no policy file"),
    (lambda d: (d / "bad.npz").write_bytes(b"not a zip") and str(d / "bad.npz"), "bad.npz"),
])
def test_bad_policy_is_exit_2(tmp_path, capsys, make, message):
    assert gate.main([make(tmp_path), "--episodes", "1", "--seconds", "0.5"]) == 2
    assert message in capsys.readouterr().err


def test_bad_settings_are_refused(capsys):
    assert gate.main([COMMAND, "--min-success", "1.5"]) == 2
    assert "gate settings out of range" in capsys.readouterr().err
    for cfg in (GateConfig(episodes=0), GateConfig(seconds=math.inf), GateConfig(min_success=math.nan)):
        with pytest.raises(evaluation.EvaluationError, match="gate settings out of range"):
            gate.check(COMMAND, cfg)


@pytest.mark.parametrize("argv, message", [(["--episodes", "0"], "must be >= 1"), (["--seconds", "inf"], "'inf' is not finite"),
                                           (["--workers", "0"], "must be >= 1"), (["--max-batch", "x"], "'x' is not a whole number")])
def test_bad_arguments_are_usage_errors(capsys, argv, message):
    """An infinite --seconds used to pass the check and end in a traceback inside the episode; a zero
    --workers or --max-batch was silently taken as 1."""
    with pytest.raises(SystemExit) as exc:
        gate.main([COMMAND, *argv])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert argv[0] in err and message in err, err
