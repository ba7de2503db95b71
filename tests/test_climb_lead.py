"""The swing lead while climbing (session 42; ControlConfig.climb_lead, estimation.track_climb,
trajectory.swing_lead_phase): the controller's own climbing estimate from its feet, and the swing target
whose horizontal travel ends earlier while it climbs. On in the stair task (0.75), off elsewhere."""

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_digit import estimation, gait, trajectory
from mjx_digit.config import ControlConfig, control_config

START, LAND = np.array([-0.12, 0.05, -0.90]), np.array([0.10, 0.03, -0.87])
CFG = control_config("stair")


def _toes(swing_xz, stance_xz, swing=0):
    """(2, 3) toes in hip frames: the swing leg's at swing_xz, the stance leg's at stance_xz."""
    sw = np.array([swing_xz[0], 0.05, swing_xz[1]])
    st = np.array([stance_xz[0], -0.05, stance_xz[1]])
    return np.stack([sw, st] if swing == 0 else [st, sw])


def _track(climb, toe, swing, touchdown, reset, cfg=CFG, xp=np):
    """track_climb with the swing and stance toes picked from `toe` as gait.update_phase picks them."""
    return float(estimation.track_climb(xp.asarray(climb), gait._pick(xp.asarray(toe), swing),
                                        gait._pick(xp.asarray(toe), 1 - swing), xp.asarray(touchdown),
                                        xp.asarray(reset), cfg, xp))


def test_the_lead_is_on_in_the_stair_task_only():
    assert CFG.climb_lead == 0.75 and CFG.climb_rise == (0.08, 0.15) and CFG.climb_decay == 0.8
    for task in ("slope", "command"):
        assert control_config(task).climb_lead == 1.0  # off
        assert trajectory.swing_lead_phase(0.2, control_config(task), np) == 1.0


@pytest.mark.parametrize("swing", [0, 1])
def test_a_step_up_ahead_counts_and_a_higher_foot_behind_does_not(swing):
    # the swing foot lands 0.12 m ahead and 0.15 m higher than the stance foot: a step up
    up = _toes((0.10, -0.75), (-0.02, -0.90), swing)
    assert _track(0.0, up, swing, True, True) == pytest.approx(0.15)
    # a descent's trailing foot lands on the tread above: higher, but behind the stance foot
    behind = _toes((-0.20, -0.75), (0.05, -0.90), swing)
    assert _track(0.0, behind, swing, True, True) == 0.0
    # a step down ahead: the rise is negative, the estimate does not go below the decayed one
    down = _toes((0.10, -1.0), (-0.02, -0.90), swing)
    assert _track(0.0, down, swing, True, True) == 0.0
    assert _track(0.1, down, swing, True, True) == pytest.approx(0.08)


def test_the_estimate_fades_at_each_reset_and_holds_between():
    up = _toes((0.10, -0.75), (-0.02, -0.90))
    level = _toes((0.10, -0.90), (-0.02, -0.90))
    c = _track(0.0, up, 0, True, True)
    assert _track(c, up, 0, False, False) == c  # between resets (mid-swing) unchanged, whatever the feet
    assert _track(c, up, 0, True, False) == c  # a touchdown counts at its reset only
    # a phase-end reset (no touchdown) with the swing foot still high does not count as a rise
    assert _track(c, up, 0, False, True) == pytest.approx(0.8 * c)
    for k in range(1, 6):  # level steps: climb_decay per step
        c_next = _track(c, level, 0, True, True)
        assert c_next == pytest.approx(0.8 * c)
        c = c_next
    assert c == pytest.approx(0.15 * 0.8 ** 5)
    assert trajectory.swing_lead_phase(c, CFG, np) == 1.0  # below climb_rise[0]: the paper's lead


def test_the_lead_phase_follows_the_estimate_and_the_target_keeps_its_ends():
    assert trajectory.swing_lead_phase(0.0, CFG, np) == 1.0
    assert trajectory.swing_lead_phase(0.08, CFG, np) == pytest.approx(1.0)
    assert trajectory.swing_lead_phase(0.115, CFG, np) == pytest.approx(0.875)
    assert trajectory.swing_lead_phase(0.15, CFG, np) == pytest.approx(0.75)
    assert trajectory.swing_lead_phase(0.3, CFG, np) == pytest.approx(0.75)
    flat = [trajectory.swing_point(t, START, LAND, CFG, np, 0.0) for t in np.linspace(0, 1, 21)]
    ref = [trajectory.swing_point(t, START, LAND, CFG, np) for t in np.linspace(0, 1, 21)]
    np.testing.assert_allclose(flat, ref, atol=1e-12)  # climb 0: as without the estimate
    for tau in (0.0, 1.0):
        np.testing.assert_allclose(trajectory.swing_point(tau, START, LAND, CFG, np, 0.2),
                                   trajectory.swing_point(tau, START, LAND, CFG, np), atol=1e-12)
    for tau in (0.75, 0.8, 0.9):  # climbing: the horizontal travel has ended by tau 0.75, the height as before
        p = trajectory.swing_point(tau, START, LAND, CFG, np, 0.2)
        np.testing.assert_allclose(p[:2], LAND[:2], atol=1e-12)
        assert p[2] == pytest.approx(trajectory.swing_point(tau, START, LAND, CFG, np)[2], abs=1e-12)
    mid = trajectory.swing_point(0.5, START, LAND, CFG, np, 0.2)
    assert mid[0] > trajectory.swing_point(0.5, START, LAND, CFG, np)[0]  # ahead of the ellipse on the way


def test_it_runs_in_jax_under_jit_as_in_numpy():
    up = _toes((0.10, -0.75), (-0.02, -0.90), 1)
    f = jax.jit(lambda c, toe: estimation.track_climb(c, gait._pick(toe, jnp.int32(1)), gait._pick(toe, jnp.int32(0)),
                                                      jnp.bool_(True), jnp.bool_(True), CFG, jnp))
    assert float(f(jnp.float32(0.0), jnp.asarray(up, jnp.float32))) == pytest.approx(0.15, abs=1e-6)
    g = jax.jit(lambda tau, c: trajectory.swing_point(tau, jnp.asarray(START, jnp.float32),
                                                      jnp.asarray(LAND, jnp.float32), CFG, jnp, c))
    for tau in (0.1, 0.5, 0.8, 1.0):
        for c in (0.0, 0.07, 0.2):
            np.testing.assert_allclose(np.asarray(g(jnp.float32(tau), jnp.float32(c))),
                                       trajectory.swing_point(tau, START, LAND, CFG, np, c), atol=1e-6)


@pytest.mark.parametrize("change, match", [
    (dict(climb_lead=0.0), "climb_lead"), (dict(climb_lead=1.5), "climb_lead"), (dict(climb_lead=math.nan), "climb_lead"),
    (dict(climb_rise=(0.1, 0.05)), "climb_rise"), (dict(climb_rise=(-0.01, 0.05)), "climb_rise"),
    (dict(climb_rise=(0.0, math.inf)), "climb_rise"), (dict(climb_rise=(0.05,)), "climb_rise"),
    (dict(climb_rise=0.1), "climb_rise"), (dict(climb_decay=math.nan), "climb_decay"),
    (dict(climb_decay=1.0), "climb_decay"), (dict(climb_decay=-0.1), "climb_decay"),
])
def test_bad_climbing_constants_are_refused(change, match):
    with pytest.raises(ValueError, match=match):
        dataclasses.replace(ControlConfig(), **change)


def test_the_step_rate_follows_the_climbing_estimate_in_the_stair_task_only():
    """ControlConfig.climb_frequency (session 43): 2.5 Hz up to climb_rise[0], 3.0 Hz from climb_rise[1]."""
    assert CFG.climb_frequency == 3.0 and CFG.step_frequency == 2.5
    assert gait.step_rate(0.0, CFG, np) == pytest.approx(2.5) and gait.step_rate(0.08, CFG, np) == pytest.approx(2.5)
    assert gait.step_rate(0.115, CFG, np) == pytest.approx(2.75) and gait.step_rate(0.3, CFG, np) == pytest.approx(3.0)
    for task in ("slope", "command"):  # off: the step frequency itself, a Python float, whatever the estimate
        c = control_config(task)
        assert c.climb_frequency is None and gait.step_rate(0.2, c, np) == c.step_frequency
    f = jax.jit(lambda c: gait.step_rate(c, CFG, jnp))
    for c in (0.0, 0.1, 0.2):
        assert float(f(jnp.float32(c))) == pytest.approx(gait.step_rate(c, CFG, np), abs=1e-6)


def test_the_phase_advances_at_the_climbing_rate():
    """gait.update_phase: one control step adds step_rate(climb) dt to tau (no touchdown, mid-swing)."""
    from mjx_digit.state import RobotState

    z3 = np.zeros(3)
    robot = RobotState(rpy=z3, gyro=z3, vel=z3, q=np.zeros((2, 8)), qd=np.zeros((2, 8)), spring=np.zeros(2),
                       toe=np.array([[0.0, 0.1, -0.9], [0.0, -0.1, -0.9]]), foot_rp=np.zeros((2, 2)))
    for climb, rate in ((0.0, 2.5), (0.2, 3.0)):  # the left leg swinging, its foot unloaded (no touchdown)
        gs = gait.init_gait(robot, np)._replace(tau=np.asarray(0.3), climb=np.asarray(climb),
                                                contact=np.array([False, True]), time=np.asarray(5.0))
        nxt = gait.update_phase(gs, robot, CFG, np)
        assert int(nxt.swing) == 0 and float(nxt.tau) == pytest.approx(0.3 + rate * CFG.control_dt)


@pytest.mark.parametrize("value", [0.0, -3.0, math.nan, math.inf, "3", True])
def test_a_bad_climbing_frequency_is_refused(value):
    with pytest.raises(ValueError, match="climb_frequency"):
        dataclasses.replace(ControlConfig(), climb_frequency=value)
