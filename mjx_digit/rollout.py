"""The controller bound to the two simulators: the simulation-rate loop in MJX, and native MuJoCo episodes.

One control step = `n_sub` simulation steps: contact logic, policy, trajectory and IK at the control
rate, joint PD plus torso regulation at the simulation rate. The MJX episode is `env.episode` (one
`jit`-compiled `lax.scan`, training and evaluation alike), built on `simulate_mjx` here; `native_episode`
runs the robot's controller (deploy.Controller: the very steps of `env.step` over NumPy, float64) in a
Python loop on a native `mujoco.MjData`, through the adapter state.measurement_from_mujoco, with the same
terminations, pushes and metrics (metrics.py).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Callable, NamedTuple

import mujoco
import numpy as np

from mjx_digit import actuator, disturbance, gait, ground, metrics, policy, state, terrain
from mjx_digit.config import ControlConfig, DeployConfig, StandConfig
from mjx_digit.model import Indices, indices

if TYPE_CHECKING:
    from mjx_digit.env import Env


class Walker(NamedTuple):
    """The linear policy as the gait controller uses it (a = offset + scale * M (s - mean) / std); for the
    joint controller (joint_space.py) its MLP: M its layers ((W, b), ...), mean/std its normaliser."""

    M: object  # (5, 12)
    mean: object  # (12,)
    std: object  # (12,)
    offset: object  # (5,)


def n_substeps(timestep: float, cfg: ControlConfig) -> int:
    n = round(cfg.control_dt / timestep)
    if n < 1 or abs(n * timestep - cfg.control_dt) > 1e-9:
        raise ValueError(f"control_dt {cfg.control_dt} is not a multiple of the timestep {timestep}")
    return n


def perturbed_stand(ix: Indices, noise, xp):
    """The stand keyframe with `noise` (2, 6) added to the actuated joints; the tarsus follows the knee
    (achilles coupling) so that the equality constraint holds at the start."""
    S = np.zeros((ix.nq, 12), np.float32)  # scatter of the 12 actuated-joint offsets into qpos
    for k, (s, j) in enumerate(np.ndindex(2, 6)):
        S[ix.act_qpos[s, j], k] += 1.0
        if j == 3:  # knee: the tarsus moves by -d knee
            S[ix.leg_qpos[s, 5], k] -= 1.0
    return xp.asarray(ix.stand_qpos, dtype=xp.float32) + xp.asarray(S) @ xp.reshape(noise, (12,))


def simulate_mjx(mx, d, jc, ix: Indices, cfg: ControlConfig, n_sub: int, pushes, t0, yaw, timestep: float,
                 strength=None, delay=None, jc_prev=None, motors=None):
    """n_sub simulation steps of MJX under the joint command `jc` (PD + torso regulation each step), the
    pushes (disturbance.py) active from time t0 (s) on the torso, pointing from heading `yaw`.
    Returns (data, work_abs, work_pos, pose): the leg motors' work over the steps (J, metrics.power) and
    the Measurement at the start of the last step, ControlConfig.pose_lag old (pose_lag_steps).
    Dynamics randomisation (randomize.py): `strength` (2, 6) scales the motors' torques; with `jc_prev`,
    the first `delay` steps still apply that previous command (a command delay); `motors` = (torque_speed,
    toe_coupling) flags of actuator.apply (the robot's motor limits)."""
    import jax
    import jax.numpy as jnp

    limit = jnp.asarray(ix.ctrl_limit)
    if pose_lag_steps(timestep, cfg) != 1:  # the scan below keeps the measurement of one step back
        raise ValueError(f"pose_lag {cfg.pose_lag} s must be one simulation step ({timestep} s)")

    def sub(carry, i):
        (d, w_abs, w_pos), _ = carry
        pose = state.measurement_from_mjx(ix, d)
        qd = d.qvel[ix.act_qvel]
        now = jc if jc_prev is None else jax.tree_util.tree_map(lambda new, old: jnp.where(i >= delay, new, old), jc, jc_prev)
        u = gait.joint_torques(now, d.qpos[ix.act_qpos], qd, d.qpos[3:7], d.qvel[3:6], limit, cfg, jnp)
        if motors is not None:
            u = actuator.apply(u, qd, motors[0], motors[1], jnp)
        if strength is not None:
            u = u * strength  # the motors' torque: the commanded one times their strength
        p_abs, p_pos = metrics.power(u, qd, jnp)
        f = disturbance.force(pushes, t0 + i * timestep, yaw, jnp)
        xfrc = d.xfrc_applied.at[ix.torso_body, 0:3].set(f) if pushes.shape[0] else d.xfrc_applied
        d = mjx_step(mx, d.replace(ctrl=jnp.zeros(ix.nu).at[ix.actuator].set(u), xfrc_applied=xfrc))
        return ((d, w_abs + p_abs * timestep, w_pos + p_pos * timestep), pose), None

    zero = jnp.asarray(0.0)
    (d, w_abs, w_pos), pose = jax.lax.scan(sub, ((d, zero, zero), state.measurement_from_mjx(ix, d)), jnp.arange(n_sub))[0]
    return d, w_abs, w_pos, pose


def pose_lag_steps(timestep: float, cfg: ControlConfig) -> int:
    """Simulation steps of ControlConfig.pose_lag, a whole number >= 1 (else ValueError). MJX's episode
    implements one (the measurement at the start of a control step's last simulation step); the native one
    any, the robot's controller keeping the pose of that many torques() calls ago (deploy.py)."""
    n = round(cfg.pose_lag / timestep)
    if n < 1 or abs(n * timestep - cfg.pose_lag) > 1e-9:
        raise ValueError(f"pose_lag {cfg.pose_lag} s is not a whole number of simulation steps ({timestep} s)")
    return n


def mjx_step(mx, d):
    from mjx_digit.model import mjx

    return mjx().step(mx, d)


def mjx_init(mx, ix: Indices, qpos0):
    """mjx.Data at qpos0 at rest, with its kinematics (positions, frames) computed."""
    from mjx_digit.model import mjx

    m = mjx()
    return m.kinematics(mx, m.make_data(mx).replace(qpos=qpos0))


def native_episode(m: mujoco.MjModel, env: "Env", walker: Walker, qpos0, ter: terrain.Terrain, command,
                   command_rate=(0.0, 0.0, 0.0), pushes=None, log: bool = False, stop_on_fall: bool = True,
                   on_step: Callable | None = None, dyn=None, command_goal=None, robot_limits: bool = False):
    """One episode of `env` (its controller, terminations and metrics) in native MuJoCo, the controller
    being the robot's (deploy.Controller) fed through the adapter state.measurement_from_mujoco: the same
    steps as env.step, over NumPy (float64). Commands are not clipped to the policy's trained range (an
    evaluation may probe beyond it; on the robot the controller clips). `m` must carry the terrain `ter`
    (terrain.set_native_hfield) or be the flat model.
    Returns (metrics.Acc, list of per-step env.StepLog or None). `on_step(data)` is called after every
    control step (e.g. to render a frame); with `stop_on_fall` the episode ends at a fall (its metrics
    cannot change any more), else it simulates on to the end (videos; the controller damps after a fall).
    dyn: a randomize.Dynamics whose model part `m` carries already (randomize.apply_native); its motor
    strength, command delay and observation noise act here as in env.step and env.episode (the noise drawn
    from NumPy's generator seeded by qpos0, so not the MJX episode's draws). command_goal: (3,) where each
    component's command_rate stops (None: never), as env.reset's. robot_limits: the controller clips the
    command to the trained range and limits its rate as on the robot (deploy.Controller's clip_commands;
    off by default: evaluations probe beyond the range, and MJX has neither)."""
    from mjx_digit.deploy import Controller
    from mjx_digit.env import StepLog, fallen, ramp_command, unbounded_goal

    ix = indices()
    cfg = env.ctrl
    n_sub = n_substeps(m.opt.timestep, cfg)
    dt = float(m.opt.timestep)
    pose_lag_steps(dt, cfg)  # any whole number of steps: deploy.Controller keeps that many torques() calls
    deploy_cfg = dataclasses.replace(DeployConfig(), motor_dt=dt)
    if env.controller == "joint":  # the baseline's joint-space MLP (walker.M: its layers)
        from mjx_digit import joint_space
        from mjx_digit.deploy_joint import JointController
        ctl = JointController(walker.M, walker.mean, walker.std, joint_space.nominal_q(ix.stand_qpos, ix.act_qpos), env.joint,
                              cfg, env.task, clip_commands=robot_limits, env_cfg=env.env, deploy_cfg=deploy_cfg)
    else:
        ctl = Controller(*walker, cfg, env.task, clip_commands=robot_limits, env_cfg=env.env, deploy_cfg=deploy_cfg)
    command = np.asarray(command, np.float64)
    rate = np.asarray(command_rate, np.float64)
    goal = unbounded_goal(rate, np) if command_goal is None else np.asarray(command_goal, np.float64)  # env.reset's
    pushes = np.zeros((0, 4)) if pushes is None else np.asarray(pushes, np.float64).reshape(-1, 4)
    pushes = pushes[pushes[:, 0] != 0]  # the padding rows (and any push of 0 N) push nothing
    # the stand baseline: the joint PD hold instead of the gait's command (the controller still observes)
    stand = gait.stand_command(ix, StandConfig()) if env.controller == "stand" else None
    ter = terrain.Terrain(np.asarray(ter.family), np.asarray(ter.params, np.float64))

    strength = None if dyn is None else np.asarray(dyn.strength, np.float64)
    motors = None if dyn is None else (float(dyn.torque_speed), float(dyn.toe_coupling))
    delay = 0 if dyn is None else int(dyn.delay_steps)
    noise = None if dyn is None or not np.any(np.asarray(dyn.obs_noise)) else np.asarray(dyn.obs_noise, np.float64)
    rng = np.random.default_rng(np.frombuffer(np.asarray(qpos0, np.float64).tobytes(), np.uint32)) if noise is not None else None
    hold = gait.JointCommand(*(np.asarray(x, np.float64) for x in gait.stand_command(ix, StandConfig())))
    # the window of boxes under the feet moves every control step (ground.py)
    boxes = ground.NativeWindow(m, ter, env.terrain_cfg) if env.ground == "boxes" else None
    if boxes is not None:
        boxes.set(ground.start_foot_x())
    d = mujoco.MjData(m)
    d.qpos[:] = qpos0
    mujoco.mj_forward(m, d)
    start = d.qpos[0:2].copy()
    ctl.observe(state.measurement_from_mujoco(ix, d), command)
    robot = ctl.robot
    acc = metrics.init(np)
    fell = False
    logs = [] if log else None
    for t in range(env.n_control):
        if noise is not None:  # what the policy sees: noisy observations (env.episode)
            ctl.obs = ctl.obs + noise * rng.standard_normal(ctl.obs.shape)
        jc_prev = ctl._jc if ctl._jc is not None else hold
        ctl.motor_command()  # policy, trajectory, IK: the command torques() applies this step
        jc_new = ctl._jc
        a = ctl.action
        work_abs = work_pos = 0.0
        force0 = disturbance.force(pushes, t * cfg.control_dt, robot.rpy[2], np) if log else None
        if boxes is not None:
            boxes.set(boxes.feet_x(d))
        for i in range(n_sub):
            meas = state.measurement_from_mujoco(ix, d)
            if jc_new is not None:  # a command delay: the motors still hold the previous command (env.step)
                ctl._jc = jc_prev if i < delay else jc_new
            u = ctl.torques(meas)
            if stand is not None:
                u = gait.joint_torques(stand, meas.motor_q, meas.motor_qd, meas.quat, meas.gyro, ix.ctrl_limit, cfg, np)
            if motors is not None and (motors[0] or motors[1]):
                u = actuator.apply(u, meas.motor_qd, motors[0], motors[1], np)
            if strength is not None:
                u = u * strength
            p_abs, p_pos = metrics.power(u, meas.motor_qd, np)
            work_abs, work_pos = work_abs + p_abs * dt, work_pos + p_pos * dt
            if len(pushes):
                d.xfrc_applied[ix.torso_body, 0:3] = disturbance.force(pushes, t * cfg.control_dt + i * dt, robot.rpy[2], np)
            d.ctrl[ix.actuator] = u
            mujoco.mj_step(m, d)
        if jc_new is not None:
            ctl._jc = jc_new  # the next step's previous command
        # native MuJoCo resets the state itself when the acceleration blows up: count that as NaN too
        nan = not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))) or \
            d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0
        command_before, command = command, ramp_command(command, rate, goal, cfg.control_dt, np)
        ctl.observe(state.measurement_from_mujoco(ix, d), command)
        robot = ctl.robot if not ctl.fault else state.from_mujoco(ix, d)  # a fault freezes the controller's
        gs = ctl.gait
        pos = d.qpos[0:3].copy()
        height = pos[2] - float(terrain.height(ter, pos[0], pos[1], np))
        was_alive = not fell
        fell = fell or bool(nan) or bool(fallen(env, height, robot.rpy, pos, command, np))
        live = was_alive and not fell
        heading = np.array([np.cos(command[2]), np.sin(command[2])])
        acc = metrics.update(
            acc, live, fell, rpy=robot.rpy, heading_err=gait.heading_error(command, robot.rpy[2], np),
            height_err=height - env.nominal_height, along=float(np.dot(pos[0:2] - start, heading)),
            vel=gs.vel[0:2], vel_err=float(np.linalg.norm(command[0:2] - gs.vel[0:2])), work_abs=work_abs if not nan else 0.0,
            work_pos=work_pos if not nan else 0.0, cfg=env.eval_cfg, xp=np,
            settled=bool(np.all(command[0:2] == command_before[0:2])))
        if log:
            logs.append(StepLog(pos=pos, height=height, rpy=robot.rpy, command=command.copy(),
                                action=a if a is not None else np.zeros(env.action_dim),
                                q=d.qpos[ix.act_qpos].copy(), qd=d.qvel[ix.act_qvel].copy(), contact=gs.contact,
                                touch=d.sensordata[ix.touch_adr].copy(), swing=gs.swing, force=force0, live=live, nan=nan))
        if on_step is not None:
            on_step(d)
        if nan or (fell and stop_on_fall):
            break
    return acc, logs
