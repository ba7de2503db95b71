"""Batched evaluation of a policy over scenarios, in MJX (one compiled batch) or native MuJoCo.

A `Scenario` is what differs between the members of one evaluation: terrain, command (v_x^d, v_y^d,
heading and its rate of turn) and pushes. `run(policy, scenarios, episodes, ...)` plays `episodes`
episodes of every scenario and returns the per-episode metrics (metrics.py) of each, both backends
through the same environment (env.py): in MJX all members go through `env.episode` under one
`jit(vmap(...))` (chunks of at most `max_batch`, one compile per chunk size); natively each episode runs
`rollout.native_episode` (float64), optionally on several processes.

Episode e of every scenario starts from the same joint noise (drawn from the key `fold_in(seed, e)`), in
both backends, so a sweep compares scenarios on common initial states.
"""

from __future__ import annotations

import dataclasses
import json
import math
import multiprocessing
from typing import NamedTuple, Sequence

import jax
import jax.numpy as jnp
import numpy as np

from mjx_digit import disturbance, env as envlib, export, ground, metrics, policy, randomize, rollout, terrain
from mjx_digit.config import EnvConfig, EvalConfig, JointSpaceConfig, TerrainConfig, control_config
from mjx_digit.model import GROUNDS, load_mj_model, model_sha256, put_mjx, total_mass

BACKENDS = ("mjx", "mujoco")
POLICIES = ("stand",) + tuple(f"hand-tuned-{t}" for t in policy.TASKS)
COMMAND_SPEED = 0.3  # m/s, the command policy's default v_x^d (terrain policies: EnvConfig.terrain_speed)


class EvaluationError(ValueError):
    """Bad input to an evaluation (a policy for another model, an empty scenario list, ...)."""


@dataclasses.dataclass(frozen=True)
class Scenario:
    terrain: str = "flat"  # a terrain spec (terrain.parse_spec) or train:slope|stair|command
    speed: float | None = None  # v_x^d (m/s); None: the policy's task default
    lateral: float = 0.0  # v_y^d (m/s)
    heading_deg: float = 0.0  # initial phi^d
    yaw_rate_deg_s: float = 0.0  # phi^d turns at this rate (turning in place: speed 0)
    # > 0: v_x^d and v_y^d start at 0 and move to `speed` and `lateral` at this rate (m/s^2), then hold (a
    # ramp, as an operator's joystick or the paper's training commands, which change by at most 0.2 m/s per
    # 3 s); 0: the command holds from the first step
    accel_mps2: float = 0.0
    pushes: tuple = ()  # push specs N,SECONDS,DIRECTION_DEG[,AT_S] (disturbance.py)
    dynamics: str = ""  # a fixed shift of the dynamics, KEY=VALUE,... (randomize.parse_spec); "": the model's

    def check(self) -> "Scenario":
        """Raises ValueError (terrain), disturbance.PushSpecError or randomize.DynamicsSpecError naming a
        malformed field."""
        terrain.from_spec(self.terrain, jax.random.PRNGKey(0), 1)
        disturbance.parse_pushes(self.pushes)
        randomize.parse_spec(self.dynamics)
        for name in ("lateral", "heading_deg", "yaw_rate_deg_s", "accel_mps2") + (("speed",) if self.speed is not None else ()):
            if not math.isfinite(getattr(self, name)):
                raise EvaluationError(f"scenario {name} = {getattr(self, name)} is not finite")
        if self.accel_mps2 < 0:
            raise EvaluationError(f"scenario accel_mps2 = {self.accel_mps2} must be >= 0 (0: no ramp)")
        return self


class Policy(NamedTuple):
    """A policy ready to run: its name, task, controller kind, controller constants and linear policy."""

    name: str
    task: str
    controller: str  # "walk" or "stand"
    ctrl: object  # config.ControlConfig
    walker: rollout.Walker
    ground: str  # the ground it was trained on (model.GROUNDS; the task's default where unrecorded)
    joint: JointSpaceConfig = JointSpaceConfig()  # the joint controller's settings (controller "joint")


def checked_policy(path: str):
    """An exported policy and its task's controller constants; refuses a policy trained on another model
    or whose constants differ from this controller's (it would not behave as trained)."""
    pol = export.load_policy(path, expected_model_sha256=model_sha256())
    ctrl = envlib.Env(pol.task).ctrl
    export.check_controller(path, pol, ctrl)
    return pol, ctrl


def _mlp_policy(name: str) -> Policy:
    """The joint-space baseline's MLP file (mlp.py), checked against this model and controller."""
    from mjx_digit import joint_space, mlp
    from mjx_digit.model import indices

    ix = indices()
    pol = mlp.load_checked(name, q_nominal=joint_space.nominal_q(ix.stand_qpos, ix.act_qpos))
    joint = JointSpaceConfig(action_scale=tuple(float(v) for v in pol.action_scale), clock_frequency=pol.clock_frequency,
                             activation=pol.activation)
    walker = rollout.Walker(pol.weights, pol.obs_mean, pol.obs_std, np.zeros(joint_space.ACTION_DIM, np.float32))
    return Policy(name, pol.task, "joint", control_config(pol.task), walker, _trained_ground(pol), joint)


def load_policy(name: str) -> Policy:
    """`stand`, `hand-tuned-slope|stair|command` or the path of an exported `.npz`: a linear policy
    (checked_policy) or the joint-space baseline's MLP (mlp.py)."""
    if name.endswith(".npz"):
        from mjx_digit import mlp
        if mlp.is_mlp_file(name):
            return _mlp_policy(name)
        pol, cfg = checked_policy(name)
        return Policy(name, pol.task, "walk", cfg, rollout.Walker(pol.M, pol.obs_mean, pol.obs_std, pol.action_offset),
                      _trained_ground(pol))
    if name not in POLICIES:
        raise EvaluationError(f"unknown policy {name!r}: expected one of {', '.join(POLICIES)} or a .npz file")
    task = "slope" if name == "stand" else name.removeprefix("hand-tuned-")
    cfg = control_config(task)
    walker = rollout.Walker(policy.hand_tuned(task, cfg), np.zeros(policy.OBS_DIM, np.float32),
                            np.ones(policy.OBS_DIM, np.float32), policy.action_offset(task, cfg, EnvConfig().terrain_speed))
    return Policy(name, task, "stand" if name == "stand" else "walk", cfg, walker, envlib.Env(task).ground)


def _trained_ground(pol) -> str:
    """The ground an exported policy's training ran on (its config.json: run.env.ground)."""
    try:
        recorded = json.loads(pol.config)["run"]["env"]["ground"]
    except (ValueError, TypeError, KeyError):
        recorded = None
    return recorded if recorded in GROUNDS else envlib.Env(pol.task).ground


def default_speed(task: str) -> float:
    return COMMAND_SPEED if task == "command" else EnvConfig().terrain_speed


def command_of(sc: Scenario, task: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(initial command (v_x^d, v_y^d, phi^d), its rate of change, where each rate stops (env.unbounded_goal:
    never)) of a scenario; with accel_mps2 the speeds ramp from 0 to (speed, lateral)."""
    v = default_speed(task) if sc.speed is None else sc.speed
    target = np.array([v, sc.lateral], np.float32)
    ramp = sc.accel_mps2 > 0
    start = np.zeros(2, np.float32) if ramp else target
    rate = np.array([*(np.sign(target) * sc.accel_mps2 if ramp else (0.0, 0.0)), math.radians(sc.yaw_rate_deg_s)], np.float32)
    goal = envlib.unbounded_goal(rate, np).astype(np.float32)
    if ramp:
        goal[:2] = target
    return np.array([*start, math.radians(sc.heading_deg)], np.float32), rate, goal


def eval_env(pol: Policy, seconds: float, ground: str, noise: float = 0.02, fall_height: float | None = None,
             eval_cfg: EvalConfig = EvalConfig()) -> envlib.Env:
    """The environment an evaluation runs: the training environment's terminations, except that
    walking backwards is no fall here (a command may ask for it), and commands follow the scenario."""
    base = EnvConfig()
    cfg = dataclasses.replace(base, episode_seconds=seconds, init_noise=noise, random_commands=False, max_backward=math.inf,
                              fall_height=base.fall_height if fall_height is None else fall_height)
    return envlib.Env(pol.task, ctrl=pol.ctrl, env=cfg, controller=pol.controller, ground=ground, eval_cfg=eval_cfg,
                      joint=pol.joint)


class Result(NamedTuple):
    """Per-episode metrics of every scenario: `episodes[key]` is (S, E) for every metrics.EPISODE_KEYS;
    `logs` (with log=True) a StepLog of (S, E, T, ...) arrays (a native episode that ended early repeats
    its last step, with live False); `summaries[s]` the metrics.summary of scenario s."""

    scenarios: tuple
    episodes: dict
    summaries: list
    logs: object
    wall_s: float
    ground: str  # the ground it ran on (model.GROUNDS)


def _ground(pol: Policy, ters: terrain.Terrain, requested: str | None = None) -> str:
    """The ground of a run over the members' terrains `ters`: the plane where all are flat; else the box
    ground if the policy was trained on it and it carries every terrain (ground.representable), else the
    heightfield. `requested` (model.GROUNDS) overrides, if it carries the terrains."""
    singles = [terrain.Terrain(f, p) for f, p in zip(np.asarray(ters.family), np.asarray(ters.params))]
    flat = all(int(t.family) == terrain.FLAT for t in singles)
    if requested is not None:
        if requested not in GROUNDS:
            raise EvaluationError(f"unknown ground {requested!r}; expected one of {', '.join(GROUNDS)}")
        if requested == "flat" and not flat or requested == "boxes" and not all(map(ground.representable, singles)):
            raise EvaluationError(f"ground {requested!r} cannot carry every terrain of this run (the box ground: "
                                  f"no sinusoid, pieces >= {2 * ground.WINDOW_REACH} m; the plane: flat only)")
        return requested
    if flat:
        return "flat"
    return "boxes" if pol.ground == "boxes" and all(map(ground.representable, singles)) else "hfield"


def _start_qpos(env: envlib.Env, keys) -> np.ndarray:
    """The members' initial qpos (n, nq) as env.reset draws it (the joint noise from the first of its three
    keys), for the native episodes, so both backends start alike."""
    return np.asarray(jax.vmap(lambda k: envlib.initial_qpos(env, jax.random.split(k, 3)[0]))(keys), np.float64)


def _with_terrain(m, gnd: str, ter: terrain.Terrain, tcfg: TerrainConfig):
    """The native model `m` carrying terrain `ter` (written into its heightfield; the plane needs nothing)."""
    if gnd == "hfield":
        terrain.set_native_hfield(m, ter, tcfg)
    return m


def _member_inputs(pol: Policy, scenarios, episodes: int, seed: int, tcfg: TerrainConfig):
    """Per member (S * E, scenario-major): keys, terrains, commands, rates, goals, pushes (padded)."""
    S, E = len(scenarios), episodes
    base = jax.random.PRNGKey(seed)
    keys = jnp.stack([jax.random.fold_in(base, e) for e in range(E)])
    keys = jnp.tile(keys, (S, 1))
    ters = [jax.device_get(terrain.from_spec(sc.terrain, jax.random.fold_in(base, 10_000 + s), E, tcfg)) for s, sc in enumerate(scenarios)]
    ters = terrain.Terrain(np.concatenate([t.family for t in ters]), np.concatenate([t.params for t in ters]))
    cmds = [command_of(sc, pol.task) for sc in scenarios]
    command, rate, goal = (np.repeat(np.stack([c[i] for c in cmds]), E, axis=0) for i in range(3))
    k = max(1, max(len(sc.pushes) for sc in scenarios))  # at least one (no-push) row: one compile with or without
    pushes = np.repeat(np.stack([disturbance.pad(disturbance.parse_pushes(sc.pushes), k) for sc in scenarios]), E, axis=0)
    return keys, ters, command, rate, goal, pushes


def _member_dynamics(scenarios, episodes: int, m, timestep: float):
    """Per member (S * E) randomize.Dynamics of the scenarios' dynamics specs (NumPy), or None where every
    scenario has the model's dynamics (the episodes then run exactly as without)."""
    if all(not randomize.parse_spec(sc.dynamics) for sc in scenarios):
        return None
    one = [randomize.from_spec(sc.dynamics, m.nbody, m.nv, float(m.pair_friction[0, 0]), timestep, envlib.OBS_SCALE_PRIOR,
                               float(m.pair_solref[0, 0])) for sc in scenarios]
    return randomize.Dynamics(*(np.repeat(np.stack(x), episodes, axis=0) for x in zip(*one)))


def _spec_timestep(sc) -> float | None:
    """The simulation step (s) a scenario's dynamics spec asks for (timestep_ms, native only), None: the model's."""
    v = randomize.parse_spec(sc.dynamics)
    return randomize.spec_timestep(v) if "timestep_ms" in v else None


def _pick(dyn, i: int):
    return None if dyn is None else randomize.Dynamics(*(np.asarray(x)[i] for x in dyn))


def _native_job(job):
    """One native episode (top level so that a process pool can run it)."""
    name, seconds, gnd, noise, fall_height, eval_cfg, qpos0, family, params, command, rate, goal, pushes, log, dyn, limits, dt = job
    pol = load_policy(name)
    env = eval_env(pol, seconds, gnd, noise, fall_height, eval_cfg)
    ter = terrain.Terrain(np.int32(family), np.asarray(params, np.float32))
    m = _with_terrain(_native_model(gnd, env.terrain_cfg), gnd, ter, env.terrain_cfg)
    if dyn is not None:
        m = randomize.apply_native(m, dyn, dt)
    acc, logs = rollout.native_episode(m, env, pol.walker, qpos0, ter, command, rate, pushes, log=log, dyn=dyn,
                                       command_goal=goal, robot_limits=limits)
    if logs is not None:
        logs = envlib.StepLog(*(np.stack(x) for x in zip(*logs)))
    return np.asarray(acc, np.float64), logs


class NativeEpisode(NamedTuple):
    """Everything rollout.native_episode needs for episode `e` of one scenario, as `run` sets it up."""

    m: object  # mujoco.MjModel carrying the terrain
    env: envlib.Env
    walker: rollout.Walker
    qpos0: np.ndarray
    terrain: terrain.Terrain
    command: np.ndarray
    command_rate: np.ndarray
    pushes: np.ndarray
    dyn: object = None  # randomize.Dynamics of the scenario's dynamics spec (None: the model's); m carries it
    command_goal: np.ndarray | None = None  # where each command_rate stops (None: never)


def native_setup(policy_name: str, sc: Scenario, seconds: float, seed: int = 0, noise: float = 0.02,
                 fall_height: float | None = None, e: int = 0, ground_name: str | None = None) -> NativeEpisode:
    """Episode e of scenario `sc` exactly as `run(..., backend="mujoco")` plays it (for rendering); the
    model is a fresh MjModel of its own."""
    sc.check()
    pol = load_policy(policy_name)
    keys, ters, command, rate, goal, pushes = _member_inputs(pol, [sc], e + 1, seed, TerrainConfig())
    gnd = _ground(pol, terrain.Terrain(ters.family[e:e + 1], ters.params[e:e + 1]), ground_name)
    env = eval_env(pol, seconds, gnd, noise, fall_height)
    ter = terrain.Terrain(np.int32(ters.family[e]), np.asarray(ters.params[e], np.float32))
    m = _with_terrain(load_mj_model(gnd, env.terrain_cfg), gnd, ter, env.terrain_cfg)
    dyn = _pick(_member_dynamics([sc], 1, m, env.timestep), 0)
    if dyn is not None:
        m = randomize.apply_native(m, dyn, _spec_timestep(sc))
    return NativeEpisode(m, env, pol.walker, _start_qpos(env, keys[e:e + 1])[0], ter, command[e], rate[e], pushes[e], dyn,
                         goal[e])


_MODELS: dict = {}


def _native_model(gnd: str, tcfg: TerrainConfig):
    if (gnd, tcfg) not in _MODELS:
        _MODELS[(gnd, tcfg)] = load_mj_model(gnd, tcfg)
    return _MODELS[(gnd, tcfg)]


def _pad_log(lg, n):
    """A native episode's log of fewer than n steps, its last step repeated (not live) up to n."""
    k = len(lg.live)
    if k == n:
        return lg
    rep = lambda x: np.concatenate([x, np.repeat(x[-1:], n - k, axis=0)])
    lg = envlib.StepLog(*(rep(np.asarray(x)) for x in lg))
    return lg._replace(live=np.where(np.arange(n) < k, lg.live, False))


def run(policy_name: str, scenarios: Sequence[Scenario], episodes: int, seconds: float, backend: str = "mjx",
        seed: int = 0, noise: float = 0.02, fall_height: float | None = None, log: bool = False, workers: int = 1,
        max_batch: int = 4096, min_batch: int = 16, eval_cfg: EvalConfig = EvalConfig(), ground_name: str | None = None,
        robot_limits: bool = False) -> Result:
    """Play `episodes` episodes of `seconds` of each scenario with the policy; see the module docstring.
    MJX plays chunks of a power of two members between min_batch and max_batch (one compile per size).
    ground_name: model.GROUNDS, None chooses (`_ground`: the policy's training ground where it can).
    robot_limits (native only): the controller clips and rate-limits the command as on the robot
    (deploy.Controller); the metrics still judge the command asked."""
    import time

    if backend not in BACKENDS:
        raise EvaluationError(f"unknown backend {backend!r}; expected one of {', '.join(BACKENDS)}")
    if backend != "mujoco" and any("timestep_ms" in randomize.parse_spec(sc.dynamics) for sc in scenarios):
        raise EvaluationError("timestep_ms: a finer simulation step runs natively only (backend mujoco); MJX's compiled "
                              "episode has the model's timestep")
    if robot_limits and backend != "mujoco":
        raise EvaluationError("robot_limits: the robot controller's command clipping and rate limit run natively only "
                              "(backend mujoco); the MJX controller has neither")
    scenarios = tuple(scenarios)
    if not scenarios:
        raise EvaluationError("no scenario to evaluate (an empty sweep)")
    if episodes < 1 or not 0 < seconds < math.inf:
        raise EvaluationError(f"episodes must be >= 1 and seconds finite and > 0, got {episodes} and {seconds}")
    for sc in scenarios:
        sc.check()
    pol = load_policy(policy_name)
    if pol.controller == "joint" and any(randomize.parse_spec(sc.dynamics).get("obs_noise") for sc in scenarios):
        raise EvaluationError(f"{policy_name}: observation noise (obs_noise) is defined on the walk controller's 12 "
                              "observations, not on the joint-space policy's")
    t0 = time.perf_counter()
    tcfg = TerrainConfig()
    keys, ters, command, rate, goal, pushes = _member_inputs(pol, scenarios, episodes, seed, tcfg)
    gnd = _ground(pol, ters, ground_name)
    env = eval_env(pol, seconds, gnd, noise, fall_height, eval_cfg)
    n = len(command)
    m = _native_model(gnd, tcfg)
    dyn = _member_dynamics(scenarios, episodes, m, env.timestep)
    if backend == "mjx":
        accs, logs = _run_mjx(env, pol, keys, ters, command, rate, goal, pushes, log, max_batch, min_batch, dyn)
    else:
        qpos0 = _start_qpos(env, keys)
        steps = [_spec_timestep(sc) for sc in scenarios]  # member i plays scenario i // episodes
        jobs = [(policy_name, seconds, gnd, noise, fall_height, eval_cfg, qpos0[i], int(ters.family[i]), ters.params[i],
                 command[i], rate[i], goal[i], pushes[i], log, _pick(dyn, i), robot_limits, steps[i // episodes])
                for i in range(n)]
        if workers > 1:
            with multiprocessing.get_context("spawn").Pool(workers) as pool:
                out = pool.map(_native_job, jobs, chunksize=1)
        else:
            out = [_native_job(j) for j in jobs]
        accs = metrics.Acc(*np.stack([o[0] for o in out], axis=1))
        logs = envlib.StepLog(*(np.stack(x) for x in zip(*[_pad_log(o[1], env.n_control) for o in out]))) if log else None
    # the cost of transport divides by the robot's weight: under a mass shift, the shifted one
    mass = total_mass(m) if dyn is None else np.sum(m.body_mass * np.asarray(dyn.mass_scale, np.float64), axis=1)
    per = metrics.finish(accs, env.ctrl.control_dt, mass, eval_cfg)
    S, E = len(scenarios), episodes
    eps = {k: np.asarray(v).reshape(S, E) for k, v in per.items()}
    summaries = [metrics.summary({k: v[s] for k, v in eps.items()}) for s in range(S)]
    if logs is not None:
        logs = envlib.StepLog(*(np.asarray(x).reshape((S, E) + np.asarray(x).shape[1:]) for x in logs))
    return Result(scenarios, eps, summaries, logs, time.perf_counter() - t0, gnd)


_COMPILED: dict = {}


def _run_mjx(env, pol: Policy, keys, ters, command, rate, goal, pushes, log: bool, max_batch: int, min_batch: int, dyn=None):
    n = len(command)
    # chunks of a power of two (at least min_batch, at most max_batch): a few sizes, so the compiled
    # batches are reused across the calls of a sweep (a bisection: pass its largest call's size as
    # min_batch and every step reuses one compile); the last chunk wraps round to the start
    chunk = min(max_batch, max(min_batch, 1 << (n - 1).bit_length()))
    mx = put_mjx(_native_model(env.ground, env.terrain_cfg))
    fn_key = (env, chunk, log, pushes.shape[1], dyn is not None)
    if fn_key not in _COMPILED:
        def batch(mx, M, mean, std, offset, keys, ters, command, rate, goal, pushes, dyn):
            mxb, axes = ground.batch(mx, ters, env.ground, env.terrain_cfg)
            one = lambda m, k, t, c, r, g, p, dy: envlib.episode(env, m, M, mean, std, offset, k, t, c, r, p, log=log, dyn=dy,
                                                                 command_goal=g)
            return jax.vmap(one, in_axes=(axes, 0, 0, 0, 0, 0, 0, 0))(mxb, keys, ters, command, rate, goal, pushes, dyn)

        _COMPILED[fn_key] = jax.jit(batch)
    fn = _COMPILED[fn_key]
    w = jax.tree_util.tree_map(lambda a: jnp.asarray(a, jnp.float32), tuple(pol.walker))
    outs = []
    for lo in range(0, n, chunk):
        idx = np.arange(lo, lo + chunk) % n
        take = lambda x: jnp.asarray(np.asarray(x)[idx])
        out = fn(mx, *w, take(keys),
                 terrain.Terrain(take(ters.family), take(ters.params)), take(command), take(rate), take(goal), take(pushes),
                 None if dyn is None else randomize.Dynamics(*(take(x) for x in dyn)))
        outs.append(jax.device_get(out))
        outs[-1] = jax.tree_util.tree_map(lambda x: np.asarray(x)[: min(chunk, n - lo)], outs[-1])
    cat = lambda *xs: np.concatenate(xs)
    out = jax.tree_util.tree_map(cat, *outs) if len(outs) > 1 else outs[0]
    stats, logs = out if log else (out, None)
    return stats.metrics, logs
