"""The robot stands under a joint PD hold, in MJX (batched) and native MuJoCo, and the two agree."""

import json
import subprocess
import sys

import numpy as np
import pytest

from mjx_digit import evaluate, evaluation
from mjx_digit.config import ControlConfig
from mjx_digit.model import indices

CFG = ControlConfig()
ARGS = ["--policy", "stand", "--seconds", "10", "--episodes", "8", "--seed", "3"]


def _run(backend):
    """(args, logs of the 8 episodes (E, T, ...), summary, nominal pelvis height)."""
    args = evaluate._parser().parse_args(ARGS + ["--backend", backend])
    res = evaluate.run_episodes(args, log=True)
    logs = res.logs._replace(**{k: v[0] for k, v in res.logs._asdict().items()})
    return args, logs, res.summaries[0], float(indices().stand_qpos[2])


@pytest.fixture(scope="module")
def mjx_stand():
    return _run("mjx")


@pytest.fixture(scope="module")
def native_stand():
    return _run("mujoco")


@pytest.mark.parametrize("which", ["mjx_stand", "native_stand"])
def test_stands_10s_from_perturbed_starts(which, request):
    args, logs, s, nominal = request.getfixturevalue(which)
    assert logs.pos.shape[:2] == (8, 1250)
    assert not logs.nan.any() and logs.live.all()
    height_err = np.abs(logs.height - nominal)
    assert height_err.max() < 0.03, f"pelvis height off nominal by {height_err.max():.3f} m"
    assert abs(s["height_err_m_max"] - height_err.max()) < 1e-6  # the in-loop metric is the logged one
    assert s["success_rate"] == 1.0 and s["steps_mean"] == 1250
    assert s["roll_deg_max"] < 5 and s["pitch_deg_max"] < 5


def test_mjx_matches_native_after_1s(mjx_stand):
    """Same start (episode e's joint noise is the same in both backends), same controller: the pelvis
    positions differ by < 1 cm after 1 s."""
    args, logs, _, _ = mjx_stand
    n = int(round(1.0 / CFG.control_dt))
    native = evaluation.run("stand", [evaluation.Scenario()], 2, 1.0, "mujoco", seed=args.seed, noise=args.noise, log=True)
    for e in (0, 1):
        gap = np.linalg.norm(native.logs.pos[0, e, n - 1] - logs.pos[e, n - 1])
        assert gap < 0.01, f"episode {e}: MJX and MuJoCo pelvis differ by {gap:.4f} m after 1 s"


def _cli(*argv):
    return subprocess.run([sys.executable, "-m", "mjx_digit.evaluate", *argv], capture_output=True, text=True, timeout=300)


def test_evaluate_cli_prints_summary_json():
    r = _cli("--policy", "stand", "--seconds", "1", "--backend", "mujoco", "--episodes", "2", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)  # the whole of stdout is one JSON object
    for key in ("success_rate", "steps_mean", "roll_deg_max", "pitch_deg_max", "height_err_m_max", "yaw_err_deg_max",
                "in_band_frac", "cot_mean", "cot_std", "tracking_err_mps_mean", "heading_err_deg_mean"):
        assert key in out["summary"]
    assert out["summary"]["success_rate"] == 1.0


def test_evaluate_cli_mjx_stdout_is_only_json():
    """mujoco-mjx prints import notices ("Failed to import warp ...") on stdout: they must go to stderr."""
    r = _cli("--policy", "hand-tuned-slope", "--seconds", "0.1", "--backend", "mjx", "--episodes", "1", "--json",
             "--push", "50,0.05,90,0")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["backend"] == "mjx" and out["push"] == ["50,0.05,90,0"] and out["summary"]["steps_mean"] == 12


@pytest.mark.parametrize("argv", [["--policy", "fly"], ["--backend", "bullet"], ["--episodes", "0"], ["--seconds", "x"], ["--bogus"],
                                  ["--push", "120,0.1"], ["--push", "120,0,90"], ["--push", "-5,0.1,90"], ["--push", "a,b,c"],
                                  ["--speed", "nan"], ["--terrain", "slope:90"], ["--ground", "sand"],
                                  ["--terrain", "sine:0.05,1.0", "--ground", "boxes", "--seconds", "0.1"],
                                  ["--terrain", "slope:5", "--ground", "flat", "--seconds", "0.1"],
                                  ["--dynamics", "mass=9"], ["--dynamics", "weight=1"]])
def test_evaluate_cli_rejects_bad_input(argv):
    r = _cli(*argv)
    assert r.returncode == 2
    assert "error" in r.stderr
