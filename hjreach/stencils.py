"""One-sided spatial derivatives: upwind first order, ENO2, ENO3 and WENO5.

Every scheme maps the seven values ``g[-3..3]`` around a node (ghost values filled in
where the node is near a domain edge) to the left and right one-sided derivatives
``(D^- phi, D^+ phi)`` at that node, following Osher & Fedkiw, *Level Set Methods and
Dynamic Implicit Surfaces* (2003), sections 3.3-3.4, and Jiang & Peng, SIAM J. Sci.
Comput. 21 (2000).

Ghost values
------------
Periodic axes wrap.  On non-periodic axes the values beyond an edge are extrapolated
linearly from the edge value ``v0`` with the slope ``sign(v0) |v0 - v1|`` (``v1`` the next
value inward): the extrapolation always moves away from the zero level set, so the
boundary neither creates nor swallows parts of the set (the choice ToolboxLS's
``addGhostExtrapolate`` makes by default).

WENO5 smoothness epsilon
------------------------
``"local"`` (default): Osher & Fedkiw's ``1e-6 max(v1^2, ..., v5^2) + 1e-99`` over the five
first differences of each stencil.  ``"global"``: ``1e-6 max(D1^2) + 1e-99`` with the
maximum over every first difference along the axis in the whole array (ghost cells
included), as ToolboxLS computes it; it costs one extra pass per stage.

The functions here are numba kernels used by the generated solver kernel and by
:func:`derivatives`, the array-level entry point used in tests and diagnostics.
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

__all__ = ["SCHEMES", "HALF_WIDTH", "scheme_code", "derivatives", "weno_global_eps"]

#: Registry of spatial schemes: name -> (code passed to kernels, stencil half-width, order).
SCHEMES = {
    "upwind1": (0, 1, 1),
    "eno2": (1, 2, 2),
    "eno3": (2, 3, 3),
    "weno5": (3, 3, 5),
}
HALF_WIDTH = {name: hw for name, (_, hw, _) in SCHEMES.items()}


def scheme_code(name: str) -> int:
    try:
        return SCHEMES[name][0]
    except KeyError:
        raise ValueError(f"scheme must be one of {', '.join(SCHEMES)}, got {name!r}") from None


@njit(cache=True)
def _ghost(v, idx, stride, i, n, j):
    """Value at offset ``j`` from node ``i`` (flat index ``idx``) on a non-periodic axis."""
    k = i + j
    if k < 0:
        e = idx - i * stride
        v0 = v[e]
        return v0 + (-k) * np.sign(v0) * abs(v0 - v[e + stride])
    if k > n - 1:
        e = idx + (n - 1 - i) * stride
        v0 = v[e]
        return v0 + (k - n + 1) * np.sign(v0) * abs(v0 - v[e - stride])
    return v[idx + j * stride]


@njit(cache=True)
def _value(v, idx, stride, i, n, periodic, j):
    if periodic:
        k = (i + j) % n
        return v[idx + (k - i) * stride]
    return _ghost(v, idx, stride, i, n, j)


@njit(cache=True)
def gather(v, idx, stride, i, n, periodic, hw):
    """The values at offsets -3..3 along one axis (ghosted); offsets beyond ``hw`` are 0."""
    if hw <= i <= n - 1 - hw:
        if hw == 1:
            return (0.0, 0.0, v[idx - stride], v[idx], v[idx + stride], 0.0, 0.0)
        if hw == 2:
            return (0.0, v[idx - 2 * stride], v[idx - stride], v[idx], v[idx + stride],
                    v[idx + 2 * stride], 0.0)
        return (v[idx - 3 * stride], v[idx - 2 * stride], v[idx - stride], v[idx],
                v[idx + stride], v[idx + 2 * stride], v[idx + 3 * stride])
    g0 = _value(v, idx, stride, i, n, periodic, -3) if hw >= 3 else 0.0
    g1 = _value(v, idx, stride, i, n, periodic, -2) if hw >= 2 else 0.0
    g2 = _value(v, idx, stride, i, n, periodic, -1)
    g4 = _value(v, idx, stride, i, n, periodic, 1)
    g5 = _value(v, idx, stride, i, n, periodic, 2) if hw >= 2 else 0.0
    g6 = _value(v, idx, stride, i, n, periodic, 3) if hw >= 3 else 0.0
    return (g0, g1, g2, v[idx], g4, g5, g6)


@njit(cache=True)
def _weno_side(v1, v2, v3, v4, v5, eps_global):
    """Jiang-Peng WENO5 combination of the five first differences (Osher & Fedkiw 3.4)."""
    p1 = v1 / 3.0 - 7.0 / 6.0 * v2 + 11.0 / 6.0 * v3
    p2 = -v2 / 6.0 + 5.0 / 6.0 * v3 + v4 / 3.0
    p3 = v3 / 3.0 + 5.0 / 6.0 * v4 - v5 / 6.0
    s1 = 13.0 / 12.0 * (v1 - 2.0 * v2 + v3) ** 2 + 0.25 * (v1 - 4.0 * v2 + 3.0 * v3) ** 2
    s2 = 13.0 / 12.0 * (v2 - 2.0 * v3 + v4) ** 2 + 0.25 * (v2 - v4) ** 2
    s3 = 13.0 / 12.0 * (v3 - 2.0 * v4 + v5) ** 2 + 0.25 * (3.0 * v3 - 4.0 * v4 + v5) ** 2
    if eps_global >= 0.0:
        eps = eps_global
    else:
        eps = 1e-6 * max(v1 * v1, v2 * v2, v3 * v3, v4 * v4, v5 * v5) + 1e-99
    a1 = 0.1 / (s1 + eps) ** 2
    a2 = 0.6 / (s2 + eps) ** 2
    a3 = 0.3 / (s3 + eps) ** 2
    return (a1 * p1 + a2 * p2 + a3 * p3) / (a1 + a2 + a3)


@njit(cache=True)
def one_sided(g, inv_dx, dx, scheme, eps_global):
    """Left and right derivatives at the centre of the 7-value stencil ``g``.

    ``scheme``: 0 upwind1, 1 eno2, 2 eno3, 3 weno5.  ``eps_global < 0`` selects the local
    WENO5 epsilon.
    """
    if scheme == 0:
        return (g[3] - g[2]) * inv_dx, (g[4] - g[3]) * inv_dx
    if scheme == 3:
        d0 = (g[1] - g[0]) * inv_dx
        d1 = (g[2] - g[1]) * inv_dx
        d2 = (g[3] - g[2]) * inv_dx
        d3 = (g[4] - g[3]) * inv_dx
        d4 = (g[5] - g[4]) * inv_dx
        d5 = (g[6] - g[5]) * inv_dx
        return _weno_side(d0, d1, d2, d3, d4, eps_global), _weno_side(d5, d4, d3, d2, d1, eps_global)
    # ENO: divided differences; node offsets -3..3 are indices 0..6, d_j sits between g_j and g_{j+1}
    d1 = (g[2] - g[1]) * inv_dx
    d2 = (g[3] - g[2]) * inv_dx
    d3 = (g[4] - g[3]) * inv_dx
    d4 = (g[5] - g[4]) * inv_dx
    h = 0.5 * inv_dx
    q2 = (d2 - d1) * h  # second divided difference at node 2 (offset -1)
    q3 = (d3 - d2) * h  # node 3 (the centre)
    q4 = (d4 - d3) * h  # node 4 (offset +1)
    if scheme == 1:
        cl = q2 if abs(q2) < abs(q3) else q3
        cr = q3 if abs(q3) < abs(q4) else q4
        return d2 + cl * dx, d3 - cr * dx
    # ties go to the stencil further right (strict comparisons), as in ToolboxLS
    d0 = (g[1] - g[0]) * inv_dx
    d5 = (g[6] - g[5]) * inv_dx
    q1 = (d1 - d0) * h
    q5 = (d5 - d4) * h
    t = inv_dx / 3.0
    c1 = (q2 - q1) * t  # third divided differences between nodes (1,2), (2,3), (3,4), (4,5)
    c2 = (q3 - q2) * t
    c3 = (q4 - q3) * t
    c4 = (q5 - q4) * t
    dx2 = dx * dx
    # left: interpolation starts at node 2; right: at node 3 (Osher & Fedkiw eq. 3.26-3.31)
    if abs(q2) < abs(q3):  # stencil starts at node 1
        left = d2 + q2 * dx + 2.0 * dx2 * (c1 if abs(c1) < abs(c2) else c2)
    else:  # starts at node 2
        left = d2 + q3 * dx - dx2 * (c2 if abs(c2) < abs(c3) else c3)
    if abs(q3) < abs(q4):  # starts at node 2
        right = d3 - q3 * dx - dx2 * (c2 if abs(c2) < abs(c3) else c3)
    else:  # starts at node 3
        right = d3 - q4 * dx + 2.0 * dx2 * (c3 if abs(c3) < abs(c4) else c4)
    return left, right


@njit(cache=True, parallel=True)
def _axis_max_sq_diff(v, shape, axis, periodic):
    """max over the array of the squared first difference along ``axis`` (wrap included)."""
    ndim = shape.shape[0]
    stride = 1
    for k in range(ndim - 1, axis, -1):
        stride *= shape[k]
    n = shape[axis]
    outer = v.size // (n * stride)
    best = np.zeros(outer)
    for o in prange(outer):
        m = 0.0
        for s in range(stride):
            base = o * n * stride + s
            for i in range(n - 1):
                d = v[base + (i + 1) * stride] - v[base + i * stride]
                if d * d > m:
                    m = d * d
            if periodic:
                d = v[base] - v[base + (n - 1) * stride]
                if d * d > m:
                    m = d * d
        best[o] = m
    return best.max()


def weno_global_eps(values, spacing, periodic) -> np.ndarray:
    """Per-axis ToolboxLS WENO5 epsilon ``1e-6 max(D1^2) + 1e-99`` of a value array."""
    flat = np.ascontiguousarray(values).ravel()
    shape = np.array(values.shape, dtype=np.int64)
    out = np.empty(len(spacing))
    for k, dx in enumerate(spacing):
        out[k] = 1e-6 * _axis_max_sq_diff(flat, shape, k, bool(periodic[k])) / (dx * dx) + 1e-99
    return out


@njit(cache=True, parallel=True)
def _derivs_kernel(v, shape, axis, periodic, dx, scheme, hw, eps_global, left, right):
    ndim = shape.shape[0]
    stride = 1
    for k in range(ndim - 1, axis, -1):
        stride *= shape[k]
    n = shape[axis]
    inv_dx = 1.0 / dx
    for idx in prange(v.size):
        i = (idx // stride) % n
        g = gather(v, idx, stride, i, n, periodic, hw)
        left[idx], right[idx] = one_sided(g, inv_dx, dx, scheme, eps_global)


def derivatives(values, grid, axis, scheme="weno5", weno_epsilon="local"):
    """Left and right one-sided derivatives of ``values`` along ``axis``.

    Parameters
    ----------
    values : ndarray of the grid's shape
    grid : hjreach.Grid
    axis : int
    scheme : {"upwind1", "eno2", "eno3", "weno5"}
    weno_epsilon : {"local", "global"}

    Returns
    -------
    (left, right) : ndarrays of the grid's shape.
    """
    code = scheme_code(scheme)
    values = grid.check_values(values).astype(np.float64)
    if not 0 <= axis < grid.ndim:
        raise ValueError(f"axis must be in 0..{grid.ndim - 1}, got {axis}")
    if weno_epsilon not in ("local", "global"):
        raise ValueError(f"weno_epsilon must be 'local' or 'global', got {weno_epsilon!r}")
    eps = -1.0
    if weno_epsilon == "global":
        eps = float(weno_global_eps(values, grid.spacing, grid.periodic)[axis])
    flat = np.ascontiguousarray(values).ravel()
    left = np.empty_like(flat)
    right = np.empty_like(flat)
    _derivs_kernel(flat, np.array(grid.shape, dtype=np.int64), axis, grid.periodic[axis],
                   grid.spacing[axis], code, SCHEMES[scheme][1], eps, left, right)
    return left.reshape(grid.shape), right.reshape(grid.shape)


@njit(cache=True, parallel=True)
def _ranges_kernel(v, shape, periodic, dx, scheme, hw, eps, lo_out, hi_out):
    ndim = shape.shape[0]
    n_last = shape[ndim - 1]
    nlines = v.size // n_last
    for line in prange(nlines):
        for k in range(ndim):
            stride = 1
            for j in range(ndim - 1, k, -1):
                stride *= shape[j]
            n = shape[k]
            inv = 1.0 / dx[k]
            lo = np.inf
            hi = -np.inf
            for il in range(n_last):
                idx = line * n_last + il
                i = (idx // stride) % n
                g = gather(v, idx, stride, i, n, periodic[k], hw)
                left, right = one_sided(g, inv, dx[k], scheme, eps[k])
                lo = min(lo, left, right)
                hi = max(hi, left, right)
            lo_out[line, k] = lo
            hi_out[line, k] = hi


def derivative_ranges(flat, shape, periodic, dx, scheme, hw, eps):
    """Per-axis (min, max) over the grid of both one-sided derivatives (flat C-ordered input)."""
    nlines = flat.size // shape[-1]
    ndim = shape.shape[0]
    lo = np.empty((nlines, ndim))
    hi = np.empty((nlines, ndim))
    _ranges_kernel(flat, shape, periodic, dx, scheme, hw, eps, lo, hi)
    return lo.min(axis=0), hi.max(axis=0)
