"""Argument types shared by the command-line entry points (evaluate, gate, train, render and the experiments):
each turns a string into a number or raises argparse.ArgumentTypeError naming what is wrong with it, so a bad
value is a usage error (exit 2, the flag named) instead of a traceback further down (an infinite episode
length, for one, used to end in an OverflowError inside the episode)."""

from __future__ import annotations

import argparse
import math


def finite(s: str) -> float:
    """A finite float."""
    try:
        v = float(s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{s!r} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{s!r} is not finite")
    return v


def non_negative(s: str) -> float:
    """A finite float >= 0."""
    v = finite(s)
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {s}")
    return v


def positive(s: str) -> float:
    """A finite float > 0."""
    v = finite(s)
    if not v > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {s}")
    return v


def share(s: str) -> float:
    """A finite float in [0, 1]."""
    v = finite(s)
    if not 0.0 <= v <= 1.0:
        raise argparse.ArgumentTypeError(f"must be a share in [0, 1], got {s}")
    return v


def positive_int(s: str) -> int:
    """A whole number >= 1."""
    try:
        v = int(s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{s!r} is not a whole number") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {s}")
    return v


def dynamics_spec(s: str) -> str:
    """A dynamics shift KEY=VALUE,... (randomize.parse_spec), returned as given."""
    from mjx_digit import randomize

    try:
        randomize.parse_spec(s)
    except randomize.DynamicsSpecError as error:
        raise argparse.ArgumentTypeError(str(error)) from None
    return s
