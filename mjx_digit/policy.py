"""The linear policy pi(s) = M s of Section III-B, its sparsity masks (Section III-D) and hand-tuned starts.

Observation (12, in this order): s = {psi, theta, e_phi, psi_dot, theta_dot, phi_dot, gamma, alpha,
e_vx, e_vy, e_vz, v_x^d}. Action (5): a = {l, varphi, x', y', z'} (step length, ellipse yaw, shifts).
The observation is mirrored for a right-leg swing (lateral quantities change sign) and the action is
left-equivalent, so one matrix serves both legs. a = offset + scale * (M (s - mean) / std), clipped to
the action limits of ControlConfig.
"""

from __future__ import annotations

import numpy as np

from mjx_digit.config import ControlConfig, by_identity

OBS_NAMES = ("psi", "theta", "e_phi", "psi_dot", "theta_dot", "phi_dot", "gamma", "alpha", "e_vx", "e_vy", "e_vz", "v_x_d")
ACTION_NAMES = ("step_length", "varphi", "x_shift", "y_shift", "z_shift")
OBS_DIM, ACTION_DIM = len(OBS_NAMES), len(ACTION_NAMES)
_V_X_D = OBS_NAMES.index("v_x_d")
_STEP_LENGTH_UNIT = tuple(float(n == "step_length") for n in ACTION_NAMES)  # the feed-forward acts on the step only
_Y_SHIFT_UNIT = tuple(float(n == "y_shift") for n in ACTION_NAMES)  # the lateral feed-forward acts on y' only
TASKS = ("slope", "stair", "command")

# Sign of each observation under the left/right mirror (y -> -y): roll, yaw and lateral terms flip.
MIRROR = np.array([-1, 1, -1, -1, 1, -1, -1, 1, 1, -1, 1, 1], dtype=np.float32)

_O = {n: i for i, n in enumerate(OBS_NAMES)}
_A = {n: i for i, n in enumerate(ACTION_NAMES)}

# Non-zero entries each task may learn, (action, observation, why). Section III-D.
_STABILISATION = [
    ("step_length", "theta", "sagittal: l corrects a disturbance in torso pitch"),
    ("step_length", "theta_dot", "sagittal: ... and its rate"),
    ("varphi", "e_phi", "coronal: varphi corrects the heading error"),
    ("x_shift", "e_vx", "sagittal: x' corrects the forward-velocity error"),
    ("y_shift", "psi", "transverse: y' corrects a disturbance in torso roll"),
    ("y_shift", "psi_dot", "transverse: ... and its rate"),
    ("y_shift", "e_vy", "transverse: y' corrects the lateral-velocity error"),
    ("z_shift", "e_vz", "sagittal: z' damps the torso's vertical oscillation"),
]
# Slope and command policies: x' and z' follow the support plane (the command policy keeps the slope setup)
_SUPPORT_PLANE = [
    ("x_shift", "gamma", "slope: x' follows the support-plane roll"),
    ("x_shift", "alpha", "slope: x' follows the support-plane pitch"),
    ("z_shift", "gamma", "slope: z' follows the support-plane roll"),
    ("z_shift", "alpha", "slope: z' follows the support-plane pitch"),
]
_SLOPE = [
    ("step_length", "e_vx", "slope: l converges to a nominal step through e_vx (no velocity target)"),
] + _SUPPORT_PLANE
_COMMAND = [
    ("step_length", "v_x_d", "command: l is tied to the commanded heading velocity"),
] + _SUPPORT_PLANE
_STAIR = [
    ("step_length", "e_vx", "stair: l converges to a nominal step through e_vx"),
    ("z_shift", "e_vx", "stair: a stub on a step jolts v_x; e_vx then raises z'"),
]
MASK_ENTRIES = {"slope": _STABILISATION + _SLOPE, "command": _STABILISATION + _COMMAND, "stair": _STABILISATION + _STAIR}


def check_task(task: str) -> str:
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}; expected one of {', '.join(TASKS)}")
    return task


def mask(task: str) -> np.ndarray:
    """(5, 12) boolean sparsity mask of the task's learnable entries."""
    m = np.zeros((ACTION_DIM, OBS_DIM), dtype=bool)
    for a, o, _ in MASK_ENTRIES[check_task(task)]:
        m[_A[a], _O[o]] = True
    return m


# Hand-tuned starts (physical units: m or rad of action per unit of observation, mean 0, std 1).
# Capture-point-like foot placement: x' = -0.5 e_vx, y' = -0.45 e_vy (lateral gain above 1/omega ~ 0.31
# of the inverted pendulum), varphi = 0.4 e_phi. On a descent (alpha > 0) the foot lands further forward
# and lower: x' = +0.1 alpha, z' = -0.1 alpha (native 7.5 s episodes on the seven training slopes:
# 24 of 24 walked, against 23 of 24 without these two terms); masks drop what a task may not use.
_HAND = {
    "x_shift/e_vx": -0.5,
    "y_shift/e_vy": -0.45,
    "varphi/e_phi": 0.4,
    "x_shift/alpha": 0.1,
    "z_shift/alpha": -0.1,
}

def hand_tuned(task: str, cfg: ControlConfig) -> np.ndarray:
    """Hand-tuned initial matrix M0 (5, 12) for the task, in the policy's units (physical gains divided
    by ControlConfig.action_scale); zero outside the mask."""
    m = np.zeros((ACTION_DIM, OBS_DIM), dtype=np.float32)
    for key, v in _HAND.items():
        a, o = key.split("/")
        m[_A[a], _O[o]] = v
    if check_task(task) == "command":
        m[_A["step_length"], _O["v_x_d"]] = 1.0 / cfg.step_frequency
    return m * mask(task) / np.asarray(cfg.action_scale, np.float32)[:, None]


def action_offset(task: str, cfg: ControlConfig, terrain_speed: float) -> np.ndarray:
    """Fixed action offsets around the nominal gait: x' = -0.03 puts the feet under the COM, which sits
    2 cm behind the hips; terrain tasks step l0 = v_d / f for their small target velocity v_d."""
    ell0 = 0.0 if check_task(task) == "command" else terrain_speed / cfg.step_frequency
    return np.array([ell0, 0.0, -0.03, 0.0, 0.0], dtype=np.float32)


def offset_with_bias(offset, action_scale, bias):
    """The action offset that makes ``act`` run ARS's policy ``M s_norm + bias`` (bias in M's output
    units, ars.ARSState.bias): ``offset + action_scale * bias``. The trainer's rollouts and its export
    both use it, so the exported policy is the one that was trained."""
    return offset + action_scale * bias


@by_identity
def _action_arrays(cfg: ControlConfig):
    """cfg's action scale and limits as (read-only) float64 arrays."""
    out = tuple(np.asarray(v, np.float64) for v in (cfg.action_scale, cfg.action_low, cfg.action_high))
    for a in out:
        a.setflags(write=False)
    return out


def act(M, obs, mean, std, offset, cfg: ControlConfig, xp, lateral_command=None):
    """pi(s) = M s on the normalised, mirrored observation, scaled, plus the fixed offset, clipped; where
    cfg.step_feedforward_speed is set, the step length also gets (g v_x^d - it) / step_frequency (g:
    cfg.step_feedforward_gain), and where
    cfg.lateral_feedforward is set, y' gets it times `lateral_command`, the mirrored v_y^d of this step
    (gait.lateral_command; required then: the observation holds only the error e_vy) (config.py)."""
    scale, low, high = _action_arrays(cfg)
    a = offset + xp.asarray(scale) * (M @ ((obs - mean) / std))
    if cfg.lateral_feedforward is not None:
        if lateral_command is None:
            raise ValueError("the lateral feed-forward (ControlConfig.lateral_feedforward) needs the mirrored v_y^d: "
                             "pass lateral_command (gait.lateral_command)")
        a = a + (cfg.lateral_feedforward * lateral_command) * xp.asarray(_Y_SHIFT_UNIT)
    if cfg.step_feedforward_speed is not None:
        if obs.shape[-1] != OBS_DIM:
            raise ValueError(f"the step feed-forward reads v_x^d from a ({OBS_DIM},) observation, got shape {obs.shape}")
        # the gain and reference in float32, as commands are (evaluation.command_of, MJX): with the gain 1 (a
        # multiplication by 1 is exact) zero at the training speed in both simulators, so that every 0.2 m/s
        # result is the same to the last bit
        v_d = np.float32(cfg.step_feedforward_gain) * obs[..., _V_X_D]
        ff = (v_d - np.float32(cfg.step_feedforward_speed)) / cfg.step_frequency
        a = a + ff[..., None] * xp.asarray(_STEP_LENGTH_UNIT)
    return xp.clip(a, xp.asarray(low), xp.asarray(high))
