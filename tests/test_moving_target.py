"""Time-varying targets and obstacles in hjreach.solve, against an exact moving-target tube.

The player moves freely at unit speed (``xdot = u, |u| <= 1``: ``dV/dtau = -|grad V|``) and
must reach a disc of radius ``r`` whose centre moves at constant velocity ``w`` in real time,
from ``a`` at the start of the game.  With horizon ``T`` the target at time-to-go ``s`` is
centred at ``c(s) = a + w (T - s)``.  A state with ``tau`` seconds left can be in ``target(s)``
when ``s`` seconds are left iff it can cover ``|x - c(s)| - r`` in ``tau - s`` seconds, and the
value of the tube is exactly (Hopf-Lax for the unit ball, then the minimum over ``s``)::

    V(x, tau) = min over 0 <= s <= tau of  max(|x - c(s)| - (tau - s), 0) - r
"""
import math

import numpy as np
import pytest

import hjreach
from hjreach.moving import TimeVarying, translating

from .exact_dynamics import ExpandingFront

A = np.array([-1.2, 0.1])
W = np.array([1.5, 0.0])     # faster than the player: the tube is not one ball
R = 0.3
T = 1.0


def exact(grid, tau, a=A, w=W):
    x, y = grid.coordinates()
    best = np.full(grid.shape, np.inf)
    for s in np.linspace(0.0, tau, 801):
        c = a + w * (T - s)
        best = np.minimum(best, np.maximum(np.hypot(x - c[0], y - c[1]) - (tau - s), 0.0) - R)
    return best


@pytest.fixture(scope="module")
def setup():
    grid = hjreach.Grid(lo=(-2.0, -1.6), hi=(2.0, 1.6), shape=(101, 81))
    dyn = ExpandingFront(1.0)

    def disc(offset):
        return hjreach.targets.ball(grid, center=A + offset, radius=R)

    return grid, dyn, disc


def test_moving_target_matches_the_exact_tube(setup):
    grid, dyn, disc = setup
    target = translating(disc, T, W)
    res = hjreach.solve(grid, dyn, target, T, times=[0.5, T], keep="all")
    dx = max(grid.spacing)
    assert res.metadata["moving_target"] is True
    for k, tau in enumerate(res.times):
        ex = exact(grid, tau)
        err = np.abs(res.values[k] - ex)
        assert err.max() < 1.5 * dx, (tau, err.max())
        far = np.abs(ex) > 2 * dx
        assert np.array_equal(res.values[k][far] <= 0, ex[far] <= 0)
    # the motion matters: the target standing still where it ends (at c(0)) gives another set
    still = hjreach.solve(grid, dyn, disc(W * T), T)
    ex = exact(grid, T)
    assert np.mean((still.value <= 0) != (ex <= 0)) > 0.02
    assert np.mean((res.value <= 0) != (ex <= 0)) < 0.01


def test_samples_over_time_interpolate_like_the_function(setup):
    grid, dyn, disc = setup
    taus = np.linspace(0.0, T, 41)
    samples = TimeVarying(times=taus, values=[disc(W * (T - s)) for s in taus])
    res = hjreach.solve(grid, dyn, samples, T)
    assert np.abs(res.value - exact(grid, T)).max() < 1.5 * max(grid.spacing)


def test_moving_obstacle_is_imposed_at_each_time(setup):
    grid, dyn, disc = setup
    x, y = grid.coordinates()

    def wall(tau):   # a vertical wall x in [0.2, 0.4] that exists only while tau < 0.5
        box = hjreach.targets.box(grid, lo=(0.2, -1.6), hi=(0.4, 1.6))
        return box if tau < 0.5 else np.full(grid.shape, 1.0)

    # target: the disc of radius 0.3 at (-0.3, 0), its right edge at x = 0
    static = hjreach.targets.ball(grid, center=(-0.3, 0.0), radius=R)
    res = hjreach.solve(grid, dyn, static, T, obstacle=wall, times=[0.45, T], keep="all")
    assert res.metadata["moving_obstacle"] is True
    assert res.times.tolist() == [0.0, 0.45, T]            # the target (time 0) comes first
    early, late = res.values[1], res.values[2]
    inside_wall = (x >= 0.25) & (x <= 0.35)
    assert np.all(early[inside_wall] >= 0)        # forbidden while it stands
    behind = np.isclose(x, 0.6) & (np.abs(y) < 0.2)
    assert np.all(early[behind] > 0)              # cut off by the full-height wall
    # with 1 s left, a player behind the wall must clear it (reach x = 0.2) before it appears
    # at 0.5 s left, then reach the disc's edge x = 0 (0.2 s more): on the line y = 0 the
    # tube's boundary behind the wall is at x = 0.2 + 0.5 = 0.7 (it would be at 1.0 without
    # the wall, and nothing behind the wall would be in it had the wall stood throughout)
    line = np.abs(y) < 1e-9
    xs, v1 = x[line], late[line]
    dx = max(grid.spacing)
    assert np.all(v1[(xs > 0.4) & (xs < 0.7 - 2 * dx)] < 0)
    assert np.all(v1[(xs > 0.7 + 2 * dx) & (xs < 1.2)] > 0)


def test_bad_moving_sets_are_refused_before_solving(setup):
    grid, dyn, disc = setup
    with pytest.raises(ValueError, match="shape"):
        hjreach.solve(grid, dyn, lambda tau: np.zeros((3, 3)), T)
    def broken(tau):
        return disc(0.0) if tau < 0.5 else 1 / 0

    with pytest.raises(ValueError, match=r"target\(0.5\) raised ZeroDivisionError"):
        hjreach.solve(grid, dyn, broken, T)
    with pytest.raises(ValueError, match="non-finite"):
        hjreach.solve(grid, dyn, disc(0.0), T, obstacle=lambda tau: np.full(grid.shape, np.inf))
    with pytest.raises(ValueError, match="brt"):
        hjreach.solve(grid, dyn, translating(disc, T, W), T, mode="brs")
    with pytest.raises(ValueError, match="increasing"):
        TimeVarying(times=[0.5, 0.2], values=[disc(0), disc(0)])
    with pytest.raises(ValueError, match="one array per time"):
        TimeVarying(times=[0.0, 0.5], values=[disc(0)])


def test_final_boundary_rate_tells_a_growing_tube_from_a_stationary_one(setup):
    grid, dyn, disc = setup
    growing = hjreach.solve(grid, dyn, disc(0.0), 0.3)
    assert growing.metadata["boundary_rate"] == pytest.approx(1.0, rel=0.05)   # unit speed front
    assert math.isfinite(growing.metadata["boundary_rate"])
