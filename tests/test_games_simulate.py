"""World-frame simulation: players, capture events, strategies (no solver needed)."""
import math

import numpy as np
import pytest

import hjreach
from games.homicidal_chauffeur import HomicidalChauffeur
from games.simulate import (
    HolonomicPlayer,
    KinematicCar,
    MoveAway,
    OptimalStrategy,
    PurePursuit,
    Sinusoidal,
    Straight,
    players_for,
    simulate_from_state,
    simulate_game,
)
from games.two_cars import TwoCars

RNG = np.random.default_rng(3)


def constant(command):
    return lambda t, pp, pe, player: command


# --------------------------------------------------------------------------- players


def test_kinematic_car_circles_and_lines():
    car = KinematicCar(2.0, 0.5)                       # radius 4 m
    car.reset([1.0, 2.0, 0.3])
    n = 1000
    for _ in range(n):
        car.step(2 * np.pi / 0.5 / n, 1.0)
    np.testing.assert_allclose(car.pose()[:2], [1.0, 2.0], atol=1e-9)
    car.reset([0, 0, 0])
    car.step(np.pi / 0.5, 1.0)                          # half a turn, counter-clockwise
    np.testing.assert_allclose(car.pose(), [0, 8, np.pi], atol=1e-12)
    car.reset([0, 0, 0])
    car.step(np.pi / 0.5, -1.0)
    np.testing.assert_allclose(car.pose(), [0, -8, -np.pi], atol=1e-12)
    car.reset([0, 0, np.pi / 4])
    car.step(2.0, 0.0)
    np.testing.assert_allclose(car.pose(), [np.sqrt(8), np.sqrt(8), np.pi / 4], atol=1e-12)
    car.step(1.0, 7.0)                                  # commands are clipped to [-1, 1]
    assert car.pose()[2] == pytest.approx(np.pi / 4 + 0.5)


def test_players_validate():
    with pytest.raises(ValueError, match="speed"):
        KinematicCar(0, 1)
    with pytest.raises(ValueError, match="max_turn_rate"):
        KinematicCar(1, -1)
    with pytest.raises(ValueError, match="pose"):
        KinematicCar(1, 1).reset([0, 0])
    with pytest.raises(TypeError, match="speed"):
        HolonomicPlayer("x")


def test_players_for_games():
    p, e = players_for(TwoCars(2, 2, 0.48, R1=1.3, R2=2))
    assert p.max_turn_rate == pytest.approx(2 / 1.3) and e.max_turn_rate == 1.0
    p, e = players_for(HomicidalChauffeur(2, 1.5, 1.3, 0.24))
    assert e.holonomic and e.speed == 1.5 and p.max_turn_rate == pytest.approx(2 / 1.3)


# --------------------------------------------------------------------------- capture events


def test_head_on_capture_time_is_exact_with_coarse_steps():
    sim = simulate_game(KinematicCar(2, 1), KinematicCar(1, 1), constant(0.0), constant(0.0),
                        [0, 0, 0], [10, 0, np.pi], capture_radius=0.5, duration=20, dt=0.7)
    assert sim.captured
    assert sim.capture_time == pytest.approx(9.5 / 3, abs=1e-12)
    assert sim.distance[-1] == pytest.approx(0.5, abs=1e-12)
    assert sim.times[-1] == sim.capture_time


def test_fly_by_between_samples_is_caught():
    # pursuer along +x at 1 m/s, evader crossing upwards at x = 5 with 1 m/s: closest approach
    # 0 at t = 5; with dt = 4 the samples at t = 4, 8 are both far apart
    sim = simulate_game(KinematicCar(1, 1), KinematicCar(1, 1), constant(0.0), constant(0.0),
                        [0, 0, 0], [5, -5, np.pi / 2], capture_radius=0.2, duration=20, dt=4.0)
    assert sim.captured
    # relative position (5 - t, t - 5): |.| = sqrt(2) |5 - t| = 0.2
    assert sim.capture_time == pytest.approx(5 - 0.2 / np.sqrt(2), abs=1e-12)
    # a miss by 1 m is not a capture, and the closest approach is measured between samples
    sim = simulate_game(KinematicCar(1, 1), KinematicCar(1, 1), constant(0.0), constant(0.0),
                        [0, 0, 0], [5, -4, np.pi / 2], capture_radius=0.2, duration=20, dt=4.0)
    assert not sim.captured and math.isnan(sim.capture_time)
    assert sim.min_distance == pytest.approx(1 / np.sqrt(2), abs=1e-12)
    assert sim.times[-1] == pytest.approx(20.0)


def test_start_inside_capture_circle():
    sim = simulate_game(KinematicCar(1, 1), KinematicCar(1, 1), constant(0.0), constant(0.0),
                        [0, 0, 0], [0.1, 0, 0], capture_radius=0.2, duration=5)
    assert sim.captured and sim.capture_time == 0.0


def test_simulate_game_validates():
    args = (KinematicCar(1, 1), KinematicCar(1, 1), constant(0.0), constant(0.0), [0, 0, 0], [5, 0, 0])
    with pytest.raises(ValueError, match="capture_radius"):
        simulate_game(*args, capture_radius=0, duration=1)
    with pytest.raises(ValueError, match="duration"):
        simulate_game(*args, capture_radius=1, duration=-1)
    with pytest.raises(ValueError, match="dt"):
        simulate_game(*args, capture_radius=1, duration=1, dt=0)
    with pytest.raises(TypeError, match="evader_strategy"):
        simulate_game(*args[:3], None, *args[4:], capture_radius=1, duration=1)


# --------------------------------------------------------------------------- strategies


def test_pure_pursuit_of_a_fleeing_evader_on_the_line_of_sight():
    sim = simulate_game(KinematicCar(2, 3), KinematicCar(1.5, 1), PurePursuit(), Straight(),
                        [0, 0, 0], [4, 0, 0], capture_radius=0.25, duration=20, dt=0.01)
    assert sim.captured and sim.capture_time == pytest.approx(3.75 / 0.5, abs=1e-9)


def test_pure_pursuit_curve_capture_time():
    """Classical pursuit curve: v1 r + v2 q decreases at v1^2 - v2^2 (q = r cos of the angle
    between the target's velocity and the line of sight), so capture at distance l happens
    between (v1 r0 + v2 q0 -/+ (v1 +/- v2) l) / (v1^2 - v2^2)."""
    v1, v2, l = 2.0, 1.0, 0.02
    r0, phi0 = 5.0, np.pi / 2                       # evader crossing the line of sight
    sim = simulate_game(KinematicCar(v1, 50.0), HolonomicPlayer(v2), PurePursuit(time_constant=0.01),
                        Straight(), [0, 0, 0], [r0, 0, phi0], capture_radius=l, duration=30, dt=1e-3)
    assert sim.captured
    c = v1 * r0 + v2 * r0 * np.cos(phi0)
    lo = (c - (v1 + v2) * l) / (v1 ** 2 - v2 ** 2)
    hi = (c - (v1 - v2) * l) / (v1 ** 2 - v2 ** 2)
    assert lo - 0.01 <= sim.capture_time <= hi + 0.01


def test_move_away_straight_and_sinusoidal_headings():
    car = KinematicCar(1.0, 2.0)
    hol = HolonomicPlayer(1.0)
    pp, pe = np.array([0.0, 0.0, 0.0]), np.array([3.0, 4.0, 0.0])
    assert MoveAway()(0.0, pp, pe, hol) == pytest.approx(math.atan2(4, 3))
    assert MoveAway()(0.0, pp, pe, car) == 1.0                  # saturated left turn
    assert MoveAway(role="pursuer")(0.0, pp, pe, hol) == pytest.approx(math.atan2(-4, -3))
    s = Straight()
    assert s(0.0, pp, [3, 4, 0.7], hol) == pytest.approx(0.7)
    assert s(1.0, pp, [3, 5, 0.2], hol) == pytest.approx(0.7)     # keeps the first heading
    s.reset()
    assert s(0.0, pp, [3, 4, 0.2], hol) == pytest.approx(0.2)
    assert Straight()(0.0, pp, pe, car) == 0.0
    w = Sinusoidal(amplitude=0.5, period=4.0)
    assert w(0.0, pp, pe, hol) == pytest.approx(math.atan2(4, 3))
    assert w(1.0, pp, [9, 9, 0], hol) == pytest.approx(math.atan2(4, 3) + 0.5)
    with pytest.raises(ValueError, match="period"):
        Sinusoidal(period=0)
    with pytest.raises(ValueError, match="role"):
        MoveAway(role="referee")


def test_optimal_strategy_uses_interpolated_gradient():
    """With a synthetic linear value function the strategy's commands are the game's optimal
    controls at the exact gradient."""
    game = TwoCars(2, 2, 0.48, R1=1.3, R2=2)
    grid = hjreach.Grid((-4, -4, 0), (4, 4, 2 * np.pi), (21, 21, 24), periodic=(False, False, True))
    X, Y, PSI = grid.coordinates()
    a = np.array([0.7, -0.4, 0.3])
    V = a[0] * X + a[1] * Y + a[2] * np.sin(PSI)
    sp = OptimalStrategy(game, grid, V, "pursuer")
    se = OptimalStrategy(game, grid, V, "evader")
    car_p, car_e = players_for(game)
    for _ in range(30):
        pp = np.array([*RNG.uniform(-1, 1, 2), RNG.uniform(-np.pi, np.pi)])
        s = np.array([*RNG.uniform(-3, 3, 2), RNG.uniform(0, 2 * np.pi)])
        p_pose, e_pose = game.from_game(s, pp)
        grad = np.array([a[0], a[1], a[2] * np.cos(game.to_game(p_pose, e_pose)[2])])
        sigma = grad[0] * s[1] - grad[1] * s[0] - grad[2]
        if abs(sigma) < 0.05 or abs(grad[2]) < 0.05:
            continue                                        # too close to a switching surface
        up, ue = game.optimal_controls(s, grad)
        assert sp(0.0, p_pose, e_pose, car_p) == up[0]
        assert se(0.0, p_pose, e_pose, car_e) == ue[0]


def test_optimal_hc_evader_ascending_distance_moves_away():
    game = HomicidalChauffeur(2, 1.5, 1.3, 0.24)
    grid = hjreach.Grid((-3, -3), (3, 3), (121, 121))
    X, Y = grid.coordinates()
    se = OptimalStrategy(game, grid, np.hypot(X, Y) - game.l, "evader")
    _, ev = players_for(game)
    for _ in range(20):
        pp = np.array([*RNG.uniform(-1, 1, 2), RNG.uniform(-np.pi, np.pi)])
        p_pose, e_pose = game.from_game(RNG.uniform(0.5, 2.5, 2) * RNG.choice([-1, 1], 2), pp)
        away = math.atan2(e_pose[1] - p_pose[1], e_pose[0] - p_pose[0])
        err = (se(0.0, p_pose, e_pose, ev) - away + np.pi) % (2 * np.pi) - np.pi
        assert abs(err) < 0.02


def test_optimal_strategy_falls_back_outside_grid():
    game = TwoCars(2, 2, 0.48, R1=1.3, R2=2)
    grid = hjreach.Grid((-1, -1, 0), (1, 1, 2 * np.pi), (11, 11, 12), periodic=(False, False, True))
    sp = OptimalStrategy(game, grid, np.zeros(grid.shape), "pursuer")
    car_p, _ = players_for(game)
    pp, pe = np.zeros(3), np.array([0.0, 5.0, 0.0])                 # evader far to the left
    assert sp(0.0, pp, pe, car_p) == PurePursuit()(0.0, pp, pe, car_p) == 1.0
    with pytest.raises(ValueError, match="role"):
        OptimalStrategy(game, grid, np.zeros(grid.shape), "judge")
    with pytest.raises(ValueError, match="shape"):
        OptimalStrategy(game, grid, np.zeros((3, 3)), "pursuer")


def test_simulate_from_state_places_players_in_game_coordinates():
    for game in (TwoCars(2, 2, 0.48, R1=1.3, R2=2), TwoCars(2, 2, 0.48, R1=1.3, R2=2, frame="evader")):
        sim = simulate_from_state(game, [3.0, 0.5, np.pi], constant(0.0), constant(0.0), duration=0.1)
        np.testing.assert_allclose(game.to_game(sim.pursuer[0], sim.evader[0]), [3.0, 0.5, np.pi], atol=1e-12)
