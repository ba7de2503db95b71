"""The gait controller of Section III-C: phase, swing/stance switching, ankle and torso regulation, PD.

`control_step` runs at the control rate (ControlConfig.control_dt): contact detection, support-plane
estimate, the linear policy, the swing trajectory and IK, giving a `JointCommand`. `joint_torques` runs
at the simulation rate: joint PD on that command plus the stance leg's torso regulation. Everything is
written over an array namespace `xp` with no Python control flow on values, so the same functions run
under `jax.jit`/`vmap` and in NumPy on the robot's computer.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from mjx_digit import estimation, kinematics, policy, trajectory
from mjx_digit.config import SIDE_SIGN, ControlConfig, StandConfig, by_identity
from mjx_digit.state import RobotState

if TYPE_CHECKING:  # the controller needs no model (the robot has no MuJoCo); only stand_command takes one
    from mjx_digit.model import Indices


class GaitState(NamedTuple):
    tau: object  # () phase in [0, 1) of the current step
    swing: object  # () int32: 0 left leg swings, 1 right leg swings
    contact: object  # (2,) bool, estimated contact of each foot
    plane: object  # (2,) support-plane roll gamma, pitch alpha, latched at the last step
    plane_acc: object  # (2,) running estimate from the current stance foot
    start: object  # (3,) lift-off point of the swing toe (left-equivalent)
    vel: object  # (3,) filtered torso velocity in the heading frame
    time: object  # () s since the start of walking (control steps times control_dt; startup_offset)
    climb: object  # () m, the climbing estimate (estimation.track_climb; ControlConfig.climb_lead)


class JointCommand(NamedTuple):
    q_target: object  # (2, 6) joint targets, model.ACTUATED order
    kp: object  # (2, 6)
    kd: object  # (2, 6)
    stance: object  # (2,) 1.0 on the leg whose hip roll/pitch carry the torso regulation


def _side(swing, xp):
    """+1 if the left leg swings, -1 if the right one does (a Python float for a concrete NumPy swing)."""
    if isinstance(swing, _CONCRETE):
        return 1.0 if int(swing) == 0 else -1.0
    return xp.where(swing == 0, 1.0, -1.0)


_CONCRETE = (np.ndarray, np.integer, int)


def _pick(rows, i):
    """rows[i] for a traced or concrete i in {0, 1}, without gather on a side index (a concrete NumPy i,
    on the robot, indexes: the same value, without three array operations)."""
    if isinstance(i, _CONCRETE):
        return rows[int(i)]
    return rows[0] * (1 - i) + rows[1] * i


def _by_leg(swing, a, b, xp):
    """(2, ...) rows: `a` on the swing leg (swing: 0 left, 1 right), `b` on the other; a, b: arrays or
    lists of scalars (one xp.asarray of both on a concrete swing)."""
    if isinstance(swing, _CONCRETE):
        return xp.asarray([a, b] if int(swing) == 0 else [b, a])
    a, b = xp.stack(a), xp.stack(b)
    is_swing = xp.stack([swing == 0, swing == 1]).reshape((2,) + (1,) * xp.ndim(a))
    return xp.where(is_swing, a, b)


_MIRROR_Y = np.array([[1.0, 1.0, 1.0], [1.0, -1.0, 1.0]])  # trajectory.mirror's factors, by swing leg
_MIRROR_Y.setflags(write=False)
# A step ends when tau reaches 1 to within this: tau sums step_frequency * control_dt once per control step,
# and at 2.5 Hz (the stair task) fifty sums of 0.02 are 1.0000000000000004 in float64 (the robot side) but
# 0.99999964 in float32 (MJX), so a step that ran to its end lasted 50 control steps on the robot and 51 in
# training (tests/test_deploy_equivalence.py caught it once the higher stair swing let steps run to the end).
# 1e-4 is far above float32's rounding of such sums and far below any increment (0.016 at 2 Hz).
_PHASE_END_TOL = 1.0e-4


@by_identity
def _tables(cfg: ControlConfig):
    """Per swing leg (index 0: the left leg swings, 1: the right one), read-only: the joint gains kp, kd
    (2, 6) of both legs, the stance indicator (2,), and the observation's mirror (12,)."""
    sw_kp, st_kp, sw_kd, st_kd = (np.asarray(v, np.float64) for v in (cfg.swing_kp, cfg.stance_kp, cfg.swing_kd, cfg.stance_kd))
    out = {"kp": np.stack([np.stack([sw_kp, st_kp]), np.stack([st_kp, sw_kp])]),
           "kd": np.stack([np.stack([sw_kd, st_kd]), np.stack([st_kd, sw_kd])]),
           "stance": np.array([[0.0, 1.0], [1.0, 0.0]]),
           "mirror": np.stack([np.ones(policy.OBS_DIM), policy.MIRROR.astype(np.float64)])}  # +-1: exact in any float
    for a in out.values():
        a.setflags(write=False)
    return out


def init_gait(robot: RobotState, xp) -> GaitState:
    """Start of walking: both feet down, the left leg swings first."""
    swing = xp.asarray(0, dtype=xp.int32)
    return GaitState(
        tau=xp.asarray(0.0),
        swing=swing,
        contact=xp.asarray([True, True]),
        plane=xp.zeros(2),
        plane_acc=xp.zeros(2),
        start=robot.toe[0],
        vel=robot.vel,
        time=xp.asarray(0.0),
        climb=xp.asarray(0.0),
    )


def heading_error(command, yaw, xp):
    """e_phi = phi^d - phi, wrapped to (-pi, pi]."""
    return xp.arctan2(xp.sin(command[2] - yaw), xp.cos(command[2] - yaw))


def observation(robot: RobotState, gs: GaitState, command, xp):
    """The 12-dim state s_t of Section III-B (unmirrored). command = (v_x^d, v_y^d, phi^d)."""
    return xp.stack(
        [
            robot.rpy[0],
            robot.rpy[1],
            heading_error(command, robot.rpy[2], xp),
            robot.gyro[0],
            robot.gyro[1],
            robot.gyro[2],
            gs.plane[0],
            gs.plane[1],
            command[0] - gs.vel[0],
            command[1] - gs.vel[1],
            -gs.vel[2],
            command[0],
        ]
    )


def step_rate(climb, cfg: ControlConfig, xp):
    """The phase rate (Hz): cfg.step_frequency, going to cfg.climb_frequency as the climbing estimate `climb`
    goes through cfg.climb_rise (estimation.climb_ramp). A Python float where the climbing frequency is off."""
    if cfg.climb_frequency is None or cfg.climb_frequency == cfg.step_frequency:
        return cfg.step_frequency
    return cfg.step_frequency + (cfg.climb_frequency - cfg.step_frequency) * estimation.climb_ramp(climb, cfg, xp)


def update_phase(gs: GaitState, robot: RobotState, cfg: ControlConfig, xp) -> GaitState:
    """Filters, contact, support plane, and the phase: tau advances at the step frequency (step_rate: faster
    while the climbing estimate says it climbs, where ControlConfig.climb_frequency is set) and resets at
    the end of each step or on a premature touchdown of the swing foot (tau > touchdown_min_phase). The
    first step from standing advances first_step_rate times faster (ControlConfig.first_step_rate)."""
    a = cfg.control_dt / (cfg.velocity_filter_tau + cfg.control_dt)
    v, rv = kinematics.components(gs.vel), kinematics.components(robot.vel)  # gs.vel + a * (robot.vel - gs.vel)
    vel = xp.stack([v[0] + a * (rv[0] - v[0]), v[1] + a * (rv[1] - v[1]), v[2] + a * (rv[2] - v[2])])
    force = estimation.foot_forces(robot.spring, cfg, xp)  # foot_force's components
    contact = estimation.detect_contact(gs.contact, force, cfg, xp)
    stance = 1 - gs.swing
    plane_acc = estimation.track_support_plane(gs.plane_acc, robot.foot_rp, stance, _pick(contact, stance), cfg, xp)
    freq = step_rate(gs.climb, cfg, xp)
    if cfg.first_step_rate == 1.0:
        tau_next = gs.tau + freq * cfg.control_dt
    else:  # the first step from standing (swing 0 from time 0) at its own rate
        # it ends by time 1 / (rate f); a later left step starts after at least touchdown_min_phase of the
        # first step and of a right one, past that time (ControlConfig checks touchdown_min_phase (rate + 1) >= 1)
        first = (gs.swing == 0) & (gs.time < 1.0 / (cfg.first_step_rate * cfg.step_frequency) - 0.5 * cfg.control_dt)
        tau_next = gs.tau + xp.where(first, cfg.first_step_rate, 1.0) * (freq * cfg.control_dt)
    touchdown = _pick(contact, gs.swing) & (gs.tau > cfg.touchdown_min_phase)
    reset = touchdown | (tau_next >= 1.0 - _PHASE_END_TOL)
    new_swing = xp.where(reset, stance, gs.swing).astype(xp.int32)
    # the new swing leg lifts off from where it stands (left-equivalent coordinates)
    start_new = _pick(robot.toe, new_swing) * _pick(xp.asarray(_MIRROR_Y), new_swing)  # trajectory.mirror
    return GaitState(
        tau=xp.where(reset, 0.0, tau_next),
        swing=new_swing,
        contact=contact,
        plane=xp.where(reset, plane_acc, gs.plane),
        plane_acc=xp.where(reset, _pick(robot.foot_rp, gs.swing), plane_acc),
        start=xp.where(reset, start_new, gs.start),
        vel=vel,
        time=gs.time + cfg.control_dt,
        climb=estimation.track_climb(gs.climb, _pick(robot.toe, gs.swing), _pick(robot.toe, stance), touchdown, reset,
                                     cfg, xp),
    )


def ankle_targets(hip_roll, hip_pitch, psi_m, theta, gamma_m, alpha, cfg: ControlConfig):
    """Ankle regulation of Section III-C, left-equivalent (mirrored psi, gamma), keeping the swing foot
    parallel to the support plane:

        q_tr^d = q_hr + c_roll - psi + gamma,     q_tp^d = q_hp + c_pitch + theta - alpha

    The paper's form q_tr^d = q_hr + S_f (0.366 + psi + gamma), q_tp^d = q_hp + S_f (0.065 - theta - alpha)
    with its joint and angle signs; our model has no hip splay (c_roll = 0) and c_pitch = toe-pitch ref -
    hip-pitch ref of our standing pose. Derived from the chain: foot pitch = theta + (q_hp - ref) -
    (q_tp - ref) + 0.35 q_shin (the shin term, zero in swing, is dropped).
    """
    return (
        hip_roll + cfg.ankle_roll_offset - psi_m + gamma_m,
        hip_pitch + cfg.ankle_pitch_offset + theta - alpha,
    )


def observe(gs: GaitState, robot: RobotState, command, cfg: ControlConfig, xp):
    """Phase update, then the policy's observation, mirrored for a right-leg swing.
    Returns (gait state, observation)."""
    gs = update_phase(gs, robot, cfg, xp)
    mirror = _pick(xp.asarray(_tables(cfg)["mirror"]), gs.swing)
    return gs, observation(robot, gs, command, xp) * mirror


def joint_command(gs: GaitState, robot: RobotState, action, cfg: ControlConfig, xp):
    """The joint-level command for an action (left-equivalent): swing leg on the trajectory through IK
    with ankle regulation; stance leg holding its length, torso regulation on its hip."""
    side = _side(gs.swing, xp)  # S_f of the paper is -side
    # the components (Python floats on NumPy: kinematics.components) of the scalars the chains read
    rpy, plane, a = kinematics.components(robot.rpy), kinematics.components(gs.plane), kinematics.components(action)
    if cfg.startup_seconds > 0:  # the leg length from the standing one to the walking one (z' shifted)
        a = (*a[:4], a[4] + startup_offset(gs.time, cfg, xp))
    psi_m = rpy[0] * side  # mirrored roll and support-plane roll
    gamma_m = plane[0] * side

    # stance toe (mirrored, left-equivalent: y times -side), read by the landing height and the stance knee
    toe_st = kinematics.components(_pick(robot.toe, 1 - gs.swing))

    # swing leg: trajectory -> IK -> joint targets, ankle regulation from the measured hips
    land = trajectory.landing_parts(a, cfg, xp)
    if cfg.landing_on_plane:
        land = trajectory.on_support_plane(land, toe_st[0], plane[1], cfg, xp)
    tx, ty, tz = trajectory.swing_parts(gs.tau, gs.start, land, cfg, xp, gs.climb)
    hip_yaw = -a[1]  # the hip-yaw axis points down: +varphi (turn left) is -q_hy on the left leg
    hr, hp, knee = kinematics.leg_ik_parts(tx, ty, tz, hip_yaw, 1, xp)
    q_sw = kinematics.components(_pick(robot.q, gs.swing))  # measured swing-leg joints (side's own; times side: left-equivalent)
    tr, tp = ankle_targets(q_sw[0] * side, q_sw[2] * side, psi_m, rpy[1], gamma_m, plane[1], cfg)
    swing_q = [hr * side, hip_yaw * side, hp * side, knee * side, tp * side, tr * side]

    # stance leg: knee holds the leg length at the current toe x, y; hip yaw returns to 0
    z_st = cfg.nominal_toe[2] + a[4]
    knee_st = kinematics.leg_knee(toe_st[0], toe_st[1] * -side, z_st, 0.0 * hip_yaw, 1, xp)  # leg_ik_parts' knee
    zero = 0.0 * knee_st
    stance_q = [zero, zero, zero, knee_st * -side, zero, zero]

    tables = _tables(cfg)
    q_target = _by_leg(gs.swing, swing_q, stance_q, xp)
    kp, kd = _pick(xp.asarray(tables["kp"]), gs.swing), _pick(xp.asarray(tables["kd"]), gs.swing)
    stance = _pick(xp.asarray(tables["stance"]), gs.swing)
    return JointCommand(q_target=q_target, kp=kp, kd=kd, stance=xp.asarray(stance, dtype=q_target.dtype))


def startup_offset(time, cfg: ControlConfig, xp):
    """The start-up shift of the leg length (added to z'), `time` s after walking began: from
    startup_toe_z - nominal_toe z at 0 linearly to 0 at startup_seconds (> 0), 0 after it."""
    left = xp.maximum(1.0 - time / cfg.startup_seconds, 0.0)
    return (cfg.startup_toe_z - cfg.nominal_toe[2]) * left


def lateral_command(gs: GaitState, command, xp):
    """The commanded lateral velocity v_y^d mirrored for the swing leg (left-equivalent, as the observation
    and the action are): what policy.act's lateral feed-forward reads."""
    return kinematics.components(command)[1] * _side(gs.swing, xp)


def control_step(gs: GaitState, robot: RobotState, command, M, mean, std, offset, cfg: ControlConfig, xp):
    """One control step with the linear policy: observe, act, command. Returns (gait state, joint command,
    mirrored observation)."""
    gs, obs = observe(gs, robot, command, cfg, xp)
    action = policy.act(M, obs, mean, std, offset, cfg, xp, lateral_command(gs, command, xp))
    return gs, joint_command(gs, robot, action, cfg, xp), obs


def stand_command(ix: Indices, cfg: StandConfig) -> JointCommand:
    """Joint PD hold at the `stand` keyframe: the standing policy."""
    q = ix.stand_qpos[ix.act_qpos].astype(np.float32)
    return JointCommand(
        q_target=q,
        kp=np.tile(np.asarray(cfg.kp, np.float32), (2, 1)),
        kd=np.tile(np.asarray(cfg.kd, np.float32), (2, 1)),
        stance=np.zeros(2, np.float32),
    )


def roll_pitch_from_quat(quat, xp):
    """Torso roll and pitch from the free joint's quaternion (w, x, y, z), for the fast loop."""
    q = kinematics.components(quat)
    w, x, y, z = q[0], q[1], q[2], q[3]
    roll = xp.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = xp.arcsin(xp.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    return roll, pitch


_SIGN_L, _SIGN_R = SIDE_SIGN


def torso_regulation(stance, quat, gyro, cfg: ControlConfig, xp):
    """Torso regulation on the stance hip (Section III-C, "Torso Regulation", attitude targets zero), (2, 6):

        u_hr = P_hr (0 - psi) + D_hr (0 - psi_dot)
        u_hp = -S_f (P_hp (0 - theta) + D_hp (0 - theta_dot))

    stance: (2,) 1.0 on the regulating leg; quat: torso orientation (w, x, y, z); gyro: torso angular
    velocity (body frame). The torques go to the hip roll of either leg, and to the hip pitch with the right
    leg mirrored (a positive left hip-pitch torque pitches the torso back); every other entry is 0."""
    psi, theta = roll_pitch_from_quat(quat, xp)
    g, st = kinematics.components(gyro), kinematics.components(stance)
    (kp_r, kp_p), (kd_r, kd_p) = cfg.torso_kp, cfg.torso_kd
    u_hr = kp_r * (0.0 - psi) + kd_r * (0.0 - g[0])
    u_hp = kp_p * (0.0 - theta) + kd_p * (0.0 - g[1])
    zero = 0.0 * u_hr
    s0, s1 = st[0], st[1]
    # one array of the twelve scalars (xp.asarray of nested lists: a single call in NumPy and JAX alike)
    return xp.asarray([[s0 * u_hr, zero, s0 * (-_SIGN_L * u_hp), zero, zero, zero],
                       [s1 * u_hr, zero, s1 * (-_SIGN_R * u_hp), zero, zero, zero]])


def joint_torques(jc: JointCommand, q, qd, quat, gyro, limit, cfg: ControlConfig, xp):
    """Simulation-rate law: joint PD on the command, plus torso regulation on the stance hip
    (torso_regulation), clipped to the motors' torque limits `limit` (2, 6).

    q, qd: (2, 6) actuated joints; quat: torso orientation; gyro: torso angular velocity (body frame).
    """
    u = jc.kp * (jc.q_target - q) - jc.kd * qd + torso_regulation(jc.stance, quat, gyro, cfg, xp)
    return xp.minimum(xp.maximum(u, -limit), limit)
