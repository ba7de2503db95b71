"""The trainer on the real environment: `python -m mjx_digit.train` runs, exports a policy that loads
without JAX and that `evaluate` runs; the same seed trains the same policy; the hand-tuned start is what the
first iteration executes."""

import csv
import json
import pathlib
import subprocess
import sys

import jax
import numpy as np
import pytest

from mjx_digit import ars, export, policy
from mjx_digit import env as envlib
from mjx_digit.config import ARSConfig, EnvConfig
from mjx_digit.model import model_sha256

COMPARE = pathlib.Path(__file__).resolve().parents[1] / "experiments" / "compare_metrics.py"


def _train(run_dir):
    cmd = [sys.executable, "-m", "mjx_digit.train", "--task", "command", "--preset", "smoke", "--iterations", "2",
           "--episode-seconds", "0.24", "--seed", "5", "--keep-exports", "--run-dir", str(run_dir)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=1500)
    assert r.returncode == 0, r.stderr[-3000:]
    return r.stdout


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("train") / "run"
    return run_dir, _train(run_dir)


@pytest.mark.timeout(1600)
def test_train_cli_runs_and_exports(trained):
    run_dir, out = trained
    assert "it 2/2" in out
    rows = (run_dir / "metrics.csv").read_text().strip().splitlines()
    assert len(rows) == 3 and rows[0].startswith("iteration,")
    pol = export.load_policy(str(run_dir / "policy.npz"), expected_model_sha256=model_sha256())
    assert pol.task == "command"
    assert not np.any(pol.M[~pol.mask])
    saved = json.loads(pol.config)
    assert saved["run"]["task"] == "command"
    # --keep-exports: one file per checkpoint, named by its iteration; the newest is policy.npz
    kept = sorted(p.name for p in (run_dir / "exports").iterdir())
    assert kept[-1] == "policy_it0002.npz" and all(k.startswith("policy_it") for k in kept), kept
    newest = export.load_policy(str(run_dir / "exports" / kept[-1]), expected_model_sha256=model_sha256())
    np.testing.assert_array_equal(newest.M, pol.M)
    np.testing.assert_array_equal(newest.obs_std, pol.obs_std)


@pytest.mark.timeout(1600)
def test_same_seed_trains_the_same_policy(trained, tmp_path):
    """A second process with the same seed writes the same metrics, timings aside, and exports the same
    M and normaliser."""
    run_dir, _ = trained
    _train(tmp_path / "again")
    compared = subprocess.run([sys.executable, str(COMPARE), str(run_dir / "metrics.csv"), str(tmp_path / "again" / "metrics.csv")],
                              capture_output=True, text=True)
    assert compared.returncode == 0 and "2 iterations compared: all identical" in compared.stdout, compared.stdout
    first, again = (export.load_policy(str(d / "policy.npz")) for d in (run_dir, tmp_path / "again"))
    np.testing.assert_array_equal(again.M, first.M)
    np.testing.assert_array_equal(again.obs_mean, first.obs_mean)
    np.testing.assert_array_equal(again.obs_std, first.obs_std)
    with open(run_dir / "metrics.csv") as f:
        assert all(float(r["update_norm"]) > 0 for r in csv.DictReader(f))  # both iterations moved M


@pytest.mark.timeout(600)
def test_exported_policy_runs_in_evaluate(trained):
    run_dir, _ = trained
    r = subprocess.run([sys.executable, "-m", "mjx_digit.evaluate", "--policy", str(run_dir / "policy.npz"), "--seconds", "1",
                        "--episodes", "1", "--backend", "mujoco", "--json"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert json.loads(r.stdout.strip().splitlines()[-1])["summary"]["steps_mean"] > 0


def test_warm_start_is_the_hand_tuned_policy():
    """ars.init's start under the normaliser prior (M0 * std0 on (s - mean0) plus the bias M0 @ mean0),
    and without normalisation, gives exactly the hand-tuned action, for any observation."""
    for task in policy.TASKS:
        _, M0, mask, info = envlib.make_task(task, "smoke")
        offset = info["export_fields"]["action_offset"]
        cfg = envlib.Env(task).ctrl
        s = np.random.default_rng(0).normal(size=(20, policy.OBS_DIM)).astype(np.float32) * 0.1
        for normalize in (True, False):
            ars_cfg = ARSConfig(normalize_observations=normalize)
            state = ars.init(ars_cfg, M0, mask, jax.random.PRNGKey(0), normalizer_prior=info["normalizer_prior"])
            mean, std = (np.asarray(x) for x in ars.normalizer_mean_std(ars_cfg, state.normalizer))
            offset_b = policy.offset_with_bias(offset, np.asarray(cfg.action_scale), np.asarray(state.bias))
            for obs in s:
                ours = policy.act(np.asarray(state.M), obs, mean, std, offset_b, cfg, np, 0.1)
                hand = policy.act(M0, obs, np.zeros(12), np.ones(12), policy.action_offset(task, cfg, EnvConfig().terrain_speed), cfg, np, 0.1)
                np.testing.assert_allclose(ours, hand, atol=1e-5)


@pytest.mark.timeout(600)
def test_resume_refuses_another_command_step(trained, tmp_path, capsys):
    """The command bound (train --command-step) is part of the run's record: resuming the default-bound run
    with another one stops with exit 2 and leaves the run as it was."""
    import shutil

    from mjx_digit import train

    run_dir = tmp_path / "run"
    shutil.copytree(trained[0], run_dir)
    before = (run_dir / "config.json").read_text()
    assert json.loads(before)["run"]["env"]["env"]["command_dvx"] == EnvConfig().command_dvx
    code = train.main(["--task", "command", "--preset", "smoke", "--iterations", "2", "--episode-seconds", "0.24",
                       "--seed", "5", "--run-dir", str(run_dir), "--resume", "--command-step", "0.5",
                       "--compile-cache", ""])
    assert code == 2 and "another configuration" in capsys.readouterr().err
    assert (run_dir / "config.json").read_text() == before
