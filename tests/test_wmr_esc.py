"""Sliding-mode ESC turn, speed control, lateral traction observer and force tracking (3.2, 4.2)."""

import numpy as np
import pytest

from wmr.esc import ESCGains, LateralTractionObserver, TurnController, run_turn
from wmr.model import SlippingRobot, simulate
from wmr.scenarios import list_scenarios, plot_scenario, run_scenario
from wmr.traction import LATERAL


@pytest.fixture(scope="module")
def sharp():
    """Dissertation section 4.2: from [0, 0, 0] at 2 m/s on mu 0.3, torque bound 1.24 N m, 8 s, every period."""
    return run_scenario("sharp_turn", duration_s=8.0)


TRANSIENT_S = 4.0   # F3 climbs at the ESC's rate lambda = 0.5 1/s; settled well before 4 s


def test_sharp_turn_keeps_lateral_force_at_its_peak(sharp):
    peak = LATERAL.peak_force(0.3)
    m = sharp.select(TRANSIENT_S, None)
    near = np.abs(np.abs(sharp.F3[m]) - peak) <= 0.05 * peak
    assert near.mean() >= 0.9                       # "most of the turn": >= 90 % of the samples
    assert np.all(sharp.omega[m] > 0)               # a left turn, as commanded
    # lateral slip near the optimum eta_opt = 0.18 v = 0.36 m/s (Fig. 4.18)
    assert np.abs(np.median(sharp.eta_dot[m]) + 0.36) < 0.05


def test_sharp_turn_observer_tracks_the_lateral_force(sharp):
    peak = LATERAL.peak_force(0.3)
    m = sharp.select(TRANSIENT_S, None)
    err = np.abs(sharp.controller["F3_hat"][m] - sharp.F3[m])
    assert err.max() <= 0.05 * peak
    # and during the climb too (after the first 0.2 s)
    m2 = sharp.select(0.2, TRANSIENT_S)
    assert np.abs(sharp.controller["F3_hat"][m2] - sharp.F3[m2]).max() <= 0.05 * peak


def test_sharp_turn_torques_respect_the_bound_and_speed_is_held(sharp):
    assert np.abs(sharp.torques).max() <= 1.24 + 1e-12
    assert np.abs(sharp.v - 2.0).max() < 0.02 * 2.0


def test_sharp_turn_curvature_is_nearly_constant(sharp):
    m = sharp.select(TRANSIENT_S, None)
    k = sharp.curvature()[m]
    med = np.median(k)
    assert np.mean(np.abs(k - med) <= 0.05 * med) >= 0.9
    # the radius is the minimum one of (6.6): M v sqrt(v^2 + eta^2) / max F3 = 1.31 m
    assert 1.0 / med == pytest.approx(1.3086, rel=0.05)


def test_sharp_turn_plot(sharp, tmp_path):
    path = plot_scenario(sharp, tmp_path / "sharp.png", title="sharp turn")
    data = open(path, "rb").read(8)
    assert data == b"\x89PNG\r\n\x1a\n"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".plot-")]   # no temp left
    assert "sharp_turn" in list_scenarios()
    with pytest.raises(TypeError, match="no parameter"):
        run_scenario("sharp_turn", frictoin=0.3)
    with pytest.raises(ValueError, match="unknown scenario"):
        run_scenario("no_such_case")


def test_right_turn_is_the_mirror_image():
    left = run_turn(2.0, 0.3, 3.0, direction=1)
    right = run_turn(2.0, 0.3, 3.0, direction=-1)
    np.testing.assert_allclose(right.y, -left.y, atol=1e-6)
    np.testing.assert_allclose(right.x, left.x, atol=1e-6)
    np.testing.assert_allclose(right.F3, -left.F3, atol=1e-6)


def test_fused_loop_equals_simulate_with_the_python_controller():
    robot = SlippingRobot(friction=0.3)
    ctrl = TurnController(2.0, 0.3)
    a = simulate(robot, ctrl, robot.initial_state((0, 0, 0), 2.0), 1.0, dt_out=0.01)
    b = run_turn(2.0, 0.3, 1.0)
    np.testing.assert_allclose(b.states, a.states[:-1], atol=1e-12)


def test_speed_sliding_mode_converges_from_both_sides():
    # (3.59) with the corrected sign: s = v - v_r -> 0 from below and above
    for v0 in (1.4, 2.6):
        robot = SlippingRobot(friction=0.3)
        x0 = robot.initial_state((0, 0, 0), v0)
        rec = run_turn(2.0, 0.3, 3.0, mode="track", yaw_rate_radps=0.0, state0=x0)
        assert abs(rec.v[-1] - 2.0) < 0.01
        err = np.abs(rec.v - 2.0)
        assert err[-1] < err[0]


def test_yaw_rate_tracking_and_force_tracking():
    rec = run_turn(2.0, 0.3, 3.0, mode="track", yaw_rate_radps=1.0)
    m = rec.select(1.5, None)
    assert np.abs(rec.omega[m] - 1.0).max() < 0.02
    # steady turn: F3 = M omega v (centripetal), carried by the wheels' differential force
    assert np.median(rec.F3[m]) == pytest.approx(17.0 * 1.0 * 2.0, rel=0.03)
    ctrl = TurnController(2.0, 0.3, mode="track", yaw_rate_radps=1.0)
    robot = SlippingRobot(friction=0.3)
    r2 = simulate(robot, ctrl, robot.initial_state((0, 0, 0), 2.0), 3.0, dt_out=0.001)
    m = r2.select(1.5, None)
    # the desired forces switch every period (speed sliding mode, +-M k / 2 = +-4.25 N); the wheels
    # follow their equivalent (average) value: 20 ms moving averages agree within 0.5 N
    box = np.ones(20) / 20
    for i, key in enumerate(("F1_des", "F2_des")):
        act = np.convolve(r2.forces[m, i], box, "valid")
        des = np.convolve(r2.controller[key][m], box, "valid")
        assert np.abs(act - des).max() < 0.5


def test_standalone_observer_tracks_a_known_force():
    robot = SlippingRobot(friction=0.3)
    obs = LateralTractionObserver(0.3)
    x = robot.initial_state((0, 0, 0), 1.5)
    est, true = [], []
    tau = (0.0, 0.0)

    def ctrl(t, s):
        nonlocal tau
        obs.update(s, tau)
        tau = (0.5 + 0.3 * np.sin(3 * t), 0.1)     # an open-loop weaving turn
        est.append(obs.estimate)
        true.append(robot.outputs(s, tau)["F3"])
        return tau

    simulate(robot, ctrl, x, 2.0, dt_out=0.01)
    est, true = np.array(est[200:]), np.array(true[200:])
    assert np.abs(true).max() > 10.0
    assert np.abs(est - true).max() < 0.05 * LATERAL.peak_force(0.3)


def test_gains_and_controller_validation():
    with pytest.raises(ValueError, match="alpha must be > 0"):
        ESCGains(alpha=0.0)
    with pytest.raises(ValueError, match="filter_time_s must be > 0"):
        ESCGains(filter_time_s=-1.0)
    with pytest.raises(ValueError, match="direction must be"):
        TurnController(2.0, 0.3, direction=2)
    with pytest.raises(ValueError, match="mode must be"):
        TurnController(2.0, 0.3, mode="fast")
    with pytest.raises(ValueError, match="speed_mps must be > 0"):
        TurnController(-2.0, 0.3)
    with pytest.raises(ValueError, match="mu must be > 0"):
        TurnController(2.0, 0.0)
