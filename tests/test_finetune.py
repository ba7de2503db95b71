"""train --init: ARS starts exactly at an exported policy (ars.start_from_export), and refuses one it cannot."""

import pathlib

import jax
import numpy as np
import pytest

from mjx_digit import ars, evaluation, policy, train
from mjx_digit.config import ARSConfig, EnvConfig

POLICIES = pathlib.Path(__file__).resolve().parents[1] / "experiments" / "policies"


@pytest.mark.parametrize("task", ["slope", "command"])
@pytest.mark.parametrize("normalize", [True, False])
def test_the_first_iteration_runs_the_exported_policy(task, normalize):
    pol, ctrl = evaluation.checked_policy(str(POLICIES / f"{task}.npz"))
    base = policy.action_offset(task, ctrl, EnvConfig().terrain_speed)
    scale = np.asarray(ctrl.action_scale)
    M0, mean, std, bias0 = ars.start_from_export(pol.M, pol.obs_mean, pol.obs_std, pol.action_offset, base, scale)
    cfg = ARSConfig(normalize_observations=normalize)
    state = ars.init(cfg, M0, np.asarray(pol.mask), jax.random.PRNGKey(0),
                     normalizer_prior={"count": 1.0e6, "mean": mean, "std": std}, bias0=bias0)
    mu, sigma = (np.asarray(x, np.float64) for x in ars.normalizer_mean_std(cfg, state.normalizer))
    rng = np.random.default_rng(0)
    for _ in range(20):
        s = np.asarray(pol.obs_mean) + np.asarray(pol.obs_std) * rng.normal(size=12)
        trainer = policy.offset_with_bias(base, scale, np.asarray(state.bias, np.float64)) \
            + scale * (np.asarray(state.M, np.float64) @ ((s - mu) / sigma))
        exported = np.asarray(pol.action_offset) + scale * (np.asarray(pol.M) @ ((s - pol.obs_mean) / pol.obs_std))
        np.testing.assert_allclose(trainer, exported, atol=2e-5)
    assert not np.any(np.asarray(state.M)[~np.asarray(pol.mask)])


def test_init_refuses_another_tasks_policy_and_a_broken_file(tmp_path, capsys):
    base = ["--task", "slope", "--preset", "smoke", "--run-dir", str(tmp_path / "run"), "--compile-cache", ""]
    with pytest.raises(SystemExit) as e:
        train.main(base + ["--init", str(POLICIES / "stair.npz")])
    assert e.value.code == 2 and "is a stair policy, not one of --task slope" in capsys.readouterr().err
    (tmp_path / "bad.npz").write_bytes(b"nope")
    with pytest.raises(SystemExit) as e:
        train.main(base + ["--init", str(tmp_path / "bad.npz")])
    assert e.value.code == 2 and "--init:" in capsys.readouterr().err and not (tmp_path / "run").exists()
