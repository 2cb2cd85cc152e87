"""The friction atlas' pieces: the torque bound on the robot's yaw rate, linked axes, the limits
offered by the two-cars game (solved on the cases' grid), and the slip-aware game's sweep
measures.  Tiny grids; the atlases themselves are run by hand (README, sweep section)."""
import math

import numpy as np
import pytest

import hjreach
from games.sweep import load_spec, spec_from_dict
from games.sweep.limits import limit_jobs
from wmr.equivalent import (equivalent_pursuer, min_turn_radius_formula, min_turn_radius_torque,
                            torque_limited_turn_rate)


# --------------------------------------------------------------------------- the torque bound


def test_torque_bound_in_closed_loop():
    """The robot's own yaw-rate tracking (wmr.esc) on friction 30 (nearly no slip) holds 0.95 of
    the bound at its speed; 15 % above the bound the saturated torques lose the speed."""
    from wmr.esc import run_turn

    v = 2.0
    w = torque_limited_turn_rate(v)
    below = run_turn(v, 30.0, 6.0, mode="track", yaw_rate_radps=0.95 * w)
    m = below.t > 4.0
    assert np.mean(below.states[m, 5]) == pytest.approx(0.95 * w, rel=0.03)
    assert np.mean(below.states[m, 3]) == pytest.approx(v, rel=0.01)
    above = run_turn(v, 30.0, 6.0, mode="track", yaw_rate_radps=1.15 * w)
    m = above.t > 4.0
    held = abs(np.mean(above.states[m, 3]) - v) < 0.02 * v and np.mean(above.states[m, 5]) > 1.1 * w
    assert not held


def test_formula_plus_torque_is_the_larger_radius():
    for v in (1.0, 2.0, 3.0):
        rt = min_turn_radius_torque(v)
        assert rt == pytest.approx(v / torque_limited_turn_rate(v))
        for mu in (0.05, 0.3, 3.0):
            eq = equivalent_pursuer(v, mu, method="formula+torque")
            assert eq.radius_m == pytest.approx(max(min_turn_radius_formula(v, mu), rt))
    # at 1 m/s the torque binds above friction ~0.38, at 3 m/s above ~0.62
    assert min_turn_radius_formula(1.0, 0.3) > min_turn_radius_torque(1.0) > min_turn_radius_formula(1.0, 0.5)
    assert min_turn_radius_formula(3.0, 0.55) > min_turn_radius_torque(3.0) > min_turn_radius_formula(3.0, 0.7)
    with pytest.raises(ValueError, match="formula\\+torque"):
        equivalent_pursuer(1.0, 0.3, method="torque")


# --------------------------------------------------------------------------- specs


def tiny_atlas(**over):
    data = {
        "name": "tiny-atlas",
        "base": {"preset": "two-cars-fig6.16", "pursuer": {"speed_mps": 1.0, "friction": 0.3,
                                                           "method": "formula+torque"},
                 "grid": {"lo": [-2.5, -2.5, 0.0], "hi": [3.5, 2.5, "2pi"], "shape": [25, 21, 16]},
                 "solver": {"horizon": 0.5}},
        "axes": {"friction": [0.1, 3.0],
                 "speed": [{"speed_mps": 1.0}, {"speed_mps": 2.0, "lo": [-3.5, -3.5, 0.0],
                                                 "hi": [4.5, 3.5, "2pi"], "shape": [29, 25, 16]}]},
        "measures": {"boundary": "record"},
        "limit": {"kind": ["torque-limited", "holonomic-pursuer"], "by": "speed_mps"},
    }
    data.update(over)
    return spec_from_dict(data)


def test_linked_axis_sets_its_axes_together():
    spec = tiny_atlas()
    cases = spec.expand()
    assert len(cases) == 4
    fast = [c.values for c in cases if c.values["speed_mps"] == 2.0]
    assert all(v["shape"] == [29, 25, 16] and v["lo"][0] == -3.5 for v in fast)
    assert all("shape" not in c.values for c in cases if c.values["speed_mps"] == 1.0)
    assert len({c.hash for c in cases}) == 4
    with pytest.raises(hjreach.InputError, match="linked axis speed\\[0\\]: unknown axis warp"):
        tiny_atlas(axes={"speed": [{"warp": 1.0}]})
    jobs = limit_jobs(spec)
    assert [(k, v) for k, v, _ in jobs] == [("torque-limited", 1.0), ("torque-limited", 2.0),
                                             ("holonomic-pursuer", 1.0), ("holonomic-pursuer", 2.0)]
    assert jobs[1][2]["shape"] == [29, 25, 16]          # the limit takes that speed's case grid


def test_limits_are_the_games_own():
    with pytest.raises(hjreach.InputError, match="not offered by game two-cars.*holonomic-pursuer"):
        tiny_atlas(limit={"kind": "whole-plane"})
    with pytest.raises(hjreach.InputError, match="offers none"):
        spec_from_dict({"base": {"game": "homicidal-chauffeur"}, "limit": {"kind": "torque-limited"}})
    with pytest.raises(hjreach.InputError, match="unknown key.*colour"):
        tiny_atlas(limit={"kind": "torque-limited", "colour": "red"})
    shipped = load_spec("friction-atlas")
    assert shipped.base["pursuer"]["method"] == "formula+torque" and len(shipped.expand()) == 21
    assert load_spec("friction-atlas-slip").game == "two-cars-slip"


# --------------------------------------------------------------------------- limits on the cases' grid


def test_limits_on_the_cases_grid():
    from games.sweep import adapter
    from games.two_cars_limits import holonomic_limit, torque_limited_limit
    from hjreach.measures import subcell_volume

    from games.scenario import solve_scenario

    spec = tiny_atlas()
    case = next(c for c in spec.expand() if c.values["speed_mps"] == 1.0 and c.values["friction"] == 3.0)
    scenario, model, _ = adapter.build_case(spec.base, case.values)
    assert model["radius_m"] == pytest.approx(min_turn_radius_torque(1.0))   # friction 3: the torque binds
    lim = torque_limited_limit(scenario, {}, {"subdivisions": 4}, 1.0)
    res = solve_scenario(scenario, warn=False)
    # at friction 3 the atlas' pursuer *is* the torque-limited car: same grid, same number
    assert lim["volume"] == pytest.approx(subcell_volume(res.grid, res.value, 4), rel=1e-12)
    hol = holonomic_limit(scenario, {}, {"subdivisions": 4}, 1.0)
    # measured on the three-state grid it agrees with 2 pi x its own area (the set fits the domain)
    assert hol["boundary_touch"] == ""
    assert hol["volume"] == pytest.approx(hol["volume_2pi_area"], rel=0.04)
    # and it bounds the torque-limited car's volume from above
    assert hol["volume"] > lim["volume"]


# --------------------------------------------------------------------------- the slip-aware game's measures


def test_slip_aware_sweep_measures_and_full_range_axis():
    from games.scenario import Scenario, solve_scenario

    numbers = dict(v1=1.0, w1_max=1.5, lag_s=0.2, k_eta=0.1, d_omega=0.05, d_eta=0.05, d_speed=0.01)
    sc = Scenario("t", "two-cars-slip", {**numbers, "v2": 1.0, "R2": 2.0, "l": 0.48},
                  lo=(-2.0, -2.0, 0.0, -1.0), hi=(2.0, 2.0, 2 * math.pi, 1.0), shape=(17, 17, 12, 7),
                  periodic=(False, False, True, False), horizon=0.5)
    res = solve_scenario(sc, warn=False)
    dyn = sc.dynamics
    assert "w" in dyn.full_range_axes
    out = dyn.sweep_measures(res, {})
    g = res.grid
    sub = hjreach.Grid(g.lo[:3], g.hi[:3], g.shape[:3], g.periodic[:3])
    from hjreach.measures import subcell_volume

    assert out["volume_w0"] == pytest.approx(subcell_volume(sub, np.ascontiguousarray(res.value[..., 3]), 4))
    assert out["pursuer_radius_m"] == pytest.approx(1.0 / 1.5)
