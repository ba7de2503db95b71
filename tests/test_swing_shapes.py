"""The two swing-target shapes of session 39 (ControlConfig.swing_touchdown_sweep and soft_landing,
trajectory.swing_parts): the sweep off in every task, the soft landing on in the two terrain tasks (stair since
session 40, slope since 41) and off in the command task;
on, they keep the ellipse's end points and apex and change only how the target arrives at the landing point."""

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_digit import trajectory
from mjx_digit.config import ControlConfig, control_config

START, LAND = np.array([-0.12, 0.05, -0.90]), np.array([0.10, 0.03, -0.87])


def _paper(tau, cfg):
    b = 0.5 * (1 - np.cos(np.pi * tau))
    return START + (LAND - START) * b + np.array([0.0, 0.0, cfg.swing_height * np.sin(np.pi * tau)])


def _rate(cfg, tau, h=1e-6):
    """d(target)/d(tau), central difference (one-sided at the ends)."""
    lo, hi = max(tau - h, 0.0), min(tau + h, 1.0)
    return (trajectory.swing_point(hi, START, LAND, cfg, np) - trajectory.swing_point(lo, START, LAND, cfg, np)) / (hi - lo)


def test_the_sweep_is_off_everywhere_the_soft_landing_only_on_terrain_tasks_and_off_the_target_is_the_paper_ellipse():
    for task in ("slope", "stair", "command"):
        cfg = control_config(task)
        assert cfg.swing_touchdown_sweep == 0.0 and cfg.soft_landing is (task != "command")  # sessions 40, 41
        # the terrain tasks land with the same stance toe-pitch damping (kd 5); the command task the default 0
        assert cfg.stance_kd[4] == (5.0 if task != "command" else 0.0)
        cfg = dataclasses.replace(cfg, soft_landing=False)
        for tau in np.linspace(0.0, 1.0, 11):
            np.testing.assert_allclose(trajectory.swing_point(tau, START, LAND, cfg, np), _paper(tau, cfg), atol=1e-12)


def test_the_touchdown_sweep_arrives_moving_forward_at_c_times_the_travel_and_keeps_the_ends():
    base = dataclasses.replace(control_config("slope"), soft_landing=False)  # the sweep alone on the ellipse
    cfg = dataclasses.replace(base, swing_touchdown_sweep=0.5)
    for tau in (0.0, 1.0):
        np.testing.assert_allclose(trajectory.swing_point(tau, START, LAND, cfg, np), _paper(tau, base), atol=1e-12)
    # the paper's target arrives at rest in the hip frame; this one with 0.5 x the travel per unit phase forward
    assert _rate(base, 1.0)[0] == pytest.approx(0.0, abs=1e-5)
    assert _rate(cfg, 1.0)[0] == pytest.approx(0.5 * (LAND[0] - START[0]), rel=1e-4)
    assert _rate(cfg, 0.0)[0] == pytest.approx(0.0, abs=1e-5)  # lift-off as before
    for tau in np.linspace(0.05, 0.95, 19):
        new, old = trajectory.swing_point(tau, START, LAND, cfg, np), _paper(tau, base)
        assert new[0] < old[0]  # behind the ellipse on the way (by 0.5 x 4/27 of the travel at most)
        assert old[0] - new[0] <= 0.5 * 4 / 27 * (LAND[0] - START[0]) + 1e-12
        assert new[2] == pytest.approx(old[2], abs=1e-12)  # the height is the ellipse's
    for bad in (1.5, -2.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="swing_touchdown_sweep"):
            dataclasses.replace(base, swing_touchdown_sweep=bad)


def test_the_soft_landing_keeps_the_apex_and_comes_down_to_rest():
    base = dataclasses.replace(control_config("stair"), soft_landing=False)
    cfg = control_config("stair")
    assert cfg.soft_landing
    for tau in np.linspace(0.0, 0.5, 6):  # the first half and the apex: the ellipse's
        np.testing.assert_allclose(trajectory.swing_point(tau, START, LAND, cfg, np), _paper(tau, base), atol=1e-12)
    for tau in np.linspace(0.55, 1.0, 10):
        new, old = trajectory.swing_point(tau, START, LAND, cfg, np), _paper(tau, base)
        np.testing.assert_allclose(new[:2], old[:2], atol=1e-12)  # the horizontal path as before
        lift = base.swing_height * np.sin(np.pi * tau) ** 2
        assert new[2] - (old[2] - base.swing_height * np.sin(np.pi * tau)) == pytest.approx(lift, abs=1e-12)
    np.testing.assert_allclose(trajectory.swing_point(1.0, START, LAND, cfg, np), LAND, atol=1e-12)
    # the ellipse's lift comes down at h pi per unit phase at touchdown, the soft one at rest
    blend_rate = 0.0  # the blend's own vertical rate at tau = 1 is 0 too
    assert _rate(base, 1.0)[2] == pytest.approx(blend_rate - base.swing_height * np.pi, rel=1e-4)
    assert _rate(cfg, 1.0)[2] == pytest.approx(blend_rate, abs=1e-4)


def test_the_shapes_run_in_jax_under_jit_as_in_numpy():
    cfg = dataclasses.replace(ControlConfig(), swing_touchdown_sweep=0.5, soft_landing=True)
    f = jax.jit(lambda tau: trajectory.swing_point(tau, jnp.asarray(START, jnp.float32), jnp.asarray(LAND, jnp.float32), cfg, jnp))
    for tau in (0.1, 0.5, 0.7, 0.95, 1.0):
        np.testing.assert_allclose(np.asarray(f(jnp.float32(tau))), trajectory.swing_point(tau, START, LAND, cfg, np),
                                   atol=1e-6)
