"""Two cars: Hamiltonian vs brute force in both frames, controls, frame maps, validation."""
import numpy as np
import pytest

from games.simulate import KinematicCar
from games.two_cars import TwoCars, swap_frame

RNG = np.random.default_rng(2)
U = np.linspace(-1.0, 1.0, 41)
CASES = [dict(v1=5, v2=5, l=5, w1_max=1, w2_max=1),
         dict(v1=2, v2=2, l=0.48, R1=1.3, R2=2),
         dict(v1=3, v2=2, l=0.48, R1=8.8, R2=2)]


def design_f(frame, v1, v2, w1, w2, s):
    """The relative kinematics of the design notes, written out per frame."""
    x, y, psi = s
    if frame == "pursuer":
        f = (-v1 + v2 * np.cos(psi) + w1 * y, v2 * np.sin(psi) - w1 * x, w2 - w1)
    else:
        f = (-v2 + v1 * np.cos(psi) + w2 * y, v1 * np.sin(psi) - w2 * x, w1 - w2)
    return np.broadcast_arrays(*f)


def games():
    for case in CASES:
        for frame in ("pursuer", "evader"):
            yield TwoCars(**case, frame=frame)


@pytest.mark.parametrize("game", list(games()), ids=repr)
def test_hamiltonian_matches_brute_force(game):
    w1 = game.w1_max * U[:, None]
    w2 = game.w2_max * U[None, :]
    for _ in range(60):
        s = np.array([*RNG.uniform(-8, 8, 2), RNG.uniform(0, 2 * np.pi)])
        p = RNG.normal(size=3)
        f = design_f(game.frame, game.v1, game.v2, w1, w2, s)
        pf = p[0] * f[0] + p[1] * f[1] + p[2] * f[2]            # (n_u1, n_u2)
        h = game.hamiltonian_at(s, p)
        assert h == pytest.approx(pf.min(axis=0).max(), abs=1e-10)   # max over evader of min over pursuer
        assert h == pytest.approx(pf.max(axis=1).min(), abs=1e-10)   # Isaacs' condition holds


@pytest.mark.parametrize("game", list(games()), ids=repr)
def test_optimal_controls_attain_hamiltonian(game):
    for _ in range(50):
        s = np.array([*RNG.uniform(-8, 8, 2), RNG.uniform(0, 2 * np.pi)])
        p = RNG.normal(size=3)
        up, ue = game.optimal_controls(s, p)
        assert p @ game.dynamics(s, up, ue) == pytest.approx(game.hamiltonian_at(s, p), abs=1e-12)


@pytest.mark.parametrize("game", list(games()), ids=repr)
def test_partial_bounds_dominate_gradient_of_h(game):
    h = 1e-7
    for _ in range(100):
        s = np.array([*RNG.uniform(-8, 8, 2), RNG.uniform(0, 2 * np.pi)])
        p = RNG.normal(size=3)
        alpha = game.partial_bounds_at(s, p - 1, p + 1)
        for i in range(3):
            dp = np.zeros(3)
            dp[i] = h
            deriv = (game.hamiltonian_at(s, p + dp) - game.hamiltonian_at(s, p - dp)) / (2 * h)
            assert abs(deriv) <= alpha[i] + 1e-6


def test_air3d_hamiltonian_is_toolboxls_form():
    """ToolboxLS's air3D integrates D_t phi + H_T = 0 with
    H_T = -(-va p1 + vb cos(psi) p1 + vb sin(psi) p2 + ua|y p1 - x p2 - p3| - ub|p3|):
    our evader-frame H (dV/dtau = H) must be -H_T."""
    game = TwoCars(5, 5, 5, w1_max=1, w2_max=1, frame="evader")
    for _ in range(50):
        x, y, psi = *RNG.uniform(-10, 10, 2), RNG.uniform(0, 2 * np.pi)
        p1, p2, p3 = RNG.normal(size=3)
        ht = -(-5 * p1 + 5 * np.cos(psi) * p1 + 5 * np.sin(psi) * p2 + abs(y * p1 - x * p2 - p3) - abs(p3))
        assert game.hamiltonian_at((x, y, psi), (p1, p2, p3)) == pytest.approx(-ht, abs=1e-12)


@pytest.mark.parametrize("frame", ["pursuer", "evader"])
def test_dynamics_agree_with_world_frame_cars(frame):
    game = TwoCars(2, 1.5, 0.5, R1=1.3, R2=2, frame=frame)
    car_p = KinematicCar(game.v1, game.w1_max)
    car_e = KinematicCar(game.v2, game.w2_max)
    dt = 1e-6
    for _ in range(30):
        pp = np.array([*RNG.uniform(-5, 5, 2), RNG.uniform(-np.pi, np.pi)])
        pe = np.array([*RNG.uniform(-5, 5, 2), RNG.uniform(-np.pi, np.pi)])
        u1, u2 = RNG.uniform(-1, 1, 2)
        s0 = game.to_game(pp, pe)
        car_p.reset(pp)
        car_e.reset(pe)
        car_p.step(dt, game.command_from_control("pursuer", [u1], pp, pe))
        car_e.step(dt, game.command_from_control("evader", [u2], pp, pe))
        s1 = game.to_game(car_p.pose(), car_e.pose())
        ds = s1 - s0
        ds[2] = (ds[2] + np.pi) % (2 * np.pi) - np.pi
        np.testing.assert_allclose(ds / dt, game.dynamics(s0, [u1], [u2]), atol=1e-4)


def test_frames_describe_the_same_configuration():
    gp = TwoCars(5, 5, 5, w1_max=1, w2_max=1, frame="pursuer")
    ge = gp.in_frame("evader")
    for _ in range(30):
        pp = np.array([*RNG.uniform(-5, 5, 2), RNG.uniform(-np.pi, np.pi)])
        pe = np.array([*RNG.uniform(-5, 5, 2), RNG.uniform(-np.pi, np.pi)])
        sp, se = gp.to_game(pp, pe), ge.to_game(pp, pe)
        np.testing.assert_allclose(swap_frame(sp), se, atol=1e-10)
        np.testing.assert_allclose(swap_frame(swap_frame(sp)), sp, atol=1e-10)
        # the relative distance is frame-invariant, so the targets agree
        assert np.hypot(*sp[:2]) == pytest.approx(np.hypot(*se[:2]))
        for g, s in ((gp, sp), (ge, se)):
            p, e = g.from_game(s, pp if g.frame == "pursuer" else pe)
            np.testing.assert_allclose(p[:2], pp[:2], atol=1e-10)
            np.testing.assert_allclose(e[:2], pe[:2], atol=1e-10)


def test_hamiltonians_of_the_two_frames_are_one_game():
    """With V_P(s) = V_E(S(s)) for the frame map S, p_P = J^T p_E and H_P(s, p_P) = H_E(S(s), p_E)."""
    gp = TwoCars(2, 1.5, 0.5, R1=1.3, R2=2, frame="pursuer")
    ge = gp.in_frame("evader")
    h = 1e-6
    for _ in range(40):
        s = np.array([*RNG.uniform(-5, 5, 2), RNG.uniform(0.1, 6.0)])
        J = np.empty((3, 3))
        for j in range(3):
            d = np.zeros(3)
            d[j] = h
            diff = swap_frame(s + d) - swap_frame(s - d)
            diff[2] = (diff[2] + np.pi) % (2 * np.pi) - np.pi
            J[:, j] = diff / (2 * h)
        pe = RNG.normal(size=3)
        assert gp.hamiltonian_at(s, J.T @ pe) == pytest.approx(ge.hamiltonian_at(swap_frame(s), pe), abs=1e-6)


def test_turn_radius_and_rate():
    g = TwoCars(2, 2, 0.48, R1=1.3, R2=2)
    assert g.w1_max == pytest.approx(2 / 1.3) and g.w2_max == 1.0
    assert g.R1 == pytest.approx(1.3)
    assert g.parameters()["frame"] == "pursuer"


@pytest.mark.parametrize("kwargs,word", [
    (dict(v1=0, v2=1, l=1, w1_max=1, w2_max=1), "v1"),
    (dict(v1=1, v2=-1, l=1, w1_max=1, w2_max=1), "v2"),
    (dict(v1=1, v2=1, l=0, w1_max=1, w2_max=1), "l"),
    (dict(v1=1, v2=1, l=1, w1_max=-1, w2_max=1), "w1_max"),
    (dict(v1=1, v2=1, l=1, w1_max=1, R2=0), "R2"),
    (dict(v1=1, v2=1, l=1, w1_max=1, R1=1, w2_max=1), "R1"),
    (dict(v1=1, v2=1, l=1, w2_max=1), "w1_max"),
    (dict(v1=1, v2=1, l=1, w1_max=1, w2_max=1, frame="world"), "frame"),
])
def test_bad_parameters_are_refused_by_name(kwargs, word):
    with pytest.raises(ValueError, match=rf"\b{word}\b"):
        TwoCars(**kwargs)


def test_swap_frame_checks_shape():
    with pytest.raises(ValueError, match="states"):
        swap_frame([1.0, 2.0])
