"""Measures of a computed set that know no game: its volume below the grid scale, its reach
along a ray, and whether it touches the domain boundary.

* :func:`subcell_volume`: the measure of ``{V <= 0}`` for the multilinear interpolant,
  converging smoothly under refinement (the node count of :meth:`hjreach.Result.volume`
  has a staircase error of one cell layer);
* :func:`reach_along`: distance from a point along a direction to where the set ends;
* :func:`check_boundary`: where the set touches a non-periodic edge of the domain (the
  usual silent error of grid-based reachability), recorded in
  ``result.metadata["boundary_touch"]`` and warned about as a :class:`DomainClippingWarning`.
"""
from __future__ import annotations

import math
import warnings

import numpy as np

from .errors import InputError

__all__ = ["DomainClippingWarning", "check_boundary", "subcell_volume", "reach_along", "near_front"]


class DomainClippingWarning(UserWarning):
    """The computed set reaches a non-periodic edge of the domain."""


def check_boundary(result, state_names=None, warn: bool = True, advice: str = None) -> list:
    """Report where ``result``'s set touches a non-periodic domain edge.

    Returns a list of ``{"axis": k, "name": state, "side": "lo" | "hi"}`` (also stored in
    ``result.metadata["boundary_touch"]``) and, if ``warn`` and the list is not empty,
    issues a :class:`DomainClippingWarning` naming them.  ``advice`` replaces the default
    advice (enlarge the domain or shorten the horizon) where the caller knows better, e.g.
    a game whose capture region is the whole plane, whose tube reaches any edge in time.
    """
    names = state_names or result.metadata.get("state_names") or [f"axis {k}" for k in range(result.grid.ndim)]
    touches = [{"axis": int(k), "name": str(names[k]), "side": side} for k, side in result.boundary_touch()]
    result.metadata["boundary_touch"] = touches
    if touches and warn:
        where = ", ".join(f"{t['name']} {t['side']} (axis {t['axis']}, "
                          f"{t['name']} = "
                          f"{result.grid.lo[t['axis']] if t['side'] == 'lo' else result.grid.hi[t['axis']]:g})"
                          for t in touches)
        if advice is None:
            advice = "it may be clipped; enlarge the domain or shorten the horizon"
        warnings.warn(f"the computed set touches the domain boundary at {where}: {advice}", DomainClippingWarning,
                      stacklevel=3)
    return touches


def subcell_volume(grid, value, subdivisions: int = 8) -> float:
    """Measure of ``{V <= 0}`` for the multilinear interpolant of ``value``.

    Every grid cell is sampled at ``subdivisions`` points per axis (cell-centred), the
    interpolant is evaluated there and the samples with ``V <= 0`` are counted.  Unlike the
    node count of :meth:`hjreach.Result.volume`, whose staircase error is of the order of one
    cell layer over the set's surface and changes erratically with the grid, this measure
    follows the sub-cell position of the zero level and converges smoothly under refinement.

    Parameters
    ----------
    grid : hjreach.Grid
    value : ndarray, grid shape
    subdivisions : int
        Samples per cell and axis, ``>= 1``.

    Returns
    -------
    float
        Volume (area) in the grid's units.
    """
    k = int(subdivisions)
    if k < 1:
        raise InputError(f"subdivisions must be an integer >= 1, got {subdivisions!r}")
    V = np.asarray(grid.check_values(value), dtype=np.float64)
    for ax, per in enumerate(grid.periodic):
        if per:
            V = np.concatenate([V, np.take(V, [0], axis=ax)], axis=ax)
    offs = (np.arange(k) + 0.5) / k

    def upsample(a, axis):
        lo = np.take(a, range(a.shape[axis] - 1), axis=axis)
        hi = np.take(a, range(1, a.shape[axis]), axis=axis)
        lo, hi = np.expand_dims(lo, axis + 1), np.expand_dims(hi, axis + 1)
        shape = [1] * (a.ndim + 1)
        shape[axis + 1] = k
        o = offs.reshape(shape)
        out = lo * (1.0 - o) + hi * o
        new_shape = list(a.shape)
        new_shape[axis] = (a.shape[axis] - 1) * k
        return out.reshape(new_shape)

    count = 0
    for i in range(V.shape[0] - 1):
        slab = upsample(V[i:i + 2], 0)
        for ax in range(1, V.ndim):
            slab = upsample(slab, ax)
        count += int(np.count_nonzero(slab <= 0))
    return count / k ** V.ndim * grid.cell_volume


def reach_along(grid, value, direction, origin=None, step: float = None) -> float:
    """Distance from ``origin`` along ``direction`` to where the set ``V <= 0`` ends.

    ``V`` is interpolated (multilinearly) along the ray and the first crossing from
    ``V <= 0`` to ``V > 0`` is located by linear interpolation between samples.

    Parameters
    ----------
    grid : hjreach.Grid
    value : ndarray, grid shape
    direction : array_like, shape (ndim,)
        Ray direction (normalised here).
    origin : array_like, optional
        Ray start, inside the set (default: the origin).
    step : float, optional
        Sample spacing along the ray (default: a tenth of the smallest grid spacing).

    Returns
    -------
    float
        The distance, or ``nan`` if the origin is outside the set or the ray leaves the
        domain before the set ends.
    """
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    o = np.zeros(grid.ndim) if origin is None else np.asarray(origin, dtype=np.float64)
    h = min(grid.spacing) / 10 if step is None else float(step)
    span = max(hi - lo for hi, lo in zip(grid.hi, grid.lo))
    s = np.arange(0.0, 2 * span, h)
    pts = o[None, :] + s[:, None] * d[None, :]
    inside_domain = np.all([(p >= lo) & (p <= hi) | per for p, lo, hi, per in
                            zip(pts.T, grid.lo, grid.hi, grid.periodic)], axis=0)
    n = int(np.argmin(inside_domain)) if not inside_domain.all() else len(s)
    v = grid.interpolate(value, pts[:n])
    if v[0] > 0:
        return math.nan
    out = np.nonzero(v > 0)[0]
    if len(out) == 0:
        return math.nan
    j = out[0]
    return float(s[j - 1] + h * v[j - 1] / (v[j - 1] - v[j]))


def near_front(value, periodic) -> np.ndarray:
    """Nodes within one cell of the zero level: where the sign of ``value <= 0`` changes
    within the node's 3-node neighbourhood along some axis (``periodic`` per axis, wrapped).
    Sign comparisons "away from the front" (narrow band against dense, a slice against a
    lower-dimensional set) leave these nodes out."""
    from scipy import ndimage

    inside = (np.asarray(value) <= 0).astype(np.uint8)
    hi, lo = inside.copy(), inside.copy()
    for k, per in enumerate(periodic):
        mode = "wrap" if per else "nearest"
        hi = ndimage.maximum_filter1d(hi, 3, axis=k, mode=mode)
        lo = ndimage.minimum_filter1d(lo, 3, axis=k, mode=mode)
    return hi != lo
