"""The training environment of Section IV, functional and batched: `reset(mx, key, terrain)`,
`step(mx, state, action)`, one env step = one control step of the linear policy.

Each batch member has its own terrain (terrain.batch_model), drawn inside the compiled rollout, so
drawing new terrains never recompiles. Rewards (Section IV-A), for terrain tasks

    r = G_w1(psi) + G_w2(theta) + G_w3(e_phi) + G_w4(e_pz) + W dx                 (r_tp)

and for the command task the progress term replaced by G_w5(e_v)                 (r_ccp)

with G_w(x) = exp(-w x^2). An episode ends on a fall, on walking back more than EnvConfig.max_backward
behind the start, on a non-finite simulator state (flagged; the batch goes on) or after
EnvConfig.episode_seconds of simulated time.

`make_task(task, preset)` packages this as the rollout function the ARS trainer needs.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from mjx_digit import ars, disturbance, export, gait, ground, joint_space, metrics, mlp, policy, randomize, rollout, state, terrain
from mjx_digit.config import (PRESETS, ControlConfig, EnvConfig, EvalConfig, JointSpaceConfig, RandomizationConfig, StandConfig,
                              TerrainConfig, control_config)
from mjx_digit.model import GROUNDS, indices, load_mj_model, model_sha256, put_mjx

# fold_in data of the keys of observation noise and of the rollouts' dynamics draws: fold_in(key, d) equals
# split(key, n)[d] for d < n, so a small d would repeat a key already in use (the step's command key, the
# rollout's episode key: split(key)[1])
OBS_NOISE_STREAM, DYNAMICS_STREAM, IN_PLACE_STREAM = 0x0B5E_0001, 0x0D1A_0001, 0x1A9A_0001
# "walk": the gait controller under the linear policy (Section III); "stand": the joint PD hold; "joint": the
# baseline's joint-space controller (joint_space.py: 12 PD targets around the stand pose, its own observation)
CONTROLLERS = ("walk", "stand", "joint")


class EnvState(NamedTuple):
    data: object  # mjx.Data
    gait: gait.GaitState
    robot: state.RobotState  # at the last observation
    obs: object  # (12,) mirrored observation for the next action (joint controller: joint_space.OBS_DIM)
    command: object  # (3,) v_x^d, v_y^d, phi^d
    terrain: terrain.Terrain
    key: object
    t: object  # () int32 control steps taken
    reward: object  # () last reward
    done: object  # () bool, episode over (stays over)
    nan: object  # () bool, ended by a non-finite simulator state
    fell: object  # () bool, ended by a fall or a non-finite state (not by the time limit)
    command_rate: object  # (3,) d command / dt where the command is not drawn (evaluation: a turning heading)
    pushes: object  # (K, 4) pushes on the torso (disturbance.py); K = 0 in training
    work: object  # (2,) the leg motors' work during the last step, absolute and positive-only (J)
    meas: state.Measurement  # what the controller measured at the last observation (state.measurement_from_mjx)
    pose: state.Measurement  # the measurement its pose came from, ControlConfig.pose_lag earlier
    dyn: randomize.Dynamics  # this episode's dynamics (nominal unless randomised; the model part is applied by episode)
    jc_prev: gait.JointCommand  # the last step's joint command (what a delayed command still applies)
    command_goal: object  # (3,) where each component's command_rate stops (evaluation: a ramp to a speed); +-NO_GOAL: never
    in_place: object  # () bool, the command is held at zero all episode (EnvConfig.command_in_place_share)


@dataclasses.dataclass(frozen=True)
class Env:
    task: str
    ctrl: ControlConfig | None = None  # None: the task's, config.control_config(task)
    env: EnvConfig = EnvConfig()
    terrain_cfg: TerrainConfig = TerrainConfig()
    controller: str = "walk"  # CONTROLLERS
    # model.GROUNDS (ground.py): "flat" (a plane), "hfield" or "boxes"; "" takes the task's: the command
    # task trains on a plane, the terrain tasks on the box ground (exact, sharp risers, and the cheapest
    # ground that carries slopes and stairs; BENCHMARKS.md)
    ground: str = ""
    eval_cfg: EvalConfig = EvalConfig()
    randomization: RandomizationConfig = RandomizationConfig()  # of training rollouts (make_rollout_fn)
    joint: JointSpaceConfig = JointSpaceConfig()  # the joint controller's
    # terrain.TERRAIN_SETS: the training terrains of the rollouts, the paper's set or our wider one
    terrain_set: str = "paper"

    def __post_init__(self):
        policy.check_task(self.task)
        terrain.training_distribution(self.task, self.terrain_set)  # ValueError naming a bad set
        if self.controller not in CONTROLLERS:
            raise ValueError(f"unknown controller {self.controller!r}; expected one of {', '.join(CONTROLLERS)}")
        if self.ctrl is None:
            object.__setattr__(self, "ctrl", control_config(self.task))
        if not self.ground:
            object.__setattr__(self, "ground", "flat" if self.task == "command" else "boxes")
        if self.ground not in GROUNDS:
            raise ValueError(f"unknown ground {self.ground!r}; expected one of {', '.join(GROUNDS)}")

    @property
    def obs_dim(self) -> int:
        return joint_space.OBS_DIM if self.controller == "joint" else policy.OBS_DIM

    @property
    def action_dim(self) -> int:
        return joint_space.ACTION_DIM if self.controller == "joint" else policy.ACTION_DIM

    @property
    def n_control(self) -> int:
        return int(round(self.env.episode_seconds / self.ctrl.control_dt))

    @property
    def n_sub(self) -> int:
        """Simulation steps per control step (from the model's timestep, a static number)."""
        return rollout.n_substeps(_timestep(self.ground), self.ctrl)

    @property
    def timestep(self) -> float:
        return _timestep(self.ground)

    @property
    def nominal_height(self) -> float:
        """Pelvis height above the ground the rewards and the height band measure against."""
        return float(indices().stand_qpos[2]) if self.controller == "stand" else self.ctrl.nominal_height

    def mj_model(self):
        return load_mj_model(self.ground, self.terrain_cfg)


@functools.cache
def _timestep(ground: str) -> float:
    return float(load_mj_model(ground).opt.timestep)


def _terrain_height(env: Env, ter: terrain.Terrain, pos):
    if env.ground == "flat":
        return 0.0 * pos[0]
    return terrain.height(ter, pos[0], pos[1], jnp)


def _initial_command(env: Env, key):
    """Terrain tasks: the constant small v_x^d. Command task: the robot starts at rest, so its first
    v_x^d is one bounded change (command_dvx) above the range's lower end, like every later change:
    a draw over the whole range made the hand-tuned start walk backwards from rest in 7 of 16 MJX
    episodes (its x' = -0.5 e_vx saturates at the action limit for e_vx near 0.5 m/s)."""
    if env.task != "command":
        return jnp.array([env.env.terrain_speed, 0.0, 0.0])
    lo, hi = env.env.command_vx_range
    return jnp.array([jax.random.uniform(key, (), minval=lo, maxval=min(hi, lo + env.env.command_dvx)), 0.0, 0.0])


NO_GOAL = 1e9  # a command goal never reached (finite: a state holds no NaN or infinity unless the simulation blew up)


def unbounded_goal(rate, xp=jnp):
    """The goal that never stops a rate: +NO_GOAL for rates >= 0, -NO_GOAL for negative ones."""
    return xp.where(xp.asarray(rate) >= 0, NO_GOAL, -NO_GOAL)


def ramp_command(command, rate, goal, dt, xp=jnp):
    """The command after one control step of its constant rate, each component stopping at its goal (on the
    rate's side; unbounded_goal: never), xp-generic (env.step and rollout.native_episode)."""
    new = command + rate * dt
    return xp.where(rate >= 0, xp.minimum(new, goal), xp.maximum(new, goal))


def _next_command(env: Env, command, t, key, rate=0.0, goal=None):
    """Command task in training: every command_period a new (v_x^d, v_y^d, phi^d), each change bounded
    (Section V-A). Otherwise the command moves at its constant rate (zero in training; evaluation turns
    the heading this way, and ramps a speed to its goal)."""
    if env.task != "command" or not env.env.random_commands:
        if goal is None:
            return command + rate * env.ctrl.control_dt
        return ramp_command(command, rate, goal, env.ctrl.control_dt)
    period = int(round(env.env.command_period / env.ctrl.control_dt))
    bound = jnp.array([env.env.command_dvx, env.env.command_dvy, math.radians(env.env.command_dyaw_deg)])
    new = command + jax.random.uniform(key, (3,), minval=-1.0, maxval=1.0) * bound
    lo = jnp.array([env.env.command_vx_range[0], env.env.command_vy_range[0], -jnp.inf])
    hi = jnp.array([env.env.command_vx_range[1], env.env.command_vy_range[1], jnp.inf])
    new = jnp.clip(new, lo, hi)
    return jnp.where((t > 0) & (t % period == 0), new, command)


def _heading(command, xp=jnp):
    """Unit vector of the commanded heading phi^d in the ground plane."""
    return xp.stack([xp.cos(command[2]), xp.sin(command[2])])


def reward(env: Env, robot: state.RobotState, command, d_pos, height_err, vel, xp=jnp):
    """r_tp (terrain tasks) or r_ccp (command task) of Section IV-A, for one control step (xp-generic:
    experiments/native_finetune.py scores native episodes with it)."""
    c = env.env
    e_phi = gait.heading_error(command, robot.rpy[2], xp)
    r = (
        xp.exp(-c.w_roll * robot.rpy[0] ** 2)
        + xp.exp(-c.w_pitch * robot.rpy[1] ** 2)
        + xp.exp(-c.w_yaw * e_phi**2)
        + xp.exp(-c.w_height * height_err**2)
    )
    if env.task == "command":
        e_v = xp.linalg.norm(command[0:2] - vel[0:2])  # velocity in the heading frame vs (v_x^d, v_y^d)
        return r + xp.exp(-c.w_velocity * e_v**2)
    progress = xp.minimum(xp.dot(d_pos[0:2], _heading(command, xp)), c.progress_cap_speed * env.ctrl.control_dt)
    return r + c.progress_weight * progress


def initial_qpos(env: Env, key):
    """The stand pose with the reset's joint noise, drawn from `key` (the first of reset's three keys):
    also what the native backend starts from, so both simulators start alike."""
    ix = indices()
    noise = jax.random.uniform(key, (2, 6), minval=-env.env.init_noise, maxval=env.env.init_noise)
    return rollout.perturbed_stand(ix, noise, jnp)


def nominal_dynamics(mx) -> randomize.Dynamics:
    return randomize.nominal(mx.nbody, mx.nv, mx.pair_friction[0, 0], mx.pair_solref[0, 0])


def reset(env: Env, mx, key, ter: terrain.Terrain, command=None, command_rate=None, pushes=None, dyn=None,
          command_goal=None, in_place=None) -> EnvState:
    """A new episode: the stand pose with joint noise, on terrain `ter` (which mx must carry).
    command: the initial (v_x^d, v_y^d, phi^d), None draws the task's (training); command_rate: its
    constant rate of change where commands are not drawn (default 0); command_goal: (3,) where each
    component's rate stops (None: never, unbounded_goal; ramp_command); pushes: (K, 4) (disturbance.py);
    dyn: randomize.Dynamics (None: nominal), whose model part `mx` must carry already (episode applies it);
    in_place: () bool, the command is zero and stays so all episode (None: False)."""
    ix = indices()
    k_noise, k_cmd, k_next = jax.random.split(key, 3)
    if env.ground == "boxes":
        mx = ground.window_model(mx, ter, jnp.asarray(ground.start_foot_x()), env.terrain_cfg)
    d = rollout.mjx_init(mx, ix, initial_qpos(env, k_noise))
    meas = state.measurement_from_mjx(ix, d)
    robot = state.from_measurement(meas, jnp)
    command = _initial_command(env, k_cmd) if command is None else jnp.asarray(command, jnp.float32)
    in_place = jnp.asarray(False) if in_place is None else jnp.asarray(in_place, bool)
    command = jnp.where(in_place, 0.0, command)
    rate = jnp.zeros(3) if command_rate is None else jnp.asarray(command_rate, jnp.float32)
    goal = unbounded_goal(rate) if command_goal is None else jnp.asarray(command_goal, jnp.float32)
    pushes = jnp.zeros((0, 4)) if pushes is None else jnp.asarray(pushes, jnp.float32)
    gs, obs = gait.observe(gait.init_gait(robot, jnp), robot, command, env.ctrl, jnp)
    false = jnp.asarray(False)
    dyn = nominal_dynamics(mx) if dyn is None else dyn
    hold = gait.JointCommand(*(jnp.asarray(a) for a in gait.stand_command(ix, StandConfig())))
    if env.controller == "joint":
        obs = _joint_obs(env, robot, command, 0, hold)
    return EnvState(d, gs, robot, obs, command, ter, k_next, jnp.asarray(0, jnp.int32), jnp.asarray(0.0), false, false,
                    false, rate, pushes, jnp.zeros(2), meas, meas, dyn, hold, goal, in_place)


def _q_nominal():
    ix = indices()
    return joint_space.nominal_q(ix.stand_qpos, ix.act_qpos)


def _joint_obs(env: Env, robot, command, t, jc):
    """The joint controller's observation after `t` control steps, `jc` the command the PD holds."""
    q0 = jnp.asarray(_q_nominal())
    return joint_space.observe(robot, command, t * env.ctrl.control_dt, joint_space.previous_action(jc, q0, env.joint, jnp), q0,
                               env.joint, jnp)


def act(env: Env, s: EnvState, M, obs, mean, std, offset):
    """The policy's action in state `s` (its command and swing leg: the lateral feed-forward's input): the
    linear policy (walk, stand: M (5, 12), offset (5,)) or, for the joint controller, the MLP (M: its
    layers ((W, b), ...), mean/std its normaliser, offset unused)."""
    if env.controller == "joint":
        return mlp.forward(M, env.joint.activation, mean, std, obs, jnp)
    return policy.act(M, obs, mean, std, offset, env.ctrl, jnp, gait.lateral_command(s.gait, s.command, jnp))


def joint_command(env: Env, s: EnvState, action) -> gait.JointCommand:
    """The joint-level command of this step: the gait controller's for the action, the stand hold, or the
    joint controller's PD targets."""
    if env.controller == "joint":
        return joint_space.command(action, jnp.asarray(_q_nominal()), env.joint, jnp)
    if env.controller == "stand":
        return gait.JointCommand(*(jnp.asarray(a) for a in gait.stand_command(indices(), StandConfig())))
    return gait.joint_command(s.gait, s.robot, action, env.ctrl, jnp)


def fallen(env: Env, height, rpy, pos, command, xp):
    """Termination by a fall: pelvis too low above the terrain, torso tilted, or (an addition of ours,
    EnvConfig.max_backward) too far behind the start along the commanded heading."""
    c = env.env
    fell = (height < c.fall_height) | (xp.abs(rpy[0]) > c.max_tilt) | (xp.abs(rpy[1]) > c.max_tilt)
    heading = xp.stack([xp.cos(command[2]), xp.sin(command[2])])
    return fell | (xp.dot(pos[0:2], heading) < -c.max_backward)  # episodes start at the origin


def step(env: Env, mx, s: EnvState, action) -> EnvState:
    """One control step: the action drives the gait controller for n_sub simulation steps (pushes
    applied); then the next observation, reward and termination. A finished episode stays finished
    (reward 0)."""
    ix = indices()
    jc = joint_command(env, s, action)
    t0 = s.t * env.ctrl.control_dt
    if env.ground == "boxes":  # the boxes under the feet for this step's simulation (ground.py)
        mx = ground.window_model(mx, s.terrain, ground.feet_x(mx, s.data), env.terrain_cfg)
    d, work_abs, work_pos, pose = rollout.simulate_mjx(mx, s.data, jc, ix, env.ctrl, env.n_sub, s.pushes, t0, s.robot.rpy[2],
                                                       env.timestep, strength=s.dyn.strength, delay=s.dyn.delay_steps,
                                                       jc_prev=s.jc_prev, motors=(s.dyn.torque_speed, s.dyn.toe_coupling))
    nan = ~(jnp.all(jnp.isfinite(d.qpos)) & jnp.all(jnp.isfinite(d.qvel)))
    meas = state.measurement_from_mjx(ix, d)
    robot = state.from_measurement(meas, jnp, pose)
    key, k_cmd = jax.random.split(s.key)
    command = jnp.where(s.in_place, s.command, _next_command(env, s.command, s.t + 1, k_cmd, s.command_rate, s.command_goal))
    gs, obs = gait.observe(s.gait, robot, command, env.ctrl, jnp)
    if env.controller == "joint":
        obs = _joint_obs(env, robot, command, s.t + 1, jc)
    pos = d.qpos[0:3]
    height = pos[2] - _terrain_height(env, s.terrain, pos)
    fell = fallen(env, height, robot.rpy, pos, command, jnp)
    r = reward(env, robot, command, pos - s.data.qpos[0:3], height - env.nominal_height, gs.vel)
    alive = ~s.done
    done = s.done | fell | nan | (s.t + 1 >= env.n_control)
    r = jnp.where(alive & ~nan, r, 0.0)
    # keep finite numbers in the carried state: a NaN episode is frozen at its last finite state
    d, robot, gs, obs, meas, pose = jax.tree_util.tree_map(
        lambda new, old: jnp.where(nan, old, new), (d, robot, gs, obs, meas, pose), (s.data, s.robot, s.gait, s.obs, s.meas, s.pose)
    )
    work = jnp.where(nan, 0.0, jnp.stack([work_abs, work_pos]))
    return EnvState(d, gs, robot, obs, command, s.terrain, key, s.t + 1, r, done, s.nan | (nan & alive),
                    s.fell | ((fell | nan) & alive), s.command_rate, s.pushes, work, meas, pose, s.dyn, jc,
                    s.command_goal, s.in_place)


class StepLog(NamedTuple):
    """Per control step (episode(..., log=True)), for figures, phase portraits and tests."""

    pos: object  # (3,) pelvis position (world)
    height: object  # () pelvis height above the terrain under it
    rpy: object  # (3,) torso roll, pitch, yaw
    command: object  # (3,) v_x^d, v_y^d, phi^d
    action: object  # (5,) the policy's action (left-equivalent) taken at this step (joint controller: (12,))
    q: object  # (2, 6) actuated joints (model.ACTUATED), after the step
    qd: object  # (2, 6) their velocities
    contact: object  # (2,) estimated contact (spring deflection)
    touch: object  # (2,) true foot normal force from the touch sensors (N)
    swing: object  # () which leg swings
    force: object  # (3,) push on the torso at the start of the step (world, N)
    live: object  # () the step counts (metrics.py)
    nan: object  # () simulator state is not finite


class EpisodeStats(NamedTuple):
    """What one episode returns: the ARS rollout's needs (return, length, NaN, observation sums) and the
    evaluation's (metrics.Acc); sums over live control steps."""

    ret: object  # () return
    length: object  # () control steps begun alive
    nan: object  # () bool
    obs_sum: object  # (12,)
    obs_sumsq: object  # (12,)
    obs_count: object  # ()
    metrics: metrics.Acc  # Section V's metrics (metrics.py)


def episode(env: Env, mx, M, mean, std, offset, key, ter, command=None, command_rate=None, pushes=None, log: bool = False,
            dyn=None, command_goal=None, in_place=None):
    """One episode of the linear policy pi(s) = M s (normalised), or of the joint controller's MLP (`act`),
    pure and scan-compiled: the one MJX episode loop, for training (make_rollout_fn, brax_env's trainers
    step the same env.step) and evaluation (evaluation.py). Returns EpisodeStats,
    and with `log` (static) also the StepLog of every control step (leading axis time). dyn: the
    episode's randomize.Dynamics (None: the model as it is); the policy then sees noisy observations
    (the normaliser's statistics are of what it sees); in_place: reset's."""
    ix = indices()
    if dyn is not None:
        mx = randomize.apply(mx, dyn)

    def body(carry, _):
        s, acc = carry
        live = ~s.done
        obs = s.obs
        if dyn is not None and env.controller != "joint":  # (the noise is defined on the walk observation)
            obs = obs + dyn.obs_noise * jax.random.normal(jax.random.fold_in(s.key, OBS_NOISE_STREAM), obs.shape)
        a = act(env, s, M, obs, mean, std, offset)
        w = live.astype(jnp.float32)
        s2 = step(env, mx, s, a)
        pos = s2.data.qpos[0:3]
        height = pos[2] - _terrain_height(env, s2.terrain, pos)
        along = jnp.dot(pos[0:2] - s0.data.qpos[0:2], _heading(s2.command))
        counts = live & ~s2.fell
        m = metrics.update(
            acc[3], counts, s2.fell, rpy=s2.robot.rpy, heading_err=gait.heading_error(s2.command, s2.robot.rpy[2], jnp),
            height_err=height - env.nominal_height, along=along,
            vel=s2.gait.vel[0:2], vel_err=jnp.linalg.norm(s2.command[0:2] - s2.gait.vel[0:2]), work_abs=s2.work[0], work_pos=s2.work[1],
            cfg=env.eval_cfg, xp=jnp, settled=jnp.all(s2.command[0:2] == s.command[0:2]))
        acc = (acc[0] + w * obs, acc[1] + w * obs**2, acc[2] + w, m)
        out = s2.reward
        if log:
            d = s2.data
            force = disturbance.force(s.pushes, s.t * env.ctrl.control_dt, s.robot.rpy[2], jnp)  # at the step's start
            out = (out, StepLog(pos=pos, height=height, rpy=s2.robot.rpy,
                                command=s2.command, action=a, q=d.qpos[ix.act_qpos], qd=d.qvel[ix.act_qvel],
                                contact=s2.gait.contact, touch=d.sensordata[ix.touch_adr], swing=s2.gait.swing,
                                force=force, live=counts, nan=s2.nan))
        return (s2, acc), out

    s0 = reset(env, mx, key, ter, command, command_rate, pushes, dyn, command_goal, in_place)
    zeros, zero = jnp.zeros(env.obs_dim), jnp.asarray(0.0)
    (s, acc), out = jax.lax.scan(body, (s0, (zeros, zeros, zero, metrics.init(jnp))), None, length=env.n_control)
    rewards, logs = out if log else (out, None)
    obs_sum, obs_sumsq, live_steps, m = acc
    stats = EpisodeStats(rewards.sum(), live_steps, s.nan, obs_sum, obs_sumsq, live_steps, m)
    return (stats, logs) if log else stats


def make_rollout_fn(env: Env, offset):
    """The ARS rollout function: P policies, member p and p + P/2 share terrain and initial state
    (paired antithetic rollouts), every member its own terrain drawn from the task's distribution."""
    mx = put_mjx(env.mj_model())
    offset = jnp.asarray(offset)
    rnd = env.randomization
    share = env.env.command_in_place_share if env.task == "command" else 0.0

    def rollout_fn(M_batch, mean, std, bias, key):
        P = M_batch.shape[0]
        member_offset = policy.offset_with_bias(offset, jnp.asarray(env.ctrl.action_scale), bias)
        half = P // 2
        k_ter, k_ep = jax.random.split(key)
        ters = terrain.sample(k_ter, terrain.training_distribution(env.task, env.terrain_set), half, env.terrain_cfg)
        ters = jax.tree_util.tree_map(lambda x: jnp.concatenate([x, x]), ters)
        keys = jax.random.split(k_ep, half)
        keys = jnp.concatenate([keys, keys])
        # the command task's in-place share: every antithetic pair its own draw (all False at share 0)
        in_place = jax.random.uniform(jax.random.fold_in(key, IN_PLACE_STREAM), (half,)) < share
        in_place = jnp.concatenate([in_place, in_place])
        mx_b, axes = ground.batch(mx, ters, env.ground, env.terrain_cfg)
        if rnd.enabled:  # every pair of antithetic members its own dynamics and push (randomize.py)
            dyn, pushes = randomize.draw(jax.random.fold_in(key, DYNAMICS_STREAM), half, rnd, mx.nbody, mx.nv, OBS_SCALE_PRIOR)
            dyn, pushes = jax.tree_util.tree_map(lambda x: jnp.concatenate([x, x]), (dyn, pushes))
            one = lambda m, M, k, t, ip, dy, pu: episode(env, m, M, mean, std, member_offset, k, t, pushes=pu, dyn=dy,  # noqa: E731
                                                         in_place=ip)
            st = jax.vmap(one, in_axes=(axes, 0, 0, 0, 0, 0, 0))(mx_b, M_batch, keys, ters, in_place, dyn, pushes)
        else:
            run = jax.vmap(lambda m, M, k, t, ip: episode(env, m, M, mean, std, member_offset, k, t, in_place=ip),
                           in_axes=(axes, 0, 0, 0, 0))
            st = run(mx_b, M_batch, keys, ters, in_place)
        return ars.RolloutResult(
            returns=st.ret, lengths=st.length, nan=st.nan, obs_sum=st.obs_sum, obs_sumsq=st.obs_sumsq, obs_count=st.obs_count
        )

    return rollout_fn


# Prior of the ARS running normaliser (ars.init): the typical spread of each observation while walking
# (rad, rad/s, m/s), and its mean where it is far from 0 (v_x^d: the terrain tasks' constant target; for
# the command task, whose commands wander over command_vx_range, its middle). ars.init starts the policy's
# bias at M0 @ mean, so the first iteration runs exactly the hand-tuned policy, and later moves of the
# running statistics leave the policy as it is (ars.py, step 6).
OBS_SCALE_PRIOR = np.array([0.03, 0.02, 0.05, 0.3, 0.2, 0.35, 0.08, 0.08, 0.2, 0.25, 0.25, 0.2], np.float32)


def obs_mean_prior(task: str, env_cfg: EnvConfig) -> np.ndarray:
    mean = np.zeros(policy.OBS_DIM, np.float32)
    v = np.mean(env_cfg.command_vx_range) if task == "command" else env_cfg.terrain_speed
    mean[policy.OBS_NAMES.index("v_x_d")] = v
    return mean


NORMALIZER_PRIOR_COUNT = 2.0e6  # about two iterations of the full preset


def export_fields(env: Env, offset) -> dict:
    """The controller constants an exported policy carries (export.controller_fields)."""
    return export.controller_fields(env.ctrl, offset)


def make_task(task: str, preset: str = "full", episode_seconds: float | None = None, ground: str = "",
              randomization: RandomizationConfig = RandomizationConfig(), terrain_set: str = "paper",
              command_step: float | None = None, in_place_share: float | None = None,
              progress_cap_speed: float | None = None):
    """(rollout_fn, M0, mask, extra_info) of a training task for the ARS trainer (train.py).
    episode_seconds: None takes the preset's, else EnvConfig's; ground: model.GROUNDS, "" the task's;
    randomization: the dynamics randomisation of the rollouts (randomize.py; off by default);
    terrain_set: terrain.TERRAIN_SETS, the paper's training terrains or our wider ones;
    command_step: the command task's bound on a change of v_x^d (m/s; the first one from rest included),
    None EnvConfig.command_dvx: 0.5 lets training see the step from standing to the range's top;
    in_place_share: the command task's share of rollouts walking in place all episode (None:
    EnvConfig.command_in_place_share, 0); progress_cap_speed: the terrain tasks' speed above which progress
    earns no more reward (m/s; None: EnvConfig.progress_cap_speed, 0.4, twice their 0.2 m/s command)."""
    policy.check_task(task)
    if preset not in PRESETS:
        raise ValueError(f"unknown preset {preset!r}; expected one of {', '.join(sorted(PRESETS))}")
    env_cfg = EnvConfig()
    if episode_seconds is None:
        episode_seconds = PRESETS[preset].get("episode_seconds", env_cfg.episode_seconds)
    if not episode_seconds > 0:
        raise ValueError(f"episode_seconds must be > 0, got {episode_seconds}")
    env_cfg = dataclasses.replace(env_cfg, episode_seconds=episode_seconds)
    if command_step is not None:
        if task != "command":
            raise ValueError(f"command_step bounds the command task's changes of v_x^d; the {task} task has none")
        if not (math.isfinite(command_step) and command_step > 0):
            raise ValueError(f"command_step must be a finite speed > 0 m/s, got {command_step}")
        env_cfg = dataclasses.replace(env_cfg, command_dvx=float(command_step))
    if in_place_share is not None:
        if task != "command":
            raise ValueError(f"in_place_share is a share of the command task's rollouts; the {task} task has no commands")
        if not 0.0 <= in_place_share <= 1.0:
            raise ValueError(f"in_place_share must be a share in [0, 1], got {in_place_share}")
        env_cfg = dataclasses.replace(env_cfg, command_in_place_share=float(in_place_share))
    if progress_cap_speed is not None:
        if task == "command":
            raise ValueError("progress_cap_speed caps the terrain tasks' progress reward; the command task's reward "
                             "tracks its commanded velocity instead")
        if not (math.isfinite(progress_cap_speed) and progress_cap_speed > 0):
            raise ValueError(f"progress_cap_speed must be a finite speed > 0 m/s, got {progress_cap_speed}")
        env_cfg = dataclasses.replace(env_cfg, progress_cap_speed=float(progress_cap_speed))
    env = Env(task, env=env_cfg, ground=ground, randomization=randomization, terrain_set=terrain_set)
    if env.ground == "flat" and task != "command":
        raise ValueError(f"the {task} task's terrains need a ground that carries them (hfield or boxes), not a plane")
    M0 = policy.hand_tuned(task, env.ctrl)
    mean0 = obs_mean_prior(task, env_cfg)
    offset = policy.action_offset(task, env.ctrl, env_cfg.terrain_speed)  # ars.init's bias M0 @ mean0 comes on top
    extra_info = {
        "model_sha256": model_sha256(),
        "export_fields": export_fields(env, offset),
        "episode_seconds": env_cfg.episode_seconds,
        "step_seconds": env.ctrl.control_dt,
        "normalizer_prior": {"count": NORMALIZER_PRIOR_COUNT, "mean": mean0, "std": OBS_SCALE_PRIOR},
        "config": {"control": env.ctrl, "env": env_cfg, "terrain": env.terrain_cfg, "ground": env.ground,
                   "randomization": env.randomization,
                   # only where not the paper's (the records of earlier runs, without the key, still resume)
                   **({"terrain_set": terrain_set} if terrain_set != "paper" else {})},
    }
    return make_rollout_fn(env, offset), M0, policy.mask(task), extra_info
