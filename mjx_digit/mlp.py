"""The joint-space baseline's exported policy (``.npz``), readable with NumPy alone like export.py.

A file holds a multilayer perceptron and everything needed to run it on the robot:

    a = tanh(out[:12]),  out = W_n h_(n-1) + b_n,  h_i = act(W_i h_(i-1) + b_i),  h_0 = (obs - obs_mean) / obs_std

(``w{i}`` of shape (inputs, outputs), ``b{i}``, i = 0 .. layers-1; ``act`` = ``activation``; the first 12
outputs are the mean of brax's tanh-normal action distribution, the deterministic policy), then the PD
targets ``q_nominal + action_scale * a`` with gains ``pd_kp``, ``pd_kd`` (joint_space.py). The observation
is joint_space.OBS_NAMES (recorded in ``obs_names``, checked on load). :data:`FIELDS` lists the fixed
fields; :func:`write` validates what it writes and :func:`load` what it reads.
"""

from __future__ import annotations

from typing import Any, Mapping, NamedTuple

import numpy as np

from mjx_digit import __version__
from mjx_digit.export import PolicyFileError, check_provenance, read_npz, write_npz_atomic
from mjx_digit.config import StandConfig
from mjx_digit.joint_space import ACTION_DIM, OBS_DIM, OBS_NAMES, gains  # (NumPy only, like this module)

KIND = "mlp-joint-space"
ACTIVATIONS = ("swish", "relu", "tanh", "elu")

FIELDS: dict[str, tuple[tuple[int, ...] | None, str]] = {
    "kind": ((), "U"),  # KIND: tells this file from a linear policy's
    "layers": ((), "i"),  # number of dense layers (hidden layers + output)
    "activation": ((), "U"),  # of the hidden layers, one of ACTIVATIONS
    "obs_mean": ((OBS_DIM,), "f"),  # normaliser of the raw observation
    "obs_std": ((OBS_DIM,), "f"),  # (> 0)
    "obs_names": ((), "U"),  # the observation's entries, comma separated (joint_space.OBS_NAMES)
    "q_nominal": ((2, 6), "f"),  # rad, the actions' zero: the stand pose's motor positions
    "action_scale": ((6,), "f"),  # rad per unit of action, per joint (both legs)
    "pd_kp": ((2, 6), "f"),  # the joint PD's gains
    "pd_kd": ((2, 6), "f"),
    "clock_frequency": ((), "f"),  # Hz, of the observation's stride clock
    "task": ((), "U"),
    "model_sha256": ((), "U"),
    "version": ((), "U"),
    "config": ((), "U"),  # the run's configuration, JSON
}


class MLPPolicy(NamedTuple):
    """A loaded, validated MLP policy file."""

    weights: tuple  # ((W0, b0), (W1, b1), ...)
    activation: str
    obs_mean: np.ndarray
    obs_std: np.ndarray
    obs_names: tuple
    q_nominal: np.ndarray
    action_scale: np.ndarray
    pd_kp: np.ndarray
    pd_kd: np.ndarray
    clock_frequency: float
    task: str
    model_sha256: str
    version: str
    config: str

    def act(self, obs) -> np.ndarray:
        """The action (12,) in [-1, 1] for a raw observation (49,) or a batch (N, 49)."""
        obs = np.asarray(obs, np.float64)
        if obs.shape[-1:] != (OBS_DIM,):
            raise ValueError(f"observations must have {OBS_DIM} entries in the last axis, got {obs.shape}")
        return forward(self.weights, self.activation, self.obs_mean, self.obs_std, obs, np)


def _activation(name: str, xp):
    if name == "swish":
        return lambda x: x / (1.0 + xp.exp(-x))
    if name == "relu":
        return lambda x: xp.maximum(x, 0.0)
    if name == "tanh":
        return xp.tanh
    if name == "elu":
        return lambda x: xp.where(x > 0, x, xp.exp(xp.minimum(x, 0.0)) - 1.0)
    raise ValueError(f"unknown activation {name!r}; expected one of {', '.join(ACTIVATIONS)}")


def forward(weights, activation: str, obs_mean, obs_std, obs, xp):
    """The deterministic action tanh(mean) of the network (xp-generic: NumPy here, jax.numpy in MJX)."""
    act = _activation(activation, xp)
    h = (obs - obs_mean) / obs_std
    for i, (w, b) in enumerate(weights):
        h = h @ w + b
        if i < len(weights) - 1:
            h = act(h)
    return xp.tanh(h[..., :ACTION_DIM])


def _check(arrays: Mapping[str, np.ndarray], expected_model_sha256: str | None) -> None:
    missing = [key for key in FIELDS if key not in arrays]
    if missing:
        raise PolicyFileError(f"missing fields {missing}")
    for key, (shape, kind) in FIELDS.items():
        v = arrays[key]
        if kind == "U" and v.dtype.kind != "U":
            raise PolicyFileError(f"field {key!r}: dtype {v.dtype} is not a string")
        if kind == "i" and v.dtype.kind not in "iu":
            raise PolicyFileError(f"field {key!r}: dtype {v.dtype} is not an integer")
        if kind == "f" and not np.issubdtype(v.dtype, np.floating):
            raise PolicyFileError(f"field {key!r}: dtype {v.dtype} is not floating point")
        if v.shape != shape:
            raise PolicyFileError(f"field {key!r}: shape {v.shape}, expected {shape}")
        if kind == "f" and not np.isfinite(v).all():
            raise PolicyFileError(f"field {key!r}: non-finite values")
    if str(arrays["kind"]) != KIND:
        raise PolicyFileError(f"field 'kind': {str(arrays['kind'])!r}, expected {KIND!r}")
    if str(arrays["activation"]) not in ACTIVATIONS:
        raise PolicyFileError(f"field 'activation': {str(arrays['activation'])!r}, expected one of {ACTIVATIONS}")
    if (arrays["obs_std"] <= 0).any():
        raise PolicyFileError("field 'obs_std': entries must be positive")
    n = int(arrays["layers"])
    if n < 1:
        raise PolicyFileError(f"field 'layers': {n}, expected >= 1")
    width = OBS_DIM
    for i in range(n):
        for key in (f"w{i}", f"b{i}"):
            if key not in arrays:
                raise PolicyFileError(f"missing field {key!r} ('layers' = {n})")
            if not np.issubdtype(arrays[key].dtype, np.floating) or not np.isfinite(arrays[key]).all():
                raise PolicyFileError(f"field {key!r}: not finite floating-point numbers")
        w, b = arrays[f"w{i}"], arrays[f"b{i}"]
        if w.ndim != 2 or w.shape[0] != width or b.shape != (w.shape[1],):
            raise PolicyFileError(f"layer {i}: w{i} {w.shape}, b{i} {b.shape} do not follow a layer of {width} outputs")
        width = w.shape[1]
    if width < ACTION_DIM:
        raise PolicyFileError(f"the last layer has {width} outputs, fewer than the {ACTION_DIM} actions")
    check_provenance(arrays, expected_model_sha256)


def write(path: str, *, weights, activation: str, obs_mean, obs_std, obs_names, q_nominal, action_scale, pd_kp, pd_kd,
          clock_frequency: float, task: str, model_hash: str, config_json: str) -> None:
    """Validate and write an MLP policy file atomically (export.write_npz_atomic)."""
    arrays: dict[str, Any] = {
        "kind": np.asarray(KIND), "layers": np.asarray(len(weights), np.int64), "activation": np.asarray(activation),
        "obs_mean": np.asarray(obs_mean, np.float32), "obs_std": np.asarray(obs_std, np.float32),
        "obs_names": np.asarray(",".join(obs_names)), "q_nominal": np.asarray(q_nominal, np.float32),
        "action_scale": np.asarray(action_scale, np.float32), "pd_kp": np.asarray(pd_kp, np.float32),
        "pd_kd": np.asarray(pd_kd, np.float32), "clock_frequency": np.asarray(clock_frequency, np.float32),
        "task": np.asarray(task), "model_sha256": np.asarray(model_hash), "version": np.asarray(__version__),
        "config": np.asarray(config_json)}
    for i, (w, b) in enumerate(weights):
        arrays[f"w{i}"], arrays[f"b{i}"] = np.asarray(w, np.float32), np.asarray(b, np.float32)
    _check(arrays, None)
    write_npz_atomic(path, arrays)


def is_mlp_file(path: str) -> bool:
    """Whether a readable .npz is an MLP policy file (has the 'kind' field of one)."""
    arrays = read_npz(path)
    return "kind" in arrays and arrays["kind"].dtype.kind == "U" and str(arrays["kind"]) == KIND


def load(path: str, expected_model_sha256: str | None = None, expected_obs_names: tuple | None = None) -> MLPPolicy:
    """Read and validate an MLP policy file; PolicyFileError names the first bad field."""
    arrays = read_npz(path)
    try:
        _check(arrays, expected_model_sha256)
        names = tuple(str(arrays["obs_names"]).split(","))
        if expected_obs_names is not None and names != tuple(expected_obs_names):
            raise PolicyFileError(f"field 'obs_names': the policy observes {names}, this controller {tuple(expected_obs_names)}")
    except PolicyFileError as error:
        raise PolicyFileError(f"{path}: {error}") from None
    n = int(arrays["layers"])
    return MLPPolicy(
        weights=tuple((arrays[f"w{i}"], arrays[f"b{i}"]) for i in range(n)), activation=str(arrays["activation"]),
        obs_mean=arrays["obs_mean"], obs_std=arrays["obs_std"], obs_names=names, q_nominal=arrays["q_nominal"],
        action_scale=arrays["action_scale"], pd_kp=arrays["pd_kp"], pd_kd=arrays["pd_kd"],
        clock_frequency=float(arrays["clock_frequency"]), task=str(arrays["task"]), model_sha256=str(arrays["model_sha256"]),
        version=str(arrays["version"]), config=str(arrays["config"]))


def load_checked(path: str, q_nominal=None, stand: StandConfig = StandConfig()) -> MLPPolicy:
    """An MLP policy file for this package's controllers (the evaluation's, the robot's deploy_joint):
    `load` with this package's model hash and observation layout, then the constants the file carries
    compared with the ones the controller runs: the PD gains (joint_space.command uses `stand`'s, so a file
    trained with other gains would otherwise run silently with these) and, where the caller has the model
    at hand, the stand pose `q_nominal` (the model's keyframe, so already covered by the hash).
    PolicyFileError names the field that differs."""
    from mjx_digit.export import model_sha256

    pol = load(path, expected_model_sha256=model_sha256(), expected_obs_names=OBS_NAMES)
    kp, kd = gains(stand)
    mine = {"pd_kp": kp, "pd_kd": kd} | ({} if q_nominal is None else {"q_nominal": np.asarray(q_nominal)})
    for key, value in mine.items():
        if not np.allclose(getattr(pol, key), value, atol=1e-6):
            raise PolicyFileError(f"{path}: {key} = {np.asarray(getattr(pol, key)).tolist()} differs from this "
                                  f"controller's {np.asarray(value).tolist()}")
    return pol
