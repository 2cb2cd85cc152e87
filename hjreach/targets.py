"""Target and obstacle sets as signed distance functions on a grid (negative inside).

Shapes take the grid and return an array of the grid's shape.  Periodic axes use the
shortest wrapped distance.  Set operations combine such arrays: union is the pointwise
minimum, intersection the maximum, complement the negation (each exact on the zero level
set, and a signed distance wherever the combined shapes' nearest points agree).
"""
from __future__ import annotations

import numpy as np

from .grid import Grid
from .errors import InputError

__all__ = ["ball", "cylinder", "box", "union", "intersection", "complement"]


def _axes(grid: Grid, axes, name="axes"):
    if axes is None:
        return tuple(range(grid.ndim))
    axes = tuple(int(a) for a in np.atleast_1d(axes))
    if not axes:
        raise InputError(f"{name} must name at least one axis, got {axes!r}")
    for a in axes:
        if not 0 <= a < grid.ndim:
            raise InputError(f"{name} entries must be in 0..{grid.ndim - 1}, got {a}")
    if len(set(axes)) != len(axes):
        raise InputError(f"{name} must not repeat an axis, got {axes!r}")
    return axes


def _vector(name, value, n):
    arr = np.asarray(value, dtype=np.float64).ravel()
    if arr.size == 1 and n > 1:
        arr = np.full(n, float(arr[0]))
    if arr.size != n:
        raise InputError(f"{name} must have {n} entries (one per axis used), got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def _offset(grid: Grid, axis: int, centre: float) -> np.ndarray:
    """Signed coordinate offset along one axis, wrapped to the nearest image if periodic."""
    d = grid.axes[axis] - centre
    if grid.periodic[axis]:
        period = grid.hi[axis] - grid.lo[axis]
        d = (d + 0.5 * period) % period - 0.5 * period
    shape = [1] * grid.ndim
    shape[axis] = grid.shape[axis]
    return d.reshape(shape)


def ball(grid: Grid, center, radius: float, axes=None) -> np.ndarray:
    """Signed distance to a ball ``|x_A - center| <= radius`` over the axes ``A``.

    With ``axes`` a subset of the grid's axes this is a cylinder (the other axes are free).
    """
    axes = _axes(grid, axes)
    center = _vector("center", center, len(axes))
    radius = float(radius)
    if not (np.isfinite(radius) and radius > 0):
        raise InputError(f"radius must be a finite number > 0, got {radius}")
    sq = np.zeros([1] * grid.ndim)
    for a, c in zip(axes, center):
        sq = sq + _offset(grid, a, c) ** 2
    return np.broadcast_to(np.sqrt(sq) - radius, grid.shape).copy()


cylinder = ball


def box(grid: Grid, lo, hi, axes=None) -> np.ndarray:
    """Signed distance to the box ``lo <= x_A <= hi`` over the axes ``A`` (exact Euclidean)."""
    axes = _axes(grid, axes)
    lo = _vector("lo", lo, len(axes))
    hi = _vector("hi", hi, len(axes))
    for k in range(len(axes)):
        if not lo[k] < hi[k]:
            raise InputError(f"box axis {axes[k]}: lo must be < hi, got lo={lo[k]}, hi={hi[k]}")
    outside_sq = np.zeros([1] * grid.ndim)
    inside = np.full([1] * grid.ndim, -np.inf)
    for a, l, h in zip(axes, lo, hi):
        c = 0.5 * (l + h)
        half = 0.5 * (h - l)
        q = np.abs(_offset(grid, a, c)) - half
        outside_sq = outside_sq + np.maximum(q, 0.0) ** 2
        inside = np.maximum(inside, q)
    return np.broadcast_to(np.sqrt(outside_sq) + np.minimum(inside, 0.0), grid.shape).copy()


def _same_shape(arrays):
    if not arrays:
        raise InputError("at least one set is needed")
    arrays = [np.asarray(a) for a in arrays]
    for a in arrays[1:]:
        if a.shape != arrays[0].shape:
            raise InputError(f"sets must share one shape, got {arrays[0].shape} and {a.shape}")
    return arrays


def union(*sets) -> np.ndarray:
    """Union of sets given as value arrays (pointwise minimum)."""
    return np.minimum.reduce(_same_shape(sets))


def intersection(*sets) -> np.ndarray:
    """Intersection of sets given as value arrays (pointwise maximum)."""
    return np.maximum.reduce(_same_shape(sets))


def complement(values) -> np.ndarray:
    """Complement of a set given as a value array (negation)."""
    return -np.asarray(values)
