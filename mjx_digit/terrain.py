"""Parameterised terrains on one MJX heightfield, a different terrain for every batch member.

Section IV-B of the paper ("Training Setup") trains each terrain policy on variants of one parameterised
terrain type, one variant drawn at the start of every episode; Section V-A gives the sets (slopes of
{-13, -11, -7, 0, 7, 11, 13} deg, stairs of (step length, step height) in {(0.3, 0.05), (0.4, 0.085),
(0.5, 0.1)} m, flat ground for the command policy) and the evaluation terrains (slopes up to +-25 deg,
varying slopes, sinusoidal ground, stairs up to 0.15 m).

Representation. The ground is ONE heightfield geom named `floor` (asset `terrain`) whose elevation data
differ per batch member (`batch_model`), so one compiled rollout serves a batch of different terrains and
drawing new terrains only changes array values, never shapes: nothing recompiles. MJX collides a
heightfield with box, sphere, capsule and mesh geoms, which covers our box feet.

A terrain is the fixed-shape pytree `Terrain(family, params)`; every family has the same `params` shape
(`NUM_PARAMS` floats), so a batch of terrains of mixed families is one `Terrain` with a leading axis.
Layout of `params` (all lengths in m, angles in degrees; x is the walking direction; every family is
flat at z = 0 for x < params[0] = `TerrainConfig.flat_landing`, so the robot starts on flat ground at x = 0):

    family    params[1]        params[2]        params[3:6]
    FLAT      -                -                -
    SLOPE     angle            -                -                 z = tan(angle) * (x - x0)
    VARYING   segment length   angle 1          angles 2..4       segments of one length; the last
                                                                  angle continues to the field's end
    SINE      amplitude A      wavelength L     -                 z = A * (1 - cos(2 pi (x - x0) / L))
    STAIRS    step length      step height H    -                 first riser at x0, one every step
                                                                  length; H < 0 descends

The sinusoid starts at x0 with zero height and zero slope (no kink where the flat landing ends) and
oscillates between 0 and 2A. Surfaces are constant along y.

`height` is the exact analytic surface (used by rewards, termination and evaluation). The heightfield is
`height` sampled at the grid vertices and linearly interpolated between them by MuJoCo, so it is exact
for flat, slope and varying-slope ground (except within one cell of a kink), within (dx^2 / 8) |z''| for
the sinusoid, and turns every stair riser into a ramp one grid cell (dx = length_x / (ncol - 1)) wide,
located in the cell that contains the riser. Heights outside [-z_range, z_range] are clipped in the
heightfield (a plateau); `height` does not clip.

Grid conventions (checked against MuJoCo 4.0.1 with `mj_ray` in tests/test_terrain.py): an hfield of
size (rx, ry, ez, bz) spans [-rx, rx] x [-ry, ry] around its geom; its data are row-major, nrow rows
along y starting at -y, ncol columns along x starting at -x; a data value u in [0, 1] is the height
ez * u above the geom; the solid extends bz below the geom. We set ez = 2 z_range and put the geom at
z = -z_range, so u = (z + z_range) / (2 z_range).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from mjx_digit.config import TerrainConfig

FLAT, SLOPE, VARYING, SINE, STAIRS = range(5)
FAMILY_NAMES = ("flat", "slope", "varying", "sine", "stairs")
NUM_PARAMS = 6
MAX_SEGMENTS = NUM_PARAMS - 2

# Limits parse_spec enforces (beyond the grid-resolution limits it derives from the config).
MAX_SLOPE_DEG = 30.0
MAX_SINE_AMPLITUDE = 1.0  # m
MAX_STEP_HEIGHT = 0.5  # m
MIN_WAVELENGTH_CELLS = 4  # a sinusoid needs at least this many grid cells per wavelength
MIN_STEP_CELLS = 2  # a step needs at least this many grid cells of tread

# Training sets of the paper, Section V-A.
TRAIN_SLOPES_DEG = (-13.0, -11.0, -7.0, 0.0, 7.0, 11.0, 13.0)
TRAIN_STAIRS = ((0.3, 0.05), (0.4, 0.085), (0.5, 0.1))  # (step length, step height), m
# Our wider sets (issue 15: the paper's limits lie beyond its training sets: +25 / -20 deg, 15 cm risers):
# the paper's entries and harder ones, so that a draw is the paper's terrain about half the time; risers
# going down as well as up (the paper's set climbs only). A policy trained on one is reported beside the
# zero-shot result of the paper's set (BENCHMARKS.md).
TRAIN_SLOPES_WIDE_DEG = TRAIN_SLOPES_DEG + (-22.0, -18.0, 18.0, 22.0, 25.0)
TRAIN_STAIRS_WIDE = TRAIN_STAIRS + ((0.5, 0.125), (0.55, 0.15), (0.5, -0.1), (0.55, -0.15))
# The stairs weighted to tall risers (issue 15's 15 cm climb): in the wide set 15 cm up is one draw in seven
# and ARS's updates followed the other six (BENCHMARKS.md "pi_command retrained at 2.5 Hz", the stair half);
# here three of ten are 15 cm up, on treads from 0.4 to 0.55 m, and the paper's three stay in.
TRAIN_STAIRS_TALL = TRAIN_STAIRS + ((0.5, 0.125), (0.4, 0.15), (0.45, 0.15), (0.55, 0.15), (0.5, -0.1),
                                    (0.4, -0.15), (0.55, -0.15))
# every training distribution but the command task's flat ground: (family, table of its parameter rows)
_TABLES = {"slope": (SLOPE, TRAIN_SLOPES_DEG), "stair": (STAIRS, TRAIN_STAIRS), "slope-wide": (SLOPE, TRAIN_SLOPES_WIDE_DEG),
           "stair-wide": (STAIRS, TRAIN_STAIRS_WIDE), "stair-tall": (STAIRS, TRAIN_STAIRS_TALL)}
DISTRIBUTIONS = ("slope", "stair", "command", "slope-wide", "stair-wide", "stair-tall")
TERRAIN_SETS = ("paper", "wide", "tall")  # which training set of a task (training_distribution); tall: stair only

FLOOR_GEOM = "floor"


class Terrain(NamedTuple):
    """One terrain (family: int32 scalar, params: float32[NUM_PARAMS]) or a batch (leading axes)."""

    family: Any
    params: Any


# ---------------------------------------------------------------------------------------------------
# Heightfield geometry shared with model.py


def hfield_asset_size(cfg: TerrainConfig) -> tuple[float, float, float, float]:
    """The `size` attribute of the `terrain` hfield asset: (length_x/2, width_y/2, 2 z_range, base)."""
    return (cfg.length_x / 2, cfg.width_y / 2, 2 * cfg.z_range, cfg.base)


def hfield_geom_pos(cfg: TerrainConfig) -> tuple[float, float, float]:
    """World position of the `floor` geom: the field's centre in x and y, and z = -z_range, so that a
    data value u in [0, 1] is the world height -z_range + 2 z_range u."""
    return (cfg.x_start + cfg.length_x / 2, 0.0, -cfg.z_range)


def grid_x(cfg: TerrainConfig, xp=jnp):
    """World x of the ncol grid columns (vertices), from x_start to x_start + length_x."""
    return cfg.x_start + cfg.length_x * xp.arange(cfg.ncol) / (cfg.ncol - 1)


def grid_y(cfg: TerrainConfig, xp=jnp):
    """World y of the nrow grid rows (vertices), from -width_y/2 to +width_y/2."""
    return cfg.width_y * (xp.arange(cfg.nrow) / (cfg.nrow - 1) - 0.5)


# ---------------------------------------------------------------------------------------------------
# Surfaces


def height(terrain: Terrain, x, y, xp=jnp):
    """World height z of the terrain surface at (x, y): the exact analytic surface of each family.

    `terrain.family` and `terrain.params[..., i]` broadcast against x and y, so one terrain with any x,
    or a batch of B terrains with x of shape (B,), both work. `xp` is numpy or jax.numpy; jit/vmap-safe.
    """
    x, y = xp.broadcast_arrays(xp.asarray(x), xp.asarray(y))
    family = xp.asarray(terrain.family)
    p = xp.asarray(terrain.params)
    s = x - p[..., 0]
    ahead = xp.maximum(s, 0.0)

    z_slope = xp.tan(xp.deg2rad(p[..., 1])) * ahead

    seg = xp.where(p[..., 1] > 0, p[..., 1], 1.0)
    z_varying = xp.zeros_like(s)
    for i in range(MAX_SEGMENTS):
        run = xp.clip(s - i * seg, 0.0, None if i == MAX_SEGMENTS - 1 else seg)
        z_varying = z_varying + xp.tan(xp.deg2rad(p[..., 2 + i])) * run

    wavelength = xp.where(p[..., 2] > 0, p[..., 2], 1.0)
    z_sine = p[..., 1] * (1.0 - xp.cos(2.0 * math.pi * ahead / wavelength))

    step = xp.where(p[..., 1] > 0, p[..., 1], 1.0)
    z_stairs = p[..., 2] * xp.where(s >= 0, xp.floor(s / step) + 1.0, 0.0)

    z = xp.where(family == SLOPE, z_slope, xp.zeros_like(s))
    z = xp.where(family == VARYING, z_varying, z)
    z = xp.where(family == SINE, z_sine, z)
    return xp.where(family == STAIRS, z_stairs, z)


def hfield_data(terrain: Terrain, cfg: TerrainConfig, xp=jnp):
    """Normalised heightfield data float32[nrow * ncol] of one terrain: `height` at the grid vertices,
    mapped by u = (z + z_range) / (2 z_range) and clipped to [0, 1]; row-major, rows along y from -y."""
    xg, yg = grid_x(cfg, xp), grid_y(cfg, xp)
    z = height(terrain, xg[None, :], yg[:, None], xp)
    u = xp.clip((z + cfg.z_range) / (2.0 * cfg.z_range), 0.0, 1.0)
    return u.reshape(-1).astype(xp.float32)


# ---------------------------------------------------------------------------------------------------
# Models


def _floor_hfield(m, cfg: TerrainConfig) -> int:
    """Id of the hfield of the `floor` geom of an MjModel or mjx.Model, checked against `cfg`."""
    names = m.names
    for g, adr in enumerate(m.name_geomadr):
        if names[adr : names.index(b"\0", adr)] == FLOOR_GEOM.encode():
            break
    else:
        raise ValueError(f"the model has no geom named {FLOOR_GEOM!r}")
    if int(m.geom_type[g]) != int(mujoco.mjtGeom.mjGEOM_HFIELD):
        raise ValueError(f"geom {FLOOR_GEOM!r} is not a heightfield (terrain needs the hfield variant)")
    h = int(m.geom_dataid[g])
    shape = (int(m.hfield_nrow[h]), int(m.hfield_ncol[h]))
    size = tuple(float(v) for v in m.hfield_size[h])
    if shape != (cfg.nrow, cfg.ncol) or not np.allclose(size, hfield_asset_size(cfg)):
        raise ValueError(
            f"the model's hfield (nrow, ncol) = {shape}, size = {size} does not match the terrain config: "
            f"{(cfg.nrow, cfg.ncol)}, {hfield_asset_size(cfg)}"
        )
    pos = m.geom_pos[g]
    if not isinstance(pos, jax.core.Tracer) and not np.allclose(np.asarray(pos, float), hfield_geom_pos(cfg)):
        raise ValueError(f"geom {FLOOR_GEOM!r} is at {m.geom_pos[g]}, expected {hfield_geom_pos(cfg)}")
    return h


def batch_model(mx, terrains: Terrain, cfg: TerrainConfig):
    """A copy of mjx.Model `mx` whose `hfield_data` has a leading batch axis, member b carrying
    `terrains[b]` on the `floor` heightfield, and the vmap `in_axes` pytree that goes with it (0 for
    `hfield_data`, None elsewhere). Traceable: call it inside the compiled rollout with drawn terrains."""
    h = _floor_hfield(mx, cfg)
    adr, n = int(mx.hfield_adr[h]), cfg.nrow * cfg.ncol
    data = jax.vmap(lambda t: hfield_data(t, cfg))(terrains)
    full = jnp.broadcast_to(mx.hfield_data, (data.shape[0],) + mx.hfield_data.shape)
    full = full.at[:, adr : adr + n].set(data)
    in_axes = jax.tree_util.tree_map(lambda _: None, mx).tree_replace({"hfield_data": 0})
    return mx.tree_replace({"hfield_data": full}), in_axes


def set_native_hfield(m: mujoco.MjModel, terrain: Terrain, cfg: TerrainConfig) -> None:
    """Writes one terrain into the `floor` heightfield of a native MjModel, in place (for evaluation
    and rendering with native MuJoCo). Call `mujoco.mjr_uploadHField` afterwards if a renderer exists."""
    h = _floor_hfield(m, cfg)
    adr = int(m.hfield_adr[h])
    m.hfield_data[adr : adr + cfg.nrow * cfg.ncol] = hfield_data(terrain, cfg, np)


# ---------------------------------------------------------------------------------------------------
# Specs and training distributions


def _pack(family, values, cfg: TerrainConfig) -> Terrain:
    """Terrain (or batch) of `family` with the family's values (shape (..., k), k < NUM_PARAMS) after x0."""
    values = np.asarray(values, np.float32)
    params = np.zeros(values.shape[:-1] + (NUM_PARAMS,), np.float32)
    params[..., 0] = cfg.flat_landing
    params[..., 1 : 1 + values.shape[-1]] = values
    return Terrain(np.full(values.shape[:-1], family, np.int32), params)


def _numbers(spec: str, name: str, body: str, counts: tuple[int, ...], usage: str) -> list[float]:
    """The comma-separated numbers of a spec's body, checked for count and finiteness."""
    words = [w.strip() for w in body.split(",")] if body.strip() else []
    if len(words) not in counts:
        want = str(counts[0]) if len(counts) == 1 else f"{counts[0]} to {counts[-1]}"
        raise ValueError(
            f"terrain spec {spec!r}: {name!r} takes {want} number(s) ({usage}), got {len(words)}"
        )
    out = []
    for w in words:
        try:
            v = float(w)
        except ValueError:
            raise ValueError(f"terrain spec {spec!r}: {w!r} is not a number") from None
        if not math.isfinite(v):
            raise ValueError(f"terrain spec {spec!r}: {w!r} is not a finite number")
        out.append(v)
    return out


def _check(spec: str, ok: bool, what: str) -> None:
    if not ok:
        raise ValueError(f"terrain spec {spec!r}: {what}")


def parse_spec(spec: str, cfg: TerrainConfig = TerrainConfig()) -> Terrain:
    """One terrain from a spec: `flat`, `slope:DEG`, `varying:DEG,DEG,...` (1 to 4 segments of
    cfg.segment_length), `sine:AMP_M,WAVELENGTH_M`, `stairs:LENGTH_M,HEIGHT_M` (negative height
    descends). Returns numpy arrays. Raises ValueError naming the problem for a malformed spec; the
    distributions `train:slope|stair|command` are rejected here (see `from_spec` and `sample`)."""
    name, _, body = spec.strip().partition(":")
    name = name.strip()
    dx = cfg.length_x / (cfg.ncol - 1)
    if name == "train":
        raise ValueError(f"terrain spec {spec!r} is a distribution, not one terrain: use from_spec or sample")
    if name == "flat":
        _numbers(spec, name, body, (0,), "none")
        return _pack(FLAT, np.zeros(0), cfg)
    if name == "slope":
        (deg,) = _numbers(spec, name, body, (1,), "DEG")
        _check(spec, abs(deg) <= MAX_SLOPE_DEG, f"slope {deg} deg is beyond +-{MAX_SLOPE_DEG} deg")
        return _pack(SLOPE, [deg], cfg)
    if name == "varying":
        degs = _numbers(spec, name, body, tuple(range(1, MAX_SEGMENTS + 1)), "DEG,DEG,...")
        for deg in degs:
            _check(spec, abs(deg) <= MAX_SLOPE_DEG, f"slope {deg} deg is beyond +-{MAX_SLOPE_DEG} deg")
        degs = degs + [degs[-1]] * (MAX_SEGMENTS - len(degs))
        return _pack(VARYING, [cfg.segment_length] + degs, cfg)
    if name == "sine":
        amp, wavelength = _numbers(spec, name, body, (2,), "AMP_M,WAVELENGTH_M")
        _check(
            spec, 0 <= amp <= MAX_SINE_AMPLITUDE, f"amplitude {amp} m is outside [0, {MAX_SINE_AMPLITUDE}] m"
        )
        _check(
            spec,
            wavelength >= MIN_WAVELENGTH_CELLS * dx,
            f"wavelength {wavelength} m is shorter than {MIN_WAVELENGTH_CELLS} grid cells "
            f"({MIN_WAVELENGTH_CELLS * dx:.3f} m)",
        )
        return _pack(SINE, [amp, wavelength], cfg)
    if name == "stairs":
        length, rise = _numbers(spec, name, body, (2,), "LENGTH_M,HEIGHT_M")
        _check(spec, length > 0, f"step length {length} m must be > 0")
        _check(
            spec,
            length >= MIN_STEP_CELLS * dx,
            f"step length {length} m is shorter than {MIN_STEP_CELLS} grid cells "
            f"({MIN_STEP_CELLS * dx:.3f} m)",
        )
        _check(spec, abs(rise) <= MAX_STEP_HEIGHT, f"step height {rise} m is beyond +-{MAX_STEP_HEIGHT} m")
        return _pack(STAIRS, [length, rise], cfg)
    raise ValueError(
        f"terrain spec {spec!r}: unknown family {name!r} (expected one of {', '.join(FAMILY_NAMES)}, "
        f"or train:{'|'.join(DISTRIBUTIONS)})"
    )


def sample(key: jax.Array, distribution: str, n: int, cfg: TerrainConfig = TerrainConfig()) -> Terrain:
    """A batch of n terrains drawn uniformly from a training set of the paper (Section IV-B, sets of
    Section V-A): `slope` (angles TRAIN_SLOPES_DEG), `stair` (TRAIN_STAIRS) or `command` (flat ground),
    or one of our wider sets `slope-wide` (TRAIN_SLOPES_WIDE_DEG), `stair-wide` (TRAIN_STAIRS_WIDE),
    `stair-tall` (TRAIN_STAIRS_TALL). jit-able with `distribution` and `n` static; raises ValueError for an unknown distribution."""
    if distribution == "command":
        return jax.tree_util.tree_map(jnp.asarray, _pack(FLAT, np.zeros((n, 0)), cfg))
    if distribution not in _TABLES:
        raise ValueError(f"unknown training distribution {distribution!r} (expected one of {DISTRIBUTIONS})")
    family, rows = _TABLES[distribution]
    table = np.asarray(rows).reshape(len(rows), -1)  # slopes: one parameter per row
    template = _pack(family, np.zeros((n, table.shape[1])), cfg)
    choice = jax.random.randint(key, (n,), 0, table.shape[0])
    values = jnp.asarray(table, jnp.float32)[choice]
    params = jnp.asarray(template.params).at[:, 1 : 1 + table.shape[1]].set(values)
    return Terrain(jnp.asarray(template.family), params)


def training_distribution(task: str, terrain_set: str = "paper") -> str:
    """The training distribution of a task (slope, stair, command) in a terrain set (TERRAIN_SETS): the
    paper's, or our wider one (the command task has only flat ground). ValueError names a bad name."""
    if terrain_set not in TERRAIN_SETS:
        raise ValueError(f"unknown terrain set {terrain_set!r} (expected one of {', '.join(TERRAIN_SETS)})")
    if task not in ("slope", "stair", "command"):
        raise ValueError(f"unknown task {task!r} (expected slope, stair or command)")
    distribution = task if terrain_set == "paper" else f"{task}-{terrain_set}"
    if distribution not in DISTRIBUTIONS:  # command has flat ground only; tall is the stair task's
        raise ValueError(f"the {task} task has no {terrain_set} terrain set (wide: slope and stair; tall: stair)")
    return distribution


def from_spec(spec: str, key: jax.Array, n: int, cfg: TerrainConfig = TerrainConfig()) -> Terrain:
    """A batch of n terrains for a spec: n copies of `parse_spec(spec)`, or n draws from the training
    distribution for `train:slope|stair|command|slope-wide|stair-wide|stair-tall`. Raises ValueError for a malformed spec."""
    name, _, body = spec.strip().partition(":")
    if name.strip() == "train":
        return sample(key, body.strip(), n, cfg)
    one = parse_spec(spec, cfg)
    return Terrain(jnp.full((n,), one.family), jnp.broadcast_to(jnp.asarray(one.params), (n, NUM_PARAMS)))
