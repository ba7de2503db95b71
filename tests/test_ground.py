"""The box ground (ground.py): its surface is the terrain's, in NumPy and JAX alike; the ground a run
chooses; and a policy walks it in MJX and native MuJoCo alike. One MJX function is compiled here."""

import numpy as np
import jax
import jax.numpy as jnp
import mujoco
import pytest

from mjx_digit import evaluation, ground, model, terrain
from mjx_digit.config import TerrainConfig

CFG = TerrainConfig()
SPECS = ["flat", "slope:13", "slope:-20", "varying:10,-10,5,-15", "stairs:0.4,0.1", "stairs:0.3,-0.12"]
POLICY = "experiments/policies/slope.npz"


def _ray_height(m, d, x):
    geom = np.zeros(1, np.int32)
    dist = mujoco.mj_ray(m, d, np.array([x, 0.05, 20.0]), np.array([0.0, 0.0, -1.0]), None, 1, -1, geom)
    assert dist >= 0, f"no ground under x = {x}"
    return 20.0 - dist


@pytest.mark.parametrize("spec", SPECS)
def test_the_boxes_under_each_foot_are_the_terrain_surface(spec):
    """Wherever a foot stands, the window's boxes give terrain.height along the foot's whole reach
    (rays cast down in native MuJoCo; the robot moved out of the way), risers sharp."""
    m = model.load_mj_model("boxes")
    d = mujoco.MjData(m)
    t = terrain.parse_spec(spec, CFG)
    assert ground.representable(t)
    worst = 0.0
    for foot in np.linspace(-1.5, 9.0, 211):
        ground.set_native_window(m, t, np.array([foot, foot + 0.37]), CFG)
        d.qpos[0] = 500.0
        mujoco.mj_kinematics(m, d)
        for centre in (foot, foot + 0.37):
            for x in centre + np.linspace(-ground.WINDOW_REACH + 2e-3, ground.WINDOW_REACH - 2e-3, 9):
                if abs(((x - 0.5) / 0.1) - round((x - 0.5) / 0.1)) < 1e-6:
                    continue  # exactly on a riser: either tread is right
                worst = max(worst, abs(_ray_height(m, d, x) - float(terrain.height(t, x, 0.0, np))))
    assert worst < 1e-6, worst


@pytest.mark.parametrize("spec", SPECS)
def test_an_episodes_moving_window_writes_exactly_what_a_fresh_one_does(spec):
    """NativeWindow (the native episode's loop: geom ids looked up once, the boxes reused while the feet
    stay on their half pieces) leaves the model, after every move, bit for bit as set_native_window does:
    feet walking forward and back, across risers, midpoints and the field's ends."""
    cached, fresh = model.load_mj_model("boxes"), model.load_mj_model("boxes")
    t = terrain.parse_spec(spec, CFG)
    win = ground.NativeWindow(cached, t, CFG)
    ids = ground._box_ids(cached).reshape(-1)
    xs = np.concatenate([np.linspace(-2.5, 15.0, 1500), np.linspace(15.0, -2.5, 700)])
    exact = 0.5 + 0.1 * np.arange(-3, 40) if spec.startswith("stairs:0.4") else 0.5 + 0.3 * np.arange(-3, 40)
    xs = np.concatenate([xs, exact, (exact[:-1] + exact[1:]) / 2])  # risers and tread middles, exactly
    for i, x in enumerate(xs):
        feet = np.array([x, xs[max(i - 37, 0)] + 0.05])
        win.set(feet)
        ground.set_native_window(fresh, t, feet, CFG)
        for field in ("geom_pos", "geom_quat", "geom_size", "geom_rbound", "geom_aabb"):
            np.testing.assert_array_equal(getattr(cached, field)[ids], getattr(fresh, field)[ids], err_msg=f"{field} at {feet}")
    d = mujoco.MjData(cached)
    mujoco.mj_kinematics(cached, d)
    np.testing.assert_array_equal(win.feet_x(d), ground.feet_x(cached, d, np))


def test_window_is_the_same_in_numpy_and_jax_and_never_recompiles():
    traces = []

    @jax.jit
    def place(ter, feet):
        traces.append(1)
        return ground.window(ter, feet, CFG, jnp)

    for spec in SPECS:
        t = terrain.parse_spec(spec, CFG)
        feet = np.array([0.93, 2.41])
        want = ground.window(terrain.Terrain(t.family, t.params.astype(np.float64)), feet, CFG, np)
        got = place(terrain.Terrain(jnp.asarray(t.family), jnp.asarray(t.params)), jnp.asarray(feet, jnp.float32))
        for w, g in zip(want, got):
            assert w.shape == g.shape
            np.testing.assert_allclose(np.asarray(g), w, atol=2e-4)
    assert len(traces) == 1
    # flat ground is one piece: each foot's second box is parked far below
    pos, _, _ = ground.window(terrain.parse_spec("flat", CFG), np.zeros(2), CFG, np)
    assert (pos[:, 1, 2] == ground.PARK_Z).all() and np.allclose(pos[:, 0, 2], -ground.BOX_DEPTH / 2)


def test_which_terrains_the_box_ground_carries_and_which_ground_a_run_takes():
    assert not ground.representable(terrain.parse_spec("sine:0.05,1.0", CFG))
    assert not ground.representable(terrain.parse_spec("stairs:0.25,0.05", CFG))  # treads shorter than a foot's reach
    for dist in ("slope", "stair"):
        drawn = jax.device_get(terrain.sample(jax.random.PRNGKey(0), dist, 64, CFG))
        assert all(ground.representable(terrain.Terrain(f, p)) for f, p in zip(drawn.family, drawn.params))
    pol = evaluation.load_policy(POLICY)
    assert pol.ground == "boxes"  # the committed policies were trained on the box ground (config.json)
    hfield_pol = pol._replace(ground="hfield")
    stairs = terrain.Terrain(*(np.stack(a) for a in zip(terrain.parse_spec("stairs:0.4,0.1", CFG),
                                                       terrain.parse_spec("slope:5", CFG))))
    sine = terrain.Terrain(*(np.stack(a) for a in zip(terrain.parse_spec("sine:0.05,1.0", CFG),)))
    flat = terrain.Terrain(*(np.stack(a) for a in zip(terrain.parse_spec("flat", CFG),)))
    assert evaluation._ground(hfield_pol, stairs) == "hfield" and evaluation._ground(pol, stairs) == "boxes"
    assert evaluation._ground(pol, sine) == "hfield" and evaluation._ground(pol, flat) == "flat"
    assert evaluation._ground(hfield_pol, stairs, "boxes") == "boxes"
    with pytest.raises(evaluation.EvaluationError, match="cannot carry"):
        evaluation._ground(pol, sine, "boxes")
    with pytest.raises(evaluation.EvaluationError, match="unknown ground"):
        evaluation._ground(pol, flat, "sand")


def test_a_policy_walks_the_box_ground_alike_in_mjx_and_native():
    """pi_slope on the box ground, 5 s up, down, stairs and varying slopes: no fall, no NaN, and the two
    simulators' distances agree (float32 MJX against float64 native MuJoCo)."""
    scenarios = [evaluation.Scenario(terrain=t) for t in ("slope:10", "slope:-10", "stairs:0.4,0.05", "varying:8,-8")]
    got = {b: evaluation.run(POLICY, scenarios, 1, 5.0, backend=b, ground_name="boxes", min_batch=4)
           for b in ("mjx", "mujoco")}
    for b, r in got.items():
        assert r.ground == "boxes"
        assert (r.episodes["success"] == 1).all(), (b, r.episodes["success"])
        # 5 s at the commanded 0.2 m/s from rest: the committed pi_slope (since session 37 at its command, not
        # 1.25 times it) walks 0.77-1.06 m (0.38 m in the first 3 s), onto each terrain past its 0.5 m
        # flat landing
        assert (r.episodes["distance_m"] > 0.6).all(), (b, r.episodes["distance_m"])
    np.testing.assert_allclose(got["mjx"].episodes["distance_m"], got["mujoco"].episodes["distance_m"], atol=0.15)


def test_training_rollouts_run_on_the_box_ground_by_default():
    """The terrain tasks train on the box ground: the ARS rollout of the hand-tuned stair walker, 4
    members on drawn stair terrains for 1 s, survives with positive returns and no NaN."""
    from mjx_digit import env as E, policy
    from mjx_digit.config import EnvConfig

    env = E.Env("stair", env=EnvConfig(episode_seconds=1.0))
    assert env.ground == "boxes" and E.Env("command").ground == "flat"
    offset = policy.action_offset("stair", env.ctrl, env.env.terrain_speed)
    fn = jax.jit(E.make_rollout_fn(env, offset))
    M = jnp.broadcast_to(jnp.asarray(policy.hand_tuned("stair", env.ctrl)), (4, policy.ACTION_DIM, policy.OBS_DIM))
    res = jax.device_get(fn(M, jnp.zeros(policy.OBS_DIM), jnp.ones(policy.OBS_DIM), jnp.zeros(policy.ACTION_DIM),
                            jax.random.PRNGKey(0)))
    assert not np.any(res.nan)
    np.testing.assert_array_equal(res.lengths, env.n_control)
    assert np.all(res.returns > 0)
