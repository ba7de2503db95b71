"""External pushes on the torso (Section V, "Disturbance rejection"), for both simulators.

A push is `N,SECONDS,DIRECTION_DEG[,AT_S]`: a horizontal force of N newtons on the torso's centre of
mass for SECONDS, starting AT_S seconds into the episode (default `DEFAULT_AT_S`), pointing DIRECTION_DEG
from the robot's heading (its torso yaw at the control step): 0 pushes forward, 90 to the left, 180
backwards, 270 (or -90) to the right. `120,0.1,90,4` is 120 N for 0.1 s to the left at t = 4 s.

An episode's pushes are one fixed-shape array (K, 4) of rows (force N, duration s, direction deg, start s),
so that a batch of episodes with different pushes is one array (B, K, 4) and a sweep over push magnitudes
never recompiles; a row of force 0 is no push. `force` gives the world-frame force at a time, over an
array namespace `xp` (numpy or jax.numpy).
"""

from __future__ import annotations

import math

import numpy as np

DEFAULT_AT_S = 2.0  # s: the default start, once the gait has settled from the stand
MAX_FORCE_N = 2000.0  # a bigger force is a typo, not an experiment
FIELDS = ("force_n", "seconds", "direction_deg", "at_s")
EPS_S = 1e-6  # s, far below any timestep


class PushSpecError(ValueError):
    """A malformed push spec; the message names the spec and the problem."""


def parse_push(spec: str) -> np.ndarray:
    """One push spec `N,SECONDS,DIRECTION_DEG[,AT_S]` as a float32 row (4,); PushSpecError if malformed."""
    words = [w.strip() for w in spec.split(",")]
    if len(words) not in (3, 4):
        raise PushSpecError(f"push spec {spec!r}: expected N,SECONDS,DIRECTION_DEG[,AT_S], got {len(words)} field(s)")
    values = []
    for name, w in zip(FIELDS, words):
        try:
            v = float(w)
        except ValueError:
            raise PushSpecError(f"push spec {spec!r}: {name} {w!r} is not a number") from None
        if not math.isfinite(v):
            raise PushSpecError(f"push spec {spec!r}: {name} {w!r} is not finite")
        values.append(v)
    if len(values) == 3:
        values.append(DEFAULT_AT_S)
    force, seconds, _, at = values
    if not 0.0 <= force <= MAX_FORCE_N:
        raise PushSpecError(f"push spec {spec!r}: force {force:g} N is outside [0, {MAX_FORCE_N:g}] N")
    if not seconds > 0.0:
        raise PushSpecError(f"push spec {spec!r}: duration {seconds:g} s must be > 0")
    if not at >= 0.0:
        raise PushSpecError(f"push spec {spec!r}: start {at:g} s must be >= 0")
    return np.asarray(values, np.float32)


def parse_pushes(specs) -> np.ndarray:
    """Several push specs as an array (K, 4) (K = 0 for none)."""
    rows = [parse_push(s) for s in specs]
    return np.stack(rows) if rows else np.zeros((0, 4), np.float32)


def pad(pushes, k: int) -> np.ndarray:
    """pushes (K, 4) padded with no-push rows to (k, 4), so that episodes of a batch share one shape."""
    pushes = np.asarray(pushes, np.float32).reshape(-1, 4)
    if len(pushes) > k:
        raise ValueError(f"{len(pushes)} pushes do not fit in {k} rows")
    return np.concatenate([pushes, np.zeros((k - len(pushes), 4), np.float32)])


def force(pushes, t, yaw, xp):
    """World-frame force (3,) on the torso at time t (s) of the episode, robot heading `yaw` (rad): the
    sum of the pushes active at t (start <= t < start + duration)."""
    if pushes.shape[0] == 0:
        return xp.zeros(3)
    # the window's ends a microsecond early: pushes are float32, and 1.2 s as 1.0 + 0.2 in float32 is
    # 1.2000000477, which would let a push of a whole number of steps act for one substep more
    start, end = pushes[:, 3] - EPS_S, pushes[:, 3] + pushes[:, 1] - EPS_S
    on = (t >= start) & (t < end)
    angle = yaw + pushes[:, 2] * (math.pi / 180.0)
    f = xp.where(on, pushes[:, 0], 0.0)
    return xp.stack([xp.sum(f * xp.cos(angle)), xp.sum(f * xp.sin(angle)), 0.0 * xp.sum(f)])
