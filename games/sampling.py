"""Random states inside and outside a computed set, for validation by simulation.

:func:`sample_states` draws uniformly in the domain (``[lo, hi]`` per axis, ``[lo, hi)`` on
a periodic axis), interpolates ``V`` multilinearly and keeps the states with
``margin < |V| <= margin + band`` on the chosen side.  The band keeps the outside samples
near the set, where the test means something (far away every evader escapes);
``band=inf`` samples the whole domain.  Inside states that are already captured are left
out (they would be "captured" at ``t = 0``).
"""
from __future__ import annotations

import numpy as np

from hjreach.errors import InputError

__all__ = ["sample_states"]


def sample_states(result, side: str, n: int, *, margin: float = 0.1, band: float = 1.0, rng=None,
                  game=None, batch: int = 4096, max_draws: int = 200):
    """Random states with ``margin < |V| <= margin + band`` on ``side`` of the set.

    Parameters
    ----------
    result : hjreach.Result
    side : {"inside", "outside"}
    n : int
        Number of states wanted.
    margin, band : float
        In units of ``V`` (for the games here, metres of the capture distance).
    rng : numpy.random.Generator, optional
    game : games.base.Game, optional
        Used to leave out inside states that are already captured (``game.capture_distance <= 0``).
    batch, max_draws : int
        Candidates per draw and the most draws before giving up.

    Returns
    -------
    (states, values) : ndarray (m, ndim), ndarray (m,)
        ``m <= n``: fewer when the region is too thin to fill ``n`` in ``max_draws`` draws.
    """
    if side not in ("inside", "outside"):
        raise InputError(f"side must be 'inside' or 'outside', got {side!r}")
    rng = np.random.default_rng() if rng is None else rng
    grid = result.grid
    lo, hi = np.array(grid.lo), np.array(grid.hi)
    value = np.asarray(result.value, dtype=np.float64)
    states, values = [], []
    count = 0
    for _ in range(max_draws):
        pts = lo + (hi - lo) * rng.random((batch, grid.ndim))
        v = grid.interpolate(value, pts)
        if side == "inside":
            keep = (v < -margin) & (v >= -margin - band)
            if game is not None:
                keep &= game.capture_distance(pts) > 0.0
        else:
            keep = (v > margin) & (v <= margin + band)
        if keep.any():
            states.append(pts[keep])
            values.append(v[keep])
            count += int(keep.sum())
        if count >= n:
            break
    if not states:
        return np.empty((0, grid.ndim)), np.empty(0)
    return np.concatenate(states)[:n], np.concatenate(values)[:n]
