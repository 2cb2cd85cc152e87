"""Homicidal Chauffeur: Hamiltonian vs brute force, controls, frames, criterion (6.2)/(6.7)."""
import math

import numpy as np
import pytest

from games.homicidal_chauffeur import (
    HomicidalChauffeur,
    capture_margin,
    whole_plane_capture,
    whole_plane_capture_slip,
    whole_plane_threshold,
)
from games.simulate import HolonomicPlayer, KinematicCar

RNG = np.random.default_rng(1)
GAMES = [HomicidalChauffeur(2.0, 0.5, 2.0, 0.5), HomicidalChauffeur(2.0, 1.5, 1.3, 0.24),
         HomicidalChauffeur(1.0, 0.9, 0.3, 0.1)]


def seed_f(game, x, phi_seed, psi):
    """(6.1) exactly as printed in the dissertation (its phi counted clockwise), v2 on the evader terms."""
    w = game.v1 / game.R
    return np.array([-w * x[1] * phi_seed + game.v2 * np.sin(psi),
                     w * x[0] * phi_seed - game.v1 + game.v2 * np.cos(psi)])


@pytest.mark.parametrize("game", GAMES, ids=repr)
def test_hamiltonian_matches_brute_force(game):
    phis = np.linspace(-1.0, 1.0, 41)
    psis = np.linspace(0.0, 2 * np.pi, 2001)
    for _ in range(60):
        x = RNG.uniform(-3, 3, 2)
        p = RNG.normal(size=2)
        f = seed_f(game, x, phis[:, None], psis[None, :])          # (2, nphi, npsi)
        pf = p[0] * f[0] + p[1] * f[1]
        brute = pf.min(axis=0).max()                                # max_E min_P
        brute_swap = pf.max(axis=1).min()                           # min_P max_E
        h = game.hamiltonian_at(x, p)
        # sampled evader headings can only under-estimate the maximum, by at most
        # v2 |p| (1 - cos(dpsi / 2))
        slack = game.v2 * np.linalg.norm(p) * (1 - np.cos(np.pi / 2000)) + 1e-12
        assert brute <= h + 1e-12 and h - brute <= slack
        assert brute_swap <= h + 1e-12 and h - brute_swap <= slack


@pytest.mark.parametrize("game", GAMES, ids=repr)
def test_optimal_controls_attain_hamiltonian(game):
    for _ in range(50):
        x = RNG.uniform(-3, 3, 2)
        p = RNG.normal(size=2)
        up, ue = game.optimal_controls(x, p)
        assert abs(up[0]) == 1.0
        assert p @ game.dynamics(x, up, ue) == pytest.approx(game.hamiltonian_at(x, p), abs=1e-12)


@pytest.mark.parametrize("game", GAMES, ids=repr)
def test_partial_bounds_dominate_gradient_of_h(game):
    h = 1e-7
    for _ in range(100):
        x = RNG.uniform(-4, 4, 2)
        p = RNG.normal(size=2)
        alpha = game.partial_bounds_at(x, p - 1, p + 1)
        for i in range(2):
            dp = np.zeros(2)
            dp[i] = h
            deriv = (game.hamiltonian_at(x, p + dp) - game.hamiltonian_at(x, p - dp)) / (2 * h)
            assert abs(deriv) <= alpha[i] + 1e-6


def test_dynamics_agree_with_world_frame_players():
    """Game-frame (6.1) equals the derivative of the world-frame relative position."""
    game = GAMES[1]
    car = KinematicCar(game.v1, game.pursuer_turn_rate)
    ev = HolonomicPlayer(game.v2)
    dt = 1e-6
    for _ in range(30):
        p_pose = np.array([*RNG.uniform(-5, 5, 2), RNG.uniform(-np.pi, np.pi)])
        e_pose = np.array([*RNG.uniform(-5, 5, 2), 0.0])
        phi = RNG.uniform(-1, 1)
        psi = RNG.uniform(0, 2 * np.pi)
        x0 = game.to_game(p_pose, e_pose)
        car.reset(p_pose)
        ev.reset(e_pose)
        heading = game.command_from_control("evader", [psi], p_pose, e_pose)
        car.step(dt, game.command_from_control("pursuer", [phi], p_pose, e_pose))
        ev.step(dt, heading)
        x1 = game.to_game(car.pose(), ev.pose())
        np.testing.assert_allclose((x1 - x0) / dt, game.dynamics(x0, [phi], [psi]), atol=1e-4)


def test_world_game_round_trip_and_axes():
    game = GAMES[0]
    # pursuer at (0, 1) heading +y (world), evader at the origin: the dissertation's Fig. 6.2 start,
    # directly behind the pursuer at distance 1
    np.testing.assert_allclose(game.to_game([0, 1, np.pi / 2], [0, 0, 0]), [0, -1], atol=1e-12)
    # evader on the pursuer's right
    np.testing.assert_allclose(game.to_game([0, 0, 0], [0, -2, 0]), [2, 0], atol=1e-12)
    for _ in range(20):
        ref = np.array([*RNG.uniform(-5, 5, 2), RNG.uniform(-4, 4)])
        s = RNG.uniform(-3, 3, 2)
        p, e = game.from_game(s, ref)
        np.testing.assert_allclose(p, ref)
        np.testing.assert_allclose(game.to_game(p, e), s, atol=1e-12)


def test_target_is_capture_disc():
    import hjreach
    grid = hjreach.Grid((-2, -2), (2, 2), (41, 41))
    t = GAMES[0].target(grid)
    X, Y = grid.coordinates()
    np.testing.assert_allclose(t, np.hypot(X, Y) - 0.5, atol=1e-12)


# --------------------------------------------------------------------------- criterion


def test_threshold_limits_and_monotone():
    # small g: sqrt(1-g^2) + g asin g - 1 = g^2/2 + O(g^4)
    assert whole_plane_threshold(1e-3) == pytest.approx(0.5e-6, rel=1e-5)
    assert whole_plane_threshold(1 - 1e-12) == pytest.approx(np.pi / 2 - 1, abs=1e-5)
    gs = np.linspace(0.01, 0.99, 50)
    vals = [whole_plane_threshold(g) for g in gs]
    assert np.all(np.diff(vals) > 0)
    assert capture_margin(0.5, 0.2) == pytest.approx(0.2 - (np.sqrt(0.75) + 0.5 * np.pi / 6 - 1))


def test_seed_examples_of_criterion():
    # Section 6.1.1: v1 = 2, v2 = 0.5, R = 2, l = 0.5 satisfies (6.2)
    assert whole_plane_capture(2, 0.5, 2, 0.5)
    assert HomicidalChauffeur(2, 0.5, 2, 0.5).whole_plane_capture()
    # Fig. 6.15: v1 = 2, v2 = 1.5, R = 1.3, l = 0.24 does not
    assert not whole_plane_capture(2, 1.5, 1.3, 0.24)


# Table I (max F3 at mu = 0.1 / 0.3, eta_opt with the corrected 0.54 m/s at v = 3), M = 17 kg
TABLE_I = [(1, 17.6, 0.18), (1, 53, 0.18), (2, 17.6, 0.36), (2, 53, 0.36), (3, 17.6, 0.54), (3, 53, 0.54)]


@pytest.mark.parametrize("v1,F3,eta", TABLE_I)
def test_slip_form_seed_claims(v1, F3, eta):
    # Section 6.4.2: with v2 = 0.5 m/s and l = 0.24 m every Table I pursuer captures everywhere
    assert whole_plane_capture_slip(0.24, F3, 17.0, v1, 0.5, eta)


def test_slip_form_limited_case_and_consistency():
    # Section 6.4.2: v2 = 1.5, v1 = 2 on mu = 0.3 gives a limited capture region (Fig. 6.15)
    assert not whole_plane_capture_slip(0.24, 53, 17.0, 2, 1.5, 0.36)
    # (6.7) is (6.2) with R from (6.6): R(2 m/s, mu 0.3) is 1.30 m
    R = 17.0 * (4 + 0.36 ** 2) * math.cos(math.atan(0.18)) / 53
    assert R == pytest.approx(1.30, abs=0.01)
    for l in (0.05, 0.2, 0.4, 0.8):
        for v2 in (0.5, 1.0, 1.5, 1.9):
            assert whole_plane_capture_slip(l, 53, 17.0, 2, v2, 0.36) == whole_plane_capture(2, v2, R, l)


# --------------------------------------------------------------------------- validation


@pytest.mark.parametrize("kwargs,word", [
    (dict(v1=1.0, v2=1.5, R=1, l=0.2), "v1"),
    (dict(v1=1.0, v2=1.0, R=1, l=0.2), "v2"),
    (dict(v1=-1.0, v2=0.5, R=1, l=0.2), "v1"),
    (dict(v1=2.0, v2=0.0, R=1, l=0.2), "v2"),
    (dict(v1=2.0, v2=0.5, R=0, l=0.2), "R"),
    (dict(v1=2.0, v2=0.5, R=1, l=-0.2), "l"),
    (dict(v1=2.0, v2=0.5, R=float("nan"), l=0.2), "R"),
    (dict(v1=2.0, v2=0.5, R=1, l=float("inf")), "l"),
])
def test_bad_parameters_are_refused_by_name(kwargs, word):
    with pytest.raises(ValueError, match=rf"\b{word}\b"):
        HomicidalChauffeur(**kwargs)


def test_non_numbers_are_refused():
    with pytest.raises(TypeError, match="v1"):
        HomicidalChauffeur("fast", 0.5, 1, 0.2)
    with pytest.raises(TypeError, match="l"):
        HomicidalChauffeur(2, 0.5, 1, True)
    with pytest.raises(ValueError, match="g"):
        whole_plane_threshold(1.2)
    with pytest.raises(ValueError, match="max_lateral_force"):
        whole_plane_capture_slip(0.24, -1, 17, 2, 0.5, 0.36)
