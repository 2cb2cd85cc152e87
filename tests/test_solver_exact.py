"""The solver against exact solutions of Hamilton-Jacobi problems."""
import numpy as np
import pytest

import hjreach
from hjreach.targets import ball
from tests.exact_dynamics import ConvexHJ1D, ExpandingFront, Rotation, Translation, convex_hj_exact


def _order(e_coarse, e_fine):
    return float(np.log2(e_coarse / e_fine))


def _band_error(value, exact, width):
    band = np.abs(exact) < width
    return float(np.abs(value - exact)[band].max())


def test_rigid_translation_of_a_disk():
    errs = []
    for n in (41, 81):
        g = hjreach.Grid((-1, -1), (1, 1), (n, n), periodic=(True, True))
        T = 0.4
        r = hjreach.solve(g, Translation((1.0, 0.5)), ball(g, (-0.3, 0.0), 0.3), T, mode="brs")
        errs.append(_band_error(r.value, ball(g, (-0.3 + T, 0.5 * T), 0.3), 0.15))
    assert errs[1] < 1e-4
    assert _order(*errs) >= 2.5, errs


def test_rigid_rotation_of_a_disk():
    errs = []
    for n in (41, 81):
        g = hjreach.Grid((-1, -1), (1, 1), (n, n))
        r = hjreach.solve(g, Rotation(1.0), ball(g, (0.5, 0.0), 0.25), np.pi / 2, mode="brs")
        errs.append(_band_error(r.value, ball(g, (0.0, 0.5), 0.25), 0.1))  # a quarter turn
    assert errs[1] < 2e-4
    assert _order(*errs) >= 2.5, errs


def test_expanding_front():
    """BRS of a ball whose boundary moves outward at speed c: V = |x| - r0 - c t."""
    errs = []
    for n in (41, 81):
        g = hjreach.Grid((-1, -1), (1, 1), (n, n))
        r = hjreach.solve(g, ExpandingFront(1.0), ball(g, (0, 0), 0.3), 0.3, mode="brs")
        errs.append(_band_error(r.value, ball(g, (0, 0), 0.6), 0.2))
    assert errs[1] < 5e-4
    assert _order(*errs) >= 2.5, errs


def test_convex_hj_1d_is_third_order_or_better_before_the_kink():
    """Osher & Fedkiw's phi_t + (phi_x + 1)^2/2 = 0, phi0 = -cos(pi x), at t = 0.5/pi^2
    (smooth until 1/pi^2); WENO5 + TVD-RK3.  Uses costate-dependent dissipation bounds."""
    T = 0.5 / np.pi ** 2
    errs = []
    for n in (40, 80, 160):
        g = hjreach.Grid((-1,), (1,), (n,), periodic=(True,))
        x = g.axes[0]
        r = hjreach.solve(g, ConvexHJ1D(), -np.cos(np.pi * x), T, mode="brs",
                          settings=hjreach.SolverSettings(cfl=0.5))
        errs.append(float(np.abs(r.value - convex_hj_exact(x, T)).max()))
    orders = [_order(errs[0], errs[1]), _order(errs[1], errs[2])]
    assert min(orders) >= 3.0, (errs, orders)


def test_a_set_carried_once_around_a_periodic_axis_returns():
    g = hjreach.Grid((0.0, -1.0), (2 * np.pi, 1.0), (48, 21), periodic=(True, False))
    target = ball(g, (1.0, 0.0), 0.6)
    r = hjreach.solve(g, Translation((1.0, 0.0)), target, 2 * np.pi, mode="brs")
    # same set (every node keeps its sign away from the boundary) and a small value error
    near = np.abs(target) > g.spacing[0]
    assert np.all((r.value <= 0)[near] == (target <= 0)[near])
    assert np.abs(r.value - target)[np.abs(target) < 0.3].max() < 0.05  # < 0.4 dx after a full period


def test_tube_contains_the_swept_set_while_the_set_only_moves():
    """Translation of an interval: the BRS is the interval shifted by c T; the BRT is the
    union of all shifts, an interval of length 2 r + c T."""
    g = hjreach.Grid((-2.0,), (2.0,), (201,))
    x = g.axes[0]
    target = ball(g, (-1.0,), 0.25)
    T = 1.5
    brs = hjreach.solve(g, Translation((1.0,)), target, T, mode="brs")
    brt = hjreach.solve(g, Translation((1.0,)), target, T, mode="brt")
    dx = g.spacing[0]
    assert brs.volume() == pytest.approx(0.5, abs=2 * dx)
    assert brt.volume() == pytest.approx(0.5 + T, abs=2 * dx)
    inside_brs = x[brs.value <= 0]
    assert inside_brs.min() == pytest.approx(-1.25 + T, abs=dx) and inside_brs.max() == pytest.approx(-0.75 + T, abs=dx)
    # exact tube: the minimum of the target's value over every shift up to c T
    exact_brt = np.min([np.abs(x - (-1.0 + s)) - 0.25 for s in np.linspace(0.0, T, 3001)], axis=0)
    assert np.abs(brt.value - exact_brt).max() < 0.02  # (kinks of |x| smear over a cell or two)
    assert np.all(brt.value <= brs.value + 1e-3)  # the tube's value never exceeds the set's
    assert np.all(brt.value <= target + 1e-12)  # and the tube only grows


def test_float32_and_float64_agree_within_a_cell():
    g = hjreach.Grid((-1, -1), (1, 1), (61, 61))
    target = ball(g, (0.3, 0.0), 0.25)
    res = {}
    for dtype in ("float64", "float32"):
        res[dtype] = hjreach.solve(g, Rotation(1.0), target, 1.0, settings=hjreach.SolverSettings(dtype=dtype))
    v64, v32 = res["float64"].value, res["float32"].value
    assert v32.dtype == np.float32 and v64.dtype == np.float64
    differ = (v64 <= 0) != (v32 <= 0)
    # sign changes only where |V| is below a cell width: the zero level moves less than a cell
    assert np.all(np.abs(v64[differ]) < min(g.spacing))
    assert np.abs(v64 - v32).max() < 1e-4
