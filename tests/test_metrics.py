"""Section V's metrics (metrics.py) and pushes (disturbance.py) on synthetic trajectories with known answers."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_digit import disturbance, metrics
from mjx_digit.config import EvalConfig

CFG = EvalConfig()
DT = 0.008
MASS = 50.0


def _trajectory(T=200, fall_at=None):
    """A robot walking 0.25 m/s along its heading for T steps: roll 1 deg (in band) on even steps and 2 deg
    (out) on odd ones, pitch 3 deg, yaw error 6 deg on the last 10 steps, height error +0.01 m, velocity error
    0.1 m/s, motors doing |tau qdot| = 24 W of which 18 W positive, falling at step `fall_at`."""
    rows = []
    for t in range(T):
        fell = fall_at is not None and t >= fall_at
        rows.append(dict(
            rpy=np.radians([1.0 if t % 2 == 0 else 2.0, 3.0, 0.0]),
            heading_err=math.radians(6.0 if t >= T - 10 else 0.0),
            height_err=0.01, along=0.25 * DT * (t + 1), vel=np.array([0.25, -0.05 if t % 2 else 0.05]), vel_err=0.1,
            work_abs=24.0 * DT, work_pos=18.0 * DT, fell=fell))
    return rows


def _run(rows, xp):
    acc, fell = metrics.init(xp), False
    for r in rows:
        was = not fell
        fell = fell or r["fell"]
        acc = metrics.update(acc, was and not fell, fell, rpy=xp.asarray(r["rpy"]), heading_err=r["heading_err"],
                             height_err=r["height_err"], along=r["along"], vel=xp.asarray(r["vel"]), vel_err=r["vel_err"],
                             work_abs=r["work_abs"], work_pos=r["work_pos"], cfg=CFG, xp=xp)
    return metrics.finish(acc, DT, MASS, CFG)


def test_metrics_of_a_known_walk():
    m = _run(_trajectory(), np)
    assert m["success"] == 1.0 and m["steps"] == 200
    assert m["distance_m"] == pytest.approx(0.4)  # 0.25 m/s for 1.6 s
    assert m["speed_mps"] == pytest.approx(0.25)
    assert m["roll_deg_max"] == pytest.approx(2.0) and m["pitch_deg_max"] == pytest.approx(3.0)
    assert m["yaw_err_deg_max"] == pytest.approx(6.0) and m["height_err_m_max"] == pytest.approx(0.01)
    assert m["in_roll_frac"] == pytest.approx(0.5) and m["in_pitch_frac"] == 1.0
    assert m["in_yaw_frac"] == pytest.approx(0.95) and m["in_height_frac"] == 1.0
    assert m["in_band_frac"] == pytest.approx(0.475)  # even steps among the first 190
    # CoT = 24 W * 1.6 s / (50 kg * 9.81 * 0.4 m), positive work 18 W
    assert m["cot"] == pytest.approx(24.0 * 1.6 / (MASS * 9.81 * 0.4))
    assert m["cot_pos"] == pytest.approx(18.0 * 1.6 / (MASS * 9.81 * 0.4))
    assert m["tracking_err_mps_mean"] == pytest.approx(0.1) and m["tracking_err_mps_max"] == pytest.approx(0.1)
    assert m["vx_mean_mps"] == pytest.approx(0.25) and m["vy_mean_mps"] == pytest.approx(0.0, abs=1e-12)  # the sway averages out
    assert m["heading_err_deg_mean"] == pytest.approx(0.3) and m["heading_err_deg_max"] == pytest.approx(6.0)


def test_a_fall_ends_the_counting():
    m = _run(_trajectory(fall_at=40), np)
    assert m["success"] == 0.0 and m["steps"] == 40
    assert m["distance_m"] == pytest.approx(0.25 * DT * 40)  # at the last live step
    assert math.isnan(m["cot"]) and math.isnan(m["cot_pos"])  # 8 cm: too short for a cost of transport


def test_jax_scan_gives_the_numpy_numbers():
    rows = _trajectory(fall_at=150)
    stacked = {k: jnp.asarray(np.array([r[k] for r in rows], np.float32)) for k in rows[0]}

    def body(carry, r):
        acc, fell = carry
        was = ~fell
        fell = fell | r["fell"].astype(bool)
        acc = metrics.update(acc, was & ~fell, fell, rpy=r["rpy"], heading_err=r["heading_err"], height_err=r["height_err"],
                             along=r["along"], vel=r["vel"], vel_err=r["vel_err"], work_abs=r["work_abs"],
                             work_pos=r["work_pos"], cfg=CFG, xp=jnp)
        return (acc, fell), None

    (acc, _), _ = jax.lax.scan(body, (metrics.init(jnp), jnp.asarray(False)), stacked)
    got, want = metrics.finish(acc, DT, MASS, CFG), _run(rows, np)
    for k in metrics.EPISODE_KEYS:
        np.testing.assert_allclose(got[k], want[k], rtol=1e-5, err_msg=k)


def test_power_absolute_and_positive():
    tau, qd = np.array([2.0, -2.0, 1.0]), np.array([3.0, 3.0, 0.0])
    p_abs, p_pos = metrics.power(tau, qd, np)
    assert p_abs == 12.0 and p_pos == 6.0


def test_summary_pools_episodes_and_leaves_undefined_cot_out():
    ep = {k: np.array([1.0, 0.0]) for k in metrics.EPISODE_KEYS}
    ep["cot"] = np.array([0.4, np.nan])
    ep["cot_pos"] = np.array([np.nan, np.nan])
    s = metrics.summary(ep)
    assert s["success_rate"] == 0.5 and s["cot_mean"] == pytest.approx(0.4) and s["cot_std"] == 0.0
    assert s["cot_pos_mean"] is None


def test_push_force_window_and_direction():
    pushes = disturbance.parse_pushes(["120,0.1,90,4", "50,0.5,0"])  # left at 4 s; forward at the default 2 s
    assert pushes.shape == (2, 4) and pushes[1, 3] == disturbance.DEFAULT_AT_S
    np.testing.assert_allclose(disturbance.force(pushes, 3.99, 0.0, np), 0.0, atol=1e-9)
    np.testing.assert_allclose(disturbance.force(pushes, 4.05, 0.0, np), [0.0, 120.0, 0.0], atol=1e-4)
    np.testing.assert_allclose(disturbance.force(pushes, 4.1, 0.0, np), 0.0, atol=1e-9)  # [start, start + duration)
    np.testing.assert_allclose(disturbance.force(pushes, 2.2, 0.0, np), [50.0, 0.0, 0.0], atol=1e-4)
    # the direction is relative to the robot's heading: facing +y, "left" is -x
    np.testing.assert_allclose(disturbance.force(pushes, 4.05, math.pi / 2, np), [-120.0, 0.0, 0.0], atol=1e-4)
    np.testing.assert_allclose(disturbance.force(jnp.asarray(pushes), 4.05, 0.0, jnp), [0.0, 120.0, 0.0], atol=1e-3)
    np.testing.assert_array_equal(disturbance.pad(pushes, 3)[2], 0.0)
    assert disturbance.force(np.zeros((0, 4)), 1.0, 0.0, np).tolist() == [0.0, 0.0, 0.0]


@pytest.mark.parametrize("spec, words", [("120,0.1", "got 2"), ("x,0.1,90", "not a number"), ("120,0.1,inf", "not finite"),
                                         ("-1,0.1,90", "outside"), ("120,0,90", "must be > 0"), ("120,0.1,90,-1", ">= 0")])
def test_bad_push_specs_are_named(spec, words):
    with pytest.raises(disturbance.PushSpecError, match=words) as info:
        disturbance.parse_push(spec)
    assert spec in str(info.value)
