"""The hj_reachability models of the presets (bench/problems.py) are hjreach's games.

The benchmark against hj_reachability (``python -m bench.compare --sections cases``) hands a
preset's grid, game and target to hj_reachability through :func:`bench.problems.hj_from_hjreach`.
These tests pin that the model is the same game: its Hamiltonian equals hjreach's at random
states and costates (in both frames of the two-cars game, and against hj_reachability's own
Air3D), and coarse solves of both tools give the same set.  Skipped without hj_reachability.
"""
import warnings

import numpy as np
import pytest

hj = pytest.importorskip("hj_reachability")
jnp = pytest.importorskip("jax.numpy")

import hjreach  # noqa: E402
from bench import problems  # noqa: E402
from games.presets import get_preset  # noqa: E402
from games.two_cars import TwoCars  # noqa: E402
from hjreach.measures import near_front  # noqa: E402

PRESETS = ("hc-limited", "two-cars-fig6.16", "air3d", "two-cars-fig6.17")


def _states_and_costates(grid, n=25, seed=3):
    rng = np.random.default_rng(seed)
    lo, hi = np.asarray(grid.lo), np.asarray(grid.hi)
    xs = lo + (hi - lo) * rng.random((n, len(lo)))
    ps = rng.normal(size=(n, len(lo))) * rng.choice([0.1, 1.0, 10.0], size=(n, 1))
    ps[0, -1] = 0.0  # a costate on a switching surface
    return xs, ps


def _hj_hamiltonian(model, x, p):
    return float(model.hamiltonian(jnp.asarray(x), 0.0, 0.0, jnp.asarray(p)))


@pytest.mark.parametrize("name", PRESETS)
def test_hamiltonian_equals_hjreach(name):
    sc = get_preset(name).replace(shape=(9,) * len(get_preset(name).shape))
    grid, game, target, _ = sc.build()
    model = problems.hj_model(game)
    xs, ps = _states_and_costates(grid)
    for x, p in zip(xs, ps):
        mine = game.hamiltonian_at(x, p)
        theirs = _hj_hamiltonian(model, x, p)
        # JAX computes in float32
        assert theirs == pytest.approx(mine, rel=2e-5, abs=2e-5 * (1 + np.abs(p).sum())), (x, p)


def test_evader_frame_model_is_hj_reachabilitys_air3d():
    """hj_reachability's own Air3D (evader frame, speeds 5 and 5, turns 1 and 1) is the
    ``air3d`` preset's game: the model written here and theirs agree."""
    grid, game, _, _ = get_preset("air3d").replace(shape=(9, 9, 9)).build()
    ours, theirs = problems.hj_model(game), hj.systems.Air3d()
    xs, ps = _states_and_costates(grid, seed=5)
    for x, p in zip(xs, ps):
        assert _hj_hamiltonian(ours, x, p) == pytest.approx(_hj_hamiltonian(theirs, x, p), rel=1e-5, abs=1e-4)


def test_frames_differ():
    """The two frames are different games (the Hamiltonian test can tell them apart)."""
    a = problems.hj_model(TwoCars(2.0, 2.0, 0.48, R1=1.3, R2=2.0, frame="pursuer"))
    b = problems.hj_model(TwoCars(2.0, 2.0, 0.48, R1=1.3, R2=2.0, frame="evader"))
    x, p = np.array([1.0, -0.5, 0.7]), np.array([0.3, -1.0, 0.4])
    assert abs(_hj_hamiltonian(a, x, p) - _hj_hamiltonian(b, x, p)) > 0.1


def test_grid_and_target_are_hjreachs():
    sc = get_preset("two-cars-fig6.16").replace(shape=(25, 21, 16))
    grid, game, target, _ = sc.build()
    _, _, hgrid, values = problems.hj_from_hjreach(grid, game, target, sc.mode)
    assert tuple(hgrid.states.shape[:-1]) == grid.shape
    for k in range(3):
        np.testing.assert_allclose(np.asarray(hgrid.coordinate_vectors[k]), grid.axes[k], atol=1e-5)
    assert np.asarray(hgrid.coordinate_vectors[2])[-1] < 2 * np.pi  # periodic: no duplicated end
    np.testing.assert_allclose(np.asarray(values), target, atol=1e-6)
    with pytest.raises(ValueError, match="mode"):
        problems.hj_from_hjreach(grid, game, target, "brs")
    with pytest.raises(ValueError, match="no hj_reachability model"):
        problems.hj_model(object())


@pytest.mark.parametrize("name, shape, horizon", [("hc-limited", (41, 41), None),
                                                   ("two-cars-fig6.16", (25, 21, 16), 2.5)])
def test_coarse_solves_agree(name, shape, horizon):
    """Both tools' tubes on a coarse grid: the same sign at >= 99 % of the nodes more than one
    cell from the front, and on the nodes the tube added to the target (a wrong frame of the
    two-cars model agrees on only about two thirds of those)."""
    sc = get_preset(name).replace(shape=shape)
    grid, game, target, h0 = sc.build()
    horizon = h0 if horizon is None else horizon
    with warnings.catch_warnings():  # the coarse two-cars grid resolves the capture disc poorly
        warnings.simplefilter("ignore")
        mine = hjreach.solve(grid, game, target, horizon, settings=hjreach.SolverSettings(), mode=sc.mode).value
    hs, model, hgrid, values = problems.hj_from_hjreach(grid, game, target, sc.mode)
    theirs = np.asarray(hj.step(hs, model, hgrid, 0.0, values, -horizon, progress_bar=False))
    a, b = mine <= 0, theirs <= 0
    far = ~near_front(mine, grid.periodic)
    assert far.sum() > 0.5 * grid.size
    assert np.mean(a[far] == b[far]) >= 0.99
    grown = (a | b) & ~(target <= 0)
    assert grown.sum() >= 5  # the tube grew: the check is not of the target alone
    assert np.mean(a[grown] == b[grown]) >= 0.9
