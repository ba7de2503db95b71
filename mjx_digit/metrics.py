"""Per-episode metrics of Section V, accumulated step by step inside an episode loop, over `xp`.

The same three functions serve the compiled MJX episode (env.episode, inside its `lax.scan`, so a GPU
sweep of thousands of episodes needs no host loop) and the native MuJoCo episode (rollout.native_episode,
over NumPy): `init` an accumulator, `update` it once per control step, `finish` it into per-episode
numbers; `summary` reduces a batch of episodes to the JSON summary of `python -m mjx_digit.evaluate`.

A control step counts ("live") when the robot had not fallen before it and has not fallen by its end.

- distance: along the commanded heading, from the start to the pelvis at the last live step (m);
- steps: live control steps; success: the episode never fell (nor went non-finite);
- torso bands (config.EvalConfig, the paper's Section V-A): roll |psi| <= 1.5 deg, pitch |theta| <= 4 deg,
  yaw error |phi^d - phi| <= 5 deg, pelvis height above the terrain under it within 0.02 m of the nominal
  height: the extremes over live steps and the share of live steps inside each band and inside all four;
- cost of transport, the mechanical CoT of Siekmann et al. 2021 (the paper's reference [siekmann2021blind]),

      CoT = ( integral over the live part of sum_j |tau_j qdot_j| dt ) / ( m g d ),

  tau_j, qdot_j the torque and velocity of the 12 leg motors at the simulation rate, m the robot's total
  mass, g gravity and d the distance walked; `cot_pos` counts positive work only (max(tau_j qdot_j, 0)),
  the variant for drives that cannot recover energy. Undefined (NaN) when d < EvalConfig.cot_min_distance;
- command tracking: |(v_x, v_y) - (v_x^d, v_y^d)| in the heading frame (the controller's filtered torso
  velocity) and |e_phi|, mean and worst over live steps; and the mean (v_x, v_y) itself, which says
  whether the commanded velocity was reached on average (the error's mean also holds the stride's sway);
  also over the "settled" live steps only, those whose (v_x^d, v_y^d) did not change in the step (all of
  them under a held command; under a ramp, the steps after it reached its goal).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from mjx_digit.config import EvalConfig


class Acc(NamedTuple):
    """Running sums and extremes of one episode (scalars; a batch has a leading axis)."""

    steps: object  # live control steps
    fell: object  # bool: the robot fell (or the state went non-finite)
    distance: object  # m along the heading, at the last live step
    roll_max: object  # rad, |psi|
    pitch_max: object  # rad, |theta|
    yaw_err_max: object  # rad, |e_phi|
    height_err_max: object  # m, |h - nominal|
    in_roll: object  # live steps inside each band ...
    in_pitch: object
    in_yaw: object
    in_height: object
    in_all: object  # ... and inside all four at once
    work_abs: object  # J, integral of sum |tau qdot|
    work_pos: object  # J, integral of sum max(tau qdot, 0)
    vel_err_sum: object  # m/s summed over live steps
    vel_err_max: object
    heading_err_sum: object  # rad summed over live steps
    heading_err_max: object
    vx_sum: object  # m/s, heading-frame velocity (v_x, v_y) summed over live steps
    vy_sum: object
    settled_steps: object  # live steps whose commanded (v_x^d, v_y^d) did not change in the step
    vx_settled_sum: object  # m/s, (v_x, v_y) summed over those
    vy_settled_sum: object


def init(xp) -> Acc:
    z = xp.asarray(0.0)
    return Acc(z, xp.asarray(False), *([z] * 21))


def update(acc: Acc, live, fell, *, rpy, heading_err, height_err, along, vel, vel_err, work_abs, work_pos,
           cfg: EvalConfig, xp, settled=True) -> Acc:
    """One control step. live: the step counts (see the module docstring); fell: the robot has fallen by
    the end of this step; rpy: torso roll, pitch, yaw (rad); heading_err: e_phi (rad); height_err: pelvis
    height above the terrain minus the nominal height (m); along: distance from the start along the
    commanded heading (m); vel: (v_x, v_y) in the heading frame (m/s); vel_err: |(v_x, v_y) - (v_x^d,
    v_y^d)| (m/s); work_abs, work_pos: the motors' work during the step (J, see `power`); settled: the
    commanded (v_x^d, v_y^d) did not change in the step."""
    w = xp.where(live, 1.0, 0.0)
    roll, pitch, yaw, h = xp.abs(rpy[0]), xp.abs(rpy[1]), xp.abs(heading_err), xp.abs(height_err)
    in_r = roll <= math.radians(cfg.roll_band_deg)
    in_p = pitch <= math.radians(cfg.pitch_band_deg)
    in_y = yaw <= math.radians(cfg.yaw_band_deg)
    in_h = h <= cfg.height_band_m

    def mx(old, new):
        return xp.where(live, xp.maximum(old, new), old)

    return Acc(
        steps=acc.steps + w,
        fell=acc.fell | fell,
        distance=xp.where(live, along, acc.distance),
        roll_max=mx(acc.roll_max, roll),
        pitch_max=mx(acc.pitch_max, pitch),
        yaw_err_max=mx(acc.yaw_err_max, yaw),
        height_err_max=mx(acc.height_err_max, h),
        in_roll=acc.in_roll + w * in_r,
        in_pitch=acc.in_pitch + w * in_p,
        in_yaw=acc.in_yaw + w * in_y,
        in_height=acc.in_height + w * in_h,
        in_all=acc.in_all + w * (in_r & in_p & in_y & in_h),
        work_abs=acc.work_abs + w * work_abs,
        work_pos=acc.work_pos + w * work_pos,
        vel_err_sum=acc.vel_err_sum + w * vel_err,
        vel_err_max=mx(acc.vel_err_max, vel_err),
        heading_err_sum=acc.heading_err_sum + w * yaw,
        heading_err_max=mx(acc.heading_err_max, yaw),
        vx_sum=acc.vx_sum + w * vel[0],
        vy_sum=acc.vy_sum + w * vel[1],
        settled_steps=acc.settled_steps + w * settled,
        vx_settled_sum=acc.vx_settled_sum + w * settled * vel[0],
        vy_settled_sum=acc.vy_settled_sum + w * settled * vel[1],
    )


def power(torque, qvel, xp):
    """(sum_j |tau_j qdot_j|, sum_j max(tau_j qdot_j, 0)) of the leg motors: the mechanical power (W) the
    cost of transport integrates, absolute and positive-only."""
    p = torque * qvel
    return xp.sum(xp.abs(p)), xp.sum(xp.maximum(p, 0.0))


# Per-episode numbers `finish` returns (arrays over the episodes), in this order.
EPISODE_KEYS = ("success", "steps", "distance_m", "speed_mps", "roll_deg_max", "pitch_deg_max", "yaw_err_deg_max",
                "height_err_m_max", "in_band_frac", "in_roll_frac", "in_pitch_frac", "in_yaw_frac", "in_height_frac",
                "cot", "cot_pos", "tracking_err_mps_mean", "tracking_err_mps_max", "heading_err_deg_mean",
                "heading_err_deg_max", "vx_mean_mps", "vy_mean_mps", "settled_frac", "vx_settled_mps", "vy_settled_mps")


def finish(acc: Acc, control_dt: float, mass, cfg: EvalConfig = EvalConfig()) -> dict[str, np.ndarray]:
    """Per-episode metrics (NumPy float64 arrays, one value per episode) from accumulators; mass (kg): the
    robot's, or one per episode (a mass shift)."""
    a = Acc(*(np.asarray(x, np.float64) for x in acc))
    steps = np.maximum(a.steps, 1.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        walked = a.distance >= cfg.cot_min_distance
        denom = mass * cfg.gravity * a.distance
        out = {
            "success": (a.fell == 0).astype(np.float64),
            "steps": a.steps,
            "distance_m": a.distance,
            "speed_mps": a.distance / (steps * control_dt),
            "roll_deg_max": np.rad2deg(a.roll_max),
            "pitch_deg_max": np.rad2deg(a.pitch_max),
            "yaw_err_deg_max": np.rad2deg(a.yaw_err_max),
            "height_err_m_max": a.height_err_max,
            "in_band_frac": a.in_all / steps,
            "in_roll_frac": a.in_roll / steps,
            "in_pitch_frac": a.in_pitch / steps,
            "in_yaw_frac": a.in_yaw / steps,
            "in_height_frac": a.in_height / steps,
            "cot": np.where(walked, a.work_abs / denom, np.nan),
            "cot_pos": np.where(walked, a.work_pos / denom, np.nan),
            "tracking_err_mps_mean": a.vel_err_sum / steps,
            "tracking_err_mps_max": a.vel_err_max,
            "heading_err_deg_mean": np.rad2deg(a.heading_err_sum / steps),
            "heading_err_deg_max": np.rad2deg(a.heading_err_max),
            "vx_mean_mps": a.vx_sum / steps,
            "vy_mean_mps": a.vy_sum / steps,
            "settled_frac": a.settled_steps / steps,
            # NaN where no live step was settled (a ramp that never reached its goal)
            "vx_settled_mps": np.where(a.settled_steps > 0, a.vx_settled_sum / np.maximum(a.settled_steps, 1.0), np.nan),
            "vy_settled_mps": np.where(a.settled_steps > 0, a.vy_settled_sum / np.maximum(a.settled_steps, 1.0), np.nan),
        }
    return out


def _nanstat(f, x) -> float | None:
    x = np.asarray(x, np.float64)
    x = x[np.isfinite(x)]
    return float(f(x)) if x.size else None


def summary(ep: dict[str, np.ndarray]) -> dict[str, float | None]:
    """The batch summary (JSON keys of `python -m mjx_digit.evaluate`): rates and means over episodes,
    worst values over episodes; the CoT's mean and std over the episodes where it is defined (None if
    none is)."""
    return {
        "success_rate": float(np.mean(ep["success"])),
        "steps_mean": float(np.mean(ep["steps"])),
        "distance_m_mean": float(np.mean(ep["distance_m"])),
        "distance_m_min": float(np.min(ep["distance_m"])),
        "speed_mps_mean": float(np.mean(ep["speed_mps"])),
        "roll_deg_max": float(np.max(ep["roll_deg_max"])),
        "pitch_deg_max": float(np.max(ep["pitch_deg_max"])),
        "yaw_err_deg_max": float(np.max(ep["yaw_err_deg_max"])),
        "height_err_m_max": float(np.max(ep["height_err_m_max"])),
        "in_band_frac": float(np.mean(ep["in_band_frac"])),
        "in_roll_frac": float(np.mean(ep["in_roll_frac"])),
        "in_pitch_frac": float(np.mean(ep["in_pitch_frac"])),
        "in_yaw_frac": float(np.mean(ep["in_yaw_frac"])),
        "in_height_frac": float(np.mean(ep["in_height_frac"])),
        "cot_mean": _nanstat(np.mean, ep["cot"]),
        "cot_std": _nanstat(np.std, ep["cot"]),
        "cot_pos_mean": _nanstat(np.mean, ep["cot_pos"]),
        "cot_pos_std": _nanstat(np.std, ep["cot_pos"]),
        "tracking_err_mps_mean": float(np.mean(ep["tracking_err_mps_mean"])),
        "tracking_err_mps_max": float(np.max(ep["tracking_err_mps_max"])),
        "heading_err_deg_mean": float(np.mean(ep["heading_err_deg_mean"])),
        "heading_err_deg_max": float(np.max(ep["heading_err_deg_max"])),
        "vx_mean_mps": float(np.mean(ep["vx_mean_mps"])),
        "vy_mean_mps": float(np.mean(ep["vy_mean_mps"])),
        "settled_frac": float(np.mean(ep["settled_frac"])),
        "vx_settled_mps": _nanstat(np.mean, ep["vx_settled_mps"]),
        "vy_settled_mps": _nanstat(np.mean, ep["vy_settled_mps"]),
    }
