"""Magic-formula traction (2.6), its slope (2.7) and the linear model (3.1)."""

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from wmr.traction import (LATERAL, LINEAR_ALPHA, LINEAR_BETA, LONGITUDINAL, MagicFormula,
                          mf_force, mf_slope, force_rate, lateral_force, linear_lateral_force,
                          linear_longitudinal_force, longitudinal_force)


def _argmax(curve, mu):
    res = minimize_scalar(lambda s: -curve.force(s, mu), bounds=(0.0, 1.5), method="bounded",
                          options={"xatol": 1e-12})
    return res.x, -res.fun


def test_lateral_peaks_match_table_one():
    # Table I: max F3 = 17.6 N at mu = 0.1 and 53 N (2 significant figures) at mu = 0.3
    _, f01 = _argmax(LATERAL, 0.1)
    _, f03 = _argmax(LATERAL, 0.3)
    assert f01 == pytest.approx(17.6, abs=0.05)
    assert abs(f03 - 53.0) <= 0.5          # inside the printed rounding
    assert f03 / f01 == pytest.approx(3.0, rel=1e-9)   # mu scales the peak only


@pytest.mark.parametrize("mu", [0.1, 0.3, 0.7])
def test_lateral_peak_at_tan_018_for_every_mu(mu):
    sa, _ = _argmax(LATERAL, mu)
    assert math.tan(sa) == pytest.approx(0.18, abs=1e-6)   # eta_opt = 0.18 m/s at 1 m/s


def test_force_rises_to_the_peak_and_falls_past_it():
    sp = LATERAL.peak_slip
    left = np.linspace(0.0, sp, 200)
    right = np.linspace(sp, 1.2, 200)
    assert np.all(np.diff(LATERAL.force(left, 0.3)) > 0)
    assert np.all(np.diff(LATERAL.force(right, 0.3)) < 0)
    # the dissertation calls 26 degrees saturated: past the peak, clearly below it
    f26 = LATERAL.force(math.radians(26.0), 0.3)
    assert f26 < 0.95 * LATERAL.peak_force(0.3)
    assert f26 > 0.5 * LATERAL.peak_force(0.3)
    # longitudinal: same shape, peak at the stated slip ratio 0.15
    sr, fmax = _argmax(LONGITUDINAL, 0.3)
    assert sr == pytest.approx(0.15, abs=1e-6)
    assert fmax == pytest.approx(0.3 * 88.0, rel=1e-9)
    assert LONGITUDINAL.force(1.0, 0.3) < fmax


def test_odd_symmetry_and_vectorisation():
    s = np.linspace(-1, 1, 41)
    f = LATERAL.force(s, 0.2)
    assert f.shape == s.shape
    np.testing.assert_allclose(f, -LATERAL.force(-s, 0.2), atol=1e-12)
    assert isinstance(lateral_force(0.1, 0.3), float)
    assert isinstance(longitudinal_force(0.05, 0.3), float)
    assert lateral_force(0.0, 0.3) == 0.0   # no vertical shift: no force without slip


def test_slope_matches_finite_difference_and_kernels_match_numpy():
    curve = MagicFormula(100.0, 8.0, 1.4, -0.7)     # a curve with nonzero E
    s = np.linspace(-0.8, 0.8, 33)
    h = 1e-6
    fd = (curve.force(s + h, 0.5) - curve.force(s - h, 0.5)) / (2 * h)
    np.testing.assert_allclose(curve.slope(s, 0.5), fd, rtol=1e-6, atol=1e-6)
    d, b, c, e = curve.coefficients(0.5)
    for si in s:
        assert mf_force(si, d, b, c, e) == pytest.approx(curve.force(si, 0.5), abs=1e-12)
        assert mf_slope(si, d, b, c, e) == pytest.approx(curve.slope(si, 0.5), abs=1e-9)


@pytest.mark.parametrize("c,e", [(1.3, 0.0), (1.9, 0.5), (1.5, -1.0)])
def test_from_peak_puts_the_peak_where_asked(c, e):
    curve = MagicFormula.from_peak(50.0, 0.2, c, e)
    s, f = _argmax(curve, 1.0)
    assert s == pytest.approx(0.2, abs=1e-6)
    assert f == pytest.approx(50.0, rel=1e-9)
    assert curve.peak_slip == pytest.approx(0.2, rel=1e-12)


def test_force_rate_2_7_matches_differentiated_wheel_dynamics():
    # wheel: Iw w' = tau - F r, centre speed v with acceleration vd; F = F(sr), sr = (r w - v)/v
    r, iw, mu = 0.095, 0.0023, 0.3
    w, v, vd, tau = 22.0, 2.0, 0.7, 0.8
    sr = (r * w - v) / v
    f = LONGITUDINAL.force(sr, mu)
    wd = (tau - f * r) / iw
    h = 1e-7

    def F(t):
        return LONGITUDINAL.force((r * (w + wd * t) - (v + vd * t)) / (v + vd * t), mu)

    fd = (F(h) - F(-h)) / (2 * h)
    assert force_rate(sr, w, v, vd, tau, mu, r, iw) == pytest.approx(fd, rel=1e-5)
    with pytest.raises(ValueError, match="wheel_centre_speed_mps"):
        force_rate(sr, w, 0.0, vd, tau, mu, r, iw)


def test_linear_model_3_1():
    assert (LINEAR_ALPHA, LINEAR_BETA) == (20.0, -12.0)
    assert linear_lateral_force(0.1, 2.0, v_eps=0.0) == pytest.approx(-12.0 * 0.05)
    assert linear_longitudinal_force(0.2, 2.0, v_eps=0.0) == pytest.approx(20.0 * 0.1)
    # regularised at standstill: finite, and opposing the lateral slip
    f = linear_lateral_force(0.1, 0.0)
    assert np.isfinite(f) and f < 0
    with pytest.raises(ValueError, match="beta"):
        linear_lateral_force(0.1, 1.0, beta=3.0)
    with pytest.raises(ValueError, match="alpha"):
        linear_longitudinal_force(0.1, 1.0, alpha=-1.0)


@pytest.mark.parametrize("mu", [0.0, -0.1, float("nan"), float("inf")])
def test_bad_friction_refused(mu):
    with pytest.raises(ValueError, match="mu must be > 0"):
        LATERAL.force(0.1, mu)


def test_bad_curves_refused():
    with pytest.raises(ValueError, match="shape_factor"):
        MagicFormula(10.0, 5.0, 0.9)
    with pytest.raises(ValueError, match="peak_per_friction_N"):
        MagicFormula(-10.0, 5.0, 1.5)
    with pytest.raises(ValueError, match="curvature_factor"):
        MagicFormula(10.0, 5.0, 1.5, 1.2)
    with pytest.raises(ValueError, match="peak_slip"):
        MagicFormula.from_peak(10.0, 0.0, 1.5)
    with pytest.raises(TypeError, match="mu must be a real number"):
        LATERAL.force(0.1, "0.3")
