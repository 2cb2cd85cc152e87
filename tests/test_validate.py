"""games.validate and games.pipeline pieces that need no solve: sampling, play, inputs, files."""
import math

import numpy as np
import pytest

import hjreach
from games.pipeline import load_scenario_file, slipping_pursuer_overrides
from games.simulate import players_for, simulate_game
from games.two_cars import TwoCars
from games.validate import (
    JointOptimalPlay,
    game_from_result,
    make_pursuer,
    result_friction,
    sample_states,
)

GAME = TwoCars(2.0, 2.0, 0.48, R1=1.3, R2=2.0)


def cylinder_result(metadata=None):
    grid = hjreach.Grid((-3.0, -3.0, 0.0), (3.0, 3.0, 2 * math.pi), (31, 31, 16), (False, False, True))
    X, Y, _ = grid.coordinates()
    meta = {"game": "two-cars", "parameters": GAME.parameters(), "horizon": 1.0}
    meta.update(metadata or {})
    return hjreach.Result(grid, np.hypot(X, Y) - 1.0, np.array([1.0]), metadata=meta)


def test_samples_lie_in_their_band_and_outside_the_capture_circle():
    res = cylinder_result()
    rng = np.random.default_rng(1)
    for side in ("inside", "outside"):
        pts, v = sample_states(res, side, 200, margin=0.1, band=0.5, rng=rng, game=GAME)
        assert len(pts) == 200
        r = np.hypot(pts[:, 0], pts[:, 1])
        # V = r - 1 is linear along rays, so the interpolated value is close to it
        np.testing.assert_allclose(v, r - 1.0, atol=0.02)
        if side == "inside":
            assert np.all((v < -0.1) & (v >= -0.6)) and np.all(r > GAME.capture_radius)
        else:
            assert np.all((v > 0.1) & (v <= 0.6))
        lo, hi = np.array(res.grid.lo), np.array(res.grid.hi)
        assert np.all(pts >= lo) and np.all(pts <= hi)


def test_lookahead_play_on_a_linear_value():
    # V = x - cos(psi): dV/dt = xdot + sin(psi) psidot with xdot = -v1 + v2 cos(psi) + w1 y and
    # psidot = w2 - w1, so the pursuer's turn enters as w1 (y - sin psi) and the evader's as
    # w2 sin(psi): at (0.5, 2, pi/2) the pursuer turns right (-1), the evader left (+1)
    grid = hjreach.Grid((-3.0, -3.0, 0.0), (3.0, 3.0, 2 * math.pi), (31, 31, 64), (False, False, True))
    X, _, P = grid.coordinates()
    play = JointOptimalPlay(GAME, grid, X - np.cos(P), lookahead_s=0.1)
    up, ue = play.controls([0.5, 2.0, math.pi / 2])
    assert (up[0], ue[0]) == (-1.0, 1.0)
    up, ue = play.controls([0.5, -2.0, 3 * math.pi / 2])       # the mirror image
    assert (up[0], ue[0]) == (1.0, -1.0)
    assert play.controls([10.0, 0.0, 0.0]) is None     # off the grid: fallbacks play


def test_play_uses_the_tube_at_the_remaining_time():
    # V(., tau) = (1 - 2 tau) x - cos(psi): the pursuer's turn enters dV/dt as
    # w1 ((1 - 2 tau) y - sin psi), which at (0.5, 2, pi/2) is -3 w1 at tau = 1 (turn left)
    # and +0.6 w1 at tau = 0.1 (turn right)
    grid = hjreach.Grid((-3.0, -3.0, 0.0), (3.0, 3.0, 2 * math.pi), (31, 31, 64), (False, False, True))
    X, Y, P = grid.coordinates()
    times = np.array([0.0, 0.5, 1.0])
    values = np.stack([(1.0 - 2.0 * tau) * X - np.cos(P) for tau in times])
    play = JointOptimalPlay(GAME, grid, values, lookahead_s=0.1, times=times)
    s = [0.5, 2.0, math.pi / 2]
    assert play.controls(s, 0.0)[0] == 1.0            # tau = 1
    assert play.controls(s, 0.9)[0] == -1.0           # tau = 0.1
    assert play.controls(s, 1.5)[0] == 1.0            # past the horizon: the value at the horizon
    with pytest.raises(ValueError, match="times"):
        JointOptimalPlay(GAME, grid, values, times=[0.0, 1.0, 0.5])


def test_head_on_capture_time_with_the_kinematic_pursuer():
    res = cylinder_result()
    play = JointOptimalPlay(GAME, res.grid, res.value)
    p, e = players_for(GAME)
    sim = simulate_game(p, e, play.pursuer, lambda t, pp, ep, pl: 0.0, (0, 0, 0), (2.0, 0.0, math.pi),
                        GAME.l, 3.0, 0.01)
    assert sim.captured and sim.capture_time == pytest.approx((2.0 - 0.48) / 4.0, abs=1e-6)


def test_inputs_from_metadata():
    assert game_from_result(cylinder_result()).w1_max == pytest.approx(2 / 1.3)
    with pytest.raises(ValueError, match="no known game"):
        game_from_result(cylinder_result({"game": "chess"}))
    assert result_friction(cylinder_result()) is None
    assert result_friction(cylinder_result({"preset": "two-cars-fig6.16"})) == 0.3
    assert result_friction(cylinder_result({"pursuer_model": {"friction": 0.2}})) == 0.2
    assert result_friction(cylinder_result({"pursuer_model": {"friction": 0.2}}), 0.5) == 0.5
    with pytest.raises(ValueError, match="friction"):
        make_pursuer("slipping-esc", GAME)
    with pytest.raises(ValueError, match="pursuer"):
        make_pursuer("wheelbarrow", GAME)
    slip = make_pursuer("slipping-track", GAME, 0.3)
    assert slip.max_turn_rate == pytest.approx(2 / 1.3086, rel=1e-3)


def test_slipping_pursuer_overrides_follow_6_6():
    over, model = slipping_pursuer_overrides("homicidal-chauffeur", 1.0, 0.3)
    R = 17.0 * (1 + 0.18 ** 2) * math.cos(math.atan(0.18)) / (176 * 0.3)     # seed Table I, v = 1, mu 0.3
    assert over == {"v1": 1.0, "R": pytest.approx(R, rel=1e-3)}
    assert model["friction"] == 0.3
    with pytest.raises(ValueError, match="friction"):
        slipping_pursuer_overrides("two-cars", 2.0, 0.0)


def test_scenario_file_pi_strings_and_refusals(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('game = "two-cars"\n[grid]\nhi = [6, 3.5, "2pi"]\nlo = [-1, -3.5, 0]\nshape = 21\n'
                 '[solver]\nrk = 2\nhorizon = 0.5\n')
    s = load_scenario_file(f).scenario
    assert s.hi[2] == pytest.approx(2 * math.pi) and s.shape == (21, 21, 21)
    assert s.time_integrator == "rk2" and s.horizon == 0.5 and s.name == "s"
    for text, word in [('game = "two-cars"\n[pursuer]\nspeed_mps = 2\n', "friction"),
                       ('game = "two-cars"\n[solver]\nrk = 4\n', "rk"),
                       ('game = "two-cars"\n[grid]\nhi = [1, 1, "two pi"]\n', "two pi"),
                       ('preset = "air3d"\ngame = "two-cars"\n', "not both"),
                       ('name = "x"\n', "preset"),
                       ('game = "two-cars"\n[parameters]\nR = 1\n', "R")]:
        f.write_text(text)
        with pytest.raises(ValueError, match=word):
            load_scenario_file(f)
