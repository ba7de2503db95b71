"""The controller bound to the two simulators: batched MJX episodes and native MuJoCo episodes.

One control step = `n_sub` simulation steps: contact logic, policy, trajectory and IK at the control
rate, joint PD plus torso regulation at the simulation rate. The MJX path is one `jit`-compiled
`lax.scan`; the native path runs the very same functions over NumPy in a Python loop.

A controller is `fn(gs, robot, walker, xp) -> (gs, JointCommand)`: `walking` (the gait controller
with a linear policy) or `standing` (joint PD hold), so that stand and walk share every other line.
"""

from __future__ import annotations

from typing import Callable, NamedTuple

import mujoco
import numpy as np

from mjx_digit import gait, state
from mjx_digit.config import ControlConfig, StandConfig
from mjx_digit.model import Indices


class Walker(NamedTuple):
    """What the gait controller needs besides the robot state: the linear policy and the command."""

    M: object  # (5, 12)
    mean: object  # (12,)
    std: object  # (12,)
    offset: object  # (5,)
    command: object  # (3,) v_x^d, v_y^d, phi^d


class StepLog(NamedTuple):
    """Per control step, for evaluation and tests."""

    pos: object  # (3,) pelvis position (world)
    rpy: object  # (3,) torso roll, pitch, yaw
    contact: object  # (2,) estimated contact (spring deflection)
    touch: object  # (2,) true foot normal force from the touch sensors (N)
    swing: object  # () which leg swings
    nan: object  # () simulator state is not finite


Controller = Callable


def walking(cfg: ControlConfig) -> Controller:
    def controller(gs, robot, walker, xp):
        gs, jc, _ = gait.control_step(
            gs, robot, walker.command, walker.M, walker.mean, walker.std, walker.offset, cfg, xp
        )
        return gs, jc

    return controller


def standing(ix: Indices, cfg: StandConfig) -> Controller:
    jc = gait.stand_command(ix, cfg)

    def controller(gs, robot, walker, xp):
        return gs, gait.JointCommand(*(xp.asarray(a) for a in jc))

    return controller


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


def _log(qpos, sensordata, robot, gs, ix, xp) -> StepLog:
    return StepLog(
        pos=qpos[0:3],
        rpy=robot.rpy,
        contact=gs.contact,
        touch=sensordata[ix.touch_adr],
        swing=gs.swing,
        nan=~xp.all(xp.isfinite(qpos)),
    )


def simulate_mjx(mx, d, jc, ix: Indices, cfg: ControlConfig, n_sub: int):
    """n_sub simulation steps of MJX under the joint command `jc` (PD + torso regulation each step)."""
    import jax
    import jax.numpy as jnp
    from mujoco import mjx

    limit = jnp.asarray(ix.ctrl_limit)

    def sub(d, _):
        u = gait.joint_torques(jc, d.qpos[ix.act_qpos], d.qvel[ix.act_qvel], d.qpos[3:7], d.qvel[3:6], limit, cfg, jnp)
        return mjx.step(mx, d.replace(ctrl=jnp.zeros(ix.nu).at[ix.actuator].set(u))), None

    return jax.lax.scan(sub, d, None, length=n_sub)[0]


def mjx_init(mx, ix: Indices, qpos0):
    """mjx.Data at qpos0 at rest, with its kinematics (positions, frames) computed."""
    from mujoco import mjx

    return mjx.kinematics(mx, mjx.make_data(mx).replace(qpos=qpos0))


def mjx_episode_fn(ix: Indices, cfg: ControlConfig, controller: Controller, n_control: int, timestep: float):
    """f(mx, qpos0, walker) -> StepLog of n_control steps (leading axis time): one MJX episode, pure.
    Wrap in jax.jit(jax.vmap(...)) to run a batch (mx batched too where each member has its terrain)."""
    import jax
    import jax.numpy as jnp

    n_sub = n_substeps(timestep, cfg)

    def episode(mx, qpos0, walker):
        def control(carry, _):
            d, gs = carry
            robot = state.from_mjx(ix, d)
            gs, jc = controller(gs, robot, walker, jnp)
            d = simulate_mjx(mx, d, jc, ix, cfg, n_sub)
            return (d, gs), _log(d.qpos, d.sensordata, robot, gs, ix, jnp)

        d = mjx_init(mx, ix, qpos0)
        gs = gait.init_gait(state.from_mjx(ix, d), jnp)
        return jax.lax.scan(control, (d, gs), None, length=n_control)[1]

    return episode


def mujoco_episode(m: mujoco.MjModel, ix: Indices, cfg: ControlConfig, controller: Controller, n_control: int, qpos0, walker,
                   on_step: Callable | None = None) -> StepLog:
    """The same episode in native MuJoCo (float64, NumPy), through the thin MjData adapter.
    `on_step(data)` is called after every control step (e.g. to render a frame)."""
    n_sub = n_substeps(m.opt.timestep, cfg)
    d = mujoco.MjData(m)
    d.qpos[:] = qpos0
    mujoco.mj_forward(m, d)
    gs = gait.init_gait(state.from_mujoco(ix, d), np)
    walker = Walker(*(np.asarray(a, np.float64) for a in walker)) if isinstance(walker, Walker) else walker
    logs = []
    for _ in range(n_control):
        robot = state.from_mujoco(ix, d)
        gs, jc = controller(gs, robot, walker, np)
        for _ in range(n_sub):
            u = gait.joint_torques(jc, d.qpos[ix.act_qpos], d.qvel[ix.act_qvel], d.qpos[3:7], d.qvel[3:6], ix.ctrl_limit, cfg, np)
            d.ctrl[ix.actuator] = u
            mujoco.mj_step(m, d)
        log = _log(d.qpos.copy(), d.sensordata.copy(), robot, gs, ix, np)
        # native MuJoCo resets the state itself when the acceleration blows up: count that as NaN too
        logs.append(log._replace(nan=log.nan | (d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0)))
        if on_step is not None:
            on_step(d)
        if logs[-1].nan:
            break
    return StepLog(*(np.stack(x) for x in zip(*logs)))
