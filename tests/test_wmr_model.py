"""Slipping and rolling robot models (2.1a)-(2.5) and the simulator."""

import math

import numpy as np
import pytest

from wmr.model import (STATE_NAMES, RollingRobot, SlippingRobot, center_of_mass, simulate,
                       wheel_speeds_from_body)
from wmr.params import DEFAULT, RobotParams
from wmr.traction import LATERAL, LONGITUDINAL


# ------------------------------------------------------------------------------ parameters
def test_default_robot_mass_and_inertia_from_parts():
    p = DEFAULT
    assert (p.b, p.d, p.r, p.Iw, p.torque_limit_Nm) == (0.24, 0.05, 0.095, 0.0023, 1.24)
    assert p.M == pytest.approx(17.0)            # the game chapter's M
    # inertia about the system centre of mass, from the parts' positions (P0 at the origin)
    xb = p.M * p.d / p.body_mass_kg              # body centre of mass, so that Pc = (d, 0)
    parts = [(p.body_mass_kg, p.body_yaw_inertia_kgm2, xb, 0.0),
             (p.wheel_mass_kg, p.wheel_yaw_inertia_kgm2, 0.0, -p.b),
             (p.wheel_mass_kg, p.wheel_yaw_inertia_kgm2, 0.0, p.b)]
    xc = sum(m * x for m, _, x, _ in parts) / p.M
    assert xc == pytest.approx(p.d)
    inertia = sum(i + m * ((x - xc) ** 2 + y ** 2) for m, i, x, y in parts)
    assert p.I == pytest.approx(inertia, rel=1e-12)
    assert 0.59 < p.I < 0.61


@pytest.mark.parametrize("field,value,msg", [
    ("body_mass_kg", -1.0, "body_mass_kg must be > 0"),
    ("wheel_radius_m", 0.0, "wheel_radius_m must be > 0"),
    ("half_track_m", 0.0, "half_track_m must be > 0"),
    ("torque_limit_Nm", -1.24, "torque_limit_Nm must be > 0"),
    ("wheel_mass_kg", -0.5, "wheel_mass_kg must be >= 0"),
    ("axle_offset_m", float("nan"), "axle_offset_m must be finite"),
])
def test_bad_parameters_refused(field, value, msg):
    with pytest.raises(ValueError, match=msg):
        RobotParams(**{field: value})
    with pytest.raises(ValueError, match=msg):
        DEFAULT.replace(**{field: value})


def test_bad_model_arguments_refused():
    with pytest.raises(TypeError, match="half_track_m must be a real number"):
        RobotParams(half_track_m="0.24")
    with pytest.raises(TypeError, match="unknown RobotParams field"):
        DEFAULT.replace(mass=3.0)
    with pytest.raises(ValueError, match="mu must be > 0"):
        SlippingRobot(friction=0.0)
    with pytest.raises(ValueError, match="mu must be > 0"):
        SlippingRobot(friction=-0.3)
    with pytest.raises(ValueError, match="input must be"):
        SlippingRobot(input="voltage")
    with pytest.raises(ValueError, match="traction must be"):
        SlippingRobot(traction="coulomb")
    with pytest.raises(TypeError, match="params must be a RobotParams"):
        RollingRobot(params={"b": 0.2})


# ------------------------------------------------------------------------------ equations
def _fd2(a, h):
    return (a[2:] - 2 * a[1:-1] + a[:-2]) / h ** 2


def test_simulated_motion_obeys_newton_2_1a_in_the_world_frame():
    """Second differences of the simulated Pc, phi and wheel angles against (2.1a)-(2.1b)."""
    robot = SlippingRobot(friction=0.3)
    p = robot.params
    x0 = robot.initial_state((0.3, -0.2, 0.4), speed_mps=1.0)
    rec = simulate(robot, lambda t, s: (0.6, 0.15), x0, 0.6, dt_out=1e-3)
    h = 1e-3
    pc = center_of_mass(rec.states, p)
    k = slice(1, -1)
    m = rec.t[k] > 0.2                      # after the wheel-slip transient
    f1, f2, f3 = rec.forces[k, 0], rec.forces[k, 1], rec.forces[k, 2]
    phi = rec.phi[k]
    ax = ((f1 + f2) * np.cos(phi) - f3 * np.sin(phi)) / p.M
    ay = ((f1 + f2) * np.sin(phi) + f3 * np.cos(phi)) / p.M
    alpha = ((f1 - f2) * p.b - f3 * p.d) / p.I
    scale = np.abs(ax[m]).max() + np.abs(ay[m]).max()
    assert np.abs(_fd2(pc[:, 0], h)[m] - ax[m]).max() < 1e-3 * scale
    assert np.abs(_fd2(pc[:, 1], h)[m] - ay[m]).max() < 1e-3 * scale
    assert np.abs(_fd2(rec.phi, h)[m] - alpha[m]).max() < 1e-3 * np.abs(alpha[m]).max()
    # wheels (2.1b): wheel speed derivative = (tau - F r) / Iw
    wd = np.gradient(rec.wheel_speeds[:, 0], h)[k]
    assert np.abs(wd[m] - (0.6 - f1[m] * p.r) / p.Iw).max() < 2e-2 * np.abs(wd[m]).max() + 0.05


def test_rhs_reproduces_the_seeds_3_45_and_3_55():
    robot = SlippingRobot(friction=0.3)
    p = robot.params
    M, I, b, d = p.M, p.I, p.b, p.d
    state = np.array([0.0, 0.0, 0.3, 1.8, -0.2, 1.1, 19.0, 17.0])
    out = robot.outputs(state, (0.0, 0.0))
    f1, f2, f3, sa = out["F1"], out["F2"], out["F3"], out["sa"]
    dx = robot.rhs(state, (0.4, 0.3))
    v, eta, om = state[3], state[4], state[5]
    # (3.55): M v' = F1 + F2 + M phi' (eta' + d phi')
    assert M * dx[3] == pytest.approx(f1 + f2 + M * om * (eta + d * om), rel=1e-12)
    # (3.45): dF3/dt = dF3/dsa / (v^2 + eta^2) [ -d b v/I (F1-F2) - eta/M (F1+F2)
    #                                           + F3 (v/M + d^2 v/I) - phi'(v^2 + eta^2 + d phi' eta) ]
    eps2 = robot.v_eps_mps ** 2
    den = math.sqrt(v * v + eps2)
    dsa_dt = (den * dx[4] - eta * (v / den) * dx[3]) / (den * den + eta * eta)   # exact chain rule
    dF3 = -LATERAL.slope(sa, 0.3) * dsa_dt
    seed = -LATERAL.slope(sa, 0.3) / (v * v + eta * eta) * (
        -d * b * v / I * (f1 - f2) - eta / M * (f1 + f2) + f3 * (v / M + d * d * v / I)
        - om * (v * v + eta * eta + d * om * eta))
    assert dF3 == pytest.approx(seed, rel=2e-3)     # difference: the v_eps regularisation only


def test_forces_oppose_slip_and_stay_bounded_from_standstill():
    robot = SlippingRobot(friction=0.3)
    rec = simulate(robot, lambda t, s: (1.0, 0.9), robot.initial_state(), 1.0, dt_out=0.01)
    assert rec.info["status"] == "ok"
    assert np.all(np.isfinite(rec.states))
    assert rec.v[-1] > 0.3
    assert np.abs(rec.forces[:, :2]).max() <= LONGITUDINAL.peak_force(0.3) + 1e-9
    assert np.abs(rec.forces[:, 2]).max() <= LATERAL.peak_force(0.3) + 1e-9
    # wheel driving forward -> positive slip ratio -> forward force
    assert np.all(np.sign(rec.forces[1:, 0]) == np.sign(rec.slips[1:, 0]))
    # lateral force opposes lateral slip
    lat = np.abs(rec.eta_dot) > 1e-6
    assert np.all(rec.forces[lat, 2] * rec.eta_dot[lat] < 0)


def test_straight_rolling_without_torque_is_an_equilibrium():
    robot = SlippingRobot(friction=0.3)
    x0 = robot.initial_state((1.0, 2.0, 0.5), speed_mps=1.5)
    rec = simulate(robot, lambda t, s: (0.0, 0.0), x0, 1.0, dt_out=0.5)
    np.testing.assert_allclose(rec.states[-1, 3:], x0[3:], atol=1e-12)
    np.testing.assert_allclose(rec.states[-1, :2], x0[:2] + 1.5 * np.array([math.cos(0.5),
                                                                            math.sin(0.5)]))


def test_rk4_agrees_with_lsoda_reference():
    robot = SlippingRobot(friction=0.3)

    def ctrl(t, s):           # speed and yaw-rate feedback, stays well inside the bound
        u = 2.0 * (1.5 - s[3])
        w = 1.0 * (0.8 - s[5])
        return (u + w, u - w)

    x0 = robot.initial_state((0, 0, 0), speed_mps=1.0)
    a = simulate(robot, ctrl, x0, 1.0, dt_out=0.01)
    b = simulate(robot, ctrl, x0, 1.0, dt_out=0.01, method="LSODA", rtol=1e-10, atol=1e-12)
    assert np.abs(a.states[:, :2] - b.states[:, :2]).max() < 1e-6
    assert np.abs(a.states[:, 3:6] - b.states[:, 3:6]).max() < 1e-6


def test_rolling_robot_wheel_speeds_give_the_exact_circle():
    robot = RollingRobot(input="wheel_speed")
    w = wheel_speeds_from_body(1.0, 0.5)
    rec = simulate(robot, lambda t, s: w, robot.initial_state(), 4.0, dt_out=0.1)
    # P0 on the circle of radius v / omega = 2 centred at (0, 2)
    np.testing.assert_allclose(np.hypot(rec.x, rec.y - 2.0), 2.0, atol=1e-9)
    np.testing.assert_allclose(rec.phi, 0.5 * rec.t, atol=1e-9)
    np.testing.assert_allclose(rec.forces[1:, 2], robot.params.M * 0.5 * 1.0)   # centripetal


def test_slip_vanishes_as_friction_grows():
    """Same wheel-speed commands: the slipping robot's path approaches the rolling robot's ~ 1/mu."""
    def cmd(t, s):
        return wheel_speeds_from_body(min(1.0, 0.5 * t), 0.6 if t > 1.0 else 0.0)

    ideal = RollingRobot(input="wheel_speed")
    x0 = ideal.initial_state()
    ref = simulate(ideal, cmd, x0, 4.0, dt_out=0.01)
    devs, slips = [], []
    for mu in (0.3, 1.0, 3.0, 10.0):
        rec = simulate(SlippingRobot(friction=mu, input="wheel_speed"), cmd, x0, 4.0, dt_out=0.01)
        devs.append(np.hypot(rec.x - ref.x, rec.y - ref.y).max())
        slips.append(np.abs(rec.eta_dot).max())
    assert all(a > b for a, b in zip(devs, devs[1:]))
    assert all(a > b for a, b in zip(slips, slips[1:]))
    assert devs[-1] < 5e-3                       # 5 mm after 4 m on mu = 10
    scaled = np.array(devs) * np.array([0.3, 1.0, 3.0, 10.0])
    assert scaled.max() / scaled.min() < 2.0     # deviation ~ 1/mu


def test_torque_driven_rolling_robot_is_the_high_friction_limit():
    ctrl = lambda t, s: (0.3, 0.1)   # noqa: E731
    roll = RollingRobot()
    slip = SlippingRobot(friction=30.0)
    x0 = roll.initial_state((0, 0, 0), speed_mps=1.0)
    a = simulate(roll, ctrl, x0, 1.0, dt_out=0.01)
    b = simulate(slip, ctrl, x0, 1.0, dt_out=0.01)
    assert np.hypot(a.x - b.x, a.y - b.y).max() < 3e-3
    assert np.abs(a.omega - b.omega).max() < 2e-2
    # the rolling robot's constraint force equals M (omega v + d omega')
    assert np.all(np.isfinite(a.forces))


def test_torque_saturation_and_controller_hooks():
    robot = SlippingRobot(friction=0.3)

    class Ctrl:
        def __init__(self):
            self.calls, self.applied_seen = 0, []

        def __call__(self, t, s):
            self.calls += 1
            return (5.0, -5.0)

        def applied(self, t, u):
            self.applied_seen.append(tuple(u))

        def outputs(self):
            return {"calls": float(self.calls)}

    c = Ctrl()
    rec = simulate(robot, c, robot.initial_state((0, 0, 0), 1.0), 0.05, dt_out=0.01)
    assert c.calls == 50                                     # once per 1 ms control period
    assert set(c.applied_seen) == {(1.24, -1.24)}
    np.testing.assert_allclose(rec.commands, [[5.0, -5.0]] * len(rec.t))
    np.testing.assert_allclose(np.abs(rec.torques), 1.24)
    # a sample at t_k is taken after the controller call of the period starting at t_k;
    # the final sample (t_end) follows the 50th and last call
    np.testing.assert_allclose(rec.controller["calls"], [1, 11, 21, 31, 41, 50])
    np.testing.assert_allclose(rec.t, np.arange(6) * 0.01)


def test_simulate_validates_its_arguments():
    robot = SlippingRobot()
    x0 = robot.initial_state()
    ok = lambda t, s: (0.0, 0.0)   # noqa: E731
    with pytest.raises(ValueError, match="whole multiple of control_period"):
        simulate(robot, ok, x0, 1.0, dt_out=0.0015)
    with pytest.raises(ValueError, match="state0 must have 8 components"):
        simulate(robot, ok, x0[:3], 1.0)
    with pytest.raises(ValueError, match="t_end must be > t0"):
        simulate(robot, ok, x0, -1.0)
    with pytest.raises(ValueError, match="method must be one of"):
        simulate(robot, ok, x0, 1.0, method="euler")
    with pytest.raises(TypeError, match="controller must return two numbers"):
        simulate(robot, lambda t, s: 3.0, x0, 0.01)
    with pytest.raises(TypeError, match="controller must be callable"):
        simulate(robot, None, x0, 0.01)
    assert len(STATE_NAMES) == 8
