"""Dynamics randomisation: what differs between training rollouts besides the terrain and the initial
joint noise (Section IV-B trains on nominal dynamics; the real robot differs from any one model).

`sample(key, n, cfg, n_body, n_dof)` draws a batch of `Dynamics` (config.RandomizationConfig: body masses
and inertias (each body's factor times one for the whole robot), centres of mass, foot friction, motor
strength (each motor's factor times one for all of them), joint damping, a command delay, observation
noise); `apply(mx, dyn)` is the model a member simulates (traceable: inside the vmapped episode, so each
member gets its own model fields and nothing recompiles); `nominal` is the identity draw (every factor 1,
every offset 0: the episode computes exactly what it computes without randomisation). The strength,
delay and noise act in the environment's step (env.py, rollout.simulate_mjx); pushes during training
episodes are drawn by `sample_pushes` in the push format of disturbance.py.

Not randomised: the quantities MJX derives from masses at put_model (`body_subtreemass`, the
constraint solver's `*_invweight0` scaling) keep their nominal values.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp

from mjx_digit.config import SIM_TIMESTEP, ControlConfig, RandomizationConfig


class Dynamics(NamedTuple):
    """One member's dynamics (or a batch: leading axis)."""

    mass_scale: object  # (n_body,) times body_mass and body_inertia
    com_offset: object  # (n_body, 3) m, added to body_ipos
    friction: object  # () sliding friction of the foot-ground contact pairs, in both tangent directions
    strength: object  # (2, 6) times each leg motor's torque and torque limit
    damping_scale: object  # (n_dof,) times dof_damping
    delay_steps: object  # () int32, simulation steps the joint command arrives late
    obs_noise: object  # (12,) std of the Gaussian noise added to each observation
    contact_timeconst: object  # () s, time constant of the foot-ground contact (pair_solref[:, 0]; the model: 0.008)
    torque_speed: object  # () 1.0: the motors' torque-speed envelope (actuator.py), 0.0: ideal torque sources
    toe_coupling: object  # () 1.0: the toe motors' diamond of pitch/roll torques (actuator.py), 0.0: a box


def nominal(n_body: int, n_dof: int, friction: float = 1.0, timeconst: float = 0.008) -> Dynamics:
    """The model as it is (friction, timeconst: the model's foot pairs' coefficient and solref time constant)."""
    zero = jnp.asarray(0.0, jnp.float32)
    return Dynamics(jnp.ones(n_body), jnp.zeros((n_body, 3)), jnp.asarray(friction, jnp.float32), jnp.ones((2, 6)),
                    jnp.ones(n_dof), jnp.asarray(0, jnp.int32), jnp.zeros(12), jnp.asarray(timeconst, jnp.float32), zero, zero)


def sample(key, n: int, cfg: RandomizationConfig, n_body: int, n_dof: int, obs_scale) -> Dynamics:
    """n draws (leading axis n). obs_scale: (12,) typical spread of each observation."""
    k = jax.random.split(key, 7)
    u = lambda kk, shape, lohi: jax.random.uniform(kk, shape, minval=lohi[0], maxval=lohi[1])  # noqa: E731
    # the whole-robot factors (keys of their own, so every draw below is what it was before they existed)
    robot_mass = u(jax.random.fold_in(key, 8), (n, 1), cfg.robot_mass_scale)
    robot_strength = u(jax.random.fold_in(key, 9), (n, 1, 1), cfg.robot_strength)
    return Dynamics(
        mass_scale=u(k[0], (n, n_body), cfg.mass_scale) * robot_mass,
        com_offset=u(k[1], (n, n_body, 3), (-cfg.com_offset, cfg.com_offset)),
        friction=u(k[2], (n,), cfg.friction),
        strength=u(k[3], (n, 2, 6), cfg.motor_strength) * robot_strength,
        damping_scale=u(k[4], (n, n_dof), cfg.damping_scale),
        delay_steps=jax.random.randint(k[5], (n,), 0, cfg.max_delay_steps + 1),
        obs_noise=jnp.broadcast_to(cfg.obs_noise * jnp.asarray(obs_scale, jnp.float32), (n, 12)),
        # (a key of its own, so the draws above are those of before these fields existed)
        contact_timeconst=u(jax.random.fold_in(key, 7), (n,), cfg.contact_timeconst),
        torque_speed=jnp.full((n,), float(cfg.torque_speed), jnp.float32),
        toe_coupling=jnp.full((n,), float(cfg.toe_coupling), jnp.float32),
    )


def apply(mx, dyn: Dynamics):
    """mjx.Model `mx` with one member's dynamics (the world body, index 0, keeps its zero mass)."""
    # both sliding coefficients (the pairs are condim 3: columns 0 and 1 are the contact's two tangent
    # directions; setting column 0 alone left the fore-aft one at the model's 1.0 until session 36)
    friction = mx.pair_friction.at[:, :2].set(dyn.friction)  # the member's scalar, broadcast over the pairs
    solref = mx.pair_solref.at[:, 0].set(dyn.contact_timeconst)
    return mx.tree_replace({
        "pair_solref": solref,
        "body_mass": mx.body_mass * dyn.mass_scale,
        "body_inertia": mx.body_inertia * dyn.mass_scale[:, None],
        "body_ipos": mx.body_ipos + jnp.asarray(dyn.com_offset).at[0].set(0.0),
        "pair_friction": friction,
        "dof_damping": mx.dof_damping * dyn.damping_scale,
    })


def sample_pushes(key, n: int, cfg: RandomizationConfig):
    """(n, 1, 4) pushes (disturbance.py: force N, seconds, direction deg from the heading, start s); an
    episode without a push has force 0."""
    k = jax.random.split(key, 4)
    on = jax.random.uniform(k[0], (n,)) < cfg.push_probability
    force = jnp.where(on, jax.random.uniform(k[1], (n,), minval=cfg.push_force[0], maxval=cfg.push_force[1]), 0.0)
    direction = jax.random.uniform(k[2], (n,), minval=0.0, maxval=360.0)
    start = jax.random.uniform(k[3], (n,), minval=cfg.push_window[0], maxval=cfg.push_window[1])
    return jnp.stack([force, jnp.full((n,), cfg.push_seconds), direction, start], axis=-1)[:, None, :]


def draw(key, n: int, cfg: RandomizationConfig, n_body: int, n_dof: int, obs_scale):
    """n episodes' randomisation from one key: (sample's Dynamics, sample_pushes' pushes), the dynamics and
    the push from the key's two halves. The MJX trainer's rollouts (env) and the native fine-tune
    (experiments/native_finetune.py) both draw so."""
    k_dyn, k_push = jax.random.split(key)
    return sample(k_dyn, n, cfg, n_body, n_dof, obs_scale), sample_pushes(k_push, n, cfg)


# ---------------------------------------------------------------------------------------------------
# A fixed shift of the dynamics, for evaluation (Scenario.dynamics, `evaluate --dynamics`)

SPEC_KEYS = {  # name: (what, lowest, highest)
    "mass": ("every body's mass and inertia times this", 0.2, 5.0),
    "friction": ("the foot-ground sliding friction coefficient (the model: 1.0)", 0.05, 3.0),
    "strength": ("every leg motor's torque and limit times this", 0.2, 2.0),
    "damping": ("every joint's damping times this", 0.0, 10.0),
    "delay_ms": ("the joint command reaches the motors this much later (rounded up to whole simulation steps: 4 ms, or timestep_ms)", 0.0, 8.0),
    "obs_noise": ("Gaussian noise on each observation, std as a fraction of its spread while walking", 0.0, 2.0),
    # no shorter than two simulation steps (MuJoCo's refsafe would simulate it as two): below 0.008 s with timestep_ms
    "contact_s": ("time constant of the foot-ground contact, s (the model: 0.008; a public Digit model: 0.005)", 0.001, 0.1),
    "torque_speed": ("1: the motors' torque-speed envelope (actuator.py); 0: ideal torque sources", 0.0, 1.0),
    "toe_coupling": ("1: the toe motors' diamond of pitch/roll torques (actuator.py); 0: independent limits", 0.0, 1.0),
    # native MuJoCo only (evaluation refuses it for MJX, whose compiled episode has the model's timestep)
    "timestep_ms": ("the simulation and motor-loop period, ms, native MuJoCo only (the model: 4; a public Digit model "
                    "and Digit's motor loop: 0.5); it divides ControlConfig.pose_lag (4 ms)", 0.25, 4.0),
}


class DynamicsSpecError(ValueError):
    """A malformed --dynamics spec."""


def parse_spec(spec: str) -> dict:
    """`KEY=VALUE,...` (SPEC_KEYS; "" or "nominal": none) as {key: float}; DynamicsSpecError naming the problem."""
    out = {}
    text = spec.strip()
    if text in ("", "nominal"):
        return out
    for item in text.split(","):
        key, eq, value = item.partition("=")
        key = key.strip()
        if not eq or key not in SPEC_KEYS:
            raise DynamicsSpecError(f"dynamics spec {spec!r}: {item.strip()!r} is not KEY=VALUE with KEY one of "
                                    f"{', '.join(SPEC_KEYS)}")
        if key in out:
            raise DynamicsSpecError(f"dynamics spec {spec!r}: {key} given twice")
        try:
            v = float(value)
        except ValueError:
            raise DynamicsSpecError(f"dynamics spec {spec!r}: {key}={value.strip()!r} is not a number") from None
        what, lo, hi = SPEC_KEYS[key]
        if not lo <= v <= hi:  # False for NaN
            raise DynamicsSpecError(f"dynamics spec {spec!r}: {key}={v} is outside [{lo}, {hi}] ({what})")
        out[key] = v
    dt = spec_timestep(out)
    lag = ControlConfig().pose_lag / dt
    if "timestep_ms" in out and abs(lag - round(lag)) > 1e-6:
        raise DynamicsSpecError(f"dynamics spec {spec!r}: timestep_ms={out['timestep_ms']} does not divide the controller's "
                                f"{1000 * ControlConfig().pose_lag:g} ms pose lag (and 8 ms control step): try 4, 2, 1, 0.5 or 0.25")
    if "contact_s" in out and out["contact_s"] < 2.0 * dt - 1e-12:
        fine = next(ms for ms in (4.0, 2.0, 1.0, 0.5, 0.25) if 2.0 * ms / 1000.0 <= out["contact_s"] + 1e-12)
        raise DynamicsSpecError(f"dynamics spec {spec!r}: contact_s={out['contact_s']} is shorter than two simulation steps "
                                f"({2 * dt:g} s at {1000 * dt:g} ms), which MuJoCo simulates as {2 * dt:g} s (refsafe); "
                                f"add timestep_ms={fine:g} or finer (native only)")
    return out


def spec_timestep(values: dict) -> float:
    """The simulation timestep (s) of parsed spec values: their timestep_ms, else the model's SIM_TIMESTEP."""
    return values.get("timestep_ms", 1000.0 * SIM_TIMESTEP) / 1000.0


def from_spec(spec: str, n_body: int, n_dof: int, friction: float, timestep: float, obs_scale, timeconst: float = 0.008) -> Dynamics:
    """The Dynamics (NumPy) of a spec; keys not given keep the model's value (friction, timeconst: its foot
    pairs' friction and solref time constant; timestep: its simulation step, s, unless the spec sets
    timestep_ms, which apply_native's `timestep` then sets and the delay is counted in)."""
    import numpy as np

    v = parse_spec(spec)
    dt = v["timestep_ms"] / 1000.0 if "timestep_ms" in v else timestep
    steps = int(math.ceil(v.get("delay_ms", 0.0) / (1000.0 * dt) - 1e-9))
    return Dynamics(np.full(n_body, v.get("mass", 1.0), np.float32), np.zeros((n_body, 3), np.float32),
                    np.float32(v.get("friction", friction)), np.full((2, 6), v.get("strength", 1.0), np.float32),
                    np.full(n_dof, v.get("damping", 1.0), np.float32), np.int32(steps),
                    (v.get("obs_noise", 0.0) * np.asarray(obs_scale, np.float32)).astype(np.float32),
                    np.float32(v.get("contact_s", timeconst)), np.float32(v.get("torque_speed", 0.0) >= 0.5),
                    np.float32(v.get("toe_coupling", 0.0) >= 0.5))


def apply_native(m, dyn: Dynamics, timestep: float | None = None):
    """A copy of native MjModel `m` with the model part of `dyn` (what `apply` does to an mjx.Model), and
    `timestep` (s; None: m's) as its simulation step (a spec's timestep_ms: from_spec counted its delay in it)."""
    import copy

    import numpy as np

    out = copy.copy(m)
    if timestep is not None:
        out.opt.timestep = timestep
    scale = np.asarray(dyn.mass_scale, np.float64)
    out.body_mass[:] = m.body_mass * scale
    out.body_inertia[:] = m.body_inertia * scale[:, None]
    offset = np.asarray(dyn.com_offset, np.float64).copy()
    offset[0] = 0.0
    out.body_ipos[:] = m.body_ipos + offset
    out.pair_friction[:, :2] = float(dyn.friction)  # both tangent directions (as apply)
    tc = float(dyn.contact_timeconst)
    # the Dynamics carries float32: the model's own time constant (the nominal draw) stays the float64 it is
    out.pair_solref[:, 0] = np.where(np.float32(m.pair_solref[:, 0]) == np.float32(tc), m.pair_solref[:, 0], tc)
    out.dof_damping[:] = m.dof_damping * np.asarray(dyn.damping_scale, np.float64)
    return out
