"""deploy.Controller (NumPy, float64) gives the JAX controller's (env.step, float32) motor commands on
measurements recorded from MJX rollouts of the three committed policies: flat ground with a push, a slope,
stairs, and command changes; whole trajectories, phase resets included."""

import pathlib

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_digit import deploy, disturbance, env as envlib, evaluation, gait, policy, state, terrain
from mjx_digit.model import indices, put_mjx

POLICIES = pathlib.Path(__file__).resolve().parents[1] / "experiments" / "policies"
SECONDS = 3.0
RTOL = 1e-5  # |deploy - jax| <= RTOL * (largest |jax| of that quantity over the trajectory)


def trace(env, mx, walker, key, ter, commands, pushes):
    """One MJX episode of env.step under the policy, the command of step t being commands[t]. Per control
    step: the Measurement observed, the pose measurement (ControlConfig.pose_lag older) of the substep
    before it, the command observed with it, the JAX joint command, the JAX torques at the measurement and
    at the last substep's measurement, the phase and the swing leg."""
    ix = indices()
    limit = jnp.asarray(ix.ctrl_limit)
    M, mean, std, offset = (jnp.asarray(a, jnp.float32) for a in walker)
    s = envlib.reset(env, mx, key, ter, commands[0], None, pushes)

    def torques(jc, m):
        return gait.joint_torques(jc, m.motor_q, m.motor_qd, m.quat, m.gyro, limit, env.ctrl, jnp)

    def body(s, cmd_next):
        a = envlib.act(env, s, M, s.obs, mean, std, offset)
        jc = envlib.joint_command(env, s, a)
        s2 = envlib.step(env, mx, s._replace(command=cmd_next), a)
        rec = dict(meas=s.meas, command=s.command, jc=jc, u0=torques(jc, s.meas), last=s2.pose,
                   u1=torques(jc, s2.pose), tau=s.gait.tau, swing=s.gait.swing, done=s.done)
        return s2, rec

    return jax.lax.scan(body, s, commands[1:])[1]


def _commands(n, dt, changes):
    """(n + 1, 3) commands: piecewise constant, `changes` = [(time s, (vx, vy, phi)), ...]."""
    c = np.zeros((n + 1, 3), np.float32)
    for t0, v in changes:
        c[int(round(t0 / dt)):] = v
    return c


CASES = {
    # policy: (ground, [(terrain spec, pushes, command changes)])
    "slope": ("hfield", [("flat", ("150,0.1,90,1.0",), [(0.0, (0.2, 0.0, 0.0))]),
                         ("slope:8", (), [(0.0, (0.2, 0.0, 0.0))])]),
    "stair": ("hfield", [("stairs:0.3,0.05", (), [(0.0, (0.2, 0.0, 0.0))])]),
    "command": ("flat", [("flat", (), [(0.0, (0.1, 0.0, 0.0)), (1.0, (0.4, 0.0, 0.0)), (1.5, (0.3, 0.1, 0.15)),
                                       (2.2, (0.2, -0.1, -0.1))])]),
}


def _record(name):
    ground, cases = CASES[name]
    pol = evaluation.load_policy(str(POLICIES / f"{name}.npz"))
    env = evaluation.eval_env(pol, SECONDS, ground)
    mx = put_mjx(env.mj_model())
    ters = [terrain.from_spec(spec, jax.random.PRNGKey(0), 1, env.terrain_cfg) for spec, _, _ in cases]
    ters = terrain.Terrain(jnp.concatenate([t.family for t in ters]), jnp.concatenate([t.params for t in ters]))
    k = max(1, max(len(p) for _, p, _ in cases))
    pushes = jnp.stack([disturbance.pad(disturbance.parse_pushes(p), k) for _, p, _ in cases])
    cmds = jnp.stack([_commands(env.n_control, env.ctrl.control_dt, ch) for _, _, ch in cases])
    keys = jax.random.split(jax.random.PRNGKey(1), len(cases))
    mxb, axes = (mx, None) if ground == "flat" else terrain.batch_model(mx, ters, env.terrain_cfg)
    run = jax.jit(jax.vmap(lambda m, k, t, c, p: trace(env, m, pol.walker, k, t, c, p), in_axes=(axes, 0, 0, 0, 0)))
    return pol, env, jax.device_get(run(mxb, keys, ters, cmds, pushes))


def _replay(pol, env, rec, b):
    """Feed member b's measurements to a deploy.Controller as the robot would: each control step, then
    the torques at the substeps' measurements (the last of which is the next step's pose)."""
    ctl = deploy.Controller(*pol.walker, pol.ctrl, pol.task, clip_commands=False, env_cfg=env.env)
    take = lambda tree, t: type(tree)(*(np.asarray(x)[b, t] for x in tree))
    out = {k: [] for k in ("q_target", "kp", "kd", "u0", "u1", "tau", "swing")}
    T = int(np.sum(~np.asarray(rec["done"])[b]))
    for t in range(T):
        mc = ctl.step(take(rec["meas"], t), np.asarray(rec["command"])[b, t])
        assert mc.reason == "", (t, mc.reason)
        out["q_target"].append(mc.q_target), out["kp"].append(mc.kp), out["kd"].append(mc.kd)
        out["tau"].append(ctl.gait.tau), out["swing"].append(ctl.gait.swing)
        out["u0"].append(ctl.torques(take(rec["meas"], t)))
        out["u1"].append(ctl.torques(take(rec["last"], t)))
    return T, {k: np.asarray(v) for k, v in out.items()}


@pytest.mark.parametrize("name", list(CASES))
def test_deploy_matches_jax_controller(name):
    pol, env, rec = _record(name)
    jc = rec["jc"]
    for b in range(len(CASES[name][1])):
        T, out = _replay(pol, env, rec, b)
        assert T > 0.9 * env.n_control, f"{name}[{b}]: the MJX episode ended after {T} steps"
        np.testing.assert_array_equal(out["swing"], np.asarray(rec["swing"])[b, :T])
        resets = int(np.sum(np.diff(out["swing"]) != 0))
        assert resets >= 5, resets  # phase resets are part of the trajectory
        ref = {"q_target": jc.q_target, "kp": jc.kp, "kd": jc.kd, "u0": rec["u0"], "u1": rec["u1"], "tau": rec["tau"]}
        for key, r in ref.items():
            r = np.asarray(r)[b, :T]
            err = np.abs(out[key] - r).max() / max(np.abs(r).max(), 1e-12)
            print(f"{name}[{b}] {key}: max |deploy - jax| / max |jax| = {err:.2e} over {T} steps, {resets} phase resets")
            assert err <= RTOL, (name, b, key, err)


@pytest.mark.parametrize("task", ["stair", "slope"])
def test_a_step_that_runs_to_its_end_lasts_as_many_control_steps_in_float32_as_in_float64(task):
    """At 2.5 Hz fifty phase increments of 0.02 sum to 0.99999964 in float32 and 1.0000000000000004 in
    float64: without gait's tolerance on the end of a step, the training controller's steps lasted 51 control
    steps and the robot's 50."""
    cfg = evaluation.control_config(task)
    counts = []
    for xp, dt in ((np, np.float64), (jnp, jnp.float32)):
        z = lambda *shape: xp.zeros(shape, dt)
        robot = state.RobotState(rpy=z(3), gyro=z(3), vel=z(3), q=z(2, 8), qd=z(2, 8),
                                 spring=xp.asarray([0.0, -0.0159], dt),  # left swings in the air, right stands
                                 toe=z(2, 3), foot_rp=z(2, 2))
        gs = gait.init_gait(robot, xp)
        gs = gs._replace(tau=xp.asarray(0.0, dt))
        n = 0
        while int(gs.swing) == 0 and n < 200:
            gs = gait.update_phase(gs, robot, cfg, xp)
            n += 1
        counts.append(n)
    assert counts[0] == counts[1] == round(1.0 / (cfg.step_frequency * cfg.control_dt) + 0.5 - 1e-9), counts
