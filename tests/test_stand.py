"""The robot stands under a joint PD hold, in MJX (batched) and native MuJoCo, and the two agree."""

import json
import subprocess
import sys

import numpy as np
import pytest

from mjx_digit import evaluate, rollout
from mjx_digit.config import ControlConfig, StandConfig
from mjx_digit.model import indices, load_mj_model

CFG = ControlConfig()
ARGS = ["--policy", "stand", "--seconds", "10", "--episodes", "8", "--seed", "3"]


def _run(backend):
    args = evaluate._parser().parse_args(ARGS + ["--backend", backend])
    logs, nominal, _ = evaluate.run_episodes(args)
    return args, logs, nominal


@pytest.fixture(scope="module")
def mjx_stand():
    return _run("mjx")


@pytest.fixture(scope="module")
def native_stand():
    return _run("mujoco")


@pytest.mark.parametrize("which", ["mjx_stand", "native_stand"])
def test_stands_10s_from_perturbed_starts(which, request):
    args, logs, nominal = request.getfixturevalue(which)
    assert logs.pos.shape[:2] == (8, 1250)
    assert not logs.nan.any()
    height_err = np.abs(logs.pos[..., 2] - nominal)
    assert height_err.max() < 0.03, f"pelvis height off nominal by {height_err.max():.3f} m"
    s = evaluate.summarise(logs, nominal, args.fall_height, CFG.control_dt)
    assert s["success_rate"] == 1.0
    assert s["roll_deg_max"] < 5 and s["pitch_deg_max"] < 5


def test_mjx_matches_native_after_1s(mjx_stand):
    """Same start, same controller: the pelvis positions differ by < 1 cm after 1 s."""
    args, logs, _ = mjx_stand
    ix = indices()
    noise = np.random.default_rng(args.seed).uniform(-args.noise, args.noise, size=(args.episodes, 2, 6))
    n = int(round(1.0 / CFG.control_dt))
    for e in (0, 1):
        q0 = rollout.perturbed_stand(ix, noise[e].astype(np.float32), np)
        native = rollout.mujoco_episode(load_mj_model(), ix, CFG, rollout.standing(ix, StandConfig()), n, q0, None)
        gap = np.linalg.norm(native.pos[n - 1] - logs.pos[e, n - 1])
        assert gap < 0.01, f"episode {e}: MJX and MuJoCo pelvis differ by {gap:.4f} m after 1 s"


def _cli(*argv):
    return subprocess.run([sys.executable, "-m", "mjx_digit.evaluate", *argv], capture_output=True, text=True, timeout=300)


def test_evaluate_cli_prints_summary_json():
    r = _cli("--policy", "stand", "--seconds", "1", "--backend", "mujoco", "--episodes", "2", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    for key in ("success_rate", "steps_mean", "roll_deg_max", "pitch_deg_max", "height_err_m_max"):
        assert key in out["summary"]
    assert out["summary"]["success_rate"] == 1.0


@pytest.mark.parametrize("argv", [["--policy", "fly"], ["--backend", "bullet"], ["--episodes", "0"], ["--seconds", "x"], ["--bogus"]])
def test_evaluate_cli_rejects_bad_input(argv):
    r = _cli(*argv)
    assert r.returncode == 2
    assert "error" in r.stderr
