"""experiments/native_finetune.py: ARS on native MuJoCo episodes. The V2-t step climbs a known objective and
keeps the mask; the training reward is env.reward's in NumPy and JAX alike; a run is deterministic, resumes
to the same matrix and exports a policy the evaluation and the robot controller load; bad input is refused."""

import json
import pathlib
import sys
import types

import jax.numpy as jnp
import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "experiments"))
import native_finetune as nft  # noqa: E402

from mjx_digit import deploy, env as envlib, evaluation, export  # noqa: E402

STAIR = str(ROOT / "experiments" / "policies" / "stair.npz")


def test_the_v2t_step_climbs_a_quadratic_and_moves_only_masked_entries():
    rng = np.random.default_rng(0)
    mask = rng.random((5, 12)) < 0.2
    target = rng.standard_normal((5, 12)) * mask
    f = lambda M: -float(np.sum((M - target) ** 2))
    M = np.zeros((5, 12))
    for it in range(200):
        deltas = nft.directions(3, it, mask, 8)
        assert not deltas[:, ~mask].any()
        r_plus = np.array([f(M + 0.05 * d) for d in deltas])
        r_minus = np.array([f(M - 0.05 * d) for d in deltas])
        M, sigma, norm = nft.ars_step(M, deltas, r_plus, r_minus, 4, 0.05)
    assert not M[~mask].any()
    assert np.sum((M - target) ** 2) < 0.02 * np.sum(target ** 2)
    same = np.ones(8)
    M2, sigma, norm = nft.ars_step(M, deltas, same, same, 4, 0.05)
    assert sigma == 0.0 and norm == 0.0 and np.array_equal(M2, M)
    # the directions and the episodes' terrains are the seed's and the iteration's
    assert np.array_equal(nft.directions(1, 5, mask, 3), nft.directions(1, 5, mask, 3))
    assert not np.array_equal(nft.directions(1, 5, mask, 3), nft.directions(1, 6, mask, 3))
    specs = [f"stairs:0.4,{h}" for h in (0.05, 0.1, 0.15)]
    assert nft.episode_terrains(0, 4, specs, 5) == nft.episode_terrains(0, 4, specs, 5)
    assert set(nft.episode_terrains(0, 4, specs, 60)) == set(specs)


@pytest.mark.parametrize("task", ["stair", "command"])
def test_the_reward_is_the_same_in_numpy_and_jax(task):
    env = envlib.Env(task)
    rng = np.random.default_rng(1)
    for _ in range(20):
        rpy, command, d_pos, vel = (rng.normal(0, s, 3) for s in (0.1, 0.3, 0.004, 0.3))
        h = float(rng.normal(0, 0.03))
        robot = types.SimpleNamespace(rpy=rpy)
        got = envlib.reward(env, robot, command, d_pos, h, vel, np)
        want = envlib.reward(env, types.SimpleNamespace(rpy=jnp.asarray(rpy)), jnp.asarray(command), jnp.asarray(d_pos), h,
                             jnp.asarray(vel))
        np.testing.assert_allclose(got, float(want), rtol=1e-5)


def test_a_native_episodes_return_counts_its_live_steps():
    ne = evaluation.native_setup(STAIR, evaluation.Scenario(terrain="stairs:0.4,0.085"), 2.0, seed=0)
    from mjx_digit import rollout

    acc, logs = rollout.native_episode(ne.m, ne.env, ne.walker, ne.qpos0, ne.terrain, ne.command, log=True)
    full = nft.episode_return(ne.env, logs, ne.qpos0)
    cap = 4.0 + ne.env.env.progress_weight * ne.env.env.progress_cap_speed * ne.env.ctrl.control_dt
    assert not acc.fell and 0.8 * 4.0 * len(logs) < full <= cap * len(logs)
    half = nft.episode_return(ne.env, logs[: len(logs) // 2], ne.qpos0)
    cut = nft.episode_return(ne.env, logs[: len(logs) // 2] + [logs[len(logs) // 2]._replace(live=False)] + logs[len(logs) // 2 + 1:],
                             ne.qpos0)
    assert half < full and cut < full and cut > half  # a step that falls still counts; nothing after it


def test_randomised_episodes_are_the_episodes_own_draw_and_shared_by_every_perturbation():
    """--randomize: an episode's dynamics and push come from its (seed, episode) alone, so the plus and minus
    perturbations (and every direction) meet the same draw; different episodes draw differently; the draw
    changes what the robot does."""
    ne = evaluation.native_setup(STAIR, evaluation.Scenario(terrain="stairs:0.4,0.085"), 0.6, seed=3)
    m1, d1, p1 = nft.randomized(ne.m, 3, 0)
    m2, d2, p2 = nft.randomized(ne.m, 3, 0)
    _, d3, _ = nft.randomized(ne.m, 3, 1)
    for a, b, c in zip(d1, d2, d3):
        np.testing.assert_array_equal(a, b)
    assert not np.array_equal(d1.mass_scale, d3.mass_scale) and not np.array_equal(d1.mass_scale, np.ones_like(d1.mass_scale))
    np.testing.assert_array_equal(p1, p2)
    np.testing.assert_allclose(m1.body_mass, ne.m.body_mass * d1.mass_scale)
    assert m1.pair_friction[0, 0] == np.float32(d1.friction) != ne.m.pair_friction[0, 0]
    src = export.read_npz(STAIR)
    job = (STAIR, "stairs:0.4,0.085", 0.6, 3, 0, src["M"], True)
    assert nft.play(job) == nft.play(job)
    assert nft.play(job)[0] != nft.play(job[:-1] + (False,))[0]


def _run(out, *extra, iterations=2, policy=STAIR):
    argv = ["--policy", policy, "--terrain", "stairs:0.4,0.085", "--terrain", "flat", "--seconds", "0.6",
            "--directions", "2", "--top", "1", "--episodes", "2", "--iterations", str(iterations), "--workers", "1",
            "--out", str(out), *extra]
    return nft.main(argv)


def test_a_run_resumes_to_the_same_matrix_and_exports_a_loadable_policy(tmp_path):
    assert _run(tmp_path / "straight") == 0
    assert _run(tmp_path / "halves", iterations=1) == 0
    assert _run(tmp_path / "halves", "--resume") == 0
    a = json.loads((tmp_path / "straight" / "state.json").read_text())
    b = json.loads((tmp_path / "halves" / "state.json").read_text())
    assert a["iteration"] == b["iteration"] == 2 and a["M"] == b["M"]
    src = export.read_npz(STAIR)
    M = np.asarray(a["M"])
    assert not np.array_equal(M, src["M"]) and not M[~src["mask"]].any()
    path = str(tmp_path / "straight" / "policy.npz")
    pol = evaluation.load_policy(path)  # the model hash and controller constants are checked
    np.testing.assert_array_equal(pol.walker.M, M.astype(np.float32))
    np.testing.assert_array_equal(pol.walker.mean, src["obs_mean"])
    deploy.Controller.from_npz(path)
    record = json.loads(str(export.read_npz(path)["config"]))["native_finetune"]
    assert record["iterations_done"] == 2 and record["terrain"] == ["stairs:0.4,0.085", "flat"] and not record["randomize"]
    rows = (tmp_path / "straight" / "metrics.csv").read_text().splitlines()
    assert rows[0].startswith("iteration,") and len(rows) == 3


def test_bad_input_is_refused_with_nothing_written(tmp_path, capsys):
    command = str(ROOT / "experiments" / "policies" / "command.npz")
    for argv, why in [(["--policy", command], "velocity"), (["--terrain", "stairs:0.4"], "stairs"),
                      (["--top", "3"], "exceeds"), (["--policy", str(tmp_path / "none.npz")], "none.npz")]:
        base = {"--policy": STAIR, "--out": str(tmp_path / "o")}
        for k, v in zip(argv[::2], argv[1::2]):
            base[k] = v
        with pytest.raises(SystemExit) as exit_:
            nft.main([x for kv in base.items() for x in kv] + ["--directions", "2"])
        assert exit_.value.code == 2 and why in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
    assert _run(tmp_path / "r", iterations=1) == 0
    with pytest.raises(SystemExit):
        _run(tmp_path / "r")  # exists: --resume or another folder
    with pytest.raises(SystemExit):
        nft.main(["--policy", STAIR, "--out", str(tmp_path / "r"), "--resume", "--seconds", "1"])  # other arguments
    assert "other arguments" in capsys.readouterr().err
