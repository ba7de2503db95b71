"""Every constant of mjx_digit in one place: simulation, terrain, controller gains, rewards, ARS.

Each section is a frozen dataclass, so a config is hashable, can be a static argument to `jax.jit`,
and is saved with a run as JSON (`dataclasses.asdict`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

# Joint names of the model (model.py builds its index tables from them; the controller's arrays follow them).
SIDES = ("left", "right")
SIDE_SIGN = (1.0, -1.0)  # right joint = -left joint for a mirror-symmetric pose
LEG_JOINTS = ("hip_roll", "hip_yaw", "hip_pitch", "knee", "shin", "tarsus", "toe_pitch", "toe_roll")
ACTUATED = ("hip_roll", "hip_yaw", "hip_pitch", "knee", "toe_pitch", "toe_roll")  # the 12 motors, per leg
PASSIVE = ("shin", "tarsus")  # measured, unactuated leg joints (encoders), per leg
# Motor torque limits (N m) in ACTUATED order, both legs: the model's actuator ctrlrange
# (tests/test_deploy.py checks they agree), for the robot side, which has no model to read them from.
MOTOR_TORQUE_LIMIT = (126.7, 79.2, 216.9, 231.3, 80.0, 25.0)
# s, the model's simulation timestep (digit.xml's <option>; training, MJX and native evaluation run at it).
# Native evaluation may run finer (`--dynamics timestep_ms=...`, randomize.SPEC_KEYS): the robot's motor loop
# runs at 1-2 kHz, and MuJoCo simulates a contact time constant no shorter than two timesteps.
SIM_TIMESTEP = 0.004
# Digit's leg motors at the joint (../shared/digit_facts.md, section 4: no-load motor speed / gear): rad/s at
# which a motor's torque falls to zero; full torque up to half of it (actuator.py). Toe pitch and roll: the
# toe motors' 11.5 rad/s (their linkage is near 1:1 about the stand pose).
MOTOR_NO_LOAD_SPEED = (4.58, 7.33, 8.51, 8.51, 11.52, 11.52)


def by_identity(fn):
    """Memoises fn(config) on the config object's identity: the controller's per-call constants (tuples as
    arrays, gain tables) without hashing a frozen dataclass (microseconds a call) or re-converting them."""
    memo: dict = {}

    def cached(cfg):
        hit = memo.get(id(cfg))
        if hit is not None and hit[0] is cfg:
            return hit[1]
        if len(memo) > 64:  # configs made per call: keep the memo small
            memo.clear()
        out = memo[id(cfg)] = (cfg, fn(cfg))
        return out[1]

    cached.__wrapped__ = fn
    cached.__doc__ = fn.__doc__
    return cached


@dataclasses.dataclass(frozen=True)
class TerrainConfig:
    """The heightfield grid that carries every terrain family (see terrain.py)."""

    nrow: int = 3  # cells along y: every family is constant along y, so 3 rows are exact
    ncol: int = 512  # cells along x (walking direction): 3.1 cm ramps at stair risers
    length_x: float = 16.0  # m, extent along x
    width_y: float = 2.0  # m, extent along y
    x_start: float = -2.0  # m, world x of the field's first column
    z_range: float = 6.0  # m, heights representable are [-z_range, +z_range]
    base: float = 0.5  # m, thickness of the solid below the field's lowest point
    flat_landing: float = 0.5  # m, every family is flat (z = 0) for x < flat_landing (robot starts at x = 0)
    segment_length: float = 1.5  # m, length of each slope segment of the `varying` family


@dataclasses.dataclass(frozen=True)
class ARSConfig:
    """Augmented Random Search V2-t (see ars.py). Defaults for step size, noise and episode length are
    the paper's (Section IV: learning rate 0.03, noise 0.04, 15 000 simulation steps)."""

    step_size: float = 0.03  # alpha of the V2-t update
    noise: float = 0.04  # nu, exploration noise of the perturbations
    episode_seconds: float = 7.5  # simulated time of one episode (15 000 steps at 2 kHz)
    step_seconds: float = 0.0005  # duration of one env step, the unit of RolloutResult.lengths
    directions: int = 64  # K perturbation directions per iteration
    top: int = 32  # b best directions used in the update
    episodes_per_direction: int = 8  # E episodes per perturbed policy (2 K E rollouts per iteration)
    optimizer: str = "sgd"  # "sgd" (plain ARS) or "adam"
    normalize_observations: bool = True  # running mean/std normaliser of V2 (off: mean 0, std 1)
    obs_std_floor: float = 1e-3  # lower bound of the normaliser's std
    nan_return: float | None = None  # return of a NaN rollout; None: the batch's lowest finite return
    seed: int = 0
    iterations: int = 100
    checkpoint_every: int = 10  # iterations between checkpoints (the last iteration is always saved)
    checkpoints_kept: int = 3
    # Proximal pull towards the start matrix (our addition, issue 15; 0 = plain ARS): after each update
    # M <- M - anchor_decay * (M - M0) on the searched entries, M0 the start in the current normaliser's
    # coordinates. ARS's step is a noisy estimate: over a fine-tune of ~100 iterations the entries the
    # return barely constrains random-walk away from a start that held what the training return does not
    # measure (pi_command's in-place pushes). The pull keeps such drift near u / sqrt(2 lambda) (u the
    # per-iteration step) and a direction the return keeps pushing (g per iteration) near g / lambda.
    # Tried on pi_command at 0.03 (BENCHMARKS.md, "pi_command on command steps from rest").
    anchor_decay: float = 0.0

    def __post_init__(self) -> None:
        positive = ("step_size", "noise", "episode_seconds", "step_seconds", "directions", "top",
                    "episodes_per_direction", "obs_std_floor", "checkpoint_every", "checkpoints_kept")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f"ARSConfig.{name} must be positive, got {getattr(self, name)!r}")
        if not 0.0 <= self.anchor_decay < 1.0:
            raise ValueError(f"ARSConfig.anchor_decay must be in [0, 1), got {self.anchor_decay!r}")
        if self.iterations < 0:
            raise ValueError(f"ARSConfig.iterations must be >= 0, got {self.iterations}")
        if self.top > self.directions:
            raise ValueError(f"ARSConfig.top ({self.top}) exceeds directions ({self.directions})")
        if self.optimizer not in ("sgd", "adam"):
            raise ValueError(f"ARSConfig.optimizer must be 'sgd' or 'adam', got {self.optimizer!r}")

    @property
    def episode_steps(self) -> int:
        """Env steps of a full episode (a rollout of this length survived)."""
        return round(self.episode_seconds / self.step_seconds)

    @property
    def rollouts(self) -> int:
        """P, rollouts per iteration: 2 signs x directions x episodes_per_direction."""
        return 2 * self.directions * self.episodes_per_direction


@dataclasses.dataclass(frozen=True)
class StandConfig:
    """Joint PD hold at the `stand` keyframe (order of model.ACTUATED, same for both legs).

    The legs carry the series shin spring, so the knee must be stiff: with knee Kp 1000 the differential
    leg compliance let the robot sway sideways and fall within 10 s in 4 of 8 seeded native runs; toe
    roll needs Kp >= 200 for the same reason (Kp 40: falls even unperturbed).
    """

    kp: tuple = (600.0, 100.0, 600.0, 2500.0, 600.0, 200.0)
    kd: tuple = (15.0, 5.0, 15.0, 40.0, 7.5, 5.0)


@dataclasses.dataclass(frozen=True)
class ControlConfig:
    """The gait controller of Section III-C and the trajectory of Section III-B.

    Joint-space arrays are in the order of model.ACTUATED and serve both legs (mirrored joints).
    Positions are toe (ankle-joint) positions relative to the hip-roll joint, in the torso frame,
    "left-equivalent" (the right leg is mirrored y -> -y).
    """

    control_dt: float = 0.008  # s, rate of policy, trajectory, IK and contact logic (125 Hz, 2 sim steps)
    step_frequency: float = 2.0  # Hz, phase tau advances by step_frequency * control_dt
    touchdown_min_phase: float = 0.5  # a premature touchdown resets tau only after this phase
    swing_height: float = 0.08  # m, h of the semi-ellipse
    # Phase at which the swing foot's horizontal travel ends (trajectory.swing_parts): 1.0 is the paper's
    # semi-ellipse (horizontal and vertical blends over the whole swing); below 1 the foot reaches its landing
    # x and y by this phase and comes down vertically after it, so a riser met on the way down is stepped
    # onto at the full step length, not short of it.
    swing_lead: float = 1.0
    # The swing lead while climbing (session 42; estimation.track_climb, trajectory.swing_lead_phase): the
    # controller estimates from its own feet whether it is climbing (at each touchdown, how much higher the
    # landing toe is than the stance toe, counted only where the landing foot is ahead of the stance foot;
    # kept as max(that rise, climb_decay x the last estimate) at every phase reset, so it fades within a few
    # steps of the last step-up), and the lead phase goes from swing_lead at an estimate of climb_rise[0] or
    # less to climb_lead at climb_rise[1] or more. On a 15 cm staircase a step-up measures 0.07-0.27 m; the
    # trailing foot of a descent lands on the tread above, up to 0.15 m higher but always behind the stance
    # foot, which is why only a foot landing ahead counts (traced natively, BENCHMARKS.md "A swing lead for
    # climbing"). climb_rise: first (0.05, 0.10), which lost 8.5 cm risers at friction 0.5 (1.00 -> 0.69), a
    # riser the paper's ellipse clears; (0.08, 0.15) leaves those to the ellipse. 1.0: off (slope, command).
    climb_lead: float = 1.0
    climb_rise: tuple = (0.08, 0.15)  # m: the estimate at which the climbing lead starts, and where it is full
    climb_decay: float = 0.8  # the estimate's factor per step
    # The step frequency while climbing (session 43; gait.update_phase): the phase rate goes from
    # step_frequency at a climbing estimate of climb_rise[0] to climb_frequency (Hz) at climb_rise[1], the same
    # ramp as the lead's. None: off (every task but stair).
    climb_frequency: float | None = None
    # m, (x, y, z) of the ellipse centre with zero shifts. y: with zero lateral shifts a foot lands at
    # y = +-0.131 m (0.091 + 0.040), Digit's stance width (digit_facts.md section 12; 0.029, our first value,
    # put it at +-0.120: with that the model lost a standing sideways push a public Digit model survives,
    # issue 15). The policy's lateral shifts move it from there (walking in place, the hand-tuned command
    # policy's feet are 0.108 m apart in the median, 0.090 with the old value)
    nominal_toe: tuple = (0.006, 0.040, -0.90)
    nominal_height: float = 0.93  # m, pelvis height above the ground when walking (measured, flat)
    velocity_filter_tau: float = 0.05  # s, first-order filter on the torso velocity
    # s, age of the pose (torso attitude, toe positions, foot orientations) the controller observes, relative
    # to the joint positions and velocities: the policies were trained on the simulator's body frames, which
    # after a step are those of the state before it (one 4 ms step old). Measured natively (8 episodes,
    # 10 s) with a current pose the committed pi_slope crossed slope:-13 3 of 8 times (5 of 8 with the lag),
    # slope:13 7 of 8 (8), and pi_stair stairs:0.5,0.1 7 of 8 (8): they learned this lag, so it stays.
    pose_lag: float = 0.004
    # Swing-leg joint PD (hip roll, yaw, pitch, knee, toe pitch, toe roll)
    swing_kp: tuple = (400.0, 100.0, 400.0, 1000.0, 200.0, 40.0)
    swing_kd: tuple = (10.0, 5.0, 10.0, 25.0, 4.0, 1.0)
    # Stance leg: knee and hip yaw PD; hip roll/pitch by torso regulation; ankle passive (zero gains)
    stance_kp: tuple = (0.0, 300.0, 0.0, 2500.0, 0.0, 0.0)
    stance_kd: tuple = (0.0, 10.0, 0.0, 40.0, 0.0, 0.0)
    # Torso regulation (Section III-C, "Torso Regulation"): P/D on torso roll (hip roll) and pitch (hip pitch)
    # Roll (2400, 240) since issue 15, was (1200, 120): with the softer roll loop the torso rolled about +-3
    # deg every step, outside the paper's +-1.5 deg band 56-60 % of the time. Measured natively with the
    # hand-tuned starts, 16 x 20 s of each training set (BENCHMARKS "A stiffer torso roll loop"): share of
    # steps within the roll band 0.40 / 0.48 / 0.44 -> 1.00 / 0.99 / 1.00 (slope / stair / command),
    # success 0.94 / 0.38 / 1.00 -> 1.00 / 0.62 / 1.00; with the robot's contact, motors and 8 ms delay,
    # pi_slope's start 0.56 -> 1.00. Doubling again (4800) bought nothing more.
    torso_kp: tuple = (2400.0, 1200.0)
    torso_kd: tuple = (240.0, 120.0)
    # Ankle regulation (Section III-C): constant offsets of our model, the analogues of the paper's
    # 0.366 (Digit's 21.5 deg hip splay: ours has none, so 0) and 0.065 (toe-pitch ref - hip-pitch ref).
    ankle_roll_offset: float = 0.0
    ankle_pitch_offset: float = -0.1959
    # Contact detection from the shin spring (Section II-C): F = k_shin * |deflection| / lever,
    # lever calibrated by standing (235 N per foot at -0.0159 rad); hysteresis thresholds in N.
    shin_stiffness: float = 6000.0
    contact_lever: float = 0.405
    contact_on: float = 120.0
    contact_off: float = 50.0
    # Support-plane estimate: first-order filter on the stance foot's roll/pitch, latched once per step
    plane_filter_tau: float = 0.05
    # a = offset + action_scale * (M s): the policy's unit of action is 0.25 m (or rad), so that ARS's
    # exploration noise of 0.04 (the paper's) moves a foot by about 1 cm per std of an observation.
    action_scale: tuple = (0.25, 0.25, 0.25, 0.25, 0.25)
    # Action limits (left-equivalent): step length, ellipse yaw, x', y', z'. y' >= -0.06 keeps the swing
    # foot's inner edge off the midline, which is why the model needs no foot-foot contact pair; y' <= 0.3
    # lets the outer foot catch a sideways drift (with 0.15 the hand-tuned pi_command drifted out of 5 of
    # 24 episodes of its training environment under lateral commands; with 0.3, 30 of 32). y' <= 0.4 since
    # session 46: a side push stronger than the targets' 120 N drove y' into 0.3, and where the outer foot could
    # land no further out the robot sidestepped ever faster until it fell (pi_command's 175 N push to the left
    # under the public model's 0.005 s contact at 0.5 ms: 3 of 16 walked; pi_slope's to the right at 4 ms: 0
    # of 16). With 0.4 (the foot up to 0.53 m from the pelvis's midline, hip roll about 26 deg of its +-60):
    # 16 of 16 in both, and on a held-out seed (native, 16 x 10 s, walking in place; BENCHMARKS.md "Room for
    # the outer foot"). Screened 0.30 / 0.35 / 0.40 / 0.50 on pi_command's 175 and 200 N left pushes; 0.5
    # recovered too but walked 1.8 m backwards doing it. The committed matrices were trained under 0.3 and
    # carried over (recontrol): every target row's number as before but pi_command's sideways limit (0.477 ->
    # >= 0.5 m/s), and of the push grid (push_recovery/) only two 200 N cells moved. pi_stair keeps 0.3
    # (TASK_CONTROL): its pushes held at 0.3, and its 15 cm climb, the thinnest row, read 56 of 64 with 0.4
    # against 57 (outer_foot/stair_15cm.txt); its folders were not rerun under 0.4.
    action_low: tuple = (-0.40, -0.35, -0.25, -0.06, -0.08)
    action_high: tuple = (0.40, 0.35, 0.25, 0.40, 0.06)
    # Step-length feed-forward (policy.act): where set (the terrain tasks: their training v_x^d), the step
    # length gets (v_x^d - this) / step_frequency on top of the policy's, so that the fixed step l0 = v_d / f
    # of their action offset follows the command. Without it pi_slope and pi_stair, trained at 0.2 m/s
    # only (their matrices barely feed e_vx to the step length: -0.05 m per m/s), stepped in place at a
    # 0.1 m/s command (0.00-0.03 m/s, issue 15's velocity sweep); with it pi_slope walked 0.095 m/s (native,
    # 8 x 20 s, flat). With the gain below at 1 it is zero at the training speed: training is unchanged. None:
    # off (pi_command learns its step length from v_x^d, with l0 = 0).
    step_feedforward_speed: float | None = None
    # Gain of that feed-forward on v_x^d (session 37): the step length gets (gain v_x^d - speed) / step_frequency.
    # 1.0: zero at the training speed, as above (the stair task until session 40, now 1.13: TASK_CONTROL).
    # pi_slope's matrix walks faster than it is told, 1.25
    # times its command on flat ground (native, 16 x 20 s: -0.01 m/s at 0, 0.24 at 0.2), and on the -13 deg
    # descent at friction 0.5 that overspeed is how it falls (traced: the speed creeps to 0.31-0.37 m/s, a
    # long fast step lands skidding and never sticks; 0 of 16 walk at 0.2, 16 of 16 when told 0.1). 1.25
    # cancels the overspeed (2 cm longer steps at 0.2 m/s, each 1 cm of step length about 2.5 cm/s slower
    # at 2.5 Hz) and leaves walking in place as it was (zero at v_x^d = 0); BENCHMARKS.md "pi_slope's overspeed".
    # The committed matrix was trained under 1.0 and carried over; a retrain of pi_slope trains under 1.25.
    step_feedforward_gain: float = 1.0
    # Lateral feed-forward (policy.act): where set (the command task), y' gets this times the mirrored v_y^d
    # (left-equivalent: the swing foot lands further towards the commanded side on either leg), in s (m of
    # y' per m/s). 0.25 = 1 / (2 f): the foot lands half a step's sideways travel ahead, chosen from that
    # rule, not fitted. Without it pi_command's only lateral drive is its e_vy feedback, which overshoots at
    # small commands and runs away from 0.2 m/s (issue 15's gain scan: 0.1 m/s -> 0.214, 0.2 m/s -> 1.35,
    # 0/8 walk); with it, 0.1 -> 0.122 and 0.2 -> 0.23 (native, 8 x 20 s, v_x^d = 0, the committed matrix).
    # Zero at v_y^d = 0. None: off (terrain tasks; their small lateral commands are steering corrections).
    lateral_feedforward: float | None = None
    # Landing on the support plane (gait.joint_command, trajectory.on_support_plane): where on (the slope
    # task), the swing foot's landing height follows the estimated support plane's pitch alpha (the
    # geometry: tan(alpha) times the distance ahead of the stance toe, no gain to fit), on top of the
    # policy's z'. Measured natively with the committed pi_slope (trained without it), 8 x 20 s per slope:
    # +20 deg 0/8 -> 8/8, -20 deg 0/8 -> 8/8, +25 deg 0/8 either way (BENCHMARKS.md). Off for stairs (their
    # treads are flat: the support plane there is a foot tipped on an edge) and the command task (flat).
    landing_on_plane: bool = False
    plane_max_pitch: float = 0.6  # rad (34 deg), the support-plane pitch the landing height follows at most
    # Start-up from standing (gait.startup_offset): over the first startup_seconds of walking the leg-length
    # target z0 + z' (the stance knee's and the landing height) is blended linearly from startup_toe_z, the
    # standing pose's toe height below the hip (-0.938 m measured at the stand keyframe), to the walking
    # nominal_toe z. Without it the stance knee is asked to lower the pelvis 4 cm within the first step; a
    # 15 % heavier robot with 15 % weaker motors saturates that knee, the first swing foot stays loaded and
    # lands ahead of the centre of mass, and the robot walks backwards until it falls (issue 15; BENCHMARKS.md
    # "Starting from standing"). 0: off (the leg length is the walking one from the first step).
    startup_seconds: float = 0.0
    startup_toe_z: float = -0.94
    # Phase rate of the first step from standing, times step_frequency (gait.update_phase): the first step
    # swings the left leg straight out of a symmetric double stance, and with the stance ankle passive the
    # body falls towards the unsupported side for that whole step, where in steady walking it falls for half
    # of one (from mid-stance to the touchdown). At 1.0 pi_command (2.5 Hz) ended its start 12-21 cm to the
    # left, in every episode (native, 4 x 6 s at 0 / 0.3 / 0.5 m/s: +0.163 / +0.120 / +0.155 m at 1.5 s),
    # and its e_vy feedback holds velocity, not position, so the offset stays. 2.0 makes the first step a
    # half step in time (the mid-stance argument, not fitted): -0.015 / -0.048 / -0.025 m (BENCHMARKS.md
    # "The first step from standing"). The command task only (it starts from standing on command); 1.0: off.
    first_step_rate: float = 1.0
    # Two swing-target shapes screened in session 39 on the descents at friction 0.5 with the committed
    # matrices (trajectory.swing_parts; BENCHMARKS.md "Two swing-target shapes"), each chosen on the cell it is
    # meant to mend, so a policy trained under one is the test of it. Trained under (session 40, BENCHMARKS.md
    # "pi_stair trained under the soft landing"): the stair task uses the soft landing (with the toe-pitch kd 5
    # and 0.24 m in TASK_CONTROL), and since session 41 the slope task too (TERRAIN_LANDING); pi_slope
    # fine-tuned under the sweep lost the descent at friction 0.5 within six iterations (16 -> 0 of 16), so the
    # sweep stays off (0) in every task.
    # swing_touchdown_sweep c: the horizontal target becomes start + (land - start) (b(tau) + c tau^2 (tau - 1)),
    # the same end points, with a forward speed of c times the travel per unit phase at tau = 1 (the paper's
    # blend b arrives at rest in the hip frame). 0.5 took pi_slope's -13 deg descent at friction 0.5 from 52 to
    # 73 of 80 (seeds 0-4) but walks 10-70 % over its command. 0: off.
    swing_touchdown_sweep: float = 0.0
    # soft_landing: the lift's second half is h sin^2(pi tau) instead of h sin(pi tau) (the same apex at tau =
    # 0.5; a vertical target speed falling to zero at touchdown instead of h pi f). With a stance toe-pitch kd
    # of 5 and a swing height of 0.24 m it took pi_stair's 8.5 cm descent at friction 0.5 from 7 to 47 of 48
    # (seeds 0-2), chosen from about 35 screened settings, with the torso bands 0.82 -> 0.72. False: off
    # (command); True in the terrain tasks (config.TERRAIN_LANDING: stair since session 40, slope since 41).
    soft_landing: bool = False

    def __post_init__(self) -> None:
        if not 0.0 < self.swing_lead <= 1.0:
            raise ValueError(f"ControlConfig.swing_lead must be a phase in (0, 1], got {self.swing_lead!r}")
        if not 0.0 < self.climb_lead <= 1.0:
            raise ValueError(f"ControlConfig.climb_lead must be a phase in (0, 1], got {self.climb_lead!r}")
        rise = tuple(self.climb_rise) if isinstance(self.climb_rise, (tuple, list)) else ()
        lo, hi = rise if len(rise) == 2 else (math.nan, math.nan)
        if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi):
            raise ValueError(f"ControlConfig.climb_rise must be (lo, hi) with 0 <= lo < hi, got {self.climb_rise!r}")
        if not 0.0 <= self.climb_decay < 1.0:
            raise ValueError(f"ControlConfig.climb_decay must be in [0, 1), got {self.climb_decay!r}")
        f = self.climb_frequency
        if f is not None and not (isinstance(f, (int, float)) and not isinstance(f, bool) and math.isfinite(f) and f > 0.0):
            raise ValueError(f"ControlConfig.climb_frequency must be None or a frequency > 0 (Hz), got {self.climb_frequency!r}")
        if not (math.isfinite(self.step_feedforward_gain) and self.step_feedforward_gain > 0.0):
            raise ValueError(f"ControlConfig.step_feedforward_gain must be a positive number, got {self.step_feedforward_gain!r}")
        if not (math.isfinite(self.first_step_rate) and self.first_step_rate >= 1.0):
            raise ValueError(f"ControlConfig.first_step_rate must be a number >= 1, got {self.first_step_rate!r}")
        if self.first_step_rate != 1.0 and self.touchdown_min_phase * (self.first_step_rate + 1.0) < 1.0:
            # gait.update_phase tells the first step by time: a premature touchdown before this bound could
            # start the next left step while the first step's time window is still open
            raise ValueError(f"ControlConfig.first_step_rate {self.first_step_rate!r} needs touchdown_min_phase >= "
                             f"1 / (rate + 1), got {self.touchdown_min_phase!r}")
        if not (math.isfinite(self.swing_touchdown_sweep) and abs(self.swing_touchdown_sweep) <= 1.0):
            raise ValueError(f"ControlConfig.swing_touchdown_sweep must be a number in [-1, 1], got {self.swing_touchdown_sweep!r}")
        if not self.startup_seconds >= 0.0:
            raise ValueError(f"ControlConfig.startup_seconds must be >= 0, got {self.startup_seconds!r}")


# Per-task departures from ControlConfig. Stair policies (Section III-D): "we explicitly choose a higher
# foot clearance". Measured natively, hand-tuned pi_stair, 7.5 s, 3 episodes per stair of the training set
# (0.3/0.05, 0.4/0.085, 0.5/0.1 m): swing height 0.08 m at 2 Hz walked 3/3, 0/3, 0/3 (the swing foot's toe
# stubs a riser of 8.5 cm or more and the robot topples over it); 0.14 m at 2.5 Hz walked 3/3, 2/3, 1/3;
# higher swings at 2 Hz lose the flat gait (0.12 m: 0/3 even on 0.3/0.05).
# Swing height 0.14 -> 0.22 m (issue 15, session 16), with the committed pi_stair's matrix (trained at 0.14;
# experiments/recontrol.py carried it over): at 0.14 the front edge of the swing foot topped out at 0.116 m
# above the tread it left and stubbed every riser taller (traced, stairs:0.4,0.12), so the stair limit sat at
# +0.094 m. Native, 4 x 20 s per terrain of the wide stair set (terrain.TRAIN_STAIRS_WIDE) and flat, episodes
# walking >= 1 m without a fall, at 0.14 / 0.22 / 0.26 m: flat 4/4/4; 0.3/0.05 4/4/4; 0.4/0.085 4/4/4;
# 0.5/0.1 2/4/4; 0.5/0.125 0/4/4; 0.55/0.15 0/0/1; 0.5/-0.1 3/4/4; 0.55/-0.15 2/4/4 (0.16-0.20: between).
# 0.22 is the lowest that walks every entry but the top one (BENCHMARKS.md "The stair swing height").
# Since session 40 the stair task lands softly (ControlConfig.soft_landing) with a stance toe-pitch kd of 5
# and a 0.24 m swing, the setting of session 39's screen (chosen there on the 8.5 cm descent at friction
# 0.5), and pi_stair is a policy trained under it (retrain_s40/): natively the descent at friction 0.5 went
# 0.19 -> 0.94 and the 15 cm climb 3 of 32 -> 41 of 96 (at_target/, box ground), at the price of the torso
# bands (0.82 -> 0.73), 14 % more energy per metre and overspeed (0.5 m/s on stairs: 16 -> 10 of 16 walked;
# BENCHMARKS.md "pi_stair trained under the soft landing"). The overspeed is met as pi_slope's was (session 37,
# step_feedforward_gain): it walked 1.13-1.15 times its command on its training stairs (0.227-0.230 m/s at 0.2,
# robustness/ nominal, velocity/, train:stair), so the stair task's gain is that ratio, 1.13 (the same matrix
# carried over; not chosen on any target cell). Native, 16 x 20 s: train:stair 0.230 -> 0.213 m/s, bands 0.73
# -> 0.76; 0.5 m/s on stairs:0.4,0.085 10 -> 16 of 16 (0.55 -> 0.45 m/s); the 15 cm climb 41 -> 38 of 96
# (seeds 0-5, within its standard error); mass 1.15 + friction 0.5 + 5 ms on the descent 0.31 -> 0.81.
# Since session 41 the slope task lands as the stair task does (TERRAIN_LANDING; the slope task's swing height
# stays the default), the committed pi_slope's matrix carried over: the stair task's landing, validated there by
# training, transferred. Two variants were screened on slope:-13 at friction 0.5 (the soft landing alone, 46 of
# 48; with the kd, 48 of 48; the ellipse 30 of 48; seeds 0-2, native 16 x 20 s) and the stair task's pair kept;
# every other cell was measured after (BENCHMARKS.md "pi_slope lands as pi_stair does").
# Since session 42 the stair task's swing lead goes to 0.75 while it climbs tall risers (ControlConfig.climb_lead),
# the committed pi_stair's matrix carried over: natively the 15 cm climb 38 -> 67 of 96 (seeds 0-5), its limit
# +0.137 -> +0.145 m, every robustness cell >= 0.81 as before, tall risers climbed more slowly (12.5 cm: 3.57 ->
# 3.16 m in 20 s). Its thresholds were raised once after the first pair lost a robustness cell (BENCHMARKS.md
# "A swing lead for climbing", where the cells looked at while choosing are named).
# Since session 43 the stair task also steps faster while it climbs tall risers: 2.5 -> 3.0 Hz over the same
# ramp of the climbing estimate (ControlConfig.climb_frequency), the committed matrix carried over. Screened
# natively (16 x 20 s per seed, 15 cm climb) first as one frequency for every stair (2.2 / 2.5 / 2.8 / 3.0 /
# 3.2 Hz on seeds 0-1: 24 / 24 / 26 / 28 / 24 of 32), which cost 8.5 cm risers at friction 0.5 (31 -> 27 of
# 32); the climbing ramp keeps 2.5 Hz elsewhere. With it the 15 cm climb read 28 of 32 on seeds 0-1 (the
# choosing seeds) and 147 of 160 on seeds 2-11 (88 of 96 on seeds 6-11, which nothing had been chosen on;
# 73 of 96 before), 8.5 cm at friction 0.5 57 of 64 (62 of 64 before; BENCHMARKS.md "Stepping faster while
# climbing").
# Step frequency 2.0 -> 2.5 Hz on slopes (issue 15, session 25), the committed pi_slope's matrix (trained at
# 2.0) carried over with experiments/recontrol.py. On +25 deg at 2.0 Hz the stance toe pitch ran into its
# +34 deg stop (Digit's range) late in every stance: the shin leans forward over a foot already pitched up by
# the slope, and it leans further the longer the stance lasts. Shorter, earlier steps keep it more upright.
# Native, 16 x 20 s a point: +25 deg 0/32 -> 31/32, limits +22.0 / -25.3 -> +27.7 / -28.6 deg, every single
# dynamics shift 16/16, bands, pushes and the gate unchanged, at 8-12 % more cost of transport and slower
# tracking (BENCHMARKS.md "Slope step frequency"). The stairs already step at 2.5 Hz. The command task stays
# at 2.0 at first: at 2.5 it tracked commands worse (tried and reverted, same section). Retrained at 2.5 Hz (session 33)
# it recovered in-place side pushes at every phase and the 0.5 m/s step from standing, but walked backwards and
# fell when 10 % heavier with 10 % weaker motors (BENCHMARKS.md "pi_command retrained at 2.5 Hz"; not kept).
# The command task starts from standing with the start-up blend (session 35; BENCHMARKS.md "Starting from
# standing"): with it the session-33 candidate's only failure, its first step when heavy with weak motors
# (mass 1.1 / strength 0.9: 0.19 -> 1.00 of 16), is gone, so since session 36 the command task steps at 2.5 Hz
# with that candidate and a start-up of 0.4 s (one step at 2.5 Hz; BENCHMARKS.md "pi_command at 2.5 Hz with
# the start-up, adopted"). The terrain tasks keep the immediate drop to the walking leg length until their
# folders are measured with it.
TERRAIN_SPEED = 0.2  # m/s, the small positive v_x^d of terrain tasks (Section IV-B; EnvConfig.terrain_speed)
# The terrain tasks' landing (sessions 40, 41): the swing target comes down at rest, the stance toe pitch damped.
TERRAIN_LANDING = {"soft_landing": True, "stance_kd": (0.0, 10.0, 0.0, 40.0, 5.0, 0.0)}
TASK_CONTROL = {"slope": {"step_frequency": 2.5, "step_feedforward_speed": TERRAIN_SPEED, "step_feedforward_gain": 1.25,
                          "landing_on_plane": True, **TERRAIN_LANDING},
                "command": {"lateral_feedforward": 0.25, "startup_seconds": 0.4, "step_frequency": 2.5,
                            "first_step_rate": 2.0},
                "stair": {"swing_height": 0.24, **TERRAIN_LANDING, "climb_lead": 0.75, "climb_frequency": 3.0,
                          "step_frequency": 2.5, "step_feedforward_speed": TERRAIN_SPEED, "step_feedforward_gain": 1.13,
                          # y' <= 0.3, the limit before session 46 (ControlConfig.action_high says why)
                          "action_high": (0.40, 0.35, 0.25, 0.30, 0.06)}}


def control_config(task: str) -> ControlConfig:
    """The gait controller's constants for a task (ControlConfig with the task's TASK_CONTROL)."""
    if task not in TASK_CONTROL:
        raise ValueError(f"unknown task {task!r}; expected one of {', '.join(TASK_CONTROL)}")
    return dataclasses.replace(ControlConfig(), **TASK_CONTROL[task])


@dataclasses.dataclass(frozen=True)
class JointSpaceConfig:
    """The joint-space baseline controller (joint_space.py; Section V-A's comparison with a neural network
    acting in joint space): an action a in [-1, 1]^12 sets the 12 leg motors' PD targets to the stand pose
    plus action_scale * a, through the joint PD that holds the stand (StandConfig's gains: the same PD as
    the `stand` baseline), with no torso regulation. A clock of clock_frequency (a stride, two steps, per
    period) is part of the observation so that a memoryless policy can step."""

    # rad per unit of action (model.ACTUATED order, both legs): about a third of each joint's walking range
    action_scale: tuple = (0.15, 0.10, 0.40, 0.40, 0.35, 0.15)
    clock_frequency: float = 1.0  # Hz: strides per second (ControlConfig's 2 steps per second)
    activation: str = "swish"  # of the policy network's hidden layers (brax's PPO default)


@dataclasses.dataclass(frozen=True)
class EnvConfig:
    """The training environment of Section IV: episodes, commands, rewards, termination."""

    episode_seconds: float = 7.5  # the paper's 15 000 simulation steps at Digit's 2 kHz
    init_noise: float = 0.02  # rad, uniform noise on the actuated joints at reset
    terrain_speed: float = TERRAIN_SPEED  # m/s, the small positive v_x^d of terrain tasks (Section IV-B)
    # Command task (Section V-A): a new command every period, each change bounded, kept in range
    command_period: float = 3.0  # s
    command_dvx: float = 0.2  # m/s
    command_dvy: float = 0.1  # m/s
    command_dyaw_deg: float = 2.5
    command_vx_range: tuple = (0.0, 0.5)
    command_vy_range: tuple = (-0.15, 0.15)
    # Off: the command moves only at the episode's constant rate (evaluation); on: the schedule above.
    random_commands: bool = True
    # Command task in training: the share of rollouts (each antithetic pair its own draw) whose command is
    # zero and stays so the whole episode, walking in place; with pushes in the randomisation these are
    # issue 15's in-place push episodes, which the schedule above almost never shows (BENCHMARKS.md "Push
    # recovery against the push's time"). 0: every rollout follows the schedule (the committed policies).
    command_in_place_share: float = 0.0
    # Rewards (Section IV-A): Gaussian kernels G_w(x) = exp(-w x^2) and the progress term W dx
    w_roll: float = 45.0  # rad^-2
    w_pitch: float = 45.0  # rad^-2
    w_yaw: float = 35.0  # rad^-2, on the heading error
    w_height: float = 800.0  # m^-2, on the pelvis height error above the terrain
    w_velocity: float = 30.0  # (m/s)^-2, command reward, on the heading-velocity error
    progress_weight: float = 1000.0  # W per metre along the heading direction
    # Our addition to r_tp: the progress term counts speed only up to this cap (m/s), so that running
    # fast and falling early cannot out-earn walking the whole episode (seen on the GPU: a slope run
    # with an uncapped term sped up to ~0.9 m/s and its survival fell from 63 % to 7 % in 17 iterations).
    progress_cap_speed: float = 0.4
    # Termination: a fall (pelvis too low above the terrain, torso tilted) or a non-finite state
    fall_height: float = 0.6  # m
    max_tilt: float = 0.6  # rad
    # Our addition: the episode also ends once the pelvis is this far behind the start along the commanded
    # heading (seen on the GPU: pi_stair learned to walk backwards, away from the stairs, 1.83 m in 7.5 s).
    max_backward: float = 0.5  # m


@dataclasses.dataclass(frozen=True)
class RandomizationConfig:
    """Dynamics randomisation of training episodes (randomize.py): every rollout its own draw, inside the
    compiled iteration. `enabled` is off in a bare config (an `Env` built without it simulates the nominal
    robot); the ARS trainer turns it on unless `--no-randomize` (issue 15: on trained no worse than off, BENCHMARKS.md
    "Randomisation on vs off"), and the committed policies were trained with it."""

    enabled: bool = False
    mass_scale: tuple = (0.85, 1.15)  # every body's mass and inertia times U(lo, hi), each body its own
    com_offset: float = 0.01  # m, every body's centre of mass moved by U(-c, c) along each axis
    friction: tuple = (0.5, 1.2)  # foot-ground sliding friction coefficient U(lo, hi) (the model: 1.0)
    motor_strength: tuple = (0.85, 1.15)  # each leg motor's torque (and limit) times U(lo, hi)
    # Whole-robot factors on top of the per-body / per-motor ones above (session 34): with only those, the
    # robot's total mass is a weighted mean of 22 independent draws (std 3.3 %, 99 % of draws within 1.07) and
    # its legs' mean strength one of 12 (std 2.5 %), so of 4 000 draws none was 10 % heavier and none had
    # 10 % weaker motors (payload, battery, heat): the robot at that corner was never trained on. Each rollout
    # draws one factor U(lo, hi) for all its bodies' masses and inertias and one for all its leg motors;
    # (1.0, 1.0) draws exactly 1 (the draws above are unchanged by these).
    robot_mass_scale: tuple = (1.0, 1.0)
    robot_strength: tuple = (1.0, 1.0)
    damping_scale: tuple = (0.8, 1.25)  # every joint's damping times U(lo, hi)
    max_delay_steps: int = 2  # the joint command reaches the motors 0..n simulation steps late (4 ms each)
    # std of Gaussian noise on each of the 12 observations, as a fraction of its typical spread while
    # walking (env.OBS_SCALE_PRIOR)
    obs_noise: float = 0.1
    push_probability: float = 0.5  # share of episodes with one push on the torso
    push_force: tuple = (0.0, 150.0)  # N, U(lo, hi), for push_seconds, in a direction U(0, 360) deg
    push_seconds: float = 0.1
    push_window: tuple = (1.0, 6.5)  # s, when in the episode it starts, U(lo, hi)
    # The robot's actuators and contact where the model idealises them (issue 15): the foot-ground contact's
    # solref time constant U(lo, hi) (the model 0.008, a public Digit model 0.005), and Digit's motor limits.
    # MuJoCo (native and MJX alike: "refsafe") simulates a time constant below two timesteps as two
    # timesteps, so at the 4 ms SIM_TIMESTEP every draw below 0.008 is simulated as 0.008: a fifth of the draws
    # of (0.005, 0.02) sit at 0.008, the rest spread over 0.008-0.02. The range is kept as it is so that a
    # seed still draws what it drew for the committed policies (BENCHMARKS.md "Stiffer than two timesteps")
    # (actuator.py: torque-speed envelope, toe pitch/roll diamond) on in every randomised rollout
    contact_timeconst: tuple = (0.005, 0.02)
    torque_speed: bool = True
    toe_coupling: bool = True


@dataclasses.dataclass(frozen=True)
class EvalConfig:
    """Section V's evaluation: the paper's torso bands (Section V-A, "Performance Analysis": roll within
    +-1.5 deg, pitch +-4 deg, yaw +-5 deg of the commanded heading, pelvis height within +-0.02 m of the
    nominal height above the terrain) and the cost-of-transport constants (metrics.py)."""

    roll_band_deg: float = 1.5
    pitch_band_deg: float = 4.0
    yaw_band_deg: float = 5.0
    height_band_m: float = 0.02
    gravity: float = 9.81  # m/s^2, g of the cost of transport m g d
    # An episode that walked less than this (m) along the heading has no cost of transport (NaN, left out of
    # the means): dividing by a near-zero distance says nothing about walking.
    cot_min_distance: float = 0.25


@dataclasses.dataclass(frozen=True)
class GateConfig:
    """The sim-to-sim gate of a trained policy (gate.py, issue 15): the same episodes of the task's training
    set in MJX and in native MuJoCo; each must walk min_success of them, and the two success rates may differ
    by max_gap at most."""

    episodes: int = 32
    seconds: float = 20.0  # longer than training's 7.5 s episodes: a policy that fails with time fails here
    min_success: float = 0.8
    max_gap: float = 0.15


@dataclasses.dataclass(frozen=True)
class DeployConfig:
    """The robot-side controller's safety limits (deploy.py).

    A measurement outside these bounds (or non-finite), or a torso tilt past EnvConfig.max_tilt (the fall of
    the training environment), makes the controller latch a damping command until `Controller.reset`.
    Commands outside the policy's trained range are clipped: the command task's range is EnvConfig's
    command_vx_range / command_vy_range; terrain policies were trained at v^d = (EnvConfig.terrain_speed, 0)
    only, and are given the neighbourhood below (our choice: +-0.2 m/s around the trained 0.2 m/s, and a
    small lateral range for steering corrections).
    """

    motor_dt: float = 0.004  # s, period of Controller.torques calls: the simulation's; Digit's 1-2 kHz: 0.0005-0.001
    terrain_vx_range: tuple = (0.0, 0.4)  # m/s
    terrain_vy_range: tuple = (-0.1, 0.1)  # m/s
    quat_norm_tol: float = 0.05  # | |q| - 1 | above this: a bad attitude estimate
    max_gyro: float = 20.0  # rad/s, per axis
    max_speed: float = 5.0  # m/s, per axis of the pelvis velocity
    max_joint_angle: float = 2.0  # rad, |q| of every leg joint (every joint range of the model is within 1.6)
    max_joint_speed: float = 40.0  # rad/s
    # Damping command (ACTUATED order, both legs): zero position gains, these velocity gains, no feed-forward
    damping_kd: tuple = (10.0, 5.0, 10.0, 25.0, 4.0, 1.0)


# Training presets (python -m mjx_digit.train --preset): ARSConfig fields, and `episode_seconds`.
PRESETS: dict[str, dict[str, Any]] = {
    "full": {},  # ARSConfig's defaults: 64 directions x 8 episodes = 1 024 rollouts per iteration
    # A few minutes on 2 CPU cores: what the README's first command runs.
    "smoke": {"iterations": 3, "directions": 4, "top": 2, "episodes_per_direction": 1,
              "episode_seconds": 1.0, "checkpoint_every": 1},
}

# The baselines' trainers (baselines.py; `python -m mjx_digit.train --algo ppo|brax-ars`): keyword arguments of
# brax's `ppo.train` / `ars.train`, plus `episode_seconds`. PPO's network: two hidden layers of 64 for the
# policy (Section V-A's compact network), brax's value network. brax-ARS: a dense linear policy from zero
# on the paper's task-space observation and action (the walk controller), "default" at brax's own
# settings, "full" at our ARS batch (1 024 rollouts per iteration: 512 directions, antithetic). PPO's
# "smoke" (the tests, CPU) evaluates once, at the end: with num_evals > 1 brax also evaluates the initial
# policy, and XLA compiles its evaluation unroll a second time for it (~85 s of a ~390 s CPU run).
ALGOS = ("ars", "ppo", "brax-ars")
BASELINE_PRESETS: dict[str, dict[str, dict[str, Any]]] = {
    "ppo": {
        "full": {"num_timesteps": 60_000_000, "num_envs": 4096, "batch_size": 1024, "num_minibatches": 32,
                 "unroll_length": 20, "num_updates_per_batch": 4, "learning_rate": 3e-4, "entropy_cost": 1e-2,
                 "discounting": 0.97, "reward_scaling": 0.1, "num_evals": 20, "num_eval_envs": 1024,
                 "normalize_observations": True, "max_grad_norm": 1.0, "episode_seconds": 7.5,
                 # brax's auto-reset returns an environment to its first state (the same terrain): new terrains
                 # and initial states for every environment between evaluations
                 "num_resets_per_eval": 1},
        "smoke": {"num_timesteps": 1_600, "num_envs": 8, "batch_size": 8, "num_minibatches": 2, "unroll_length": 5,
                  "num_updates_per_batch": 1, "learning_rate": 3e-4, "entropy_cost": 1e-2, "discounting": 0.97,
                  "reward_scaling": 0.1, "num_evals": 1, "num_eval_envs": 8, "normalize_observations": True,
                  "episode_seconds": 0.4},
    },
    "brax-ars": {
        # eval_every (env steps, of live episodes as brax counts them; baselines._run_brax_ars turns it into brax's
        # num_evals): default, one evaluation per 2-11 epochs of 120 episodes (113 K steps when all 938 control
        # steps of every episode live, 18 K when they fall at 1.2 s, as from zero); full, per 1-5 epochs of
        # 1 024 episodes. num_timesteps is an upper bound: the time cap (--max-minutes) ends a run.
        "default": {"num_timesteps": 100_000_000, "number_of_directions": 60, "top_directions": 20, "step_size": 0.015,
                    "exploration_noise_std": 0.025, "normalize_observations": False, "eval_every": 200_000,
                    "num_eval_envs": 128, "episode_seconds": 7.5},
        "full": {"num_timesteps": 100_000_000, "number_of_directions": 512, "top_directions": 256, "step_size": 0.015,
                 "exploration_noise_std": 0.025, "normalize_observations": True, "eval_every": 800_000,
                 "num_eval_envs": 1024, "episode_seconds": 7.5},
        "smoke": {"num_timesteps": 400, "number_of_directions": 4, "top_directions": 2, "step_size": 0.015,
                  "exploration_noise_std": 0.025, "normalize_observations": True, "eval_every": 200, "num_eval_envs": 4,
                  "episode_seconds": 0.4},
    },
}
