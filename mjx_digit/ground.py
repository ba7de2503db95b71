"""How the ground of a terrain is made of geoms, per batch member and per step: the plane, the heightfield
(terrain.py) or a window of boxes.

Grounds (model.GROUNDS):
- "flat": one plane (the command task).
- "hfield": the one heightfield whose data differ per member (terrain.batch_model); every family, stair
  risers turned into ramps one grid cell wide. Colliding box feet with it is MJX's costliest ground.
- "boxes": exact and sharp-edged for every piecewise-planar family (flat, slope, varying, stairs; not the
  sinusoid), and cheap: each foot has two boxes of its own (explicit contact pairs, four pairs in all),
  placed under it at every control step (`window`). Such a terrain is a sequence of *pieces*, straight
  stretches of the surface along x (the flat landing, a slope, one slope segment, one stair tread); a
  piece's box has the piece's surface as its top face and reaches `BOX_DEPTH` below it, so a riser is a
  box's side face. A foot's two boxes are the piece under the foot's centre and the neighbouring piece at
  the nearer end. A foot reaches past its piece only near an end, and then only into that neighbour, as
  long as every piece is at least 2 `WINDOW_REACH` long (a foot's half-length is 0.1175 m; the rest is
  what the foot moves within one control step); `representable` checks it. A missing neighbour (the
  field's ends, the single piece of flat ground) parks its box `PARK_Z` below the world.

The window moves only the four boxes' positions, orientations and sizes (model fields MJX batches), so
it is a function of the state inside the compiled step, and nothing recompiles. Native MuJoCo applies
the same window (`set_native_window`), so both simulators collide with the same boxes.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from mjx_digit import terrain
from mjx_digit.config import SIDES, TerrainConfig

BOX_GEOMS = (("floor_left_0", "floor_left_1"), ("floor_right_0", "floor_right_1"))  # per side, two each
BOX_FAMILIES = (terrain.FLAT, terrain.SLOPE, terrain.VARYING, terrain.STAIRS)
WINDOW_REACH = 0.15  # m, a foot's reach from its centre along x that the window covers (see the docstring)
BOX_DEPTH = 1.0  # m, thickness of a box below its top face (> terrain.MAX_STEP_HEIGHT: risers are faces)
PARK_Z = -100.0  # m, where an unused box waits


def representable(ter: terrain.Terrain) -> bool:
    """Whether the box ground carries terrain `ter` (one, NumPy): a piecewise-planar family whose pieces
    are all at least 2 WINDOW_REACH long."""
    family, p = int(np.asarray(ter.family)), np.asarray(ter.params, np.float64)
    if family not in BOX_FAMILIES:
        return False
    if family == terrain.STAIRS:
        return p[1] >= 2 * WINDOW_REACH
    if family == terrain.VARYING:
        return p[1] >= 2 * WINDOW_REACH
    return True


def n_pieces(ter: terrain.Terrain, cfg: TerrainConfig, xp=jnp):
    """Number of pieces of a terrain over the field [x_start, x_start + length_x] (xp-generic)."""
    family, p = xp.asarray(ter.family), xp.asarray(ter.params)
    x_end = cfg.x_start + cfg.length_x
    step = xp.where(p[..., 1] > 0, p[..., 1], 1.0)
    stairs = 1 + xp.ceil(xp.maximum(x_end - p[..., 0], 0.0) / step)
    n = xp.where(family == terrain.SLOPE, 2.0, 1.0)
    n = xp.where(family == terrain.VARYING, 1.0 + terrain.MAX_SEGMENTS, n)
    return xp.where(family == terrain.STAIRS, stairs, n)


def piece_index(ter: terrain.Terrain, x, cfg: TerrainConfig, xp=jnp):
    """Index (float) of the piece that holds world x: 0 is the flat landing (x < params[0])."""
    family, p = xp.asarray(ter.family), xp.asarray(ter.params)
    s = x - p[..., 0]
    step = xp.where(p[..., 1] > 0, p[..., 1], 1.0)
    k = xp.where(s >= 0, xp.floor(s / step) + 1.0, 0.0)  # stairs and the segments of `varying`
    k = xp.where(family == terrain.VARYING, xp.minimum(k, float(terrain.MAX_SEGMENTS)), k)
    k = xp.where(family == terrain.SLOPE, xp.where(s >= 0, 1.0, 0.0), k)
    k = xp.where(family == terrain.FLAT, 0.0, k)
    return xp.clip(k, 0.0, n_pieces(ter, cfg, xp) - 1.0)


def piece_extent(ter: terrain.Terrain, k, cfg: TerrainConfig, xp=jnp):
    """(xa, xb): piece k's extent along x."""
    family, p = xp.asarray(ter.family), xp.asarray(ter.params)
    x0, x_start, x_end = p[..., 0], cfg.x_start, cfg.x_start + cfg.length_x
    step = xp.where(p[..., 1] > 0, p[..., 1], 1.0)
    last = k >= n_pieces(ter, cfg, xp) - 1.0
    xa = xp.where(k == 0, x_start, x0 + (k - 1.0) * step)
    xb = xp.where(last, x_end, x0 + k * step)
    xa = xp.where(family == terrain.SLOPE, xp.where(k == 0, x_start, x0), xa)
    xb = xp.where(family == terrain.SLOPE, xp.where(k == 0, x0, x_end), xb)
    xa = xp.where(family == terrain.FLAT, x_start, xa)
    xb = xp.where(family == terrain.FLAT, x_end, xb)
    return xa, xp.maximum(xb, xa + 1e-3)


def piece(ter: terrain.Terrain, k, cfg: TerrainConfig, xp=jnp):
    """(xa, xb, za, zb): piece k's extent along x and its surface height at both ends."""
    family, p = xp.asarray(ter.family), xp.asarray(ter.params)
    xa, xb = piece_extent(ter, k, cfg, xp)
    za, zb = terrain.height(ter, xa, 0.0 * xa, xp), terrain.height(ter, xb, 0.0 * xb, xp)
    tread = k * p[..., 2]  # a stair tread is flat at k H (height() at xb would be the next tread's)
    za = xp.where(family == terrain.STAIRS, tread, za)
    zb = xp.where(family == terrain.STAIRS, tread, zb)
    return xa, xb, za, zb


def piece_box(xa, xb, za, zb, cfg: TerrainConfig, xp=jnp):
    """(pos (3,), quat (4,), half-size (3,)) of the box whose top face is the piece's surface."""
    dx, dz = xb - xa, zb - za
    length = xp.sqrt(dx * dx + dz * dz)
    ux, uz = dx / length, dz / length  # along the surface; its upward normal is (-uz, ux)
    half = BOX_DEPTH / 2
    pos = xp.stack([(xa + xb) / 2 + uz * half, 0.0 * xa, (za + zb) / 2 - ux * half])
    angle = xp.arctan2(dz, dx)  # rotation about +y by -angle takes +x onto the surface direction
    quat = xp.stack([xp.cos(angle / 2), 0.0 * xa, -xp.sin(angle / 2), 0.0 * xa])
    size = xp.stack([length / 2, 0.0 * xa + cfg.width_y / 2, 0.0 * xa + half])
    return pos, quat, size


def window_pieces(ter: terrain.Terrain, foot_x, cfg: TerrainConfig, xp=jnp):
    """(k, j): per foot the index of the piece under it and of its nearer neighbour (j may be -1 or n, no
    piece); the window's boxes are a function of these alone."""
    return _window_pieces_extent(ter, foot_x, cfg, xp)[:2]


def _window_pieces_extent(ter: terrain.Terrain, foot_x, cfg: TerrainConfig, xp):
    """(k, j, xa, xb): window_pieces and the extent of piece k (NativeWindow.set needs both)."""
    k = piece_index(ter, foot_x, cfg, xp)
    xa, xb = piece_extent(ter, k, cfg, xp)
    return k, xp.where(foot_x - xa < xb - foot_x, k - 1.0, k + 1.0), xa, xb


def window(ter: terrain.Terrain, foot_x, cfg: TerrainConfig, xp=jnp):
    """Boxes under the feet at world x `foot_x` (2,): (pos (2, 2, 3), quat (2, 2, 4), size (2, 2, 3)),
    rows the sides (BOX_GEOMS), columns the piece under the foot and its nearer neighbour."""
    n = n_pieces(ter, cfg, xp)
    k, j = window_pieces(ter, foot_x, cfg, xp)
    valid = (j >= 0) & (j <= n - 1)
    out = []
    for idx, ok in ((k, None), (xp.clip(j, 0.0, n - 1.0), valid)):
        pos, quat, size = piece_box(*piece(ter, idx, cfg, xp), cfg, xp)  # each (3 or 4, 2): columns the sides
        if ok is not None:
            pos = xp.stack([pos[0], pos[1], xp.where(ok, pos[2], PARK_Z)])
        out.append((pos.T, quat.T, size.T))
    return tuple(xp.stack([a[i] for a in out], axis=1) for i in range(3))


def _geom_ids(m, names) -> np.ndarray:
    """Geom ids (array shaped like `names`) in an MjModel or mjx.Model, looked up by name: a ground
    variant's geom ids differ from another's (the world's geoms come first)."""
    raw = bytes(m.names) if not isinstance(m.names, bytes) else m.names
    table = {raw[a : raw.index(b"\0", a)].decode(): g for g, a in enumerate(np.asarray(m.name_geomadr))}
    try:
        return np.vectorize(table.__getitem__, otypes=[int])(np.asarray(names))
    except KeyError as error:
        raise ValueError(f"the model has no geom {error}: the box ground needs model.load_mj_model('boxes')") from None


def _box_ids(m) -> np.ndarray:
    """(2, 2) geom ids of BOX_GEOMS."""
    return _geom_ids(m, BOX_GEOMS)


def feet_x(m, d, xp=jnp):
    """World x (2,) of the two foot geoms' centres in data `d` of model `m` (MjData or mjx.Data)."""
    return xp.asarray(d.geom_xpos)[_geom_ids(m, [f"{s}_foot" for s in SIDES]), 0]


def window_model(mx, ter: terrain.Terrain, foot_x, cfg: TerrainConfig):
    """mjx.Model `mx` with the four boxes placed under the feet (traceable; inside vmap per member)."""
    ids = _box_ids(mx)
    pos, quat, size = window(ter, foot_x, cfg, jnp)
    flat = ids.reshape(-1)
    updates = {"geom_pos": mx.geom_pos.at[flat].set(pos.reshape(-1, 3)),
               "geom_quat": mx.geom_quat.at[flat].set(quat.reshape(-1, 4)),
               "geom_size": mx.geom_size.at[flat].set(size.reshape(-1, 3)),
               "geom_rbound": mx.geom_rbound.at[flat].set(jnp.linalg.norm(size.reshape(-1, 3), axis=-1))}
    return mx.tree_replace(updates)


def free_frames(m) -> None:
    """Tell native MuJoCo that the boxes' frames are their own (geom_sameframe none): compiled at the
    world's orientation, it would otherwise copy the world's rotation and ignore a window's geom_quat."""
    m.geom_sameframe[_box_ids(m).reshape(-1)] = 0


def set_native_window(m, ter: terrain.Terrain, foot_x, cfg: TerrainConfig) -> None:
    """The same window in a native MjModel, in place (geom_aabb too: native MuJoCo's broadphase reads it;
    the model must come from model.load_mj_model("boxes"), whose box frames are free). One call; an
    episode's loop uses a NativeWindow, which does the same work once per change of the pieces."""
    NativeWindow(m, ter, cfg).set(foot_x)


_KEEP_MARGIN = 1e-9  # m (NativeWindow)


class NativeWindow:
    """The box window of one native MjModel on one terrain, moved at every control step of an episode.

    What `set_native_window` writes, but cheap enough for every control step: the geom ids are looked up
    once, and the boxes, a function of the pieces under the feet only (`window_pieces`), are computed by
    `window` only when those pieces change (a few times per step taken) and reused from a table otherwise,
    so an episode on the box ground costs about what one on the plane does (BENCHMARKS.md "Native
    episodes on the box ground"). The boxes written are `window`'s, bit for bit."""

    def __init__(self, m, ter: terrain.Terrain, cfg: TerrainConfig):
        self.m, self.cfg = m, cfg
        self.ter = terrain.Terrain(np.asarray(ter.family), np.asarray(ter.params, np.float64))
        self.ids = _box_ids(m).reshape(-1)
        self.foot_ids = _geom_ids(m, [f"{s}_foot" for s in SIDES])
        self._boxes: dict = {}  # (k, j) of both feet -> (pos, quat, size, rbound) of the four boxes
        self._last = None  # the key written into the model last
        self._keep = np.array([[np.inf, -np.inf]] * 2)  # per foot an x interval inside which its (k, j) holds

    def feet_x(self, d) -> np.ndarray:
        """World x (2,) of the foot geoms' centres in MjData `d` (feet_x)."""
        return d.geom_xpos[self.foot_ids, 0]

    def set(self, foot_x) -> None:
        """Place the boxes under feet at world x `foot_x` (2,), as set_native_window does."""
        foot_x = np.asarray(foot_x, np.float64)
        x0, x1 = foot_x.tolist()
        (a0, b0), (a1, b1) = self._keep.tolist()
        if a0 < x0 < b0 and a1 < x1 < b1:  # both feet in the half piece they were in: nothing changes
            return
        # the half of the piece (from its end to its middle) that keeps this (k, j), less a margin far
        # above the rounding of piece_index and piece_extent, so that the shortcut never changes a key
        k, j, xa, xb = _window_pieces_extent(self.ter, foot_x, self.cfg, np)
        mid = (xa + xb) / 2
        self._keep = np.where((j < k)[:, None], np.stack([xa, mid], 1), np.stack([mid, xb], 1)) + [_KEEP_MARGIN, -_KEEP_MARGIN]
        key = (*k.tolist(), *j.tolist())
        if key == self._last:
            return
        boxes = self._boxes.get(key)
        if boxes is None:
            pos, quat, size = (np.asarray(a, np.float64).reshape(4, -1) for a in window(self.ter, foot_x, self.cfg, np))
            boxes = self._boxes[key] = (pos, quat, size, np.linalg.norm(size, axis=-1))
        m, ids = self.m, self.ids
        m.geom_pos[ids], m.geom_quat[ids], m.geom_size[ids], m.geom_rbound[ids] = boxes
        m.geom_aabb[ids, :3], m.geom_aabb[ids, 3:] = 0.0, boxes[2]
        self._last = key


def start_foot_x() -> np.ndarray:
    """Feet x at an episode's start (the stand pose at the origin): where the first window is laid."""
    return np.zeros(2)


def batch(mx, ters: terrain.Terrain, ground: str, cfg: TerrainConfig):
    """(model, vmap in_axes) for a batch of members on `ground`: the heightfield's data per member
    (terrain.batch_model); the plane and the box ground share one model (the boxes move per step)."""
    if ground == "hfield":
        return terrain.batch_model(mx, ters, cfg)
    return mx, None
