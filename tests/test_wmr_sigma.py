"""Sigma-process regulation (dissertation section 3.1): the coordinates (3.4)-(3.11), the z3 = 0 start,
and the regulation from [-2, -1, 0]."""


import numpy as np
import pytest

from wmr import sigma_process as sp
from wmr.model import SlippingRobot
from wmr.params import DEFAULT
from wmr.scenarios import run_scenario


def test_appendix_a_inverse_mass_matrix():
    """M^-1 of Appendix A equals the inverse of the kinetic-energy matrix in (eta', v1, v2)."""
    m, inertia, b, d = DEFAULT.M, DEFAULT.I, DEFAULT.b, DEFAULT.d
    # (v, v_yc, omega) = J (eta', v1, v2):  v = (v1+v2)/2, omega = (v1-v2)/(2b), v_yc = eta' + d omega
    J = np.array([[0.0, 0.5, 0.5], [1.0, d / (2 * b), -d / (2 * b)], [0.0, 1 / (2 * b), -1 / (2 * b)]])
    MT = J.T @ np.diag([m, m, inertia]) @ J
    A, B, D, E = (m * d * d + inertia) / (m * inertia), d / inertia, -b / inertia, 1 / m
    minv = np.array([[A, -b * B, b * B], [-b * B, E - b * D, E + b * D], [b * B, E + b * D, E - b * D]])
    np.testing.assert_allclose(np.linalg.inv(MT), minv, rtol=1e-12)


def test_z_dynamics_match_the_model():
    """z1'..z4' as derived (with (3.6) corrected to D z2 (z5 - z6)), and z5', z6' = F_i plus the
    exact velocity terms (m/2) phi' (eta' -+ (d/b) v_j), against the model's equations."""
    model = sp.sigma_model()
    ctl = sp.SigmaProcessController(model)
    rng = np.random.default_rng(0)
    m, b, d = DEFAULT.M, DEFAULT.b, DEFAULT.d
    for _ in range(5):
        x = np.array([*rng.uniform(-2, 2, 2), rng.uniform(-1, 1), rng.uniform(-1, 1),
                      rng.uniform(-0.2, 0.2), rng.uniform(-1, 1), 0.0, 0.0])
        u = rng.uniform(-10, 10, 2)
        x[6:] = u
        f = model.rhs(x, u)
        e = 1e-6
        zp = np.array(sp._z_and_rates(x + e * f, ctl._p)[:6])
        zm = np.array(sp._z_and_rates(x - e * f, ctl._p)[:6])
        z0 = sp._z_and_rates(x, ctl._p)
        F = model.outputs(x, u)
        v1, v2 = x[3] + b * x[5], x[3] - b * x[5]
        want = [z0[6], z0[7], z0[8], z0[9],
                F["F1"] + 0.5 * m * x[5] * (x[4] - d / b * v2),
                F["F2"] + 0.5 * m * x[5] * (x[4] + d / b * v1)]
        np.testing.assert_allclose((zp - zm) / (2 * e), want, rtol=1e-6, atol=1e-8)


def test_start_on_z3_zero_needs_the_pre_rotation():
    model = sp.sigma_model()
    x0 = model.initial_state((-2.0, -1.0, 0.0), 0.0)
    assert sp.z_coordinates(x0, model)[2] == 0.0
    with pytest.raises(ValueError, match="needs z3 = phi != 0"):
        sp.start_condition(x0, model)
    with pytest.raises(ValueError, match="phi_start_rad must be nonzero"):
        sp.SigmaProcessController(model, phi_start_rad=0.0)
    # the dissertation's sufficient condition y10 w10 >= 0 holds after turning to 1 rad, not at 0.5 rad
    assert sp.start_condition(model.initial_state((-2.0, -1.0, 1.0), 0.0), model) > 0
    assert sp.start_condition(model.initial_state((-2.0, -1.0, 0.5), 0.0), model) < 0


def test_bad_arguments():
    with pytest.raises(ValueError, match="input='wheel_speed' and traction='linear'"):
        sp.SigmaProcessController(SlippingRobot())
    with pytest.raises(ValueError, match="K must be > k1"):
        sp.SigmaProcessController(sp.sigma_model(), K=0.01)
    with pytest.raises(ValueError, match="l2 must be > l1"):
        sp.SigmaProcessController(sp.sigma_model(), l1=2.0, l2=1.0)
    with pytest.raises(ValueError, match="variant must be one of"):
        sp.SigmaProcessController(sp.sigma_model(), variant="best")


@pytest.fixture(scope="module")
def corrected():
    return run_scenario("sigma_process")


@pytest.fixture(scope="module")
def printed_law():
    return run_scenario("sigma_process", variant="as-printed")


def test_regulation_reaches_the_origin(corrected):
    """Seed Figs. 3.1-3.5: converges to the origin, controls bounded and converging to zero,
    heading decreasing monotonically. Thresholds (after 250 s, k1 = 0.044 1/s being the slowest
    rate): P0 within 1 cm of the origin and |phi| < 1e-3 rad; wheel speeds never above 5 rad/s
    (0.5 m/s at the rim) and below 1e-3 rad/s at the end; after the switch to the sigma-process
    the heading never rises between samples by more than 1e-3 rad (0.1 % of the 1 rad it starts
    from: the hand-over under a 10 ms sampled control; the continuous-time law is monotone there)
    and stays positive."""
    s = corrected.info["summary"]
    assert corrected.info["status"] == "ok"
    assert s["final_distance_m"] < 0.01
    assert abs(s["final_heading_rad"]) < 1e-3
    assert s["peak_wheel_speed_radps"] < 5.0
    assert s["final_wheel_speed_radps"] < 1e-3
    assert s["switch_time_s"] is not None and s["switch_time_s"] < 20.0
    assert s["max_heading_increase_after_switch_rad"] < 1e-3
    after = corrected.t >= s["switch_time_s"]
    assert np.all(corrected.phi[after] > 0)
    # the heading decays about as exp(-k1 t) once the integrator transients are gone
    t, phi = corrected.t[after], corrected.phi[after]
    sel = (t > t[0] + 40) & (t < t[0] + 120)
    rate = -np.polyfit(t[sel], np.log(phi[sel]), 1)[0]
    assert rate == pytest.approx(0.044, rel=0.05)


def test_printed_law_stops_d_l2_over_l2_minus_l1_short(printed_law):
    """The dissertation's (3.23) as printed leaves P0 at x0 = d l2 / (l2 - l1) = 0.1 m (derivation in
    wmr.sigma_process), not at the origin."""
    s = printed_law.info["summary"]
    assert s["printed_law_offset_m"] == pytest.approx(DEFAULT.d * 2.0)
    assert printed_law.x[-1] == pytest.approx(s["printed_law_offset_m"], abs=0.005)
    assert abs(printed_law.y[-1]) < 1e-3 and abs(printed_law.phi[-1]) < 1e-3
    assert s["final_wheel_speed_radps"] < 1e-3
