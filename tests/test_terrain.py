"""Terrain families, heightfield sampling, MJX contact on per-member terrains, and terrain specs.

One MJX function is compiled in this module (a batch of boxes dropped on different terrains), shared by
the tests through a module-scoped fixture.
"""

import math

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from mjx_digit.model import mjx as _mjx_module

mjx = _mjx_module()

from mjx_digit import ground, terrain as T
from mjx_digit.config import TerrainConfig

CFG = TerrainConfig()
HALF = (0.1175, 0.04, 0.0115)  # half-sizes of the foot-like box, m
DT, STEPS = 0.004, 300  # 1.2 s of settling
DX = CFG.length_x / (CFG.ncol - 1)


def _drop_model(cfg: TerrainConfig) -> mujoco.MjModel:
    """A 1 kg foot-sized box on a freejoint above the `floor` heightfield built from the terrain config."""
    size = " ".join(str(v) for v in T.hfield_asset_size(cfg))
    pos = " ".join(str(v) for v in T.hfield_geom_pos(cfg))
    xml = f"""
    <mujoco>
      <option timestep="{DT}" iterations="4" ls_iterations="8"/>
      <asset><hfield name="terrain" nrow="{cfg.nrow}" ncol="{cfg.ncol}" size="{size}"/></asset>
      <worldbody>
        <geom name="floor" type="hfield" hfield="terrain" pos="{pos}"/>
        <body name="box" pos="0 0 1">
          <freejoint/>
          <geom type="box" size="{HALF[0]} {HALF[1]} {HALF[2]}" mass="1"/>
        </body>
      </worldbody>
    </mujoco>"""
    return mujoco.MjModel.from_xml_string(xml)


# (spec, x of the box centre): each x is on a part of the terrain the box can rest on flat (mid-tread for
# stairs, the sinusoid's inflection point), away from kinks.
DROPS = [
    ("flat", 0.0),
    ("slope:10", 2.0),
    ("slope:-13", 2.0),
    ("varying:8,4,-6,0", CFG.flat_landing + 2.5 * CFG.segment_length),
    ("sine:0.1,2.0", CFG.flat_landing + 0.5),
    ("stairs:0.4,0.1", CFG.flat_landing + 2 * 0.4 + 0.2),
    ("stairs:0.5,-0.1", CFG.flat_landing + 3 * 0.5 + 0.25),
    ("stairs:0.5,0.17", CFG.flat_landing + 1 * 0.5 + 0.25),
]


def _stack(terrains):
    return T.Terrain(*(np.stack(f) for f in zip(*terrains)))


@pytest.fixture(scope="module")
def dropper():
    """A compiled `(terrains, qpos0) -> final qpos, qvel` over a batch, and a trace counter."""
    mx = mjx.put_model(_drop_model(CFG))
    traces = []

    def run(terrains, qpos0):
        traces.append(1)
        mx_b, axes = T.batch_model(mx, terrains, CFG)

        def one(m, q):
            d = mjx.make_data(m).replace(qpos=q)
            d = jax.lax.fori_loop(0, STEPS, lambda _, d: mjx.step(m, d), d)
            return d.qpos, d.qvel

        return jax.vmap(one, in_axes=(axes, 0))(mx_b, qpos0)

    return jax.jit(run), traces


def _start(terrains, xs):
    """Initial qpos: each box level, bottom 3 cm above the surface at its x."""
    z = T.height(terrains, xs, np.zeros_like(xs), np) + HALF[2] + 0.03
    quat = np.tile([1.0, 0, 0, 0], (len(xs), 1))
    return np.concatenate([np.stack([xs, np.zeros_like(xs), z], 1), quat], 1).astype(np.float32)


def _bottom_error(terrains, qpos):
    """Height of each box's bottom-face centre above the terrain surface below it, m."""
    qpos = np.asarray(qpos, np.float64)
    mats = np.stack([_quat_to_mat(q) for q in qpos[:, 3:7]])
    bottom = qpos[:, :3] - mats[:, :, 2] * HALF[2]
    return bottom[:, 2] - T.height(terrains, bottom[:, 0], bottom[:, 1], np)


def _quat_to_mat(q):
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, q)
    return m.reshape(3, 3)


@pytest.mark.timeout(600)
def test_box_rests_at_height_on_every_family_without_recompiling(dropper):
    run, traces = dropper
    terrains = _stack([T.parse_spec(s) for s, _ in DROPS])
    xs = np.array([x for _, x in DROPS])
    qpos, qvel = run(terrains, _start(terrains, xs))
    err = _bottom_error(terrains, qpos)
    assert np.all(np.isfinite(qpos)), qpos
    assert np.max(np.abs(err)) < 0.01, dict(zip([s for s, _ in DROPS], err))
    assert np.max(np.abs(qvel)) < 0.05, qvel
    # the box stayed where it was dropped (no sliding off the slopes or treads)
    np.testing.assert_allclose(qpos[:, 0], xs, atol=0.02)

    # The same compiled function with the batch reversed: every member's terrain comes from the data.
    rev = T.Terrain(terrains.family[::-1], terrains.params[::-1])
    qpos2, _ = run(rev, _start(rev, xs[::-1]))
    assert np.max(np.abs(_bottom_error(rev, qpos2))) < 0.01
    np.testing.assert_allclose(np.asarray(qpos2)[:, 2], np.asarray(qpos)[::-1, 2], atol=2e-3)
    assert len(traces) == 1  # traced (so compiled) once for both batches


def _ray_heights(m, xs, ys):
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    gid = np.zeros(1, np.int32)
    top = 2 * CFG.z_range
    return np.array(
        [top - mujoco.mj_ray(m, d, np.array([x, y, top]), np.array([0, 0, -1.0]), None, 1, -1, gid)
         for x, y in zip(xs, ys)]
    )


def test_hfield_conventions_match_mujoco():
    """Native MuJoCo ray casts onto the heightfield see `height` (asset size, geom position, row order)."""
    m = _drop_model(CFG)
    rng = np.random.default_rng(0)
    xs = rng.uniform(CFG.flat_landing + 0.2, CFG.x_start + CFG.length_x - 0.2, 50)
    ys = rng.uniform(-CFG.width_y / 2 + 0.05, CFG.width_y / 2 - 0.05, 50)
    for spec, tol in [("slope:20", 1e-4), ("slope:-7", 1e-4), ("sine:0.2,3.0", 2e-3)]:
        t = T.parse_spec(spec)
        T.set_native_hfield(m, t, CFG)
        np.testing.assert_allclose(_ray_heights(m, xs, ys), T.height(t, xs, ys, np), atol=tol, err_msg=spec)
    # A terrain that varies along y too would reveal a row/column swap: write one by hand.
    rows = np.linspace(0.4, 0.6, CFG.nrow)[:, None] * np.ones((1, CFG.ncol))
    m.hfield_data[:] = rows.reshape(-1)
    z = _ray_heights(m, [0.0, 0.0], [-CFG.width_y / 2, CFG.width_y / 2])
    np.testing.assert_allclose(z, [-0.2 * CFG.z_range, 0.2 * CFG.z_range], atol=1e-4)


@pytest.mark.parametrize("deg", [-25.0, -13.0, 7.0, 10.0, 30.0])
def test_slope_angle_from_height_and_hfield(deg):
    t = T.parse_spec(f"slope:{deg}")
    x = np.linspace(CFG.flat_landing + 0.1, 6.0, 40)
    fd = (T.height(t, x + 1e-3, 0.0, np) - T.height(t, x, 0.0, np)) / 1e-3
    np.testing.assert_allclose(np.degrees(np.arctan(fd)), deg, atol=1e-6)
    assert np.all(T.height(t, np.linspace(CFG.x_start, CFG.flat_landing, 20), 0.0, np) == 0)

    u = np.asarray(jax.jit(T.hfield_data, static_argnums=1)(t, CFG)).reshape(CFG.nrow, CFG.ncol)
    z = -CFG.z_range + 2 * CFG.z_range * u.astype(np.float64)
    xg = np.asarray(T.grid_x(CFG, np))
    on = (xg > CFG.flat_landing + DX) & (xg < 6.0)
    angle = np.degrees(np.arctan(np.diff(z, axis=1) / DX))[:, on[1:] & on[:-1]]
    np.testing.assert_allclose(angle, deg, atol=0.01)
    np.testing.assert_allclose(z, np.broadcast_to(z[:1], z.shape), atol=1e-6)  # constant along y


@pytest.mark.parametrize("length,rise", [(0.3, 0.05), (0.4, 0.085), (0.5, 0.1), (0.37, -0.12)])
def test_stair_edges_where_parameters_put_them(length, rise):
    t = T.parse_spec(f"stairs:{length},{rise}")
    # analytic surface: a riser of `rise` at every x0 + k * length
    edges = CFG.flat_landing + length * np.arange(10)
    below = T.height(t, edges - 1e-4, 0.0, np)
    above = T.height(t, edges + 1e-4, 0.0, np)
    np.testing.assert_allclose(above - below, rise, atol=1e-6)
    np.testing.assert_allclose(above, rise * np.arange(1, 11), atol=1e-6)

    # heightfield: each riser is a ramp over exactly the grid cell that contains the edge
    z = -CFG.z_range + 2 * CFG.z_range * np.asarray(T.hfield_data(t, CFG), np.float64)[: CFG.ncol]
    xg = np.asarray(T.grid_x(CFG, np))
    end = xg[-8]  # compare risers up to a vertex near the field's end
    jumps = np.flatnonzero(np.abs(np.diff(z)) > abs(rise) / 2)
    jumps = jumps[xg[jumps + 1] <= end]
    expected = CFG.flat_landing + length * np.arange(100)
    expected = expected[expected < end]
    assert len(jumps) == len(expected)
    assert np.all(xg[jumps] <= expected + 1e-5) and np.all(expected <= xg[jumps + 1] + 1e-5)
    np.testing.assert_allclose(np.diff(z)[jumps], rise, atol=1e-5)


def _angle_deg(t, x):
    return np.degrees(np.arctan((T.height(t, x + 1e-4, 0.0, np) - T.height(t, x, 0.0, np)) / 1e-4))


def test_sine_and_varying_shapes():
    x0, seg = CFG.flat_landing, CFG.segment_length
    s = T.parse_spec("sine:0.1,2.0")
    z = T.height(s, x0 + np.array([-0.3, 0.0, 0.5, 1.0, 2.0]), 0.0, np)
    np.testing.assert_allclose(z, [0, 0, 0.1, 0.2, 0], atol=1e-9)
    np.testing.assert_allclose(_angle_deg(s, np.array([x0, x0 + 1.0])), 0.0, atol=0.01)  # smooth onset, crest
    v = T.parse_spec("varying:10,-5")  # the last angle continues
    x = x0 + np.array([0.3, seg + 0.3, 4 * seg])
    np.testing.assert_allclose(_angle_deg(v, x), [10, -5, -5], atol=1e-4)
    z = seg * (np.tan(np.radians(10)) + np.tan(np.radians(-5)))
    np.testing.assert_allclose(T.height(v, x0 + 2 * seg, 0.0, np), z)


def test_jnp_and_np_heights_agree():
    terrains = _stack([T.parse_spec(s) for s, _ in DROPS])
    x = np.linspace(-1, 10, 8)
    z_jnp = np.asarray(jax.jit(T.height)(terrains, x, np.zeros(8)))
    np.testing.assert_allclose(z_jnp, T.height(terrains, x, np.zeros(8), np), atol=1e-5)


def test_sample_draws_the_paper_sets():
    key = jax.random.PRNGKey(0)
    s = jax.jit(T.sample, static_argnums=(1, 2))(key, "slope", 500)
    assert s.params.shape == (500, T.NUM_PARAMS) and np.all(np.asarray(s.family) == T.SLOPE)
    assert {round(float(a), 3) for a in np.asarray(s.params[:, 1])} == set(T.TRAIN_SLOPES_DEG)
    st = T.sample(key, "stair", 300)
    pairs = {(round(float(a), 3), round(float(b), 3)) for a, b in np.asarray(st.params[:, 1:3])}
    assert pairs == set(T.TRAIN_STAIRS) and np.all(np.asarray(st.family) == T.STAIRS)
    c = T.from_spec("train:command", key, 4)
    assert np.all(np.asarray(c.family) == T.FLAT)
    assert not np.array_equal(T.sample(jax.random.PRNGKey(1), "slope", 50).params, s.params[:50])
    with pytest.raises(ValueError, match="unknown training distribution 'stairs'"):
        T.from_spec("train:stairs", key, 4)


def test_wide_sets_hold_the_paper_sets_and_the_paper_limits():
    key = jax.random.PRNGKey(0)
    s = T.from_spec("train:slope-wide", key, 800)
    drawn = {round(float(a), 3) for a in np.asarray(s.params[:, 1])}
    assert drawn == set(T.TRAIN_SLOPES_WIDE_DEG) and set(T.TRAIN_SLOPES_DEG) < drawn
    assert max(drawn) >= 25.0 and min(drawn) <= -20.0  # the paper's +25 / -20 deg limits are trained on
    st = T.sample(key, "stair-wide", 800)
    pairs = {(round(float(a), 3), round(float(b), 3)) for a, b in np.asarray(st.params[:, 1:3])}
    assert pairs == set(T.TRAIN_STAIRS_WIDE) and set(T.TRAIN_STAIRS) < pairs
    assert max(h for _, h in pairs) >= 0.15 and min(h for _, h in pairs) <= -0.15  # 15 cm up and down
    for length, rise in T.TRAIN_STAIRS_WIDE:  # every wide terrain is one the box ground carries and parse_spec takes
        assert ground.representable(T.parse_spec(f"stairs:{length},{rise}"))
    assert T.training_distribution("slope") == "slope" and T.training_distribution("stair", "wide") == "stair-wide"
    with pytest.raises(ValueError, match="no wide terrain set"):
        T.training_distribution("command", "wide")
    with pytest.raises(ValueError, match="unknown terrain set 'steep'"):
        T.training_distribution("slope", "steep")


def test_tall_stair_set_weights_the_15_cm_climb_and_keeps_the_paper_set():
    st = T.sample(jax.random.PRNGKey(1), T.training_distribution("stair", "tall"), 2000)
    pairs = [(round(float(a), 3), round(float(b), 3)) for a, b in np.asarray(st.params[:, 1:3])]
    assert set(pairs) == set(T.TRAIN_STAIRS_TALL) and set(T.TRAIN_STAIRS) < set(pairs)
    share_15_up = np.mean([h >= 0.15 - 1e-6 for _, h in pairs])
    assert 0.25 < share_15_up < 0.35  # three of ten draws, where the wide set has one of seven
    assert any(h <= -0.15 + 1e-6 for _, h in pairs)  # and 15 cm down stays in
    for length, rise in T.TRAIN_STAIRS_TALL:
        assert ground.representable(T.parse_spec(f"stairs:{length},{rise}"))
    for task in ("slope", "command"):
        with pytest.raises(ValueError, match=f"the {task} task has no tall terrain set"):
            T.training_distribution(task, "tall")


def test_parse_spec_valid_forms():
    x0 = CFG.flat_landing
    assert int(T.parse_spec("flat").family) == T.FLAT
    np.testing.assert_allclose(T.parse_spec(" slope:-12.5 ").params[:2], [x0, -12.5])
    np.testing.assert_allclose(T.parse_spec("varying:5,-3").params, [x0, CFG.segment_length, 5, -3, -3, -3])
    np.testing.assert_allclose(T.parse_spec("sine:0.05,1.5").params[:3], [x0, 0.05, 1.5])
    t = T.parse_spec("stairs:0.4,-0.085")
    assert int(t.family) == T.STAIRS
    np.testing.assert_allclose(t.params[:3], [x0, 0.4, -0.085], rtol=1e-6)
    b = T.from_spec("stairs:0.4,0.1", jax.random.PRNGKey(0), 3)
    assert b.params.shape == (3, T.NUM_PARAMS)


@pytest.mark.parametrize(
    "spec,message",
    [
        ("hills:1", "unknown family 'hills'"),
        ("slope", "'slope' takes 1 number"),
        ("slope:1,2", "'slope' takes 1 number"),
        ("slope:abc", "'abc' is not a number"),
        ("slope:nan", "not a finite number"),
        ("slope:31", "beyond"),
        ("varying:1,2,3,4,5", "'varying' takes 1 to 4"),
        ("varying:10,-40", "slope -40.0 deg is beyond"),
        ("sine:0.1", "'sine' takes 2 number"),
        ("sine:-0.1,2", "amplitude"),
        ("sine:0.1,0.05", "wavelength 0.05 m is shorter"),
        ("stairs:0,0.1", "step length 0.0 m must be > 0"),
        ("stairs:-0.3,0.1", "step length -0.3 m must be > 0"),
        ("stairs:0.4,0.9", "step height 0.9 m is beyond"),
        ("flat:1", "'flat' takes 0 number"),
        ("train:slope", "is a distribution"),
        ("", "unknown family ''"),
    ],
)
def test_parse_spec_rejects_malformed(spec, message):
    with pytest.raises(ValueError, match=message):
        T.parse_spec(spec)


def test_batch_model_rejects_a_mismatched_grid():
    mx = mjx.put_model(_drop_model(CFG))
    with pytest.raises(ValueError, match="does not match the terrain config"):
        T.batch_model(mx, T.from_spec("flat", None, 2), TerrainConfig(ncol=CFG.ncol * 2))
