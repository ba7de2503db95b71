"""NumPy, with the few functions that cost microseconds of Python overhead on the controller's tiny arrays
replaced by cheaper equivalents of the same values: the array namespace `xp` of the robot-side controller
(deploy.py). The controller's numerical code stays the one shared xp-generic code (gait.py, estimation.py,
kinematics.py, trajectory.py, policy.py, state.py); only the namespace differs.

- `stack`: `np.asarray` of the list (about 0.3 us for a few scalars, against 3 us for `np.stack`).
- `clip`: `np.minimum(np.maximum(...))` (1 us, against 2-2.5 us for `np.clip` on a scalar or a (2,) array).
- `where` with a scalar condition and operands of one shape: the operand picked (np.where: 1.3 us).
- `broadcast_to`: the array itself when it has the shape already (np.broadcast_to: 8 us).
"""

from __future__ import annotations

import numpy as _np
from numpy import *  # noqa: F401,F403  (the namespace: everything else is NumPy's own)

__all__ = [name for name in dir(_np) if not name.startswith("_")] + ["stack", "clip", "broadcast_to", "where"]  # noqa: PLE0604


def stack(arrays, axis=0):
    """np.stack for arrays of one shape (what the controller stacks: scalars, (2,) rows)."""
    out = _np.asarray(arrays)
    if axis == 0 or out.ndim <= 1:
        return out
    if out.ndim == 2 and axis in (1, -1):
        return out.T
    return _np.moveaxis(out, 0, axis)


def clip(a, a_min, a_max):
    """np.clip, as min(max(a, a_min), a_max)."""
    return _np.minimum(_np.maximum(a, a_min), a_max)


def broadcast_to(a, shape):
    """np.broadcast_to, without its cost when `a` has the shape already."""
    if _np.shape(a) == tuple(shape):
        return _np.asarray(a)
    return _np.broadcast_to(a, shape)


_SCALAR_BOOL = (bool, _np.bool_)


def where(condition, x, y):
    """np.where; with a scalar condition and x, y of one shape, the one picked (as an array)."""
    if type(condition) in _SCALAR_BOOL and _np.shape(x) == _np.shape(y):
        return _np.asarray(x if condition else y)
    return _np.where(condition, x, y)
