"""Every constant of mjx_digit in one place: simulation, terrain, controller gains, rewards, ARS.

Each section is a frozen dataclass, so a config is hashable, can be a static argument to `jax.jit`,
and is saved with a run as JSON (`dataclasses.asdict`).
"""

from __future__ import annotations

import dataclasses


@dataclasses.dataclass(frozen=True)
class TerrainConfig:
    """The heightfield grid that carries every terrain family (see terrain.py)."""

    nrow: int = 32  # cells along y
    ncol: int = 256  # cells along x (walking direction)
    length_x: float = 16.0  # m, extent along x
    width_y: float = 2.0  # m, extent along y
    x_start: float = -2.0  # m, world x of the field's first column
    z_range: float = 6.0  # m, heights representable are [-z_range, +z_range]
    base: float = 0.5  # m, thickness of the solid below the field's lowest point
