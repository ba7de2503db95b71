"""NumPy, with the few functions that cost microseconds of Python overhead on the controller's tiny arrays
replaced by cheaper equivalents of the same values: the array namespace `xp` of the robot-side controller
(deploy.py). The controller's numerical code stays the one shared xp-generic code (gait.py, estimation.py,
kinematics.py, trajectory.py, policy.py, state.py); only the namespace differs.

- `stack`: `np.asarray` of the list (about 0.3 us for a few scalars, against 3 us for `np.stack`).
- `clip`: `np.minimum(np.maximum(...))` (1 us, against 2-2.5 us for `np.clip` on a scalar or a (2,) array);
  on a NumPy float64 scalar with scalar bounds, in Python (0.2 us; np.maximum's and np.minimum's rule, NaN
  propagating). `maximum`, `minimum` likewise (np.maximum on two scalars: 0.5 us).
- `where` with a scalar condition and operands of one shape: the operand picked, without np.where's type
  promotion (np.where: 1.3 us); a scalar or 0-d operand as a NumPy scalar (np.where would give a 0-d
  array, whose every later operation costs 0.25 us, against 0.03 us for a NumPy scalar's), two Python
  bools as the Python bool.
- `broadcast_to`: the array itself when it has the shape already (np.broadcast_to: 8 us).
- `cumsum`: `np.add.accumulate` (the same sums; np.cumsum's dispatch costs 1 us more).
- Python floats stay Python floats (the shared code takes the components of float64 arrays as Python floats,
  kinematics.components: their arithmetic costs a third of NumPy scalars'): `cos`, `sin`, `sqrt` of a Python
  float are math's (the same values as NumPy's on this platform: sqrt is correctly rounded, and NumPy's
  float64 cos and sin are libm's; tests/test_deploy.py checks it; NumPy's where math raises, at inf or a
  negative sqrt), `arctan2`, `arcsin` NumPy's (SVML: not libm's values) as a Python float; `maximum`,
  `minimum`, `clip` give a Python float for a Python float, a NumPy float64 for a NumPy float64.
"""

from __future__ import annotations

import builtins as _builtins
import math as _math

import numpy as _np
from numpy import *  # noqa: F401,F403  (the namespace: everything else is NumPy's own)

__all__ = [name for name in dir(_np) if not name.startswith("_")] + [  # noqa: PLE0604
    "stack", "clip", "maximum", "minimum", "broadcast_to", "where", "cumsum", "cos", "sin", "tan", "sqrt", "arctan2", "arcsin"]

_ndarray, _float64, _add = _np.ndarray, _np.float64, _np.add


def stack(arrays, axis=0):
    """np.stack for arrays of one shape (what the controller stacks: scalars, (2,) rows)."""
    out = _np.asarray(arrays)
    if axis == 0 or out.ndim <= 1:
        return out
    if out.ndim == 2 and axis in (1, -1):
        return out.T
    return _np.moveaxis(out, 0, axis)


# `from numpy import *` shadows `bool` (np.bool): the builtins by name
_bool, _int, _float = _builtins.bool, _builtins.int, _builtins.float
_SCALAR = (_float, _int, _float64)
_np_maximum, _np_minimum = _np.maximum, _np.minimum


def _smax(a, b):  # np.maximum's rule on scalars: a if a > b or a is NaN, else b (so NaN propagates)
    return a if (a > b or a != a) else b


def _smin(a, b):
    return a if (a < b or a != a) else b


def maximum(a, b):
    """np.maximum; on a float (Python or NumPy float64, which it returns) and a scalar, on Python floats
    (0.1 us, against 0.5 us)."""
    c = a.__class__
    if c is _float and b.__class__ in _SCALAR:
        return _float(_smax(a, b))
    if c is _float64 and b.__class__ in _SCALAR:
        return _float64(_smax(a, b))
    return _np_maximum(a, b)


def minimum(a, b):
    """np.minimum; on a float and a scalar, on Python floats (as maximum)."""
    c = a.__class__
    if c is _float and b.__class__ in _SCALAR:
        return _float(_smin(a, b))
    if c is _float64 and b.__class__ in _SCALAR:
        return _float64(_smin(a, b))
    return _np_minimum(a, b)


def clip(a, a_min, a_max):
    """np.clip, as min(max(a, a_min), a_max); on a float and scalar bounds, on Python floats (as maximum)."""
    c = a.__class__
    if (c is _float or c is _float64) and a_min.__class__ in _SCALAR and a_max.__class__ in _SCALAR:
        return c(_smin(_smax(a, a_min), a_max))
    return _np_minimum(_np_maximum(a, a_min), a_max)


_np_arctan2, _np_arcsin = _np.arctan2, _np.arcsin


def _math_on_floats(name, why):
    """np.NAME; of a Python float, math.NAME (a Python float of the same value: `why`); where math raises
    (+-inf for cos/sin/tan, x < 0 for sqrt), NumPy's NaN and its warning. One shape for the four."""
    np_fn, math_fn = getattr(_np, name), getattr(_math, name)

    def fn(x):
        if x.__class__ is _float:
            try:
                return math_fn(x)
            except ValueError:
                return _float(np_fn(x))
        return np_fn(x)

    fn.__name__ = fn.__qualname__ = name
    fn.__doc__ = f"np.{name}; of a Python float, math.{name} ({why})."
    return fn


cos = _math_on_floats("cos", "libm's, as NumPy's float64 cos")
sin = _math_on_floats("sin", "libm's, as NumPy's float64 sin")
tan = _math_on_floats("tan", "libm's, as NumPy's float64 tan")
sqrt = _math_on_floats("sqrt", "correctly rounded, as NumPy's")


def arctan2(y, x):
    """np.arctan2; of two Python floats, its value as a Python float."""
    if y.__class__ is _float and x.__class__ is _float:
        return _float(_np_arctan2(y, x))
    return _np_arctan2(y, x)


def arcsin(x):
    """np.arcsin; of a Python float, its value as a Python float."""
    if x.__class__ is _float:
        return _float(_np_arcsin(x))
    return _np_arcsin(x)


def broadcast_to(a, shape):
    """np.broadcast_to, without its cost when `a` has the shape already."""
    if _np.shape(a) == tuple(shape):
        return _np.asarray(a)
    return _np.broadcast_to(a, shape)


def cumsum(a, axis=None):
    """np.cumsum of a float array along an axis, as np.add.accumulate."""
    if axis is None or a.__class__ is not _ndarray:
        return _np.cumsum(a, axis)
    return _add.accumulate(a, axis)


_SCALARS = frozenset((_bool, _int, _float, _np.bool_, _np.int32, _np.int64, _np.float32, _float64))


def _shape(a):
    c = a.__class__
    if c is _ndarray:
        return a.shape
    return () if c in _SCALARS else _np.shape(a)


def where(condition, x, y):
    """np.where; with a scalar condition and x, y of one shape, the one picked (an array as it is; two Python
    bools as they are; another Python scalar, a NumPy scalar or a 0-d array as a NumPy scalar)."""
    c = condition.__class__
    if c is _np.bool_ or c is _bool:
        xc, yc = x.__class__, y.__class__
        if xc is _bool and yc is _bool:  # Python bools: the one picked, as it is
            return x if condition else y
        if xc is _ndarray and yc is _ndarray:
            if x.shape == y.shape:
                out = x if condition else y
                return out if out.ndim else out[()]
        elif xc in _SCALARS and yc in _SCALARS:
            out = x if condition else y
            return _float64(out) if out.__class__ is _float else _np.asarray(out)[()] if out.__class__ in (_bool, _int) else out
        elif _shape(x) == _shape(y):
            out = _np.asarray(x if condition else y)
            return out if out.ndim else out[()]
    return _np.where(condition, x, y)
