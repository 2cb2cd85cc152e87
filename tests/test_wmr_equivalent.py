"""Equivalent kinematic pursuer (6.3-6.4, Table I, (6.7)) and the slipping pursuer player."""

import math
import time

import numpy as np
import pytest
from scipy.optimize import brentq

from wmr.equivalent import (SEED_TABLE_I, equivalent_pursuer, fit_circle,
                            hc_whole_plane_capture, max_turn_rate, min_turn_radius_formula,
                            table_one)
from wmr.model import SlippingRobot
from wmr.params import DEFAULT
from wmr.pursuer import SlippingPursuer
from wmr.traction import LATERAL, LONGITUDINAL


@pytest.fixture(scope="module")
def table():
    return table_one()


def _seed_row(v, mu):
    return next(r for r in SEED_TABLE_I if r["speed_mps"] == v and r["friction"] == mu)


def test_table_one_formula_column_matches_the_seed(table):
    for row in table:
        seed = _seed_row(row["speed_mps"], row["friction"])
        # within 5 %, or within the rounding of the printed value (one decimal: +-0.05 m;
        # this is what admits 0.327 m for the printed 0.3 m at v = 1, mu = 0.3)
        tol = max(0.05 * seed["radius_m"], 0.05)
        assert abs(row["radius_formula_m"] - seed["radius_m"]) <= tol, row
        assert row["max_lateral_force_N"] == pytest.approx(seed["max_lateral_force_N"], rel=0.01)
        # eta_opt = 0.18 v (0.54 m/s at v = 3; the printed 1.1 is a typo)
        assert row["eta_opt_mps"] == pytest.approx(0.18 * row["speed_mps"], rel=1e-4)


def test_printed_eta_opt_at_3_mps_is_a_typo():
    # with eta = 1.1 m/s, (6.6) gives 9.3 m and 3.1 m, not the printed 8.8 m and 2.9 m
    def r66(v, eta, f):
        return 17.0 * (v * v + eta * eta) * math.cos(math.atan2(eta, v)) / f

    assert r66(3.0, 1.1, 17.6) == pytest.approx(9.3, abs=0.05)
    assert r66(3.0, 1.1, 53.0) == pytest.approx(3.1, abs=0.05)
    assert r66(3.0, 0.54, 17.6) == pytest.approx(8.8, abs=0.05)
    assert r66(3.0, 0.54, 53.0) == pytest.approx(2.9, abs=0.05)


def test_table_one_esc_column_matches_the_formula(table):
    for row in table:
        assert row["radius_esc_m"] == pytest.approx(row["radius_formula_m"], rel=0.05), row


def test_turn_rate_bounds_of_the_seeds_games():
    # Fig. 6.16: |w1| <= 1.54 (v = 2, mu = 0.3); Fig. 6.17: |w1| <= 0.34 (v = 3, mu = 0.1)
    assert max_turn_rate(2.0, 0.3) == pytest.approx(1.54, rel=0.02)
    assert max_turn_rate(3.0, 0.1) == pytest.approx(0.34, rel=0.02)
    eq = equivalent_pursuer(2.0, 0.3)
    assert eq.max_turn_rate_radps == pytest.approx(eq.speed_mps / eq.radius_m)


def test_formula_radius_is_the_models_steady_turn():
    """Build the steady left turn at eta_opt in the slipping model: every rate vanishes and the
    P0 radius equals (6.6)."""
    robot = SlippingRobot(friction=0.3)
    p = DEFAULT
    v = 2.0
    eta = -0.18 * v                                   # left turn: the axle slides to the right
    sa = math.atan(eta / math.hypot(v, robot.v_eps_mps))
    f3 = -LATERAL.force(sa, 0.3)
    om = f3 / (p.M * v)                               # eta'' = 0 with omega' = 0
    fsum = -p.M * om * (eta + p.d * om)               # v' = 0
    fdiff = f3 * p.d / p.b                            # omega' = 0
    forces = (0.5 * (fsum + fdiff), 0.5 * (fsum - fdiff))
    wheel = []
    for i, fi in enumerate(forces):
        vi = v + (p.b if i == 0 else -p.b) * om
        sr = brentq(lambda s: LONGITUDINAL.force(s, 0.3) - fi, -0.15, 0.15, xtol=1e-14)
        wheel.append((vi + sr * math.hypot(vi, robot.v_eps_mps)) / p.r)
    state = np.array([0.0, 0.0, 0.0, v, eta, om, wheel[0], wheel[1]])
    tau = (forces[0] * p.r, forces[1] * p.r)
    dx = robot.rhs(state, tau)
    np.testing.assert_allclose(dx[3:], 0.0, atol=1e-9)
    assert max(abs(t) for t in tau) < p.torque_limit_Nm
    radius = math.hypot(v, eta) / om
    assert radius == pytest.approx(min_turn_radius_formula(v, 0.3), rel=1e-3)


def test_hc_capture_criterion_6_7_reproduces_the_seeds_statements():
    # "v2 = 0.5 m/s, l = 0.24 m: for all the cases in Table I the entire game space is capture"
    for row in SEED_TABLE_I:
        res = hc_whole_plane_capture(0.24, row["speed_mps"], 0.5, row["friction"])
        assert res["satisfied"], row
    # "v2 = 1.5 m/s, v1 = 2 m/s, mu = 0.3: the capture region is a limited area"
    assert not hc_whole_plane_capture(0.24, 2.0, 1.5, 0.3)["satisfied"]
    # (6.2) example of 6.1: v1 = 2, v2 = 0.5, R = 2, l = 0.5 is satisfied
    res = hc_whole_plane_capture(0.5, 2.0, 0.5, 0.3, radius_m=2.0)
    assert res["satisfied"]
    g = 0.25
    assert res["rhs"] == pytest.approx(math.sqrt(1 - g * g) + g * math.asin(g) - 1)
    with pytest.raises(ValueError, match="evader_speed_mps must be <"):
        hc_whole_plane_capture(0.24, 1.0, 2.0, 0.3)


def test_fit_circle_exact():
    th = np.linspace(0, 1.0, 50)
    xc, yc, r = fit_circle(3.0 + 2.5 * np.cos(th), -1.0 + 2.5 * np.sin(th))
    assert (xc, yc, r) == pytest.approx((3.0, -1.0, 2.5), abs=1e-9)


@pytest.mark.parametrize("v,mu", [(0.0, 0.3), (-1.0, 0.3), (1.0, 0.0), (1.0, -0.2)])
def test_bad_speed_or_friction_refused(v, mu):
    with pytest.raises(ValueError, match="must be > 0"):
        min_turn_radius_formula(v, mu)
    with pytest.raises(ValueError, match="must be > 0"):
        SlippingPursuer(v, mu)


# ------------------------------------------------------------------------------ pursuer player
def _run(p, cmd, seconds, dt=0.01):
    poses = []
    for _ in range(int(round(seconds / dt))):
        p.step(dt, cmd)
        poses.append(p.pose())
    return np.array(poses)


def test_pursuer_protocol_and_esc_turn_radius():
    p = SlippingPursuer(2.0, 0.3, mode="esc")
    assert p.speed == 2.0
    assert p.max_turn_rate == pytest.approx(2.0 / min_turn_radius_formula(2.0, 0.3))
    p.reset((1.0, -2.0, 0.5))
    np.testing.assert_allclose(p.pose(), [1.0, -2.0, 0.5])
    poses = _run(p, 1.0, 10.0)
    assert poses[-1, 2] > 0.5 + 6.0                  # turned left (counter-clockwise) a lot
    _, _, radius = fit_circle(poses[600:, 0], poses[600:, 1])
    assert radius == pytest.approx(p.radius_m, rel=0.05)
    assert p.lateral_force_estimate_N == pytest.approx(LATERAL.peak_force(0.3), rel=0.05)
    # small commands: straight-line speed keeping
    p.reset((0.0, 0.0, 0.0))
    poses = _run(p, 0.3, 2.0)
    assert abs(poses[-1, 2]) < 1e-6 and abs(poses[-1, 1]) < 1e-6
    assert poses[-1, 0] == pytest.approx(4.0, rel=1e-3)
    # right turn
    p.reset((0.0, 0.0, 0.0))
    poses = _run(p, -0.9, 3.0)
    assert poses[-1, 2] < -2.0


def test_pursuer_track_mode_follows_the_commanded_fraction():
    p = SlippingPursuer(2.0, 0.3, mode="track")
    p.reset((0.0, 0.0, 0.0))
    _run(p, 0.5, 3.0)
    assert p.state[5] == pytest.approx(0.5 * p.max_turn_rate, rel=0.03)
    _run(p, -1.0, 4.0)
    assert p.state[5] == pytest.approx(-p.max_turn_rate, rel=0.03)
    assert p.state[3] == pytest.approx(2.0, rel=0.01)


def test_pursuer_step_is_fast_and_keeps_time_exactly():
    p = SlippingPursuer(3.0, 0.1)
    p.reset((0.0, 0.0, 0.0))
    p.step(0.01, 1.0)                                # warm-up (compilation)
    p.reset((0.0, 0.0, 0.0))
    t0 = time.perf_counter()
    for k in range(1000):
        p.step(0.0137, 1.0 if k % 200 < 100 else 0.0)
    wall = time.perf_counter() - t0
    assert p.time == pytest.approx(13.7, abs=1e-3)   # remainders carried between steps
    assert wall < 2.0                                # typically ~0.05 s
    with pytest.raises(ValueError, match="dt must be > 0"):
        p.step(0.0, 1.0)
    with pytest.raises(ValueError, match="mode must be"):
        SlippingPursuer(2.0, 0.3, mode="kinematic")
