"""Exported policy files (``.npz``) for the real robot's controller, readable with NumPy alone.

Every field, its shape and dtype kind is listed once, in :data:`FIELDS`; :func:`export_policy`
checks what it writes against it and :func:`load_policy` checks what it reads against it. The policy
is ``action = M @ ((obs - obs_mean) / obs_std)``; ``action_scale`` / ``action_offset`` and the gait, PD
and regulation constants are those of the controller the policy was trained with, carried along so
that the robot side runs it with the same settings.

This module imports no JAX: ``from mjx_digit.export import load_policy`` works on a robot computer
that has only NumPy.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import pathlib
import re
import zipfile
from typing import Any, Mapping

import numpy as np

from mjx_digit import __version__, runlog

ASSET_DIR = pathlib.Path(__file__).parent / "assets"
MODEL_XML = ASSET_DIR / "digit.xml"


def file_sha256(path) -> str:
    """SHA-256 (hex) of a file's bytes: the model's (model_sha256), a policy file's (the gate's and the
    experiments' records of what they measured, recontrol's source)."""
    return hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()


def model_sha256() -> str:
    """Hash of the model file, stored in exported policies so they are not run on another robot (here,
    not in model.py, so that the robot side checks it without MuJoCo)."""
    return file_sha256(MODEL_XML)


ANY_LENGTH = None  # shape entry of FIELDS: a non-empty 1-D array of any length

# key -> (shape, dtype kind): "f" floating point, "b" boolean, "U" string (a 0-d str array).
FIELDS: dict[str, tuple[tuple[int, ...] | None, str]] = {
    "M": ((5, 12), "f"),  # policy matrix, actions x observations
    "mask": ((5, 12), "b"),  # entries ARS was allowed to change; M is zero elsewhere
    "obs_mean": ((12,), "f"),  # normaliser mean of the raw observations
    "obs_std": ((12,), "f"),  # normaliser standard deviation (> 0)
    "action_scale": ((5,), "f"),  # controller: policy output -> ellipse parameters
    "action_offset": ((5,), "f"),
    "action_low": ((5,), "f"),  # controller: the action is clipped to [action_low, action_high]
    "action_high": ((5,), "f"),
    "gait_frequency": ((), "f"),  # Hz, walking steps per second
    "swing_height": ((), "f"),  # m, apex of the semi-ellipse
    "nominal_ellipse": (ANY_LENGTH, "f"),  # nominal semi-ellipse parameters
    "pd_kp": ((12,), "f"),  # joint PD gains of the 12 actuated leg joints
    "pd_kd": ((12,), "f"),
    "ankle_offsets": (ANY_LENGTH, "f"),  # rad, ankle regulation offsets (0.366, 0.065 in the paper)
    "torso_gains": (ANY_LENGTH, "f"),  # torso regulation P/D gains
    "task": ((), "U"),  # slope, stair or command
    "model_sha256": ((), "U"),  # SHA-256 (hex) of the robot model file trained on
    "version": ((), "U"),  # mjx_digit version that wrote the file
    "config": ((), "U"),  # the run's configuration, JSON
}
# Fields that export_policy takes from the controller's settings (its `extras` argument).
EXTRA_FIELDS = tuple(key for key in FIELDS if key not in
                     ("M", "mask", "obs_mean", "obs_std", "task", "model_sha256", "version", "config"))
ZERO_OR_ONE = "0|1"  # shape entry of OPTIONAL_FIELDS: a 1-D array of length 0 (the constant is off) or 1 (its value)
# Controller constants added after the format (config.ControlConfig; sessions 15-32, the start-up pair 35,
# the feed-forward gain 37, the swing-target shapes 39, the climbing lead 42, the climbing frequency 43):
# every export since session 34 (35, 37) carries them, a file written before lacks them and still loads (its
# Policy has None there), and check_controller holds a file to each one it carries. Same format as FIELDS.
OPTIONAL_FIELDS: dict[str, tuple[tuple[int, ...] | str, str]] = {
    "swing_lead": ((), "f"),  # phase at which the swing foot's horizontal travel ends (1.0: the paper's ellipse)
    "landing_on_plane": ((), "b"),  # the landing height follows the estimated support plane
    "step_feedforward_speed": (ZERO_OR_ONE, "f"),  # m/s: the step length gets (gain v_x^d - this) / gait_frequency
    "step_feedforward_gain": ((), "f"),  # that gain on v_x^d (1: zero at the training speed)
    "lateral_feedforward": (ZERO_OR_ONE, "f"),  # s: y' gets this times the mirrored v_y^d
    "startup_seconds": ((), "f"),  # s: the leg length blends from the standing one over this (0: off)
    "startup_toe_z": ((), "f"),  # m: the standing pose's toe height below the hip it blends from
    "first_step_rate": ((), "f"),  # the first step's phase rate, times the step frequency (1: off)
    "swing_touchdown_sweep": ((), "f"),  # the swing target's forward speed at touchdown, times its travel per phase (0: off)
    "soft_landing": ((), "b"),  # the swing lift's second half is h sin^2(pi tau)
    "climb_lead": ((), "f"),  # the swing lead phase while climbing (1.0: off)
    "climb_rise": ((2,), "f"),  # m: the climbing estimate where that lead starts and where it is full
    "climb_decay": ((), "f"),  # the climbing estimate's factor per step
    "climb_frequency": (ZERO_OR_ONE, "f"),  # Hz: the step frequency at the full climbing estimate (empty: off)
}
_FORMAT = {**FIELDS, **OPTIONAL_FIELDS}  # every field a file may hold: (shape, dtype kind)
_SHA256 = re.compile(r"[0-9a-f]{64}")


class PolicyFileError(ValueError):
    """A policy file (or the arrays given to the writer) is missing a field or has a bad one."""


@dataclasses.dataclass(frozen=True)
class Policy:
    """A loaded, validated policy file (NumPy arrays; strings for the text fields)."""

    M: np.ndarray
    mask: np.ndarray
    obs_mean: np.ndarray
    obs_std: np.ndarray
    action_scale: np.ndarray
    action_offset: np.ndarray
    action_low: np.ndarray
    action_high: np.ndarray
    gait_frequency: np.ndarray
    swing_height: np.ndarray
    nominal_ellipse: np.ndarray
    pd_kp: np.ndarray
    pd_kd: np.ndarray
    ankle_offsets: np.ndarray
    torso_gains: np.ndarray
    task: str
    model_sha256: str
    version: str
    config: str
    # OPTIONAL_FIELDS: None where the file predates them
    swing_lead: np.ndarray | None = None
    landing_on_plane: np.ndarray | None = None
    step_feedforward_speed: np.ndarray | None = None
    step_feedforward_gain: np.ndarray | None = None
    lateral_feedforward: np.ndarray | None = None
    startup_seconds: np.ndarray | None = None
    startup_toe_z: np.ndarray | None = None
    first_step_rate: np.ndarray | None = None
    swing_touchdown_sweep: np.ndarray | None = None
    soft_landing: np.ndarray | None = None
    climb_lead: np.ndarray | None = None
    climb_rise: np.ndarray | None = None
    climb_decay: np.ndarray | None = None
    climb_frequency: np.ndarray | None = None

    def act(self, obs) -> np.ndarray:
        """Policy output ``M @ ((obs - obs_mean) / obs_std)`` for obs of shape (12,) or (N, 12)."""
        obs = np.asarray(obs)
        if obs.shape[-1:] != (12,):
            raise ValueError(f"observations must have 12 entries in the last axis, got {obs.shape}")
        return ((obs - self.obs_mean) / self.obs_std) @ self.M.T


def _check_field(key: str, value: np.ndarray) -> None:
    shape, kind = _FORMAT[key]
    if kind == "f" and not np.issubdtype(value.dtype, np.floating):
        raise PolicyFileError(f"field {key!r}: dtype {value.dtype} is not floating point")
    if kind == "b" and value.dtype != np.bool_:
        raise PolicyFileError(f"field {key!r}: dtype {value.dtype} is not bool")
    if kind == "U" and value.dtype.kind != "U":
        raise PolicyFileError(f"field {key!r}: dtype {value.dtype} is not a string")
    if shape is ANY_LENGTH:
        if value.ndim != 1 or value.size == 0:
            raise PolicyFileError(f"field {key!r}: shape {value.shape}, expected a non-empty 1-D array")
    elif shape == ZERO_OR_ONE:
        if value.ndim != 1 or value.size > 1:
            raise PolicyFileError(f"field {key!r}: shape {value.shape}, expected (0,) (off) or (1,) (its value)")
    elif value.shape != shape:
        raise PolicyFileError(f"field {key!r}: shape {value.shape}, expected {shape}")
    if kind == "f" and not np.isfinite(value).all():
        raise PolicyFileError(f"field {key!r}: non-finite values at {np.argwhere(~np.isfinite(value)).tolist()}")


def _validate(arrays: Mapping[str, np.ndarray], expected_model_sha256: str | None) -> None:
    """Every check of the format, in the order a reader would want the first error reported."""
    missing = [key for key in FIELDS if key not in arrays]
    if missing:
        raise PolicyFileError(f"missing fields {missing}")
    for key in FIELDS:
        _check_field(key, arrays[key])
    for key in OPTIONAL_FIELDS:
        if key in arrays:
            _check_field(key, arrays[key])
    if (arrays["obs_std"] <= 0).any():
        raise PolicyFileError(f"field 'obs_std': entries must be positive, got {arrays['obs_std'].tolist()}")
    inverted = np.flatnonzero(arrays["action_low"] > arrays["action_high"])
    if inverted.size:
        raise PolicyFileError(f"fields 'action_low' / 'action_high': low above high at actions {inverted.tolist()}")
    outside = np.argwhere((arrays["M"] != 0) & ~arrays["mask"])
    if outside.size:
        raise PolicyFileError(f"field 'M': non-zero entries outside 'mask' at (row, col) {outside.tolist()}")
    check_provenance(arrays, expected_model_sha256)


def check_provenance(arrays: Mapping[str, np.ndarray], expected_model_sha256: str | None) -> None:
    """The fields every policy file carries about where it comes from (also mlp.py's): non-empty task and
    version, a SHA-256 model hash (equal to the expected one, if given), a JSON config."""
    for key in ("task", "version"):
        if not str(arrays[key]):
            raise PolicyFileError(f"field {key!r}: empty string")
    sha = str(arrays["model_sha256"])
    if not _SHA256.fullmatch(sha):
        raise PolicyFileError(f"field 'model_sha256': {sha!r} is not a lowercase hex SHA-256")
    if expected_model_sha256 is not None and sha != expected_model_sha256:
        raise PolicyFileError(f"field 'model_sha256': the policy was trained on model {sha}, "
                              f"but the model in use is {expected_model_sha256}")
    try:
        json.loads(str(arrays["config"]))
    except json.JSONDecodeError as error:
        raise PolicyFileError(f"field 'config': not valid JSON ({error})") from None


def _as_field(key: str, value: Any) -> np.ndarray:
    kind = _FORMAT[key][1]
    if kind == "U":
        return np.asarray(str(value))
    array = np.asarray(value)
    if kind == "f" and array.dtype.kind in "biu":
        array = array.astype(np.float64)  # integer gains written as floats
    return array


def write_npz_atomic(path: str, arrays: Mapping[str, np.ndarray]) -> None:
    """Write an .npz atomically (runlog.write_atomic: temporary file in the same directory, fsync,
    ``os.replace``): a reader never sees a partial file, and a crash leaves the old one in place."""
    runlog.write_atomic(path, lambda f: np.savez(f, **arrays))


def read_npz(path: str) -> dict[str, np.ndarray]:
    """Every array of an .npz file (no pickles); PolicyFileError if it is not one."""
    try:
        with open(path, "rb") as f:
            head = f.read(6)
        if not head.startswith(b"PK") and not head.startswith(b"\x93NUMPY"):
            # np.load would try it as a pickle and say "contains pickled (object) data": misleading for a text file
            raise PolicyFileError(f"{path}: not a readable .npz policy file (not a zip archive: an .npz starts with b'PK', "
                                  f"this file with {head!r})")
        data = np.load(path, allow_pickle=False)
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise PolicyFileError(f"{path}: a single .npy array, not an .npz policy file")
        with data:
            return {key: data[key] for key in data.files}
    except PolicyFileError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as error:
        raise PolicyFileError(f"{path}: not a readable .npz policy file ({error})") from None


def export_policy(path: str, *, M, mask, obs_mean, obs_std, task: str, config_json: str,
                  model_hash: str, extras: Mapping[str, Any]) -> None:
    """Validate and write a policy file atomically (temporary file in the same directory, fsync,
    ``os.replace``): a reader never sees a partial file, and a crash leaves the old one in place.

    ``extras`` holds the controller fields :data:`EXTRA_FIELDS` (gait, PD, regulation, action scale/offset)
    and any of :data:`OPTIONAL_FIELDS` (controller_fields gives them all). Raises :class:`PolicyFileError`
    naming the first bad field.
    """
    unknown = sorted(set(extras) - set(EXTRA_FIELDS) - set(OPTIONAL_FIELDS))
    if unknown:
        raise PolicyFileError(f"extras has unknown fields {unknown}; expected {list(EXTRA_FIELDS) + list(OPTIONAL_FIELDS)}")
    given = {"M": M, "mask": mask, "obs_mean": obs_mean, "obs_std": obs_std, "task": task,
             "model_sha256": model_hash, "version": __version__, "config": config_json, **extras}
    arrays = {key: _as_field(key, value) for key, value in given.items()}
    _validate(arrays, None)

    write_npz_atomic(path, arrays)


def controller_fields(ctrl, offset) -> dict:
    """The controller constants an exported policy carries (see README, "Exported policy"), from a
    config.ControlConfig and the policy's action offset."""
    c = ctrl
    return {
        "action_scale": np.asarray(c.action_scale, np.float32),
        "action_offset": np.asarray(offset, np.float32),
        "action_low": np.asarray(c.action_low, np.float32),
        "action_high": np.asarray(c.action_high, np.float32),
        "gait_frequency": np.float32(c.step_frequency),
        "swing_height": np.float32(c.swing_height),
        "nominal_ellipse": np.asarray(c.nominal_toe, np.float32),
        "pd_kp": np.asarray(c.swing_kp + c.stance_kp, np.float32),
        "pd_kd": np.asarray(c.swing_kd + c.stance_kd, np.float32),
        "ankle_offsets": np.array([c.ankle_roll_offset, c.ankle_pitch_offset], np.float32),
        "torso_gains": np.asarray(c.torso_kp + c.torso_kd, np.float32),
        "swing_lead": np.float32(c.swing_lead),
        "landing_on_plane": np.bool_(c.landing_on_plane),
        "step_feedforward_speed": _zero_or_one(c.step_feedforward_speed),
        "step_feedforward_gain": np.float32(c.step_feedforward_gain),
        "lateral_feedforward": _zero_or_one(c.lateral_feedforward),
        "startup_seconds": np.float32(c.startup_seconds),
        "startup_toe_z": np.float32(c.startup_toe_z),
        "first_step_rate": np.float32(c.first_step_rate),
        "swing_touchdown_sweep": np.float32(c.swing_touchdown_sweep),
        "soft_landing": np.bool_(c.soft_landing),
        "climb_lead": np.float32(c.climb_lead),
        "climb_rise": np.asarray(c.climb_rise, np.float32),
        "climb_decay": np.float32(c.climb_decay),
        "climb_frequency": _zero_or_one(c.climb_frequency),
    }


def _zero_or_one(value: float | None) -> np.ndarray:
    return np.zeros(0, np.float32) if value is None else np.array([value], np.float32)


def _same(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return False
    return bool(np.array_equal(a, b)) if a.dtype == np.bool_ or b.dtype == np.bool_ else bool(np.allclose(a, b))


def recontrol(src: str, dst: str, ctrl, reason: str) -> dict:
    """Write `src`'s policy (matrix, mask, normaliser, action offset, task, model hash: unchanged) to
    `dst` with the controller fields of `ctrl` (a config.ControlConfig) where they differ: for a
    controller constant changed after training, so that check_controller accepts the file under the new
    controller. The file says so: its config JSON gains an entry under "controller_changes" (each changed
    field's old and new value, `reason`, the source file's SHA-256), so a reader can tell a matrix trained
    under other constants from one trained under these. Atomic (export_policy). Returns the changes
    ({field: [old, new]}); raises PolicyFileError for an unreadable `src`, a blank `reason` or no change."""
    if not reason.strip():
        raise PolicyFileError("recontrol: give the reason for the controller change")
    arrays = read_npz(src)
    try:
        _validate(arrays, None)
    except PolicyFileError as error:
        raise PolicyFileError(f"{src}: {error}") from None
    fields = controller_fields(ctrl, arrays["action_offset"])
    # a field the source predates (OPTIONAL_FIELDS) is written too, recorded as a change from None
    changed = {k: [np.asarray(arrays[k]).tolist() if k in arrays else None, np.asarray(v).tolist()]
               for k, v in fields.items() if k not in arrays or not _same(arrays[k], v)}
    if not changed:
        raise PolicyFileError(f"recontrol: {src} already carries this controller's constants")
    config = json.loads(str(arrays["config"]))
    config.setdefault("controller_changes", []).append(
        {"changes": changed, "reason": reason, "source_sha256": file_sha256(src)})
    export_policy(dst, M=arrays["M"], mask=arrays["mask"], obs_mean=arrays["obs_mean"], obs_std=arrays["obs_std"],
                  task=str(arrays["task"]), config_json=json.dumps(config), model_hash=str(arrays["model_sha256"]),
                  extras=fields)
    return changed


def check_controller(path: str, pol: "Policy", ctrl) -> None:
    """Refuses a policy whose controller constants differ from `ctrl`'s (a config.ControlConfig): it
    would not behave as trained. Raises PolicyFileError naming the first field that differs."""
    for key, value in controller_fields(ctrl, pol.action_offset).items():
        if getattr(pol, key) is None:  # an OPTIONAL_FIELDS constant the file predates: not checked
            continue
        if not _same(getattr(pol, key), value):
            raise PolicyFileError(f"{path}: {key} = {getattr(pol, key)} differs from this controller's {value}")


def load_policy(path: str, expected_model_sha256: str | None = None) -> Policy:
    """Read and validate a policy file; :class:`PolicyFileError` names the first bad field.

    ``expected_model_sha256``: the hash of the robot model in use; a policy trained on another
    model is refused.
    """
    arrays = read_npz(path)
    try:
        _validate(arrays, expected_model_sha256)
    except PolicyFileError as error:
        raise PolicyFileError(f"{path}: {error}") from None
    text = {key: str(arrays[key]) for key, (_, kind) in FIELDS.items() if kind == "U"}
    return Policy(**{key: arrays[key] for key in FIELDS if key not in text}, **text,
                  **{key: arrays[key] for key in OPTIONAL_FIELDS if key in arrays})
