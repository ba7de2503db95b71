"""ARS V2-t trainer (mjx_digit.ars, mjx_digit.train) on a toy problem in pure JAX.

The toy is a noisy linear system with a 12-dim state and 5-dim control: five state dimensions are
unstable unless the policy feeds them back, the observation carries a constant offset (so the
normaliser has something to learn), and an episode ends when the state leaves a box. Its return is
high when M stabilises the system.
"""

from __future__ import annotations

import csv
import io
import dataclasses
import json
import os
import pathlib
import signal
import subprocess
import sys
import textwrap
import time

import jax
import jax.numpy as jnp
import numpy as np
import optax
import pytest

from mjx_digit import ars
from mjx_digit.config import ARSConfig, EnvConfig
from mjx_digit.train import ProgressBar, RunDirError, run_training

REPO = pathlib.Path(__file__).resolve().parents[1]
TOY_STEPS = 16
TOY_CFG = ARSConfig(directions=8, top=4, episodes_per_direction=2, episode_seconds=TOY_STEPS,
                    step_seconds=1.0, step_size=0.05, noise=0.1, iterations=6, checkpoint_every=2)
OBS_OFFSET = jnp.linspace(-1.0, 1.0, 12)
A_DIAG = jnp.concatenate([jnp.full(5, 1.2), jnp.full(7, 0.8)])
B = jnp.concatenate([jnp.eye(5), 0.1 * jnp.ones((7, 5))])
# Searched entries: the diagonal feedback (i, i) and one cross term (i, i + 5) per action.
MASK = np.zeros((5, 12), bool)
MASK[np.arange(5), np.arange(5)] = True
MASK[np.arange(5), np.arange(5) + 5] = True
M0 = np.zeros((5, 12), np.float32)
M0[np.arange(5), np.arange(5)] = -0.05  # a weak hand-tuned start


def toy_rollout(m_batch, obs_mean, obs_std, bias, key):
    """Members p and p + P/2 (the + and - of one direction and episode) share start and noise."""
    p = m_batch.shape[0]
    keys = jax.random.split(key, p // 2)
    keys = jnp.concatenate([keys, keys])

    def one(m, k):
        k0, kw = jax.random.split(k)
        x0 = 0.5 * jax.random.normal(k0, (12,))
        noise = 0.05 * jax.random.normal(kw, (TOY_STEPS, 12))

        def step(carry, w):
            x, alive = carry
            obs = x + OBS_OFFSET
            u = m @ ((obs - obs_mean) / obs_std) + bias
            x_next = A_DIAG * x + B @ u + w
            reward = alive * (1.0 - jnp.mean(x**2))
            alive_next = alive * (jnp.max(jnp.abs(x_next)) < 3.0)
            return (x_next, alive_next), (reward, alive, alive * obs)

        _, (rewards, alive, obs) = jax.lax.scan(step, (x0, jnp.float32(1.0)), noise)
        return rewards.sum(), alive.sum(), obs.sum(0), (obs**2).sum(0), alive.sum()

    returns, lengths, obs_sum, obs_sumsq, obs_count = jax.vmap(one)(m_batch, keys)
    return ars.RolloutResult(returns=returns, lengths=lengths, nan=jnp.zeros(p, bool),
                             obs_sum=obs_sum, obs_sumsq=obs_sumsq, obs_count=obs_count)


def nan_rollout(m_batch, obs_mean, obs_std, bias, key):
    """The toy with every third member's simulation gone NaN (return, statistics and flag)."""
    result = toy_rollout(m_batch, obs_mean, obs_std, bias, key)
    bad = jnp.arange(m_batch.shape[0]) % 3 == 0
    return result.replace(
        returns=jnp.where(bad, jnp.nan, result.returns),
        nan=bad,
        obs_sum=jnp.where(bad[:, None], jnp.nan, result.obs_sum),
        obs_sumsq=jnp.where(bad[:, None], jnp.nan, result.obs_sumsq))


def _state(cfg=TOY_CFG, m0=M0):
    return ars.init(cfg, m0, MASK, jax.random.PRNGKey(cfg.seed))


def _finite(state):
    return all(np.isfinite(np.asarray(leaf)).all() for leaf in jax.tree.leaves(state))


# --- configuration and initial state -----------------------------------------------------------

def test_config_defaults_and_validation():
    cfg = ARSConfig()
    assert (cfg.step_size, cfg.noise, cfg.episode_steps) == (0.03, 0.04, 15000)
    assert cfg.rollouts == 2 * cfg.directions * cfg.episodes_per_direction
    with pytest.raises(ValueError, match="top"):
        ARSConfig(directions=4, top=5)
    with pytest.raises(ValueError, match="optimizer"):
        ARSConfig(optimizer="rmsprop")
    with pytest.raises(ValueError, match="noise"):
        ARSConfig(noise=0.0)


def test_init_rejects_bad_warm_start():
    outside = M0.copy()
    outside[0, 11] = 1.0
    with pytest.raises(ValueError, match=r"outside the mask at \(row, col\) \[\[0, 11\]\]"):
        ars.init(TOY_CFG, outside, MASK, jax.random.PRNGKey(0))
    with pytest.raises(ValueError, match="shape"):
        ars.init(TOY_CFG, np.zeros((12, 5)), MASK, jax.random.PRNGKey(0))
    with pytest.raises(ValueError, match="non-finite"):
        ars.init(TOY_CFG, np.full((5, 12), np.nan), np.ones((5, 12)), jax.random.PRNGKey(0))


def test_one_compilation_for_every_iteration():
    traces = []

    def counted(m_batch, obs_mean, obs_std, bias, key):
        traces.append(1)  # runs only while JAX traces, i.e. once per compilation
        return toy_rollout(m_batch, obs_mean, obs_std, bias, key)

    iteration = ars.make_iteration(TOY_CFG, counted)
    state = _state()
    for _ in range(3):
        state, _ = iteration(state)
    assert len(traces) == 1


def test_rollout_result_shapes_are_checked():
    def wrong(m_batch, obs_mean, obs_std, bias, key):
        return toy_rollout(m_batch, obs_mean, obs_std, bias, key).replace(returns=jnp.zeros(3))

    with pytest.raises(ValueError, match="returns with shape"):
        ars.make_iteration(TOY_CFG, wrong)(_state())


# --- the algorithm -----------------------------------------------------------------------------

def test_normalizer_merge_matches_numpy():
    rng = np.random.default_rng(0)
    batches = [rng.normal(3.0, 0.5, (n, 12)).astype(np.float32) for n in (5, 40, 1, 17)]
    norm = _state().normalizer
    for batch in batches:
        norm = ars.merge_normalizer(norm, batch.sum(0), (batch**2).sum(0), jnp.float32(len(batch)))
    norm = ars.merge_normalizer(norm, jnp.zeros(12), jnp.zeros(12), jnp.float32(0))  # empty batch
    everything = np.concatenate(batches)
    mean, std = ars.normalizer_mean_std(TOY_CFG, norm)
    assert float(norm.count) == len(everything)
    np.testing.assert_allclose(mean, everything.mean(0), rtol=1e-5)
    np.testing.assert_allclose(std, everything.std(0), rtol=1e-3)
    off = ars.normalizer_mean_std(ARSConfig(normalize_observations=False), norm)
    np.testing.assert_array_equal(off[0], 0.0)
    np.testing.assert_array_equal(off[1], 1.0)


def _linear_rollout(W):
    """A rollout_fn with the linear objective r(M) = <W, M>, its observations of mean 0 and std 1 (the
    normaliser stays where it starts, so M is not moved by it)."""

    def linear(m_batch, obs_mean, obs_std, bias, key):
        p = m_batch.shape[0]
        return ars.RolloutResult(returns=jnp.einsum("pij,ij->p", m_batch, W), lengths=jnp.ones(p),
                                 nan=jnp.zeros(p, bool), obs_sum=jnp.zeros((p, 12)),
                                 obs_sumsq=jnp.ones((p, 12)), obs_count=jnp.ones(p))

    return linear


def test_update_is_the_v2t_formula():
    """With a linear objective r(M) = <W, M> the update can be written down exactly."""
    cfg = ARSConfig(directions=6, top=3, episodes_per_direction=2, episode_seconds=1.0,
                    step_seconds=1.0, step_size=0.1, noise=0.2)
    W = jnp.asarray(np.random.default_rng(1).normal(size=(5, 12)), jnp.float32)
    linear = _linear_rollout(W)
    state = _state(cfg)
    new, metrics = ars.make_iteration(cfg, linear)(state)
    _, key_noise, _ = jax.random.split(state.key, 3)
    delta = np.asarray(jax.random.normal(key_noise, (6, 5, 12)) * MASK)
    r_plus = np.einsum("kij,ij->k", M0 + 0.2 * delta, W)
    r_minus = np.einsum("kij,ij->k", M0 - 0.2 * delta, W)
    top = np.argsort(-np.maximum(r_plus, r_minus))[:3]
    sigma = np.concatenate([r_plus[top], r_minus[top]]).std()
    expected = M0 + 0.1 / (3 * sigma) * np.einsum("k,kij->ij", r_plus[top] - r_minus[top], delta[top])
    np.testing.assert_allclose(new.M, expected, rtol=1e-5, atol=1e-6)
    np.testing.assert_array_equal(np.asarray(new.M)[~MASK], 0.0)
    np.testing.assert_allclose(metrics["sigma_r"], sigma, rtol=1e-5)
    np.testing.assert_allclose(metrics["return_best_dir"], np.maximum(r_plus, r_minus).max(), rtol=1e-5)
    assert float(metrics["survival_rate"]) == 1.0 and int(new.iteration) == 1
    mean, std = ars.normalizer_mean_std(cfg, new.normalizer)
    np.testing.assert_allclose(mean, 0.0)
    np.testing.assert_allclose(std, 1.0)
    np.testing.assert_allclose(metrics["update_norm"], np.linalg.norm(expected - M0), rtol=1e-5)


def _flat_rollout(obs_mean, obs_std):
    """A rollout_fn with equal returns for every rollout (so the ARS gradient estimate is zero) whose 100
    observations per rollout have mean `obs_mean` and std `obs_std`: only the normaliser moves."""

    def rollout(m_batch, mean, std, bias, key):
        p = m_batch.shape[0]
        return ars.RolloutResult(returns=jnp.ones(p), lengths=jnp.ones(p), nan=jnp.zeros(p, bool),
                                 obs_sum=jnp.broadcast_to(obs_mean, (p, 12)) * 100.0,
                                 obs_sumsq=jnp.broadcast_to(obs_mean**2 + obs_std**2, (p, 12)) * 100.0,
                                 obs_count=jnp.full(p, 100.0))

    return rollout


def _policy(state, cfg, obs):
    mean, std = ars.normalizer_mean_std(cfg, state.normalizer)
    return (np.asarray(state.M) @ ((obs - np.asarray(mean)) / np.asarray(std)).T).T + np.asarray(state.bias)


def test_normaliser_moves_keep_the_policy():
    """Step 6: statistics far from the prior change M and the bias but not the policy's actions."""
    cfg = dataclasses.replace(TOY_CFG, episodes_per_direction=1)
    rng = np.random.default_rng(2)
    obs_mean, obs_std = rng.normal(size=12).astype(np.float32), rng.uniform(0.2, 3.0, 12).astype(np.float32)

    flat = _flat_rollout(obs_mean, obs_std)
    prior = {"count": 50.0, "mean": np.linspace(0.0, 0.5, 12), "std": np.full(12, 0.5)}
    M_warm = M0.copy()
    M_warm[np.arange(5), np.arange(5) + 5] = 0.3
    state = ars.init(cfg, M_warm, MASK, jax.random.PRNGKey(0), normalizer_prior=prior)
    obs = rng.normal(size=(32, 12)).astype(np.float32)
    np.testing.assert_allclose(_policy(state, cfg, obs), obs @ M_warm.T, rtol=1e-5, atol=1e-5)  # the raw M0 s
    iteration = ars.make_iteration(cfg, flat)  # equal returns: the ARS step is zero
    for _ in range(3):
        new, metrics = iteration(state)
        assert float(metrics["update_norm"]) == 0.0
        assert not np.allclose(new.M, state.M) and not np.allclose(new.bias, state.bias)
        np.testing.assert_allclose(_policy(new, cfg, obs), _policy(state, cfg, obs), rtol=1e-4, atol=1e-4)
        state = new
    mean, std = ars.normalizer_mean_std(cfg, state.normalizer)
    np.testing.assert_allclose(mean, obs_mean, atol=0.05)  # the statistics did move to the data (prior 1 %)
    np.testing.assert_array_equal(np.asarray(state.M)[~MASK], 0.0)


def test_anchor_decay_pulls_the_update_back_towards_the_start():
    """ARSConfig.anchor_decay: the V2-t step, then M <- M - lambda (M - M0 sigma) on the mask; with the linear
    objective the result is the exact formula's, and lambda = 0 is plain ARS."""
    cfg = ARSConfig(directions=6, top=3, episodes_per_direction=2, episode_seconds=1.0,
                    step_seconds=1.0, step_size=0.1, noise=0.2)
    linear = _linear_rollout(jnp.asarray(np.random.default_rng(1).normal(size=(5, 12)), jnp.float32))
    start = M0.copy()
    start[np.arange(5), np.arange(5) + 5] = 0.4
    # the state has moved away from the start (as after many iterations): the pull is towards `start`
    moved = ars.init(cfg, start, MASK, jax.random.PRNGKey(0))
    moved = moved.replace(M=moved.M + 0.5 * jnp.asarray(MASK, jnp.float32))
    plain, _ = ars.make_iteration(cfg, linear)(moved)
    pulled_cfg = dataclasses.replace(cfg, anchor_decay=0.25)
    pulled, _ = ars.make_iteration(pulled_cfg, linear, anchor=start)(moved)
    expected = np.asarray(plain.M) - 0.25 * MASK * (np.asarray(plain.M) - start)  # normaliser at std 1
    np.testing.assert_allclose(pulled.M, expected, rtol=1e-5, atol=1e-6)
    np.testing.assert_array_equal(np.asarray(pulled.M)[~MASK], 0.0)
    assert np.abs(np.asarray(pulled.M) - start).sum() < np.abs(np.asarray(plain.M) - start).sum()
    with pytest.raises(ValueError, match="needs the start matrix"):
        ars.make_iteration(pulled_cfg, linear)
    with pytest.raises(ValueError, match="anchor_decay"):
        ARSConfig(anchor_decay=1.0)


def test_anchor_is_in_raw_units_under_the_normaliser():
    """With a normaliser prior (std s), M holds M0 * s: a state at its start is not pulled at all."""
    cfg = dataclasses.replace(TOY_CFG, episodes_per_direction=1, anchor_decay=0.5)
    rng = np.random.default_rng(3)
    flat = _flat_rollout(np.zeros(12, np.float32), np.full(12, 2.0, np.float32))
    prior = {"count": 1e9, "mean": np.zeros(12), "std": np.full(12, 2.0)}  # the flat rollout's own statistics
    start = M0.copy()
    start[MASK] = rng.normal(size=MASK.sum()).astype(np.float32)
    state = ars.init(cfg, start, MASK, jax.random.PRNGKey(0), normalizer_prior=prior)
    new, metrics = ars.make_iteration(cfg, flat, anchor=start)(state)
    assert float(metrics["update_norm"]) < 1e-5  # equal returns, at the anchor: nothing moves
    np.testing.assert_allclose(new.M, start * 2.0, rtol=1e-5, atol=1e-5)


def test_adam_moments_follow_the_coordinates():
    """Gradients g1 in the old coordinates, then a change M -> M diag(s), then g2 in the new ones: the
    re-expressed moments are those of an Adam that had seen g1 / s and g2 in the new coordinates."""
    rng = np.random.default_rng(4)
    g1, g2 = (jnp.asarray(rng.normal(size=(5, 12)), jnp.float32) for _ in range(2))
    s = jnp.asarray(rng.uniform(0.2, 5.0, 12), jnp.float32)
    adam = optax.adam(0.03)
    M = jnp.zeros((5, 12))
    _, moved = adam.update(g1, adam.init(M), M)
    _, moved = adam.update(g2, ars.reexpress_moments(moved, s), M)
    _, direct = adam.update(g1 / s, adam.init(M), M)
    _, direct = adam.update(g2, direct, M)
    for got, want in zip(jax.tree.leaves(moved), jax.tree.leaves(direct)):
        np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-7)
    sgd = optax.sgd(0.03).init(M)
    assert jax.tree.structure(ars.reexpress_moments(sgd, s)) == jax.tree.structure(sgd)


def test_adam_moments_move_with_the_normaliser():
    """In the trainer: an iteration whose ARS gradient estimate is zero but whose statistics move decays
    Adam's moments and re-expresses them by the normaliser's std ratio."""
    cfg = dataclasses.replace(TOY_CFG, optimizer="adam")
    state, _ = ars.make_iteration(cfg, toy_rollout)(_state(cfg))
    mu, nu = state.opt_state[0].mu, state.opt_state[0].nu
    assert float(jnp.abs(mu).max()) > 0
    mean, std = ars.normalizer_mean_std(cfg, state.normalizer)

    flat = _flat_rollout(np.full(12, 3.0, np.float32), np.full(12, 4.0, np.float32))  # far from the statistics
    new, _ = ars.make_iteration(cfg, flat)(state)  # M still moves: Adam's momentum
    _, new_std = ars.normalizer_mean_std(cfg, new.normalizer)
    s = np.asarray(new_std / std)
    assert not np.allclose(s, 1.0)
    np.testing.assert_allclose(new.opt_state[0].mu, 0.9 * np.asarray(mu) / s, rtol=1e-5, atol=1e-8)
    np.testing.assert_allclose(new.opt_state[0].nu, 0.999 * np.asarray(nu) / s**2, rtol=1e-5, atol=1e-12)


@pytest.mark.parametrize("optimizer", ["sgd", "adam"])
def test_learns_the_toy(optimizer):
    cfg = dataclasses.replace(TOY_CFG, optimizer=optimizer)
    iteration = ars.make_iteration(cfg, toy_rollout)
    state, history = _state(cfg), []
    for _ in range(30):
        state, metrics = iteration(state)
        history.append(jax.device_get(metrics))
    first = np.mean([m["return_mean"] for m in history[:3]])
    last = np.mean([m["return_mean"] for m in history[-3:]])
    assert last > first + 2.0, (first, last)
    assert history[-1]["survival_rate"] > history[0]["survival_rate"]
    np.testing.assert_array_equal(np.asarray(state.M)[~MASK], 0.0)
    mean, _ = ars.normalizer_mean_std(cfg, state.normalizer)
    # The stable dimensions stay near 0, so the normaliser's mean there is the observation offset.
    np.testing.assert_allclose(mean[5:], OBS_OFFSET[5:], atol=0.15)


def test_nan_rollouts_never_reach_m_or_normalizer():
    iteration = ars.make_iteration(TOY_CFG, nan_rollout)
    state = _state()
    n_bad = int(np.sum(np.arange(TOY_CFG.rollouts) % 3 == 0))
    for _ in range(4):
        state, metrics = iteration(state)
        assert float(metrics["nan_count"]) == n_bad
        assert float(metrics["normalizer_skipped"]) == 0.0
        assert float(metrics["survival_rate"]) <= 1 - n_bad / TOY_CFG.rollouts
        assert np.isfinite(float(metrics["return_mean"]))
    assert _finite(state)
    assert float(state.normalizer.count) > 0
    assert not np.array_equal(np.asarray(state.M), M0)  # training went on despite the NaNs


def test_all_nan_and_summed_nan_statistics_leave_state_unchanged():
    def all_nan(m_batch, obs_mean, obs_std, bias, key):
        p = m_batch.shape[0]
        return ars.RolloutResult(returns=jnp.full(p, jnp.nan), lengths=jnp.full(p, jnp.nan),
                                 nan=jnp.ones(p, bool), obs_sum=jnp.full(12, jnp.nan),
                                 obs_sumsq=jnp.full(12, jnp.nan), obs_count=jnp.float32(5))

    state = _state()
    new, metrics = ars.make_iteration(TOY_CFG, all_nan)(state)
    assert _finite(new)
    np.testing.assert_array_equal(new.M, state.M)
    assert float(new.normalizer.count) == 0.0
    assert float(metrics["nan_count"]) == TOY_CFG.rollouts
    assert float(metrics["normalizer_skipped"]) == 1.0 and float(metrics["survival_rate"]) == 0.0


# --- run_training: files, determinism, resume after SIGKILL ------------------------------------

def test_run_training_writes_the_run(tmp_path):
    seen, saved = [], []
    state = run_training(TOY_CFG, toy_rollout, M0, MASK, str(tmp_path), run_info={"task": "toy"},
                         progress=lambda it, m: seen.append((it, m["env_steps_per_s"])),
                         on_checkpoint=lambda s: saved.append(int(s.iteration)))
    assert [it for it, _ in seen] == list(range(1, TOY_CFG.iterations + 1))
    config = json.loads((tmp_path / "config.json").read_text())
    assert config["ars"]["directions"] == 8 and config["run"] == {"task": "toy"}
    assert np.array_equal(config["mask"], MASK)
    with open(tmp_path / "metrics.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["iteration"]) for r in rows] == list(range(1, TOY_CFG.iterations + 1))
    assert list(tmp_path.glob("tensorboard/events.out.tfevents.*"))
    steps = sorted(int(p.name) for p in (tmp_path / "checkpoints").iterdir() if p.name.isdigit())
    assert steps == [2, 4, 6] and saved == steps  # on_checkpoint after every checkpoint
    again = run_training(TOY_CFG, toy_rollout, M0, MASK, str(tmp_path / "again"))
    np.testing.assert_array_equal(state.M, again.M)  # same seed, same result
    with pytest.raises(RunDirError, match="already holds checkpoints"):
        run_training(TOY_CFG, toy_rollout, M0, MASK, str(tmp_path), run_info={"task": "toy"})
    done = run_training(TOY_CFG, toy_rollout, M0, MASK, str(tmp_path), resume=True, run_info={"task": "toy"},
                        on_checkpoint=lambda s: saved.append(int(s.iteration)))
    assert saved == steps + [6]  # a finished run resumed: on_checkpoint once, with the restored state
    np.testing.assert_array_equal(done.M, state.M)
    other = dataclasses.replace(TOY_CFG, noise=0.2)
    with pytest.raises(RunDirError, match=r"differs in \['noise'\]"):
        run_training(other, toy_rollout, M0, MASK, str(tmp_path), resume=True,
                     run_info={"task": "toy"})


def test_a_run_carried_to_another_directory_resumes_and_a_changed_init_policy_is_refused(tmp_path):
    """gpu_session.sh's RESUME: a run directory unpacked elsewhere, its --init policy at another path (the
    next machine's checkout), continues; an --init file with other contents is another run."""
    import shutil

    half = dataclasses.replace(TOY_CFG, iterations=4)
    info = lambda path, digest: {"task": "toy", "init": {"policy": path, "sha256": digest}}  # noqa: E731
    run_training(half, toy_rollout, M0, MASK, str(tmp_path / "a"), run_info=info("/machine1/slope.npz", "ab"))
    shutil.copytree(tmp_path / "a", tmp_path / "b")
    carried = run_training(TOY_CFG, toy_rollout, M0, MASK, str(tmp_path / "b"), resume=True,
                           run_info=info("/machine2/slope.npz", "ab"))
    whole = run_training(TOY_CFG, toy_rollout, M0, MASK, str(tmp_path / "c"), run_info=info("/machine1/slope.npz", "ab"))
    assert int(carried.iteration) == TOY_CFG.iterations
    np.testing.assert_array_equal(carried.M, whole.M)  # the carried run ends where an uninterrupted one does
    with pytest.raises(RunDirError, match=r"differs in \['run'\]"):
        run_training(TOY_CFG, toy_rollout, M0, MASK, str(tmp_path / "a"), resume=True,
                     run_info=info("/machine1/slope.npz", "cd"))


def test_resume_refuses_a_checkpoint_of_another_state(tmp_path):
    """A checkpoint whose tree is not this trainer's ARSState (an older version's, say) is named, not
    restored into garbage."""
    import orbax.checkpoint as ocp

    manager = ocp.CheckpointManager(str(tmp_path / "checkpoints"), options=ocp.CheckpointManagerOptions(create=True))
    old = {"M": np.zeros((5, 12), np.float32), "iteration": np.int32(4)}  # no bias, normaliser, ...
    manager.save(4, args=ocp.args.StandardSave(old))
    manager.wait_until_finished()
    manager.close()
    with pytest.raises(RunDirError, match="checkpoint of iteration 4 does not hold this trainer's state"):
        run_training(TOY_CFG, toy_rollout, M0, MASK, str(tmp_path), resume=True)


KILL_SCRIPT = """
import os, sys, time
os.environ["JAX_PLATFORMS"] = "cpu"
sys.path.insert(0, {tests!r})
import dataclasses
from test_ars import TOY_CFG, M0, MASK, toy_rollout
from mjx_digit.train import run_training
cfg = dataclasses.replace(TOY_CFG, iterations=12, checkpoint_every=3)
run_training(cfg, toy_rollout, M0, MASK, sys.argv[1], resume=True,
             progress=lambda it, m: time.sleep(0.4))  # slow enough to be killed mid-run
"""


def _finished_steps(run_dir: pathlib.Path) -> list[int]:
    ckpt = run_dir / "checkpoints"
    return sorted(int(p.name) for p in ckpt.iterdir() if p.name.isdigit()) if ckpt.exists() else []


def test_resume_after_sigkill_equals_uninterrupted_run(tmp_path):
    script = tmp_path / "train_toy.py"
    script.write_text(KILL_SCRIPT.format(tests=str(REPO / "tests")))
    run_dir = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, str(script), str(run_dir)], cwd=REPO)
    try:
        deadline = time.monotonic() + 120
        while not _finished_steps(run_dir) and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        proc.send_signal(signal.SIGKILL)
        assert proc.wait(30) == -signal.SIGKILL
    finally:
        if proc.poll() is None:
            proc.kill()
    steps = _finished_steps(run_dir)
    assert steps and steps[-1] < 12, steps  # killed after a checkpoint, before the end
    # A save cut short by a kill leaves an orbax tmp directory; it must not be taken as a step.
    (run_dir / "checkpoints" / "99.orbax-checkpoint-tmp-1234567").mkdir()
    cfg = dataclasses.replace(TOY_CFG, iterations=12, checkpoint_every=3)
    resumed = run_training(cfg, toy_rollout, M0, MASK, str(run_dir), resume=True)
    reference = run_training(cfg, toy_rollout, M0, MASK, str(tmp_path / "reference"))
    assert int(resumed.iteration) == 12
    for got, want in zip(jax.tree.leaves(resumed), jax.tree.leaves(reference)):
        np.testing.assert_array_equal(got, want)  # bitwise: M, normaliser, optimizer state, key
    with open(run_dir / "metrics.csv") as f:
        assert [int(r["iteration"]) for r in csv.DictReader(f)] == list(range(1, 13))
    assert not list((run_dir / "checkpoints").glob("*tmp*"))


# --- several devices ---------------------------------------------------------------------------

SHARD_SCRIPT = """
import json, os, sys
os.environ["XLA_FLAGS"] = "--xla_force_host_platform_device_count=2"
os.environ["JAX_PLATFORMS"] = "cpu"
import jax
import numpy as np
sys.path.insert(0, {tests!r})
from test_ars import TOY_CFG, M0, MASK, nan_rollout
from mjx_digit import ars
out = {{"devices": len(jax.devices())}}
for name, devices in (("one", jax.devices()[:1]), ("two", jax.devices())):
    step = ars.make_iteration(TOY_CFG, nan_rollout, devices)
    state = ars.init(TOY_CFG, M0, MASK, jax.random.PRNGKey(3), devices)
    for it in range(1, 5):
        state, metrics = step(state)
        out[f"{{name}}_{{it}}"] = [np.asarray(x).tolist() for x in jax.tree.leaves(state)]
        out[f"{{name}}_{{it}}_metrics"] = {{k: float(v) for k, v in metrics.items()}}
    out[name + "_shards"] = len(state.M.sharding.device_set)
print(json.dumps(out))
"""


def test_two_devices_equal_one_device(tmp_path):
    """The trainer's own arithmetic is replicated, so the first iteration's ARS step (same returns) is
    bitwise the same; XLA may round the rollout's internal observation sums differently when the batch
    is split, and those reach M through the normaliser (ars.py, step 6), so the states agree to float32
    rounding after one iteration and after four."""
    script = tmp_path / "shard.py"
    script.write_text(SHARD_SCRIPT.format(tests=str(REPO / "tests")))
    env = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}
    done = subprocess.run([sys.executable, str(script)], cwd=REPO, env=env, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out["devices"] == 2 and out["one_shards"] == 1 and out["two_shards"] == 2
    for key in ("return_mean", "sigma_r", "update_norm"):
        assert out["one_1_metrics"][key] == out["two_1_metrics"][key], key
    for n in (1, 4):
        for one, two in zip(out[f"one_{n}"], out[f"two_{n}"]):
            np.testing.assert_allclose(np.asarray(one, float), np.asarray(two, float), rtol=1e-5, atol=1e-7)


def test_rollouts_must_split_evenly():
    cfg = dataclasses.replace(TOY_CFG, directions=3, top=1, episodes_per_direction=1)
    with pytest.raises(ValueError, match="cannot be split evenly over 4 devices"):
        ars.make_iteration(cfg, toy_rollout, jax.devices() * 4)


def test_a_run_saved_before_a_new_ars_field_resumes(tmp_path):
    """A config.json written before ARSConfig grew a field (anchor_decay) resumes when the field is at its
    default, and is another run when it is not."""
    half = dataclasses.replace(TOY_CFG, iterations=4)
    run_training(half, toy_rollout, M0, MASK, str(tmp_path), run_info={"task": "toy"})
    path = tmp_path / "config.json"
    record = json.loads(path.read_text())
    del record["ars"]["anchor_decay"]
    path.write_text(json.dumps(record))
    done = run_training(TOY_CFG, toy_rollout, M0, MASK, str(tmp_path), resume=True, run_info={"task": "toy"})
    assert int(done.iteration) == TOY_CFG.iterations
    record = json.loads(path.read_text())
    del record["ars"]["anchor_decay"]
    path.write_text(json.dumps(record))
    with pytest.raises(RunDirError, match=r"differs in \['anchor_decay'\]"):
        run_training(dataclasses.replace(TOY_CFG, anchor_decay=0.1, iterations=8), toy_rollout, M0, MASK,
                     str(tmp_path), resume=True, run_info={"task": "toy"})


def test_a_run_saved_before_a_new_environment_field_resumes(tmp_path):
    """The same for config.EnvConfig (command_in_place_share): a record without the field resumes at its
    default and is another run otherwise."""
    half = dataclasses.replace(TOY_CFG, iterations=4)
    info = lambda share: {"task": "toy", "env": {"env": EnvConfig(command_in_place_share=share)}}  # noqa: E731
    run_training(half, toy_rollout, M0, MASK, str(tmp_path), run_info=info(0.0))
    path = tmp_path / "config.json"

    def drop_field():
        record = json.loads(path.read_text())
        del record["run"]["env"]["env"]["command_in_place_share"]
        path.write_text(json.dumps(record))

    drop_field()
    done = run_training(TOY_CFG, toy_rollout, M0, MASK, str(tmp_path), resume=True, run_info=info(0.0))
    assert int(done.iteration) == TOY_CFG.iterations
    drop_field()
    with pytest.raises(RunDirError, match=r"differs in \['run'\]"):
        run_training(dataclasses.replace(TOY_CFG, iterations=8), toy_rollout, M0, MASK, str(tmp_path), resume=True,
                     run_info=info(0.25))


# --- command line ------------------------------------------------------------------------------

@pytest.mark.parametrize("args, code, text", [
    (["--help"], 0, "--episodes-per-direction"),
    (["--task", "walk"], 2, "invalid choice: 'walk'"),
    (["--task", "slope", "--preset", "huge"], 2, "invalid choice: 'huge'"),
    (["--task", "command", "--randomization", "push_force=5"], 2, "expected LO,HI"),
    (["--task", "command", "--randomization", "pushes=1"], 2, "FIELD one of"),
    (["--task", "command", "--randomization", "push_probability=1.5"], 2, "must be in [0, 1]"),
    (["--task", "command", "--randomization", "torque_speed=maybe"], 2, "expected true or false"),
    (["--task", "command", "--no-randomize", "--randomization", "push_probability=1"], 2, "--no-randomize turns off"),
    (["--task", "command", "--algo", "ppo", "--anchor-decay", "0.1"], 2, "--anchor-decay: ARS options"),
    (["--task", "command", "--in-place-share", "1.5"], 2, "must be a share in [0, 1]"),
    (["--task", "command", "--algo", "ppo", "--in-place-share", "0.25"], 2, "--in-place-share: ARS options"),
])
def test_cli_arguments(args, code, text):
    done = subprocess.run([sys.executable, "-m", "mjx_digit.train", *args], cwd=REPO,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == code, done.stderr
    assert text in done.stdout + done.stderr


def test_cli_trains_and_exports_with_a_stand_in_environment(tmp_path, monkeypatch, capsys):
    """`main` wired to a stand-in `mjx_digit.env` (the toy) until the real environment exists."""
    from mjx_digit import train
    from mjx_digit.export import load_policy

    extras = {"action_scale": np.ones(5), "action_offset": np.zeros(5), "action_low": -np.ones(5),
              "action_high": np.ones(5), "gait_frequency": 2.0,
              "swing_height": 0.1, "nominal_ellipse": np.ones(3), "pd_kp": np.ones(12),
              "pd_kd": np.ones(12), "ankle_offsets": np.zeros(2), "torso_gains": np.ones(4)}
    calls, sets = [], []

    def make_task(task, preset, episode_seconds=None, randomization=None, terrain_set="paper"):
        calls.append((task, preset, randomization is not None and randomization.enabled))  # on unless --no-randomize
        sets.append(terrain_set)
        return toy_rollout, M0, MASK, {"model_sha256": "0" * 64, "export_fields": extras,
                                       "episode_seconds": TOY_STEPS, "step_seconds": 1.0,
                                       "config": {"terrain": TOY_CFG, "gains": np.ones(2)}}

    fake_env = type(sys)("mjx_digit.env")
    fake_env.make_task = make_task
    monkeypatch.setitem(sys.modules, "mjx_digit.env", fake_env)
    run_dir = tmp_path / "run"
    args = ["--task", "stair", "--preset", "smoke", "--run-dir", str(run_dir), "--seed", "4",
            "--compile-cache", str(tmp_path / "cache")]
    missing = ["--task", "stair", "--preset", "smoke", "--run-dir", str(tmp_path / "typo"), "--resume"]
    assert train.main(missing) == 2  # --resume of a directory that holds no run: stop, do not start over
    assert f"{tmp_path / 'typo'} holds no run" in capsys.readouterr().err and not (tmp_path / "typo").exists()
    assert train.main(args) == 0
    out = capsys.readouterr().out
    assert '"episodes_per_direction": 1' in out and "it 3/3" in out and calls == [("stair", "smoke", True)] * 2
    policy = load_policy(str(run_dir / "policy.npz"), expected_model_sha256="0" * 64)
    assert policy.task == "stair"
    saved = json.loads(policy.config)
    assert saved["ars"]["seed"] == 4 and saved["run"]["env"]["gains"] == [1.0, 1.0]
    assert saved["run"]["env"]["terrain"]["directions"] == TOY_CFG.directions  # a dataclass, saved
    assert train.main(args) == 2  # the run exists: --resume or another directory
    assert "already holds checkpoints" in capsys.readouterr().err
    assert train.main(args + ["--resume", "--iterations", "4"]) == 0
    assert train.main(args + ["--resume", "--no-normalize-observations"]) == 2  # not this run's config
    assert "differs in ['normalize_observations']" in capsys.readouterr().err
    with open(run_dir / "metrics.csv") as f:
        assert [int(r["iteration"]) for r in csv.DictReader(f)] == [1, 2, 3, 4]
    with pytest.raises(SystemExit) as exit_info:
        train.main(args + ["--top", "9"])  # more than the preset's 4 directions
    assert exit_info.value.code == 2
    for flag, value, words in (("--episode-seconds", "inf", "'inf' is not finite"), ("--max-minutes", "-1", "must be > 0"),
                               ("--max-minutes", "nan", "'nan' is not finite")):
        capsys.readouterr()
        with pytest.raises(SystemExit) as exit_info:  # an infinite episode was an OverflowError; -1 min trained on
            train.main(args + [flag, value])
        err = capsys.readouterr().err
        assert exit_info.value.code == 2 and flag in err and words in err, err
    for corrupt in ('{"ars": {"seed": 4', '[1, 2]'):  # cut short by a full disk; not a configuration
        (run_dir / "config.json").write_text(corrupt)
        assert train.main(args + ["--resume"]) == 2
        err = capsys.readouterr().err
        assert f"{run_dir / 'config.json'}" in err and "Traceback" not in err

    # --dense: every entry of the matrix searched (issue 15's mask-versus-dense comparison), said in config.json
    dense = ["--task", "stair", "--preset", "smoke", "--run-dir", str(tmp_path / "dense"), "--seed", "4",
             "--compile-cache", str(tmp_path / "cache"), "--dense"]
    assert train.main(dense) == 0
    pol = load_policy(str(tmp_path / "dense" / "policy.npz"), expected_model_sha256="0" * 64)
    assert pol.mask.all() and not np.asarray(MASK).all() and np.any(pol.M[~np.asarray(MASK)] != 0)
    assert json.loads(pol.config)["run"]["mask"] == "dense"
    assert train.main(dense[:-1] + ["--resume"]) == 2  # a dense run does not resume as a masked one
    fixed = dense[:-1] + ["--no-randomize"]
    fixed[fixed.index(str(tmp_path / "dense"))] = str(tmp_path / "fixed")
    assert train.main(fixed) == 0 and calls[-1] == ("stair", "smoke", False)  # randomisation off, only when asked
    assert set(sets) == {"paper"}  # the paper's training terrains unless asked
    wide = dense[:-1] + ["--terrain-set", "wide"]
    wide[wide.index(str(tmp_path / "dense"))] = str(tmp_path / "wide")
    assert train.main(wide) == 0 and sets[-1] == "wide"
    capsys.readouterr()
    with pytest.raises(SystemExit) as exit_info:
        train.main(wide + ["--resume", "--terrain-set", "steep"])
    assert exit_info.value.code == 2 and "invalid choice: 'steep'" in capsys.readouterr().err


def test_progress_bar_redraws_on_a_terminal_and_prints_lines_otherwise():
    metrics = {"return_mean": 1.5, "return_best_dir": 2.0, "episode_length_mean": 900.0,
               "survival_rate": 0.5, "nan_count": 0.0, "env_steps_per_s": 12345.0}

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    terminal, log = Terminal(), io.StringIO()
    for it in (1, 2):
        ProgressBar(2, terminal)(it, metrics)
        ProgressBar(2, log)(it, metrics)
    assert terminal.getvalue().startswith("\r[############............] it 1/2")
    assert terminal.getvalue().count("\n") == 1 and "12,345 env-steps/s" in terminal.getvalue()
    assert log.getvalue().splitlines()[1].startswith("it 2/2  return mean 1.500 best 2.000")


def test_randomization_overrides_parse_into_the_config():
    """train --randomization FIELD=VALUE: each field with its own kind, the rest at RandomizationConfig's
    defaults, randomisation on."""
    import argparse

    from mjx_digit.config import RandomizationConfig
    from mjx_digit.train import randomization_from_args

    got = randomization_from_args(["push_probability=1.0", "push_force=50,150", "max_delay_steps=3",
                                   "torque_speed=false"], argparse.ArgumentParser())
    assert got == dataclasses.replace(RandomizationConfig(enabled=True), push_probability=1.0,
                                      push_force=(50.0, 150.0), max_delay_steps=3, torque_speed=False)
    assert randomization_from_args([], argparse.ArgumentParser()) == RandomizationConfig(enabled=True)
