"""Observed orders of the one-sided derivatives under refinement, and a simple reference."""
import numpy as np
import pytest

import hjreach

# every registered scheme, held to 0.9 times its formal order
MIN_ORDER = {s.name: 0.9 * s.order for s in hjreach.SCHEME_REGISTRY.values()}


def _f(x):
    return np.sin(2 * np.pi * x) + 0.5 * np.cos(4 * np.pi * x + 0.3)


def _df(x):
    return 2 * np.pi * np.cos(2 * np.pi * x) - 2 * np.pi * np.sin(4 * np.pi * x + 0.3)


def _errors(scheme, sizes):
    errs = []
    for n in sizes:
        g = hjreach.Grid((0.0,), (1.0,), (n,), periodic=(True,))
        x = g.axes[0]
        left, right = hjreach.derivatives(_f(x), g, 0, scheme)
        errs.append(max(np.abs(left - _df(x)).max(), np.abs(right - _df(x)).max()))
    return np.array(errs)


@pytest.mark.parametrize("scheme", list(MIN_ORDER))
def test_observed_order_periodic(scheme):
    sizes = [40, 80, 160]
    errs = _errors(scheme, sizes)
    orders = np.log2(errs[:-1] / errs[1:])
    assert orders.min() >= MIN_ORDER[scheme], f"{scheme}: errors {errs}, orders {orders}"


@pytest.mark.parametrize("scheme", list(MIN_ORDER))
def test_exact_on_linear_data_away_from_the_reflected_edge(scheme):
    """Ghosts extrapolate away from the zero level: data growing outward stays linear."""
    g = hjreach.Grid((0.0,), (1.0,), (21,))
    v = 1.0 + 2.0 * g.axes[0]  # positive, growing toward hi
    left, right = hjreach.derivatives(v, g, 0, scheme)
    hw = hjreach.SCHEME_REGISTRY[scheme].half_width
    np.testing.assert_allclose(left[hw:], 2.0, atol=1e-9)
    np.testing.assert_allclose(right[hw:], 2.0, atol=1e-9)
    # at the lo edge the ghosts rise again (away from zero): the first left difference flips
    assert left[0] == pytest.approx(-2.0)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_ghosts_move_away_from_zero(sign):
    from hjreach.stencils import _value

    g = hjreach.Grid((0.0,), (1.0,), (11,))
    v = sign * (1.0 + np.sin(g.axes[0]))
    for i in (0, 10):
        for j in (1, 2, 3):
            off = -j if i == 0 else j
            ghost = _value(v, i, 1, i, 11, False, off)
            assert sign * ghost > sign * v[i]


def test_along_each_axis_of_a_4d_grid_matches_1d():
    g = hjreach.Grid((0,) * 4, (1,) * 4, (9, 10, 11, 12), periodic=(True,) * 4)
    coords = g.coordinates()
    for axis in range(4):
        v = np.sin(2 * np.pi * coords[axis]) + 0.1 * coords[(axis + 1) % 4]
        left, _ = hjreach.derivatives(v, g, axis, "weno5")
        g1 = hjreach.Grid((0,), (1,), (g.shape[axis],), periodic=(True,))
        l1, _ = hjreach.derivatives(np.sin(2 * np.pi * g1.axes[0]), g1, 0, "weno5")
        shape = [1] * 4
        shape[axis] = -1
        np.testing.assert_allclose(left, np.broadcast_to(l1.reshape(shape), g.shape), atol=1e-12)


def test_upwind_matches_plain_differences():
    g = hjreach.Grid((0.0, 0.0), (1.0, 2.0), (7, 9), periodic=(True, False))
    rng = np.random.default_rng(1)
    v = rng.normal(size=g.shape) + 3.0
    left, right = hjreach.derivatives(v, g, 0, "upwind1")
    np.testing.assert_allclose(left, (v - np.roll(v, 1, axis=0)) / g.spacing[0], atol=1e-12)
    np.testing.assert_allclose(right, (np.roll(v, -1, axis=0) - v) / g.spacing[0], atol=1e-12)
    left, right = hjreach.derivatives(v, g, 1, "upwind1")
    np.testing.assert_allclose(left[:, 1:], np.diff(v, axis=1) / g.spacing[1], atol=1e-12)
    np.testing.assert_allclose(right[:, :-1], np.diff(v, axis=1) / g.spacing[1], atol=1e-12)
