"""Preset registry, scenario validation, boundary-touch report and set measures (no solve)."""
import math
import warnings

import numpy as np
import pytest

import hjreach
from games.homicidal_chauffeur import HomicidalChauffeur, isaacs_capture_region, polygon_area
from games.presets import (
    GAMES,
    PRESETS,
    DomainClippingWarning,
    Scenario,
    check_boundary,
    get_preset,
    reach_along,
    subcell_volume,
)


@pytest.mark.parametrize("name", list(PRESETS))
def test_every_preset_builds(name):
    s = PRESETS[name]
    grid, dyn, target, horizon = s.build()
    assert isinstance(dyn, GAMES[s.game])
    assert target.shape == grid.shape == s.shape
    assert horizon == s.horizon > 0
    assert dyn.ndim == grid.ndim
    # the target is the capture set: negative exactly where the game's capture distance is
    # (within l of the origin for one pursuer; of either pursuer for two), checked at sampled nodes
    idx = np.random.default_rng(0).integers(0, grid.size, 4000)
    states = np.stack([ax[i] for ax, i in zip(grid.axes, np.unravel_index(idx, grid.shape))], axis=-1)
    assert np.array_equal(target.ravel()[idx] <= 0, dyn.capture_distance(states) <= 0)
    assert s.description


def test_air3d_is_toolboxls_air3d():
    s = PRESETS["air3d"]
    dyn = s.dynamics
    assert (dyn.v1, dyn.v2, dyn.w1_max, dyn.w2_max, dyn.l, dyn.frame) == (5, 5, 1, 1, 5, "evader")
    assert s.lo == (-6, -10, 0) and s.hi == (20, 10, 2 * math.pi)
    assert s.shape == (51, 40, 50) and s.periodic == (False, False, True)
    assert s.horizon == 2.8 and s.mode == "brt"
    assert s.grid.spacing[2] == pytest.approx(2 * math.pi / 50)
    fig63 = PRESETS["two-cars-fig6.3"].dynamics
    assert fig63.frame == "pursuer" and fig63.parameters() == {**dyn.parameters(), "frame": "pursuer"}


def test_seed_parameters_of_presets():
    d = PRESETS["two-cars-fig6.16"].dynamics
    assert d.w1_max == pytest.approx(2 / 1.3) and d.w2_max == 1 and d.l == 0.48
    d = PRESETS["two-cars-fig6.17"].dynamics
    assert d.w1_max == pytest.approx(3 / 8.8) and d.v1 == 3 and d.v2 == 2
    assert PRESETS["hc-whole-plane"].dynamics.whole_plane_capture()
    assert not PRESETS["hc-limited"].dynamics.whole_plane_capture()


def test_domains_hold_the_seed_start_states():
    # Fig. 6.16: e0 = [3, 0, pi] and [5, 0, pi]; Fig. 6.2: evader 1 m behind the pursuer
    g = PRESETS["two-cars-fig6.16"].grid
    for x in (3.0, 5.0):
        assert g.lo[0] < x < g.hi[0]
    g = PRESETS["hc-whole-plane"].grid
    assert g.lo[1] < -1 < g.hi[1]
    # hc-limited's domain holds Isaacs' capture region with a margin of a few cells
    poly = isaacs_capture_region(**PRESETS["hc-limited"].parameters)
    g = PRESETS["hc-limited"].grid
    assert np.all(np.abs(poly) < np.array(g.hi) - 10 * np.array(g.spacing))


def test_overrides():
    s = get_preset("air3d").replace(shape=31, w1_max=1.5, horizon=1.0)
    assert s.shape == (31, 31, 31) and s.dynamics.w1_max == 1.5 and s.horizon == 1.0
    assert PRESETS["air3d"].dynamics.w1_max == 1.0                  # the registry is untouched
    s = get_preset("two-cars-fig6.16").replace(w1_max=2.0)           # a rate replaces the radius
    assert s.dynamics.w1_max == 2.0 and "R1" not in s.parameters
    assert get_preset("two-cars").game == "two-cars"
    assert get_preset("homicidal-chauffeur").game == "homicidal-chauffeur"
    with pytest.raises(TypeError, match="colour"):
        get_preset("air3d").replace(colour="red")
    with pytest.raises(ValueError, match="not both"):
        get_preset("air3d").replace(R1=1.0, w1_max=2.0)
    with pytest.raises(TypeError):
        PRESETS["air3d"].parameters["v1"] = 3.0                     # read-only


@pytest.mark.parametrize("kwargs,word", [
    (dict(horizon=-1.0), "horizon"),
    (dict(horizon=float("nan")), "horizon"),
    (dict(mode="forward"), "mode"),
    (dict(scheme="weno7"), "scheme"),
    (dict(time_integrator="rk4"), "time_integrator"),
    (dict(shape=(21, 21)), "shape"),
    (dict(lo=(1.0, 0.0, 0.0), hi=(0.0, 1.0, 1.0)), "lo"),
    (dict(v1=-5.0), "v1"),
    (dict(frame="referee"), "frame"),
])
def test_bad_scenarios_are_refused_by_name(kwargs, word):
    with pytest.raises((ValueError, TypeError), match=word):
        get_preset("air3d").replace(**kwargs)


def test_unknown_names():
    with pytest.raises(ValueError, match="air3d"):
        get_preset("air4d")
    with pytest.raises(ValueError, match="game"):
        Scenario("x", "chess", {}, (0,), (1,), (5,), (False,), 1.0)
    with pytest.raises(ValueError, match="unknown parameter"):
        Scenario("x", "homicidal-chauffeur", dict(v1=2, v2=1, R=1, l=0.1, mu=0.3),
                 (-1, -1), (1, 1), (5, 5), (False, False), 1.0)


def test_boundary_check_names_axis_and_side():
    grid = hjreach.Grid((-1, -1, 0), (1, 1, 2 * np.pi), (11, 11, 8), periodic=(False, False, True))
    X, Y, _ = grid.coordinates()
    res = hjreach.Result(grid=grid, value=X - 0.5, times=np.array([1.0]), metadata={})
    with pytest.warns(DomainClippingWarning, match=r"x lo.*y lo.*y hi"):
        touches = check_boundary(res, ("x", "y", "psi"))
    assert touches == res.metadata["boundary_touch"] == [
        {"axis": 0, "name": "x", "side": "lo"}, {"axis": 1, "name": "y", "side": "lo"},
        {"axis": 1, "name": "y", "side": "hi"}]
    inside = hjreach.Result(grid=grid, value=np.hypot(X, Y) - 0.5, times=np.array([1.0]), metadata={})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert check_boundary(inside, ("x", "y", "psi")) == []


def test_subcell_volume_and_reach_on_known_shapes():
    g = hjreach.Grid((-1, -1, 0), (1, 1, 2 * np.pi), (21, 21, 10), periodic=(False, False, True))
    X, Y, _ = g.coordinates()
    # cylinder of radius 0.7 over the full period: pi r^2 2 pi, to the interpolant's accuracy
    assert subcell_volume(g, np.hypot(X, Y) - 0.7) == pytest.approx(np.pi * 0.49 * 2 * np.pi, rel=5e-3)
    g2 = hjreach.Grid((-1, -1), (1, 1), (41, 41))
    X, Y = g2.coordinates()
    V = np.hypot(X, Y - 0.1) - 0.63
    assert subcell_volume(g2, V) == pytest.approx(np.pi * 0.63 ** 2, rel=2e-3)
    assert reach_along(g2, V, (0, 1)) == pytest.approx(0.73, abs=1e-3)
    assert reach_along(g2, V, (1, 0)) == pytest.approx(math.sqrt(0.63 ** 2 - 0.01), abs=1e-3)
    assert math.isnan(reach_along(g2, V, (0, 1), origin=(0.9, 0.9)))
    with pytest.raises(ValueError, match="subdivisions"):
        subcell_volume(g2, V, 0)


def test_isaacs_region_geometry():
    poly = isaacs_capture_region(2, 1.5, 1.3, 0.24)
    l = 0.24
    area = polygon_area(poly)
    assert area > math.pi * l ** 2                        # contains the capture disc ...
    assert area < 1.2 * math.pi * l ** 2                  # ... and is "only a little larger"
    assert np.allclose(np.sort(poly[:, 0]), np.sort(-poly[:, 0]))   # mirror-symmetric in x
    assert poly[:, 1].max() > l and poly[:, 1].min() == pytest.approx(-l, abs=1e-4)
    # the barrier starts at the ends of the usable part, cos(a) = v2/v1
    assert HomicidalChauffeur(2, 1.5, 1.3, 0.24).whole_plane_capture() is False
    assert isaacs_capture_region(2, 0.5, 2, 0.5) is None


@pytest.mark.parametrize("g", [0.3, 0.5, 0.7, 0.9])
@pytest.mark.parametrize("factor", [0.5, 0.9, 1.1, 2.0])
def test_barrier_closes_exactly_when_criterion_fails(g, factor):
    """Two independent routes to the same fact: the closed form (6.2) and the integration of
    the semipermeable curve from the end of the usable part."""
    from games.homicidal_chauffeur import whole_plane_threshold
    l_over_R = factor * whole_plane_threshold(g)
    region = isaacs_capture_region(1.0, g, 1.0, l_over_R)
    assert (region is None) == (factor > 1)
