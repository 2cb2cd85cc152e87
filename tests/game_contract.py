"""Checks every registered game must pass (the contract of :mod:`games.base`).

:func:`check_contract` is run on every game in the registry by ``test_game_contract.py``; a
game written in its own file can call it too.
"""
import math

import numpy as np

import hjreach
from games.base import Game, NamedStart, Parameter
from games.scenario import PRESETS


def check_contract(cls, rng=None):
    rng = np.random.default_rng(0) if rng is None else rng
    assert issubclass(cls, Game) and cls.name and cls.title
    assert len(cls.state_names) == len(cls.state_units) >= 2
    assert all(isinstance(p, Parameter) for p in cls.PARAMETERS)
    assert cls.parameter_names == tuple(p.name for p in cls.PARAMETERS)
    for p in cls.PARAMETERS:
        if p.alternative:
            assert cls.parameter(p.alternative).alternative == p.name
    assert cls.default_preset in PRESETS and PRESETS[cls.default_preset].game == cls.name
    assert all(isinstance(s, NamedStart) for s in cls.named_starts)
    game = cls.create()
    # the metadata parameters rebuild the same game
    again = cls.create(**game.parameters())
    np.testing.assert_allclose(again.params, game.params)
    for name in cls.parameter_names:          # every parameter is readable as an attribute
        getattr(game, name)
    # pursuer substitution gives exactly the requested pursuer
    speed, rate = 0.9 * game.pursuer_speed, 0.7 * game.pursuer_turn_rate
    sub = cls.create(**{**game.parameters(), **cls.pursuer_overrides(speed, rate)})
    assert math.isclose(sub.pursuer_speed, speed, rel_tol=1e-12)
    assert math.isclose(sub.pursuer_turn_rate, rate, rel_tol=1e-12) or math.isinf(rate)
    assert set(cls.pursuer_overrides(speed, rate)) <= set(cls.pursuer_parameters())
    # world poses <-> game states
    n = len(cls.state_names)
    for _ in range(5):
        p = np.array([*rng.uniform(-3, 3, 2), rng.uniform(-math.pi, math.pi)])
        e = np.array([*rng.uniform(-3, 3, 2), rng.uniform(-math.pi, math.pi)])
        state = game.to_game(p, e)
        assert state.shape == (n,)
        p2, e2 = game.from_game(state, reference_pose=p)
        np.testing.assert_allclose(game.to_game(p2, e2), state, atol=1e-9)
        np.testing.assert_allclose(game.capture_distance(state), math.hypot(*(e - p)[:2]) - game.capture_radius,
                                   atol=1e-9)
    # H(x, p) = p . f(x, u*_pursuer, u*_evader)
    up_s, ue_s = game.control_samples("pursuer"), game.control_samples("evader")
    for _ in range(20):
        x = rng.uniform(-2, 2, n)
        costate = rng.normal(size=n)
        u_p, u_e = game.optimal_controls(x, costate)
        h = game.hamiltonian_at(x, costate)
        assert math.isclose(h, float(costate @ game.dynamics(x, u_p, u_e)), rel_tol=1e-9, abs_tol=1e-9)
        # a saddle point: no sampled pursuer control does better against the optimal evader,
        # no sampled evader control does better against the optimal pursuer
        assert np.all(game.dynamics(x, up_s, np.broadcast_to(u_e, (len(up_s), len(u_e)))) @ costate >= h - 1e-9)
        assert np.all(game.dynamics(x, np.broadcast_to(u_p, (len(ue_s), len(u_p))), ue_s) @ costate <= h + 1e-9)
        # the dissipation bounds hold: |dH/dp_i| <= alpha_i (central differences in p)
        bounds = game.partial_bounds_at(x, -np.abs(costate), np.abs(costate))
        for i in range(n):
            step = np.zeros(n)
            step[i] = 1e-6
            slope = (game.hamiltonian_at(x, costate + step) - game.hamiltonian_at(x, costate - step)) / 2e-6
            assert abs(slope) <= bounds[i] + 1e-5
    # the target is the capture set
    grid = hjreach.Grid([-2.0] * n, [2.0] * n, [9] * n)
    pts = np.stack([c.ravel() for c in grid.coordinates()], axis=1)
    np.testing.assert_allclose(game.target(grid).ravel(), game.capture_distance(pts), atol=1e-12)
    markers = game.plot_markers()
    assert markers["capture_radius"] == game.capture_radius and len(markers["pursuer"]) == 3
    pursuer, evader = game.players()
    assert math.isclose(pursuer.speed, game.pursuer_speed) and math.isclose(evader.speed, game.evader_speed)
