"""Augmented Random Search (Mania, Guy & Recht 2018, "Simple random search provides a competitive
approach to reinforcement learning"), variant V2-t, for the linear policy
``action = M @ ((s - mu) / sigma) + c``.

One iteration j (all of it one compiled function, see :func:`make_iteration`):

1. Draw ``K = cfg.directions`` perturbations ``delta_k`` with i.i.d. standard normal entries on the
   entries that the task's mask allows and zero elsewhere (the paper's Section IV: "we only search a
   sub-space of this parameter space").
2. Roll out the antithetic pair ``M_j + nu delta_k`` and ``M_j - nu delta_k`` (``nu = cfg.noise``),
   ``E = cfg.episodes_per_direction`` episodes each, with the normaliser ``(mu_j, sigma_j)`` of the
   previous iterations and the bias ``c_j``: ``action = M (s - mu_j) / sigma_j + c_j``. ``r_{k,+}``,
   ``r_{k,-}`` are the returns averaged over the E episodes.
3. Keep the ``b = cfg.top`` directions with the largest ``max(r_{k,+}, r_{k,-})`` (the "-t" of V2-t).
4. V2-t update::

       M'_{j+1} = M_j + alpha / (b sigma_R) * sum_{k in top b} (r_{k,+} - r_{k,-}) delta_k

   with ``alpha = cfg.step_size`` and ``sigma_R`` the standard deviation of the 2b selected returns.
   The bracketed step is handed to optax as the negative gradient, so ``cfg.optimizer = "sgd"`` is
   exactly ARS and ``"adam"`` is a drop-in alternative.
5. Merge the observation statistics of this iteration's rollouts into the running normaliser
   (``mu_{j+1}``, ``sigma_{j+1}`` = mean and standard deviation of every observation seen so far; the
   "V2" of V2-t), with the pairwise update of Chan, Golub & LeVeque (1979)::

       n = n_a + n_b,  d = mean_b - mean_a,
       mean = mean_a + d n_b / n,   M2 = M2_a + M2_b + d^2 n_a n_b / n,   sigma = sqrt(M2 / n).

6. Policy-preserving normaliser move (our addition to V2): the new statistics must not change the
   policy, only the coordinates ARS searches in, so M and the bias are re-expressed::

       M_{j+1} = M'_{j+1} diag(sigma_{j+1} / sigma_j),   c_{j+1} = c_j + M'_{j+1} (mu_{j+1} - mu_j) / sigma_j

   which keeps ``M (s - mu) / sigma + c`` the same function of ``s``. Plain V2 lets the policy drift
   with the statistics; from a hand-tuned warm start that drift alone wrecked the walkers (the running
   statistics of pi_command's own episodes multiply its raw gains by 0.7 to 80 and move x' by about
   3 cm; BENCHMARKS.md, "ARS from a warm start"). With ``cfg.optimizer = "adam"`` the moment
   estimates follow too: in the new coordinates the return's gradient with respect to M is the old one
   divided by ``s = sigma_{j+1} / sigma_j`` column by column, so Adam's first moment becomes ``mu / s``
   and its second ``nu / s^2`` (:func:`reexpress_moments`).

A rollout whose simulator state became NaN (or whose return is not finite) is a failed episode: its
return is replaced by ``cfg.nan_return`` or, when that is ``None``, by the lowest finite return of the
batch, and its observations are left out of the normaliser, so it can never put a NaN into M or the
normaliser.

The environment is not imported here: the trainer takes a pure ``rollout_fn`` (contract in
:data:`RolloutFn`).
"""

from __future__ import annotations

from typing import Any, Callable, Mapping, Sequence

import flax.struct
import jax
import jax.numpy as jnp
import numpy as np
import optax

from mjx_digit.config import ARSConfig

ACTION_DIM = 5
OBS_DIM = 12


@flax.struct.dataclass
class RolloutResult:
    """What ``rollout_fn`` returns for a batch of P policies (P = ``cfg.rollouts``).

    returns:    f32[P]  episode return of each rollout.
    lengths:    f32[P]  environment steps survived (``cfg.episode_steps`` when it lasted the episode).
    nan:        bool/f32[P]  true where the simulator state became NaN.
    obs_sum:    f32[P, 12] (preferred) or f32[12]  sum of the raw observations seen.
    obs_sumsq:  f32[P, 12] or f32[12]  sum of their squares.
    obs_count:  f32[P] or f32[]  number of observations summed.

    Per-rollout statistics ([P, 12], [P]) are preferred: the trainer itself drops those of failed
    rollouts, and their sum over the batch is taken after the results are gathered, in the same
    order as on one device. Statistics already summed over the batch ([12], []) are accepted too;
    they must then leave out NaN rollouts themselves, and a non-finite sum skips that iteration's
    normaliser update.
    """

    returns: jax.Array
    lengths: jax.Array
    nan: jax.Array
    obs_sum: jax.Array
    obs_sumsq: jax.Array
    obs_count: jax.Array


RolloutFn = Callable[[jax.Array, jax.Array, jax.Array, jax.Array, jax.Array], RolloutResult]
"""``rollout_fn(M_batch f32[P,5,12], obs_mean f32[12], obs_std f32[12], bias f32[5], key) -> RolloutResult``.

A pure JAX function: member p runs the policy
``action = M_batch[p] @ ((obs - obs_mean) / obs_std) + bias``.
Layout of the batch: ``p = sign * K * E + k * E + e`` with sign 0 for ``M + nu delta_k`` and 1 for
``M - nu delta_k``, k the direction and e the episode. Giving members p and p + K * E the same
terrain and initial state (e.g. ``keys = split(key, K * E)`` tiled twice) makes ``r_+ - r_-`` a
paired difference with less variance.
"""


@flax.struct.dataclass
class NormalizerState:
    """Running mean and sum of squared deviations (M2) of the raw observations (Chan et al. 1979)."""

    count: jax.Array  # f32[]
    mean: jax.Array  # f32[12]
    m2: jax.Array  # f32[12]


@flax.struct.dataclass
class ARSState:
    """Everything needed to continue training bitwise-identically (what a checkpoint holds)."""

    M: jax.Array  # f32[5, 12]
    bias: jax.Array  # f32[5], the policy's constant term c (moves only with the normaliser, step 6)
    mask: jax.Array  # bool[5, 12], entries ARS may change
    normalizer: NormalizerState
    opt_state: optax.OptState
    key: jax.Array  # uint32[2], raw PRNG key
    iteration: jax.Array  # i32[], iterations completed


_OPTIMIZERS = {"sgd": optax.sgd, "adam": optax.adam}  # the names ARSConfig.optimizer accepts


def make_optimizer(cfg: ARSConfig) -> optax.GradientTransformation:
    """The optax transformation that applies the ARS step: SGD (plain ARS) or Adam."""
    return _OPTIMIZERS[cfg.optimizer](cfg.step_size)


def reexpress_moments(opt_state: optax.OptState, scale: jax.Array) -> optax.OptState:
    """Step 6 for Adam's moments: ``mu / scale`` and ``nu / scale^2`` for a change of coordinates
    ``M -> M diag(scale)``; every other optimiser state (SGD's is empty) is returned unchanged."""

    def move(s):
        if isinstance(s, optax.ScaleByAdamState):
            return s._replace(mu=s.mu / scale[None, :], nu=s.nu / jnp.square(scale)[None, :])
        return s

    return jax.tree.map(move, opt_state, is_leaf=lambda s: isinstance(s, optax.ScaleByAdamState))


def _check_matrix(name: str, value, dtype) -> np.ndarray:
    array = np.asarray(value)
    if array.shape != (ACTION_DIM, OBS_DIM):
        raise ValueError(f"{name} must have shape ({ACTION_DIM}, {OBS_DIM}), got {array.shape}")
    if dtype is bool:
        if not (array.dtype == np.bool_ or np.isin(array, (0, 1)).all()):
            raise ValueError(f"{name} must be boolean (or 0/1), got values {np.unique(array)}")
        return array.astype(bool)
    array = array.astype(np.float32)
    if not np.isfinite(array).all():
        raise ValueError(f"{name} has non-finite entries")
    return array


def _check_vector(name: str, value, size: int = OBS_DIM) -> np.ndarray:
    array = np.asarray(value, np.float32)
    if array.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got {array.shape}")
    if not np.isfinite(array).all():
        raise ValueError(f"{name} has non-finite entries")
    return array


def _replicated(devices: Sequence[jax.Device] | None) -> jax.sharding.NamedSharding:
    """Replicated sharding over a 1-D mesh (axis "rollouts") of ``devices`` (default: all)."""
    mesh = jax.sharding.Mesh(np.array(list(jax.devices() if devices is None else devices)),
                             ("rollouts",))
    return jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec())


def start_from_export(M, obs_mean, obs_std, action_offset, base_offset, action_scale):
    """``(M0, mean, std, bias0)`` that make :func:`init` (``normalizer_prior`` mean/std = mean/std, and
    ``bias0``) start exactly at an exported policy ``a = action_offset + scale * M (s - mean) / std``
    (export.py), for a trainer whose rollouts act ``base_offset + scale * (M' s_norm + bias)``: ``M0`` is
    the policy in raw units (``M / std`` column-wise) and ``bias0`` the part of the exported offset the
    base offset does not hold, ``(action_offset - base_offset) / scale - M0 @ mean``. Fine-tuning an
    exported policy (``train --init``) then continues from it, with or without normalisation."""
    M = _check_matrix("M", M, np.float32).astype(np.float64)
    mean, std = (_check_vector(n, v).astype(np.float64) for n, v in (("obs_mean", obs_mean), ("obs_std", obs_std)))
    scale = np.asarray(action_scale, np.float64)
    if (std <= 0).any() or scale.shape != (ACTION_DIM,) or (scale <= 0).any():
        raise ValueError("obs_std and action_scale must be positive")
    M0 = M / std[None, :]
    bias0 = (np.asarray(action_offset, np.float64) - np.asarray(base_offset, np.float64)) / scale - M0 @ mean
    return M0.astype(np.float32), mean.astype(np.float32), std.astype(np.float32), bias0.astype(np.float32)


def init(cfg: ARSConfig, M0, mask, key, devices: Sequence[jax.Device] | None = None,
         normalizer_prior: Mapping[str, Any] | None = None, bias0=None) -> ARSState:
    """State before the first iteration: ``M = M0`` (the task's hand-tuned warm start), an empty
    normaliser (mean 0, std 1 until observations arrive) and a fresh optimizer state, replicated on
    ``devices`` (default all) as :func:`make_iteration` with the same devices expects it, so the
    first call and every later one hit the same compiled function.

    ``M0`` must be zero outside ``mask``: those entries are never searched, so a non-zero one would be
    a hidden constant of the policy. ``key`` is a raw ``jax.random.PRNGKey``.

    Warm start under normalisation: ``M0`` is in raw observation units. With ``normalizer_prior``
    (``{"count": n, "mean": mu0 [12], "std": sigma0 [12]}``, as if n observations with that mean and
    std had been seen) and ``cfg.normalize_observations`` on, the normaliser starts from the prior,
    M at ``M0 * sigma0`` (column-wise) and the bias at ``M0 @ mu0``, so that the first iteration runs
    exactly the raw policy ``M0 @ s``; the running statistics then move the normaliser from the prior
    without changing the policy (step 6 of the module docstring). ``bias0`` (ACTION_DIM, M's output
    units) is added to the bias: a constant term of the starting policy (:func:`start_from_export`).
    """
    M0 = _check_matrix("M0", M0, np.float32)
    mask = _check_matrix("mask", mask, bool)
    outside = np.argwhere((M0 != 0) & ~mask)
    if outside.size:
        raise ValueError(f"M0 has non-zero entries outside the mask at (row, col) {outside.tolist()}")
    normalizer = NormalizerState(
        count=jnp.zeros((), jnp.float32),
        mean=jnp.zeros((OBS_DIM,), jnp.float32),
        m2=jnp.zeros((OBS_DIM,), jnp.float32),
    )
    if normalizer_prior is not None and cfg.normalize_observations:
        count = float(normalizer_prior["count"])
        mean = _check_vector("normalizer_prior mean", normalizer_prior["mean"])
        std = _check_vector("normalizer_prior std", normalizer_prior["std"])
        if not count > 0 or (std <= 0).any():
            raise ValueError("normalizer_prior needs count > 0 and std > 0")
        normalizer = NormalizerState(count=jnp.float32(count), mean=jnp.asarray(mean),
                                     m2=jnp.asarray(std**2 * count, jnp.float32))
        bias = M0 @ mean
        M0 = M0 * std[None, :]
    else:
        bias = np.zeros(ACTION_DIM, np.float32)
    if bias0 is not None:
        bias = bias + _check_vector("bias0", bias0, ACTION_DIM)
    M = jnp.asarray(M0)
    state = ARSState(
        M=M,
        bias=jnp.asarray(bias, jnp.float32),
        mask=jnp.asarray(mask),
        normalizer=normalizer,
        opt_state=make_optimizer(cfg).init(M),
        key=jnp.asarray(key, dtype=jnp.uint32),
        iteration=jnp.zeros((), jnp.int32),
    )
    return jax.device_put(state, _replicated(devices))


def normalizer_mean_std(cfg: ARSConfig, normalizer: NormalizerState) -> tuple[jax.Array, jax.Array]:
    """``(mu, sigma)`` the policy uses: ``sigma = max(sqrt(M2 / n), cfg.obs_std_floor)``.

    Mean 0 and std 1 before any observation, or always when ``cfg.normalize_observations`` is off.
    Used by the iteration and by the export, so both apply the same normalisation.
    """
    if not cfg.normalize_observations:
        return jnp.zeros((OBS_DIM,), jnp.float32), jnp.ones((OBS_DIM,), jnp.float32)
    seen = normalizer.count > 0
    std = jnp.sqrt(normalizer.m2 / jnp.where(seen, normalizer.count, 1.0))
    std = jnp.where(seen, jnp.maximum(std, cfg.obs_std_floor), 1.0)
    return normalizer.mean, std


def merge_normalizer(
    normalizer: NormalizerState, obs_sum: jax.Array, obs_sumsq: jax.Array, obs_count: jax.Array
) -> NormalizerState:
    """Merge a batch given by its sum, sum of squares and count (Chan et al. 1979, pairwise update).

    The batch's own M2 is ``sumsq - sum^2 / n`` (clipped at 0 against rounding). A batch with no
    observations leaves the state unchanged.
    """
    has_batch = obs_count > 0
    n_b = jnp.where(has_batch, obs_count, 1.0)
    mean_b = obs_sum / n_b
    m2_b = jnp.maximum(obs_sumsq - obs_sum * mean_b, 0.0)
    n = normalizer.count + n_b
    delta = mean_b - normalizer.mean
    merged = NormalizerState(
        count=n,
        mean=normalizer.mean + delta * (n_b / n),
        m2=normalizer.m2 + m2_b + delta**2 * (normalizer.count * n_b / n),
    )
    return jax.tree.map(lambda new, old: jnp.where(has_batch, new, old), merged, normalizer)


def _check_result(result: RolloutResult, p: int) -> None:
    """Trace-time shape check of what rollout_fn returned (a clear error instead of a broadcast)."""
    expected = {"returns": [(p,)], "lengths": [(p,)], "nan": [(p,)],
                "obs_sum": [(p, OBS_DIM), (OBS_DIM,)], "obs_sumsq": [(p, OBS_DIM), (OBS_DIM,)],
                "obs_count": [(p,), ()]}
    for name, shapes in expected.items():
        shape = tuple(jnp.shape(getattr(result, name)))
        if shape not in shapes:
            raise ValueError(f"rollout_fn returned {name} with shape {shape}, expected one of {shapes}")
    if (jnp.ndim(result.obs_sum) == 2) != (jnp.ndim(result.obs_count) == 1):
        raise ValueError("rollout_fn must give obs_sum/obs_sumsq/obs_count all per rollout or all summed")


def _batch_statistics(result: RolloutResult, failed: jax.Array):
    """Observation sums of the batch without failed or non-finite rollouts, and whether usable."""
    if jnp.ndim(result.obs_count) == 1:
        ok = (~failed & jnp.isfinite(result.obs_count)
              & jnp.isfinite(result.obs_sum).all(-1) & jnp.isfinite(result.obs_sumsq).all(-1))
        keep = ok[:, None]
        stats = (jnp.where(keep, result.obs_sum, 0.0).sum(0),
                 jnp.where(keep, result.obs_sumsq, 0.0).sum(0),
                 jnp.where(ok, result.obs_count, 0.0).sum())
    else:
        stats = (result.obs_sum, result.obs_sumsq, result.obs_count)
    finite = jnp.stack([jnp.isfinite(s).all() for s in stats]).all()
    return stats, finite


def make_iteration(
    cfg: ARSConfig, rollout_fn: RolloutFn, devices: Sequence[jax.Device] | None = None, anchor=None
) -> Callable[[ARSState], tuple[ARSState, dict[str, jax.Array]]]:
    """One compiled ARS V2-t iteration ``state -> (state, metrics)`` (see the module docstring).

    With ``cfg.anchor_decay > 0``, ``anchor`` (f32[5, 12], raw observation units: the ``M0`` given to
    :func:`init`) is the start the update is pulled back towards: ``M <- M - anchor_decay * (M - anchor
    * sigma)`` on the mask after step 4, ``sigma`` the normaliser's std of this iteration.

    With several ``devices`` (default ``jax.devices()``) the P rollouts are split along the batch axis
    over a 1-D mesh (``NamedSharding``) and everything else is replicated, so the trainer computes
    exactly what it computes on one device; only the rollout's own arithmetic may round differently
    on the smaller per-device batch (XLA compiles it for that size), so results agree bitwise or to
    float32 rounding. P must be a multiple of the number of devices.

    Metrics (scalars): ``return_mean``, ``return_max`` (over rollouts, failed ones at their replaced
    return), ``return_best_dir`` (best ``max(r+, r-)``), ``episode_length_mean``, ``survival_rate``
    (share of rollouts that lasted ``cfg.episode_steps`` without NaN), ``nan_count`` (failed
    rollouts), ``sigma_r``, ``update_norm`` (Frobenius norm of the ARS step, step 4), ``update_skipped``
    (1 if a non-finite update was discarded), ``normalizer_skipped`` (1 if non-finite statistics
    were discarded).
    """
    devices = list(jax.devices() if devices is None else devices)
    k, e, b = cfg.directions, cfg.episodes_per_direction, cfg.top
    p = cfg.rollouts
    if p % len(devices):
        raise ValueError(f"{p} rollouts (2 x {k} directions x {e} episodes) cannot be split evenly "
                         f"over {len(devices)} devices")
    replicated = _replicated(devices)
    split = jax.sharding.NamedSharding(replicated.mesh, jax.sharding.PartitionSpec("rollouts"))
    optimizer = make_optimizer(cfg)
    if cfg.anchor_decay > 0:
        if anchor is None:
            raise ValueError(f"ARSConfig.anchor_decay = {cfg.anchor_decay} needs the start matrix (anchor=M0)")
        anchor = jnp.asarray(_check_matrix("anchor", anchor, np.float32))

    def iteration(state: ARSState) -> tuple[ARSState, dict[str, jax.Array]]:
        key, key_noise, key_rollout = jax.random.split(state.key, 3)
        mask = state.mask.astype(jnp.float32)
        delta = jax.random.normal(key_noise, (k, ACTION_DIM, OBS_DIM), jnp.float32) * mask
        signed = jnp.stack([state.M + cfg.noise * delta, state.M - cfg.noise * delta])  # (2,K,5,12)
        m_batch = jnp.broadcast_to(signed[:, :, None], (2, k, e, ACTION_DIM, OBS_DIM))
        m_batch = jax.lax.with_sharding_constraint(m_batch.reshape(p, ACTION_DIM, OBS_DIM), split)

        obs_mean, obs_std = normalizer_mean_std(cfg, state.normalizer)
        result = rollout_fn(m_batch, obs_mean, obs_std, state.bias, key_rollout)
        _check_result(result, p)
        result = jax.lax.with_sharding_constraint(result, replicated)

        returns = result.returns.astype(jnp.float32)
        failed = result.nan.astype(bool) | ~jnp.isfinite(returns)
        if cfg.nan_return is None:
            lowest = jnp.min(jnp.where(failed, jnp.inf, returns))
            floor = jnp.where(jnp.isfinite(lowest), lowest, 0.0)
        else:
            floor = jnp.float32(cfg.nan_return)
        returns = jnp.where(failed, floor, returns)

        per_direction = returns.reshape(2, k, e).mean(-1)
        r_plus, r_minus = per_direction[0], per_direction[1]
        score = jnp.maximum(r_plus, r_minus)
        best, top = jax.lax.top_k(score, b)
        selected = jnp.concatenate([r_plus[top], r_minus[top]])
        sigma_r = jnp.std(selected)
        sigma_r = jnp.where(sigma_r > 0, sigma_r, 1.0)
        ascent = jnp.tensordot(r_plus[top] - r_minus[top], delta[top], axes=1) / (b * sigma_r)

        updates, opt_state = optimizer.update(-ascent, state.opt_state, state.M)
        updates = updates * mask
        update_ok = jnp.isfinite(updates).all()
        new_m = jnp.where(update_ok, state.M + updates, state.M)
        if cfg.anchor_decay > 0:  # proximal pull towards the start (ARSConfig.anchor_decay)
            new_m = new_m - cfg.anchor_decay * mask * (new_m - anchor * obs_std[None, :])
        opt_state = jax.tree.map(lambda new, old: jnp.where(update_ok, new, old),
                                 opt_state, state.opt_state)

        (obs_sum, obs_sumsq, obs_count), stats_ok = _batch_statistics(result, failed)
        merged = merge_normalizer(state.normalizer, obs_sum, obs_sumsq, obs_count)
        normalizer = jax.tree.map(lambda new, old: jnp.where(stats_ok, new, old),
                                  merged, state.normalizer)
        next_mean, next_std = normalizer_mean_std(cfg, normalizer)
        scale = next_std / obs_std
        moved_m = new_m * scale[None, :]  # step 6: the same policy in the new coordinates
        bias = state.bias + new_m @ ((next_mean - obs_mean) / obs_std)
        opt_state = reexpress_moments(opt_state, scale)

        lengths = result.lengths.astype(jnp.float32)
        survived = (lengths >= cfg.episode_steps) & ~failed
        metrics = {
            "return_mean": returns.mean(),
            "return_max": returns.max(),
            "return_best_dir": best[0],
            "episode_length_mean": jnp.where(jnp.isfinite(lengths), lengths, 0.0).mean(),
            "survival_rate": survived.mean(),
            "nan_count": failed.sum().astype(jnp.float32),
            "sigma_r": sigma_r,
            "update_norm": jnp.linalg.norm(new_m - state.M),
            "update_skipped": 1.0 - update_ok.astype(jnp.float32),
            "normalizer_skipped": 1.0 - stats_ok.astype(jnp.float32),
        }
        new_state = ARSState(M=moved_m, bias=bias, mask=state.mask, normalizer=normalizer, opt_state=opt_state,
                             key=key, iteration=state.iteration + 1)
        return new_state, metrics

    return jax.jit(iteration, in_shardings=replicated, out_shardings=replicated)

