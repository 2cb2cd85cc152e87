"""Narrow-band solve: update only the nodes near the zero level set.

The set a solve computes is decided on its boundary; far from it the value is only read
for its sign.  With ``SolverSettings(narrow_band=W)`` the solver keeps a *band*, the nodes
within ``W`` cells (Chebyshev distance in index space, periodic axes wrapped) of a node
whose sign differs from one of its axis neighbours, and every stage updates only the band
(Adalsteinsson & Sethian 1995; Peng, Merriman, Osher, Zhao & Kang 1999 use a band in
distance; a band in cells needs no signed-distance re-initialisation).

Band shape
    ``BAND_METRIC`` (module constant, default ``"chebyshev"``): the band is the front
    dilated by a cube of half-width ``W`` ("chebyshev"), by the cross-polytope of L1
    radius ``W`` ("l1"), or by their intersection with L1 radius ``ceil(sqrt(d) W)``
    ("octagon", which still contains the Euclidean ball of radius ``W``).  The L1 shapes
    hold fewer nodes (Air3D 101^3: 28 % against 43 % at W = 6-7) but keep less distance
    between the front and the frozen values along the diagonals, and in the tests the
    error at the front is then far larger (a translating disc, 61^2: 0.4 cells with the
    octagon at W = 12 against the dense error with the cube), so the cube is the default.
Band edge
    Nodes outside the band are *frozen*: they keep the value they had when they left the
    band (at the start: the target, with the obstacle applied).  Stencils at the band's
    edge read those frozen values.
Rebuild
    The front moves, per step, at most ``dt max_i(alpha_i / dx_i)`` cells in Chebyshev
    distance and ``dt sum_i(alpha_i / dx_i)`` (the CFL bound, at most ``cfl``) in L1
    distance, with the ``alpha_i`` maximised over the band, which holds the front.  The
    solver adds these up after every step and rebuilds the band before the next step could
    take the front past ``W - h - 1`` cells from where it was at the last rebuild (``h`` the
    scheme's stencil half-width: 3 for WENO5), in each distance the band's shape uses; so
    the front is always at least ``h + 1`` cells inside it.  (Air3D 101^3 at W = 6: a
    rebuild every 4.7 steps on average, against every 2 with the old rule.)  A new part of
    the set can only appear next to the old one (the set a step later lies within one
    step's reach of the set before), so nothing is missed.  A rebuild marks the front on
    the old band's nodes only; with the WENO5 tiles in 2-D and 3-D (the default) it then
    ORs the marks of the lines within ``W`` planes of each block of tile planes, then those
    within ``W`` lines of each tile block, and dilates the block's row by ``W`` along the
    contiguous axis: the block's tiles, the same as dilating the front over the whole grid
    and tiling the result, for work that grows with the band (the scratch rows it writes
    are cleared the same way).  Other cases (4-D and up, the L1 shapes, other schemes)
    dilate with separable passes over byte arrays of the grid's size.
Kernel
    WENO5 in 2-D and up: the band is covered by *tiles* (``TILE_PLANES`` planes along the
    sweep axis K times ``TILE_LINES`` lines along A times the band's interval along the
    contiguous axis B, intervals closer than ``TILE_GAP`` nodes merged), and each tile is
    run by the dense kernel's work unit (:mod:`hjreach.kernels`): every WENO5 interface
    along B, A and K computed once for the nodes on both sides, the rings started afresh
    at each tile.  Every node of a tile is updated, so the band that is updated (and
    reported: ``band_share_*``) is the tiles' cover, a superset of the dilated front.
    Other schemes, and 1-D: line segments with node-by-node stencils across lines.
CFL bound and dissipation
    ``max alpha_i`` (and, for local Lax-Friedrichs or bounds that depend on the costate,
    the derivative ranges) are taken over the band only; for bounds that depend on ``x``
    only they are measured at the first step after a rebuild and the untracked kernel runs
    until the next one.
Accuracy
    The zero level set is the dense solve's to within the scheme's error when the band is
    wide enough; a narrow band feeds its frozen (stale) values into the band at its
    edges.  Under transport the error they carry stays at their own level of V, but the
    dissipation spreads it a few cells: in the tests (a translating disc, 61^2, WENO5) a
    7-cell band keeps every sign away from the front but has about 50 times the dense error
    right at the front (0.08 cells), a 12-cell band the dense error.
Values away from the front
    At the end the nodes outside the band are *clamped*: set to ``-c`` inside (``V <= 0``)
    and ``+c`` outside, ``c`` the largest ``|V|`` over the band.  Their sign is the dense
    solve's; their magnitude is not the dense value function.  The result's metadata
    carries ``narrow_band`` (width, shape, rebuilds, band share of the grid,
    ``clamp_value``), and the layers that read values as numbers (comparison of two value
    functions, export of the value at a state) refuse or warn.  The first-hitting-time map
    is exact where it is finite: a node's time is recorded when the front crosses it,
    inside the band.

Post-step pass
    The obstacle, the first-hitting time and the largest change of a step are applied by
    the tile kernel's last stage to each line right after writing it (no separate pass
    over the band); other kernels run them as a separate pass over the band.

Cost: each stage costs about the tiles' node count times the per-node cost of the tile
kernel (the dense kernel's, plus the rings' restart at each tile and shorter lines), plus
a rebuild every few steps.  The tile buffers are those of one dense work unit; the
band-local rebuild keeps one byte per node of scratch (plus one per ``TILE_PLANES``
nodes), the grid-wide rebuild needs three byte arrays of the grid's size.
"""
from __future__ import annotations

import math

import numba
import numpy as np
from numba import njit, prange

from . import stencils
from .codegen import load_generated_module, source_hash
from .errors import InputError
from .kernels import KERNEL_VERSION, Dissipation, _check_kernel_function, _indent, node_loop_lines
from .solver import _Stepper, post_node

__all__ = ["DEFAULT_WIDTH", "BandStepper", "band_kernel", "is_narrow_band", "min_width", "refuse_values",
           "require_sign_only"]

#: Band half-width in cells used when ``--narrow-band`` is given without a value.
DEFAULT_WIDTH = 10
#: Tile size of the WENO5 band kernel: planes along K, lines along A; B intervals of a tile
#: closer than ``TILE_GAP`` nodes are merged.
TILE_PLANES, TILE_LINES, TILE_GAP = 8, 8, 6
#: The band's shape around each front node (index space): "chebyshev" (a cube of half-width
#: W), "l1" (a cross-polytope of radius W) or "octagon" (their intersection with the L1
#: radius sqrt(ndim) W: contains the Euclidean ball of radius W).
BAND_METRIC = "chebyshev"
#: Widths beyond this many cells are measured as this many (the distances are uint8).
MAX_DISTANCE_WIDTH = 254


def min_width(scheme):
    """Smallest band half-width (cells) for a scheme: its stencil half-width plus two, so
    the band is rebuilt at least every step."""
    return stencils.get_scheme(scheme).half_width + 2


def is_narrow_band(result) -> bool:
    """Whether a result (or its metadata dict) comes from a narrow-band solve."""
    meta = result if isinstance(result, dict) else getattr(result, "metadata", None) or {}
    return bool(meta.get("narrow_band"))


def require_sign_only(result, what, level=0.0):
    """Refuse to use a narrow-band result's values as numbers: only the zero level set (the
    sign of V) is the dense solve's.  ``what`` names the operation in the message."""
    if is_narrow_band(result) and float(level) != 0.0:
        raise InputError(f"{what}: the result comes from a narrow-band solve, whose values away from the zero "
                         f"level are clamped (sign only); only level 0 is available, got level {level!r}. "
                         "Solve without narrow_band for other levels.")


def refuse_values(result, what):
    """Refuse an operation that hands out the value function itself (export as dense data)."""
    if is_narrow_band(result):
        raise InputError(f"{what}: the result comes from a narrow-band solve, whose values away from the zero "
                         "level are clamped (sign only) and would be read as the value function; solve "
                         "without narrow_band to export values")


# ---------------------------------------------------------------------------- generated kernel
_HEADER = '''"""Generated by hjreach (kernel version {version}): narrow-band stage kernel for
{ham_mod}.{ham_name} in {ndim} dimension(s), internal axis order {order}, {variant}.
Safe to delete; it is regenerated."""
import numpy as np
from numba import njit, prange
from hjreach.stencils import pad_segment, line_weno, line_generic, rows_weno, rows_generic, _U
from {ham_mod} import {ham_name} as _ham
from {pb_mod} import {pb_name} as _pb
'''


def _band_source(ham, pb, order, weno, dmode):
    ndim = len(order)
    B = ndim - 1
    others = list(range(ndim - 1))
    lines = ["", "", '@njit(cache=True, parallel=True, error_model="numpy")',
             "def band_stage(v, y0, out, segs, chunks, shape, lo, dx, periodic, scheme, eps, plo, phi, params,",
             "               clamp, combine, dt, a, b, alpha_max):"]
    pro = [f"nB = shape[{B}]"]
    for k in range(ndim):
        pro.append(f"lo{k} = lo[{k}]; dx{k} = dx[{k}]; n{k} = shape[{k}]; plo{k} = plo[{k}]; phi{k} = phi[{k}]; "
                   f"inv{k} = 1.0 / dx[{k}]; eps{k} = eps[{k}]; per{k} = periodic[{k}]")
    if others:
        pro.append(f"s{others[-1]} = nB")
        for k in reversed(others[:-1]):
            pro.append(f"s{k} = s{k + 1} * n{k + 1}")
    pro.append("nchunks = chunks.shape[0] - 1")
    pro.append("for c in prange(nchunks):")
    lines += _indent(pro, 4)
    u = ["w = np.empty(nB + 6)", "dd = np.empty(nB + 5)", "Ls = np.empty(nB + 1)", "Rs = np.empty(nB + 1)",
         "gbuf = np.empty(7 * nB, v.dtype)", f"LO = np.empty({max(1, len(others))} * nB)",
         f"RO = np.empty({max(1, len(others))} * nB)", f"AL = np.empty({ndim} * nB)"]
    u += [f"m{k} = 0.0" for k in range(ndim)]
    seg = ["rb = segs[sg, 0]", "line = segs[sg, 1]", "first = segs[sg, 2]", "m = segs[sg, 3]", "rem = line"]
    for k in reversed(others):
        seg += [f"i{k} = rem % n{k}", f"rem = rem // n{k}", f"x{k} = lo{k} + i{k} * dx{k}"]
    seg.append(f"pad_segment(v, line * nB, nB, first, m, per{B}, w)")
    if weno:
        seg.append(f"line_weno(w, m, inv{B}, eps{B}, dd, Ls, Rs)")
    else:
        seg.append(f"line_generic(w, m, inv{B}, dx{B}, scheme, eps{B}, Ls, Rs)")
    for j, k in enumerate(others):
        if weno:
            seg.append(f"rows_weno(v, gbuf, rb - i{k} * s{k}, s{k}, i{k}, n{k}, per{k}, m, inv{k}, eps{k}, "
                       f"LO, {j} * nB, RO, {j} * nB)")
        else:
            seg.append(f"rows_generic(v, gbuf, rb - i{k} * s{k}, s{k}, i{k}, n{k}, per{k}, m, inv{k}, dx{k}, "
                       f"scheme, eps{k}, LO, {j} * nB, RO, {j} * nB)")
    left = {B: "Ls[i]"}
    right = {B: "Rs[i + 1]"}
    for j, k in enumerate(others):
        left[k] = f"LO[_U({j} * nB + i)]"
        right[k] = f"RO[_U({j} * nB + i)]"
    seg += node_loop_lines(order, dmode, True, left, right, "rb", f"(first + i) * dx{B}", "m")
    u += ["for sg in range(chunks[c], chunks[c + 1]):"] + _indent(seg, 4)
    u += [f"alpha_max[c, {k}] = m{k}" for k in range(ndim)]
    lines += _indent(u, 8)
    head = _HEADER.format(version=KERNEL_VERSION, ham_mod=ham.__module__, ham_name=ham.__name__,
                          pb_mod=pb.__module__, pb_name=pb.__name__, ndim=ndim, order=tuple(order),
                          variant=f"{'WENO5' if weno else 'generic'} scheme, dissipation "
                                  f"{Dissipation(dmode).label}")
    return head + "\n".join(lines) + "\n"


def band_kernel(ham, pb, order, *, weno=True, dmode=0):
    """The generated narrow-band stage kernel: the fused stage of :mod:`hjreach.kernels`
    restricted to a list of line segments, always recording the largest ``alpha_i``."""
    _check_kernel_function(ham, "hamiltonian")
    _check_kernel_function(pb, "partial_bounds")
    order = tuple(int(k) for k in order)
    if dmode not in tuple(Dissipation):
        raise InputError(f"dmode must be one of {[int(d) for d in Dissipation]}, got {dmode!r}")
    dmode = Dissipation(dmode)
    src = _band_source(ham, pb, order, bool(weno), dmode)
    deps = (source_hash(ham.py_func), source_hash(pb.py_func), source_hash(stencils))
    tag = "".join(str(k) for k in order) + ("w" if weno else "g") + str(int(dmode))
    return load_generated_module(f"band{len(order)}d_{tag}", src, deps).band_stage


_TILE_HEADER = '''"""Generated by hjreach (kernel version {version}): narrow-band tile stage kernel for
{ham_mod}.{ham_name} in {ndim} dimension(s), internal axis order {order}, WENO5, dissipation
{variant}.  Safe to delete; it is regenerated."""
import numpy as np
from numba import njit, prange
from hjreach.stencils import pad_segment, line_weno, rows_weno, diff_row, rows_interface, _U
from hjreach.solver import post_node
from {ham_mod} import {ham_name} as _ham
from {pb_mod} import {pb_name} as _pb
'''


def _tile_source(ham, pb, order, dmode, track=True):
    """The dense WENO5 kernel's work unit (:mod:`hjreach.kernels`: interfaces shared along
    the line, across lines along A and across planes along K) on a *tile*: planes
    ``k0 .. k1 - 1`` along K times lines ``r0 .. r1 - 1`` along A times the nodes
    ``b0 .. b1 - 1`` of each line, for one index ``o`` of the axes before K."""
    ndim = len(order)
    B = ndim - 1
    A = ndim - 2
    K = ndim - 3 if ndim >= 3 else None
    P = list(range(ndim - 3)) if ndim >= 3 else []
    plane_axes = [] if K is None else list(range(ndim - 2))
    L = ["", "", '@njit(cache=True, parallel=True, error_model="numpy")',
         "def tile_stage(v, y0, out, tiles, chunks, shape, lo, dx, periodic, scheme, eps, plo, phi, params,",
         "               clamp, combine, dt, a, b, alpha_max, ta, post, obstacle, use_obstacle, hit, use_hit, t0,",
         "               change):"]
    pro = [f"nB = shape[{B}]"]
    for k in range(ndim):
        pro.append(f"lo{k} = lo[{k}]; dx{k} = dx[{k}]; n{k} = shape[{k}]; plo{k} = plo[{k}]; phi{k} = phi[{k}]; "
                   f"inv{k} = 1.0 / dx[{k}]; eps{k} = eps[{k}]; per{k} = periodic[{k}]")
    pro.append(f"nA = shape[{A}]")
    pro.append("sA = nB")
    if plane_axes:
        pro.append(f"s{plane_axes[-1]} = nA * nB")
        for k in reversed(plane_axes[:-1]):
            pro.append(f"s{k} = s{k + 1} * n{k + 1}")
    if P:
        pro.append(f"q{P[-1]} = 1")
        for k in reversed(P[:-1]):
            pro.append(f"q{k} = q{k + 1} * n{k + 1}")
    pro.append("nK = 1" if K is None else f"nK = n{K}")
    pro.append("for c in prange(chunks.shape[0] - 1):")
    L += _indent(pro, 4)
    u = ["w = np.empty(nB + 6)", "dd = np.empty(nB + 5)", "Ls = np.empty(nB + 1)", "Rs = np.empty(nB + 1)",
         "LA = np.empty(2 * nB)", "RA = np.empty(nB)", "DR = np.empty(5 * nB)",
         "gbuf = np.empty(7 * nB, v.dtype)", f"LO = np.empty({max(1, len(P))} * nB)",
         f"RO = np.empty({max(1, len(P))} * nB)", f"AL = np.empty({ndim} * nB)"]
    if K is not None:
        u += ["DK = np.empty(5 * ta * nB)", "LK = np.empty(2 * ta * nB)", "RK = np.empty(nB)"]
    if track:
        u += [f"m{k} = 0.0" for k in range(ndim)]
    u.append("cm = 0.0")
    t = ["o = tiles[t, 0]", "k0 = tiles[t, 1]", "k1 = tiles[t, 2]", "r0 = tiles[t, 3]", "r1 = tiles[t, 4]",
         "b0 = tiles[t, 5]", "m = tiles[t, 6] - b0", "nr = r1 - r0"]
    for k in P:
        t += [f"i{k} = (o // q{k}) % n{k}", f"x{k} = lo{k} + i{k} * dx{k}"]
    t.append("pbase = " + " + ".join([f"i{k} * s{k}" for k in P] + ["0"]) + " + b0")
    ks = "nr * nB"
    if K is not None:
        t += ["for r in range(r0, r1):",
              "    rk = (r - r0) * nB",
              "    for j in range(k0 - 3, k0 + 2):",
              f"        diff_row(v, gbuf, pbase + r * sA, s{K}, j, nK, per{K}, m, inv{K}, DK, "
              f"((j + 15) % 5) * {ks} + rk)",
              f"    rows_interface(DK, ((k0 + 12) % 5) * {ks} + rk, ((k0 + 13) % 5) * {ks} + rk, "
              f"((k0 + 14) % 5) * {ks} + rk,",
              f"                   ((k0 + 15) % 5) * {ks} + rk, ((k0 + 16) % 5) * {ks} + rk, m, eps{K}, "
              f"RK, 0, LK, (k0 & 1) * {ks} + rk)"]
    plane = []
    if K is not None:
        plane += [f"x{K} = lo{K} + iK * dx{K}", f"obase = pbase + iK * s{K}", "kcur = (iK & 1) * nr * nB"]
    else:
        plane += ["obase = pbase"]
    plane += ["for j in range(r0 - 3, r0 + 2):",
              f"    diff_row(v, gbuf, obase, sA, j, nA, per{A}, m, inv{A}, DR, ((j + 15) % 5) * nB)",
              "rows_interface(DR, ((r0 + 12) % 5) * nB, ((r0 + 13) % 5) * nB, ((r0 + 14) % 5) * nB,",
              f"               ((r0 + 15) % 5) * nB, ((r0 + 16) % 5) * nB, m, eps{A}, RA, 0, LA, (r0 & 1) * nB)"]
    row = ["rb = obase + r * sA", "rk = (r - r0) * nB", "cur = (r & 1) * nB", f"x{A} = lo{A} + r * dx{A}",
           f"pad_segment(v, rb - b0, nB, b0, m, per{B}, w)",
           f"line_weno(w, m, inv{B}, eps{B}, dd, Ls, Rs)",
           f"diff_row(v, gbuf, obase, sA, r + 2, nA, per{A}, m, inv{A}, DR, ((r + 17) % 5) * nB)",
           "rows_interface(DR, ((r + 13) % 5) * nB, ((r + 14) % 5) * nB, ((r + 15) % 5) * nB,",
           f"               ((r + 16) % 5) * nB, ((r + 17) % 5) * nB, m, eps{A}, RA, 0, LA, ((r + 1) & 1) * nB)"]
    if K is not None:
        row += [f"diff_row(v, gbuf, pbase + r * sA, s{K}, iK + 2, nK, per{K}, m, inv{K}, DK, "
                f"((iK + 17) % 5) * {ks} + rk)",
                f"rows_interface(DK, ((iK + 13) % 5) * {ks} + rk, ((iK + 14) % 5) * {ks} + rk, "
                f"((iK + 15) % 5) * {ks} + rk,",
                f"               ((iK + 16) % 5) * {ks} + rk, ((iK + 17) % 5) * {ks} + rk, m, eps{K}, RK, 0, "
                f"LK, ((iK + 1) & 1) * {ks} + rk)"]
    for j, k in enumerate(P):
        row.append(f"rows_weno(v, gbuf, rb - i{k} * s{k}, s{k}, i{k}, n{k}, per{k}, m, inv{k}, eps{k}, "
                   f"LO, {j} * nB, RO, {j} * nB)")
    left = {B: "Ls[i]", A: "LA[_U(cur + i)]"}
    right = {B: "Rs[i + 1]", A: "RA[i]"}
    if K is not None:
        left[K] = "LK[_U(kcur + rk + i)]"
        right[K] = "RK[i]"
    for j, k in enumerate(P):
        left[k] = f"LO[_U({j} * nB + i)]"
        right[k] = f"RO[_U({j} * nB + i)]"
    row += node_loop_lines(order, dmode, track, left, right, "rb", f"(b0 + i) * dx{B}", "m")
    # the last stage of a step: obstacle, first-hitting time and largest change on the line
    # just written (y0 holds the values before the step)
    row += ["if post:",
            "    for i in range(m):",
            "        d = post_node(out, y0, _U(rb + i), obstacle, use_obstacle, hit, use_hit, t0, dt)",
            "        if d > cm:",
            "            cm = d"]
    plane += ["for r in range(r0, r1):"] + _indent(row, 4)
    t += ["for iK in range(k0, k1):"] + _indent(plane, 4)
    u += ["for t in range(chunks[c], chunks[c + 1]):"] + _indent(t, 4)
    if track:
        u += [f"alpha_max[c, {k}] = m{k}" for k in range(ndim)]
    u.append("change[c] = cm")
    L += _indent(u, 8)
    head = _TILE_HEADER.format(version=KERNEL_VERSION, ham_mod=ham.__module__, ham_name=ham.__name__,
                               pb_mod=pb.__module__, pb_name=pb.__name__, ndim=ndim, order=tuple(order),
                               variant=Dissipation(dmode).label + (", tracked" if track else ", fixed")
                               + " CFL bound")
    return head + "\n".join(L) + "\n"


def tile_kernel(ham, pb, order, *, dmode=0, track=True):
    """The generated WENO5 tile stage kernel (2-D and up): the dense kernel's work unit on
    the band's tiles; ``track``: record the largest ``alpha_i`` per work unit (always for
    local dissipation)."""
    _check_kernel_function(ham, "hamiltonian")
    _check_kernel_function(pb, "partial_bounds")
    order = tuple(int(k) for k in order)
    if len(order) < 2:
        raise InputError(f"the tile kernel needs 2 or more dimensions, got {len(order)}")
    dmode = Dissipation(dmode)
    track = bool(track) or dmode != Dissipation.GLOBAL
    src = _tile_source(ham, pb, order, dmode, track)
    deps = (source_hash(ham.py_func), source_hash(pb.py_func), source_hash(stencils), source_hash(post_node.py_func))
    tag = "".join(str(k) for k in order) + str(int(dmode)) + ("t" if track else "f")
    return load_generated_module(f"tile{len(order)}d_{tag}", src, deps).tile_stage


@njit(cache=True, inline="always")
def _block_intervals(any_b, d0, d1, gap, fill, out, row, o, k0, k1, r0, r1):
    """The intervals of ``any_b[d0:d1]`` (runs of 1s, runs closer than ``gap`` nodes
    merged): written as tile rows ``(o, k0, k1, r0, r1, b0, b1)`` from ``row`` on when
    ``fill``; returns their count."""
    cnt = 0
    i = d0
    while i < d1:
        if any_b[i]:
            j = i
            last = i
            while j < d1 and j - last <= gap:
                if any_b[j]:
                    last = j
                j += 1
            if fill:
                out[row + cnt, 0] = o
                out[row + cnt, 1] = k0
                out[row + cnt, 2] = k1
                out[row + cnt, 3] = r0
                out[row + cnt, 4] = r1
                out[row + cnt, 5] = i
                out[row + cnt, 6] = last + 1
            cnt += 1
            i = last + 1
        else:
            i += 1
    return cnt


@njit(cache=True, parallel=True)
def _tile_cover(mask, nO, nK, nA, nB, tk, ta, gap, counts, out, cover):
    """Tiles of the band: the (K, A) plane of each index ``o`` of the axes before K cut into
    blocks of ``tk x ta`` lines; per block, the B intervals where any of its lines is in
    ``mask``, intervals closer than ``gap`` nodes merged.  First call (``out`` empty):
    ``counts[blk]`` = number of intervals; second call: rows ``(o, k0, k1, r0, r1, b0, b1)``
    written from ``counts[blk]`` on, and ``cover`` (the tiles' nodes) set to 1."""
    nkb = (nK + tk - 1) // tk
    nab = (nA + ta - 1) // ta
    fill = out.shape[0] > 0
    for blk in prange(nO * nkb * nab):
        o = blk // (nkb * nab)
        kb = (blk // nab) % nkb
        ab = blk % nab
        k0 = kb * tk
        k1 = min(nK, k0 + tk)
        r0 = ab * ta
        r1 = min(nA, r0 + ta)
        any_b = np.zeros(nB, np.uint8)
        for iK in range(k0, k1):
            for r in range(r0, r1):
                base = ((o * nK + iK) * nA + r) * nB
                for i in range(nB):
                    any_b[i] |= mask[base + i]
        row = counts[blk] if fill else 0
        cnt = _block_intervals(any_b, 0, nB, gap, fill, out, row, o, k0, k1, r0, r1)
        if fill:
            for t in range(row, row + cnt):
                for iK in range(k0, k1):
                    for r in range(r0, r1):
                        base = ((o * nK + iK) * nA + r) * nB
                        for q in range(out[t, 5], out[t, 6]):
                            cover[base + q] = 1
        else:
            counts[blk] = cnt


@njit(cache=True)
def _line_spans(segs, lo, hi):
    """``[lo[line], hi[line])``: the hull along B of each line's segments (the only nodes
    that can hold front marks); lines without segments keep ``lo >= hi``."""
    for sg in range(segs.shape[0]):
        line = segs[sg, 1]
        lo[line] = min(lo[line], segs[sg, 2])
        hi[line] = max(hi[line], segs[sg, 2] + segs[sg, 3])


@njit(cache=True, parallel=True)
def _reduce_planes(rows, flags, lo, hi, nO, nK, nA, nB, tk, width, per_k, krow, kflag, klo, khi):
    """Band-local rebuild, first reduction: for each block of ``tk`` planes along K (per
    index ``o`` of the axes before K) and each line ``r`` along A, ``krow`` = the OR of the
    front-mark rows of the lines ``(o, k, r)`` with ``k`` within ``width`` planes of the
    block (wrapped if ``per_k``); only lines flagged in ``flags`` are read, each over its
    span ``[lo, hi)``, and the result's span goes to ``klo``, ``khi``.  ``kflag`` marks
    the non-empty results; ``krow`` must be zero where it is not written."""
    nkb = (nK + tk - 1) // tk
    for item in prange(nO * nkb * nA):
        o = item // (nkb * nA)
        kb = (item // nA) % nkb
        r = item % nA
        k0 = kb * tk
        a = k0 - width
        z = min(nK, k0 + tk) + width
        if per_k and z - a >= nK:
            a, z = 0, nK
        elif not per_k:
            a, z = max(a, 0), min(z, nK)
        dst = item * nB
        f = 0
        s0, s1 = nB, 0
        for kk in range(a, z):
            k = kk % nK
            line = (o * nK + k) * nA + r
            if flags[line]:
                f = 1
                src = line * nB
                s0, s1 = min(s0, lo[line]), max(s1, hi[line])
                for i in range(lo[line], hi[line]):
                    krow[dst + i] |= rows[src + i]
        kflag[item] = f
        klo[item] = s0
        khi[item] = s1


@njit(cache=True, parallel=True)
def _reduce_lines(krow, kflag, klo, khi, nO, nK, nA, nB, tk, ta, width, per_a, per_b, gap, counts, out):
    """Band-local rebuild, second reduction and tiling: per tile block (``tk`` planes x
    ``ta`` lines of one index ``o``), the OR of the reduced rows (over their spans) of the
    lines within ``width`` lines of the block along A (wrapped if ``per_a``), dilated by
    ``width`` nodes along B (wrapped if ``per_b``): the B positions where some node of the
    block is within ``width`` cells (Chebyshev) of a front node.  Its intervals, closer
    than ``gap`` merged, are the block's tiles, counted (``out`` empty) or written as in
    :func:`_tile_cover`."""
    nkb = (nK + tk - 1) // tk
    nab = (nA + ta - 1) // ta
    fill = out.shape[0] > 0
    w = min(width, nB)
    for blk in prange(nO * nkb * nab):
        o = blk // (nkb * nab)
        kb = (blk // nab) % nkb
        ab = blk % nab
        k0 = kb * tk
        k1 = min(nK, k0 + tk)
        r0 = ab * ta
        r1 = min(nA, r0 + ta)
        a = r0 - width
        z = r1 + width
        if per_a and z - a >= nA:
            a, z = 0, nA
        elif not per_a:
            a, z = max(a, 0), min(z, nA)
        marks = np.zeros(nB, np.uint8)
        s0, s1 = nB, 0
        for rr in range(a, z):
            item = (o * nkb + kb) * nA + rr % nA
            if kflag[item]:
                src = item * nB
                s0, s1 = min(s0, klo[item]), max(s1, khi[item])
                for i in range(klo[item], khi[item]):
                    marks[i] |= krow[src + i]
        cnt = 0
        row = counts[blk] if fill else 0
        if s0 < s1:
            # dilation along B (distance to the nearest mark, both ways) over the marks' span
            # plus the width, or over the whole line when it wraps
            if per_b:
                d0, d1 = 0, nB
            else:
                d0, d1 = max(0, s0 - width), min(nB, s1 + width)
            any_b = np.zeros(nB, np.uint8)
            dist = width + 1
            if per_b:
                for i in range(nB - w, nB):
                    dist = 0 if marks[i] else dist + 1
            for i in range(d0, d1):
                dist = 0 if marks[i] else dist + 1
                if dist <= width:
                    any_b[i] = 1
            dist = width + 1
            if per_b:
                for i in range(w - 1, -1, -1):
                    dist = 0 if marks[i] else dist + 1
            for i in range(d1 - 1, d0 - 1, -1):
                dist = 0 if marks[i] else dist + 1
                if dist <= width:
                    any_b[i] = 1
            cnt = _block_intervals(any_b, d0, d1, gap, fill, out, row, o, k0, k1, r0, r1)
        if not fill:
            counts[blk] = cnt


@njit(cache=True, parallel=True)
def _clear_marks(rows, flags, lo, hi, segs, chunks, krow, kflag, klo, khi, nB):
    """Undo a band-local rebuild's scratch writes: the mark rows on the (old) band's
    segments, the line flags and spans, and the reduced rows that were written."""
    for c in prange(chunks.shape[0] - 1):
        for sg in range(chunks[c], chunks[c + 1]):
            rb = segs[sg, 0]
            rows[rb:rb + segs[sg, 3]] = 0
            line = segs[sg, 1]
            flags[line] = 0
            lo[line] = nB
            hi[line] = 0
    for item in prange(kflag.size):
        if kflag[item]:
            krow[item * nB + klo[item]:item * nB + khi[item]] = 0
            kflag[item] = 0
        klo[item] = nB
        khi[item] = 0


@njit(cache=True)
def _tile_segments(tiles, nK, nA, nB):
    """The band rows (see below) of the tiles' lines, sorted by flat index: one segment per
    line of each tile (a line lies in one tile block, whose intervals are apart)."""
    n = 0
    for t in range(tiles.shape[0]):
        n += (tiles[t, 2] - tiles[t, 1]) * (tiles[t, 4] - tiles[t, 3])
    segs = np.empty((n, 5), np.int64)
    q = 0
    for t in range(tiles.shape[0]):
        o, b0, m = tiles[t, 0], tiles[t, 5], tiles[t, 6] - tiles[t, 5]
        for k in range(tiles[t, 1], tiles[t, 2]):
            for r in range(tiles[t, 3], tiles[t, 4]):
                line = (o * nK + k) * nA + r
                segs[q, 0] = line * nB + b0
                segs[q, 1] = line
                segs[q, 2] = b0
                segs[q, 3] = m
                q += 1
    segs = segs[np.argsort(segs[:, 0])]
    pos = 0
    for q in range(n):
        segs[q, 4] = pos
        pos += segs[q, 3]
    return segs


@njit(cache=True, parallel=True)
def _segments_mask(segs, chunks, mask):
    """``mask = 1`` on the segments."""
    for c in prange(chunks.shape[0] - 1):
        for sg in range(chunks[c], chunks[c + 1]):
            rb = segs[sg, 0]
            mask[rb:rb + segs[sg, 3]] = 1


# ---------------------------------------------------------------------------- band bookkeeping
# A band is a list of line segments, one row per segment: (flat index of its first node,
# line index, index of its first node along the last axis, node count), int64.  ``chunks``
# splits the rows into parallel work units of about equal node counts.

@njit(cache=True, parallel=True)
def _front_marks(v, shape, periodic, segs, chunks, mark, flags):
    """``mark[idx] = 1`` for every node of the segments whose sign (``V <= 0`` or not)
    differs from that of an axis neighbour (periodic axes wrapped), and (when ``flags``
    has one entry per line) ``flags[line] = 1`` for the lines holding such a node.  Each
    node writes only its own mark; a line's flag may be written by several work units,
    always with the same value.  The neighbours' offsets across lines are constant along
    a segment (a missing neighbour, at a non-periodic edge, is the node itself)."""
    ndim = shape.shape[0]
    nB = shape[ndim - 1]
    per_line = flags.size > 1
    last_up = -(nB - 1) if periodic[ndim - 1] and nB > 1 else 0
    last_down = (nB - 1) if periodic[ndim - 1] and nB > 1 else 0
    for c in prange(chunks.shape[0] - 1):
        up = np.zeros(max(ndim - 1, 1), np.int64)
        down = np.zeros(max(ndim - 1, 1), np.int64)
        sgn = np.empty(nB, np.bool_)
        hit = np.empty(nB, np.bool_)
        for sg in range(chunks[c], chunks[c + 1]):
            rb = segs[sg, 0]
            rem = segs[sg, 1]
            stride = nB
            for k in range(ndim - 2, -1, -1):
                n = shape[k]
                ik = rem % n
                rem //= n
                if ik + 1 < n:
                    up[k] = stride
                elif periodic[k] and n > 1:
                    up[k] = -ik * stride
                else:
                    up[k] = 0
                if ik > 0:
                    down[k] = -stride
                elif periodic[k] and n > 1:
                    down[k] = (n - 1) * stride
                else:
                    down[k] = 0
                stride *= n
            i0 = segs[sg, 2]
            m = segs[sg, 3]
            for i in range(m):
                sgn[i] = v[rb + i] <= 0.0
            # along B: the segment's own signs inside, the values beyond its ends
            for i in range(1, m - 1):
                hit[i] = (sgn[i - 1] != sgn[i]) | (sgn[i + 1] != sgn[i])
            for i in (0, m - 1):  # (the same node when m = 1)
                ib = i0 + i
                pu = 1 if ib + 1 < nB else last_up
                pd = -1 if ib > 0 else last_down
                hit[i] = ((v[rb + i + pu] <= 0.0) != sgn[i]) | ((v[rb + i + pd] <= 0.0) != sgn[i])
            for k in range(ndim - 1):
                ou, od = rb + up[k], rb + down[k]
                for i in range(m):
                    hit[i] |= ((v[ou + i] <= 0.0) != sgn[i]) | ((v[od + i] <= 0.0) != sgn[i])
            found = False
            for i in range(m):
                if hit[i]:
                    mark[rb + i] = 1
                    found = True
            if found and per_line:
                flags[segs[sg, 1]] = 1


@njit(cache=True, parallel=True)
def _dilate_axis(src, dst, n, s, outer, width, periodic):
    """``dst = 1`` where ``src`` has a 1 within ``width`` nodes along an axis of length ``n``
    and stride ``s`` (the array seen as ``(outer, n, s)``), wrapped if ``periodic``."""
    cbs = 4096
    ncb = (s + cbs - 1) // cbs
    w = min(width, n)
    for u in prange(outer * ncb):
        o = u // ncb
        c0 = (u % ncb) * cbs
        c1 = min(s, c0 + cbs)
        base = o * n * s
        dist = np.empty(c1 - c0, np.int64)
        for c in range(c1 - c0):
            dist[c] = width + 1
        if periodic:
            for i in range(n - w, n):
                for c in range(c1 - c0):
                    dist[c] = 0 if src[base + i * s + c0 + c] else dist[c] + 1
        for i in range(n):
            for c in range(c1 - c0):
                j = base + i * s + c0 + c
                dist[c] = 0 if src[j] else dist[c] + 1
                dst[j] = 1 if dist[c] <= width else 0
        for c in range(c1 - c0):
            dist[c] = width + 1
        if periodic:
            for i in range(w - 1, -1, -1):
                for c in range(c1 - c0):
                    dist[c] = 0 if src[base + i * s + c0 + c] else dist[c] + 1
        for i in range(n - 1, -1, -1):
            for c in range(c1 - c0):
                j = base + i * s + c0 + c
                dist[c] = 0 if src[j] else dist[c] + 1
                if dist[c] <= width:
                    dst[j] = 1


@njit(cache=True, parallel=True)
def _runs(mask, nB):
    """The runs of 1s of ``mask`` along each line of ``nB`` nodes, as band rows (with their
    band positions: the running node count)."""
    nlines = mask.size // nB
    counts = np.zeros(nlines + 1, np.int64)
    nodes = np.zeros(nlines + 1, np.int64)
    for line in prange(nlines):
        base = line * nB
        prev = 0
        c = 0
        t = 0
        for i in range(nB):
            mm = mask[base + i]
            if mm and not prev:
                c += 1
            t += mm
            prev = mm
        counts[line + 1] = c
        nodes[line + 1] = t
    for line in range(nlines):
        counts[line + 1] += counts[line]
        nodes[line + 1] += nodes[line]
    segs = np.empty((counts[nlines], 5), np.int64)
    for line in prange(nlines):
        base = line * nB
        r = counts[line]
        p = nodes[line]
        i = 0
        while i < nB:
            if mask[base + i]:
                j = i
                while j < nB and mask[base + j]:
                    j += 1
                segs[r, 0] = base + i
                segs[r, 1] = line
                segs[r, 2] = i
                segs[r, 3] = j - i
                segs[r, 4] = p
                p += j - i
                r += 1
                i = j
            else:
                i += 1
    return segs


@njit(cache=True, parallel=True)
def _dist_last(mark, out, nB, width, periodic):
    """``out`` = distance (in cells) along the last axis to the nearest marked node, capped
    at ``width + 1``; wrapped if ``periodic``."""
    cap = width + 1
    w = min(width, nB)
    for line in prange(mark.size // nB):
        base = line * nB
        dist = cap
        if periodic:
            for i in range(nB - w, nB):
                dist = 0 if mark[base + i] else min(dist + 1, cap)
        for i in range(nB):
            dist = 0 if mark[base + i] else min(dist + 1, cap)
            out[base + i] = dist
        dist = cap
        if periodic:
            for i in range(w - 1, -1, -1):
                dist = 0 if mark[base + i] else min(dist + 1, cap)
        for i in range(nB - 1, -1, -1):
            dist = 0 if mark[base + i] else min(dist + 1, cap)
            if dist < out[base + i]:
                out[base + i] = dist


@njit(cache=True, parallel=True)
def _dist_axis(d, n, s, outer, width, periodic):
    """One pass of the separable L1 (city-block) distance, in place, along an axis of length
    ``n`` and stride ``s`` (the array seen as ``(outer, n, s)``), wrapped if ``periodic``:
    ``d[i] <- min_j (d[i + j] + |j|)``, capped at ``width + 1`` (only distances up to
    ``width`` matter).  A forward and a backward sweep, each over contiguous blocks."""
    cap = width + 1
    cbs = 1024
    ncb = (s + cbs - 1) // cbs
    w = min(width, n)
    for u in prange(outer * ncb):
        o = u // ncb
        c0 = (u % ncb) * cbs
        c1 = min(s, c0 + cbs)
        base = o * n * s
        run = np.empty(c1 - c0, np.int64)
        for c in range(c1 - c0):
            run[c] = cap
        if periodic:
            for i in range(n - w, n):
                row = base + i * s + c0
                for c in range(c1 - c0):
                    run[c] = min(run[c] + 1, d[row + c])
        for i in range(n):
            row = base + i * s + c0
            for c in range(c1 - c0):
                x = min(run[c] + 1, d[row + c], cap)
                run[c] = x
                d[row + c] = x
        for c in range(c1 - c0):
            run[c] = cap
        if periodic:
            for i in range(w - 1, -1, -1):
                row = base + i * s + c0
                for c in range(c1 - c0):
                    run[c] = min(run[c] + 1, d[row + c])
        for i in range(n - 1, -1, -1):
            row = base + i * s + c0
            for c in range(c1 - c0):
                x = min(run[c] + 1, d[row + c])
                run[c] = x
                d[row + c] = x


@njit(cache=True, parallel=True)
def _le(d, limit, out):
    """``out = d <= limit`` (as 0/1)."""
    for i in prange(d.size):
        out[i] = 1 if d[i] <= limit else 0


@njit(cache=True, parallel=True)
def _dilate_last(src, dst, nB, width, periodic):
    """``_dilate_axis`` along the last (contiguous) axis: one line at a time."""
    w = min(width, nB)
    for line in prange(src.size // nB):
        base = line * nB
        dist = width + 1
        if periodic:
            for i in range(nB - w, nB):
                dist = 0 if src[base + i] else dist + 1
        for i in range(nB):
            dist = 0 if src[base + i] else dist + 1
            dst[base + i] = 1 if dist <= width else 0
        dist = width + 1
        if periodic:
            for i in range(w - 1, -1, -1):
                dist = 0 if src[base + i] else dist + 1
        for i in range(nB - 1, -1, -1):
            dist = 0 if src[base + i] else dist + 1
            if dist <= width:
                dst[base + i] = 1


@njit(cache=True, parallel=True)
def _band_copy(src, dst1, dst2, segs, chunks):
    """``dst1 = dst2 = src`` on the band."""
    for c in prange(chunks.shape[0] - 1):
        for sg in range(chunks[c], chunks[c + 1]):
            rb = segs[sg, 0]
            m = segs[sg, 3]
            dst1[rb:rb + m] = src[rb:rb + m]
            dst2[rb:rb + m] = src[rb:rb + m]


@njit(cache=True, parallel=True)
def _band_axpy(y, x, dt, segs, chunks):
    """x <- y + dt * x on the band."""
    for c in prange(chunks.shape[0] - 1):
        for sg in range(chunks[c], chunks[c + 1]):
            rb = segs[sg, 0]
            for i in range(segs[sg, 3]):
                x[rb + i] = y[rb + i] + dt * x[rb + i]


@njit(cache=True, parallel=True)
def _band_post_step(new, old, obstacle, use_obstacle, hit, use_hit, t0, dt, segs, chunks):
    """``solver._post_step`` on the band: obstacle, first-hitting time, largest change."""
    nch = chunks.shape[0] - 1
    change = np.zeros(max(nch, 1))
    for c in prange(nch):
        m = 0.0
        for sg in range(chunks[c], chunks[c + 1]):
            rb = segs[sg, 0]
            for j in range(segs[sg, 3]):
                m = max(m, post_node(new, old, rb + j, obstacle, use_obstacle, hit, use_hit, t0, dt))
        change[c] = m
    return change.max()


@njit(cache=True, parallel=True)
def _band_ranges(v, shape, periodic, dx, scheme, hw, eps, segs, chunks, lo_out, hi_out):
    """Per work unit and axis, the (min, max) of both one-sided derivatives over the band."""
    ndim = shape.shape[0]
    for c in prange(chunks.shape[0] - 1):
        idxs = np.empty(ndim, np.int64)
        for k in range(ndim):
            lo_out[c, k] = np.inf
            hi_out[c, k] = -np.inf
        for sg in range(chunks[c], chunks[c + 1]):
            rb = segs[sg, 0]
            rem = segs[sg, 1]
            for k in range(ndim - 2, -1, -1):
                idxs[k] = rem % shape[k]
                rem //= shape[k]
            for j in range(segs[sg, 3]):
                idx = rb + j
                idxs[ndim - 1] = segs[sg, 2] + j
                stride = 1
                for k in range(ndim - 1, -1, -1):
                    g = stencils.gather(v, idx, stride, idxs[k], shape[k], periodic[k], hw)
                    left, right = stencils.one_sided(g, 1.0 / dx[k], dx[k], scheme, eps[k])
                    lo_out[c, k] = min(lo_out[c, k], left, right)
                    hi_out[c, k] = max(hi_out[c, k], left, right)
                    stride *= shape[k]


def _chunks(lengths, units):
    """Boundaries splitting segments of the given node counts into about ``units`` runs of
    equal total length."""
    n = lengths.size
    if n == 0:
        return np.zeros(1, dtype=np.int64)
    cum = np.cumsum(lengths)
    units = max(1, min(units, n))
    targets = cum[-1] * np.arange(1, units, dtype=np.float64) / units
    cuts = np.searchsorted(cum, targets, side="left") + 1
    return np.unique(np.concatenate(([0], cuts, [n]))).astype(np.int64)


class BandStepper(_Stepper):
    """The solver's stepper restricted to a band of ``width`` cells around the zero level."""

    def __init__(self, grid, dynamics, settings, mode, order=None, width=DEFAULT_WIDTH):
        super().__init__(grid, dynamics, settings, mode, order=order)
        self.width = int(width)
        # the front may move this far (cells, Euclidean in index space) between rebuilds
        self.metric = BAND_METRIC
        w = self.width
        # the band: within w_inf cells in Chebyshev distance and w_1 in L1 distance (index
        # space) of the front; the front may move (in each metric) its margin between rebuilds
        self.w_inf = w if self.metric in ("chebyshev", "octagon") else None
        self.w_1 = {"l1": w, "octagon": int(math.ceil(math.sqrt(grid.ndim) * w))}.get(self.metric)
        self.margin = w - self.hw - 1
        self.margin_1 = None if self.w_1 is None else self.w_1 - self.hw - 1
        ham, pb = dynamics.kernel_functions()
        # WENO5 in 2-D and up: the band is a set of tiles run by the dense kernel's work unit;
        # otherwise: line segments, node-by-node stencils across lines
        self.tiled = bool(self.scheme.weno_kernel) and grid.ndim >= 2
        if self.tiled:
            self.tile = tile_kernel(ham, pb, self.order, dmode=self.dmode)
            # bounds that depend on x only: measured once per band, then the untracked variant
            self.tile_fixed = tile_kernel(ham, pb, self.order, dmode=self.dmode, track=False) \
                if self.fixed_bound else self.tile
        else:
            self.band = band_kernel(ham, pb, self.order, weno=self.scheme.weno_kernel, dmode=self.dmode)
        self.tk, self.ta, self.gap = TILE_PLANES, TILE_LINES, TILE_GAP
        # band-local rebuilds (cost with the band, not the grid): WENO5 tiles, Chebyshev band, 2-D/3-D
        self.local = self.tiled and self.metric == "chebyshev" and grid.ndim <= 3
        self._rows = self._flags = self._krow = self._kflag = None
        self._lo = self._hi = self._klo = self._khi = None
        self._mask = None
        self._post = None  # (obstacle, use_obstacle, hit, use_hit): see fuse_post
        self._change = None
        self.tau = 0.0
        self.tiles = None
        self.segs = None
        self.rebuilds = 0
        self.since = 0
        self.band_nodes = []
        self.steps_between = []
        self.speed = None

    # ------------------------------------------------------------------ band
    def _units(self):
        return 16 * numba.get_num_threads()

    def _full(self):
        nB = self.internal_shape[-1]
        nlines = int(np.prod(self.internal_shape[:-1], dtype=np.int64))
        line = np.arange(nlines, dtype=np.int64)
        segs = np.stack([line * nB, line, np.zeros_like(line), np.full_like(line, nB), line * nB], axis=1)
        return np.ascontiguousarray(segs), _chunks(segs[:, 3], self._units())

    def band_mask(self, V, segs=None, chunks=None):
        """``uint8`` mask of the band around the front of ``V`` (flat, internal order; front
        nodes: those with an axis neighbour of the other sign, searched on the given segments,
        default the whole grid): the nodes within ``w_inf`` cells in Chebyshev distance and
        within ``w_1`` cells in L1 distance (index space, periodic axes wrapped) of a front
        node, for the distances the metric uses."""
        shape = self.internal_shape
        if segs is None:
            segs, chunks = self._full()
        mark = np.zeros(V.size, dtype=np.uint8)
        _front_marks(V, self.shape, self.periodic, segs, chunks, mark, np.zeros(1, np.uint8))
        nB = shape[-1]
        out = None
        if self.w_1 is not None:
            width = min(self.w_1, MAX_DISTANCE_WIDTH)
            d = np.empty(V.size, dtype=np.uint8)
            _dist_last(mark, d, nB, width, bool(self.periodic[-1]))
            stride = nB
            for k in range(len(shape) - 2, -1, -1):
                n = shape[k]
                _dist_axis(d, n, stride, V.size // (n * stride), width, bool(self.periodic[k]))
                stride *= n
            out = np.empty(V.size, dtype=np.uint8)
            _le(d, width, out)
            del d
        if self.w_inf is not None:
            a, b = np.empty_like(mark), np.empty_like(mark)
            _dilate_last(mark, a, nB, self.w_inf, bool(self.periodic[-1]))
            stride = nB
            for k in range(len(shape) - 2, -1, -1):
                n = shape[k]
                _dilate_axis(a, b, n, stride, V.size // (n * stride), self.w_inf, bool(self.periodic[k]))
                a, b = b, a
                stride *= n
            out = a if out is None else np.bitwise_and(out, a, out=out)
        return out

    @property
    def mask(self):
        """``uint8`` mask of the nodes the stages update (flat, internal order): built from
        the segments when asked for (the band-local rebuild does not keep one)."""
        if self._mask is None:
            self._mask = np.zeros(self.grid.size, dtype=np.uint8)
            _segments_mask(self.segs, self.chunks, self._mask)
        return self._mask

    def build(self, V):
        """The band around the zero level of ``V`` (flat, internal order)."""
        if self.local:
            new = self._build_local(V)
        else:
            if self.segs is not None:
                mark = self.band_mask(V, self.segs, self.chunks)
            else:
                mark = self.band_mask(V)
            if self.tiled:
                mark = self._tile(mark)
            new = _runs(mark, self.internal_shape[-1])
            self._mask = mark
        self.segs = new
        self.chunks = _chunks(new[:, 3], self._units())
        if self.local:
            self._mask = None
        units = self.chunks.size - 1
        if self.tiled:
            units = max(units, self.tile_chunks.size - 1)
        self.alpha_max = np.zeros((max(1, units), self.grid.ndim))
        self.change = np.zeros(max(1, units))
        nodes = int(new[:, 3].sum())
        self.rebuilds += 1
        self.since = 0
        self.moved = 0.0
        self.moved_1 = 0.0
        self.speed = None
        self.speed_1 = None
        self._band_bound = None
        self.band_nodes.append(nodes)

    def _tile(self, mark):
        """Cover the band ``mark`` with tiles (:func:`_tile_cover`); returns the tiles' nodes
        as the new mask."""
        shape = self.internal_shape
        nB, nA = shape[-1], shape[-2]
        nK = shape[-3] if len(shape) >= 3 else 1
        nO = int(np.prod(shape[:-3], dtype=np.int64)) if len(shape) > 3 else 1
        tk = self.tk if len(shape) >= 3 else 1
        nblk = nO * (-(-nK // tk)) * (-(-nA // self.ta))
        counts = np.zeros(nblk + 1, dtype=np.int64)
        empty = np.zeros((0, 7), dtype=np.int64)
        cover = np.zeros(1, dtype=np.uint8)
        _tile_cover(mark, nO, nK, nA, nB, tk, self.ta, self.gap, counts[1:], empty, cover)
        start = np.concatenate(([0], np.cumsum(counts[1:])))
        tiles = np.empty((int(start[-1]), 7), dtype=np.int64)
        cover = np.zeros(mark.size, dtype=np.uint8)
        _tile_cover(mark, nO, nK, nA, nB, tk, self.ta, self.gap, start[:-1].copy(), tiles, cover)
        self._set_tiles(tiles)
        return cover

    def _set_tiles(self, tiles):
        self.tiles = tiles
        sizes = (tiles[:, 2] - tiles[:, 1]) * (tiles[:, 4] - tiles[:, 3]) * (tiles[:, 6] - tiles[:, 5])
        self.tile_chunks = _chunks(sizes, 4 * numba.get_num_threads())

    def _build_local(self, V):
        """Band-local rebuild (WENO5 tiles, 2-D and 3-D, Chebyshev band): front marks on
        the old band's nodes only, then two reductions over the lines near each tile block
        and a dilation along B per block, so the cost grows with the band, not the grid
        (the first build reads the whole grid).  Gives the same tiles as :meth:`band_mask`
        followed by :meth:`_tile`.  Returns the band's segments."""
        shape = self.internal_shape
        three = len(shape) == 3
        nB, nA = shape[-1], shape[-2]
        nK = shape[-3] if three else 1
        tk = self.tk if three else 1
        nkb = -(-nK // tk)
        nab = -(-nA // self.ta)
        nlines = V.size // nB
        if self._rows is None:
            self._rows = np.zeros(V.size, dtype=np.uint8)
            self._flags = np.zeros(nlines, dtype=np.uint8)
            self._lo = np.full(nlines, nB, dtype=np.int64)
            self._hi = np.zeros(nlines, dtype=np.int64)
            if three:
                self._krow = np.zeros(nkb * nA * nB, dtype=np.uint8)
                self._kflag = np.zeros(nkb * nA, dtype=np.uint8)
                self._klo = np.full(nkb * nA, nB, dtype=np.int64)
                self._khi = np.zeros(nkb * nA, dtype=np.int64)
            else:  # 2-D: the lines are the reduced rows
                self._krow, self._kflag, self._klo, self._khi = self._rows, self._flags, self._lo, self._hi
        segs, chunks = (self.segs, self.chunks) if self.segs is not None else self._full()
        rows, flags, lo, hi = self._rows, self._flags, self._lo, self._hi
        krow, kflag, klo, khi = self._krow, self._kflag, self._klo, self._khi
        w = self.w_inf
        per = [bool(p) for p in self.periodic]
        _front_marks(V, self.shape, self.periodic, segs, chunks, rows, flags)
        _line_spans(segs, lo, hi)
        if three:
            _reduce_planes(rows, flags, lo, hi, 1, nK, nA, nB, tk, w, per[0], krow, kflag, klo, khi)
        counts = np.zeros(nkb * nab + 1, dtype=np.int64)
        empty = np.zeros((0, 7), dtype=np.int64)
        args = (1, nK, nA, nB, tk, self.ta, w, per[-2], per[-1], self.gap)
        _reduce_lines(krow, kflag, klo, khi, *args, counts[1:], empty)
        start = np.cumsum(counts)
        tiles = np.empty((int(start[-1]), 7), dtype=np.int64)
        _reduce_lines(krow, kflag, klo, khi, *args, start[:-1].copy(), tiles)
        if three:
            _clear_marks(rows, flags, lo, hi, segs, chunks, krow, kflag, klo, khi, nB)
        else:
            _clear_marks(rows, flags, lo, hi, segs, chunks, krow, np.zeros(0, np.uint8), klo[:0], khi[:0], nB)
        self._set_tiles(tiles)
        return _tile_segments(tiles, nK, nA, nB)

    def start(self, V, bufs):
        """Build the first band; the spare buffers start as copies of ``V`` (they must hold
        the frozen values outside the band)."""
        for b in bufs:
            np.copyto(b, V)
        self.build(V)

    def after_step(self, V, bufs):
        """Count the step and the distance the front may have moved; rebuild the band before
        the next step could take the front within ``h + 1`` cells of its edge (the spare
        buffers get ``V``'s values on the old band first, so all three agree outside the new
        one)."""
        self.since += 1
        dt = max(self.last_dt, self.next_dt)
        self.moved += self.speed * self.last_dt
        self.moved_1 += self.speed_1 * self.last_dt
        due = False
        if self.w_inf is not None:
            due = self.moved + self.speed * dt > self.margin
        if self.w_1 is not None:
            due = due or self.moved_1 + self.speed_1 * dt > self.margin_1
        if due:
            _band_copy(V, bufs[0], bufs[1], self.segs, self.chunks)
            self.steps_between.append(self.since)
            self.build(V)

    # ------------------------------------------------------------------ stages
    def fuse_post(self, obst, use_obstacle, hit, use_hit):
        """The tile kernel runs the post-step pass (obstacle, first-hitting time, largest
        change) in the step's last stage, on the lines it has just written."""
        if self.tiled:
            if not use_hit:
                hit = np.empty(1, dtype=self.dtype)
            self._post = (obst, bool(use_obstacle), hit, bool(use_hit))

    def rate(self, v, out, combine=False, y0=None, dt=0.0, a=0.0, b=0.0, post=False):
        eps = self._eps(v)
        if self.needs_ranges:
            nu = max(1, self.chunks.size - 1)
            lo = np.empty((nu, self.grid.ndim))
            hi = np.empty((nu, self.grid.ndim))
            _band_ranges(v, self.shape, self.periodic, self.dx, self.code, self.hw, eps, self.segs, self.chunks,
                         lo, hi)
            plo, phi = lo.min(axis=0), hi.max(axis=0)
        else:
            plo = phi = self.no_range
        self.alpha_max[:] = 0.0
        if self.tiled:
            known = self.fixed_bound and self._band_bound is not None
            kern = self.tile_fixed if known else self.tile
            obst, use_obstacle, hit, use_hit = self._post if post else self._no_post(v)
            kern(v, v if y0 is None else y0, out, self.tiles, self.tile_chunks, self.shape, self.lo, self.dx,
                 self.periodic, self.code, eps, plo, phi, self.params, self.clamp, combine, dt, a, b,
                 self.alpha_max, self.ta, post, obst, use_obstacle, hit, use_hit, self.tau, self.change)
            if post:
                self._change = float(self.change.max())
            if known:
                return self._band_bound
        else:
            self.band(v, v if y0 is None else y0, out, self.segs, self.chunks, self.shape, self.lo, self.dx,
                      self.periodic, self.code, eps, plo, phi, self.params, self.clamp, combine, dt, a, b,
                      self.alpha_max)
        amax = self.alpha_max.max(axis=0)
        # the front's largest speed over the band in cells per unit time in index space:
        # Chebyshev (largest axis component) and L1 (the CFL bound itself)
        bound = float(np.dot(amax, self.inv_dx))
        cheb = float(np.max(amax * self.inv_dx))
        self.speed = cheb if self.speed is None else max(self.speed, cheb)
        self.speed_1 = bound if self.speed_1 is None else max(self.speed_1, bound)
        return bound

    def _no_post(self, v):
        return v[:1], False, np.empty(1, dtype=self.dtype), False

    def step(self, V, bufs, dt_max):
        K, Y = bufs
        fuse = self._post is not None
        self._change = None
        if self.fixed_bound and self._band_bound is not None:
            # the bounds depend on x only and the band has not changed: the bound measured at
            # the first step after the rebuild holds, so the first stage is fused with its RK update
            bound = self._band_bound
            dt = min(self.settings.cfl / bound if bound > 0 else np.inf, dt_max)
            self.rate(V, K, True, V, dt, 0.0, 1.0, post=fuse and self.rk_order == 1)
        else:
            bound = self.rate(V, K)
            self._band_bound = bound
            dt = self.settings.cfl / bound if bound > 0 else np.inf
            dt = min(dt, dt_max)
            _band_axpy(V, K, dt, self.segs, self.chunks)
        self.last_bound = bound  # read by the solver's step guard
        self.last_dt = dt if np.isfinite(dt) else 0.0
        self.next_dt = self.settings.cfl / bound if bound > 0 else 0.0
        if self.rk_order == 1:
            return K, dt, (V, Y)
        if self.rk_order == 2:
            self.rate(K, Y, True, V, dt, 0.5, 0.5, post=fuse)
            return Y, dt, (K, V)
        self.rate(K, Y, True, V, dt, 0.75, 0.25)
        self.rate(Y, K, True, V, dt, 1.0 / 3.0, 2.0 / 3.0, post=fuse)
        return K, dt, (V, Y)

    def post_step(self, new, old, obst, use_obstacle, hit, use_hit, t0, dt):
        if self._change is not None:  # done by the step's last stage (fuse_post)
            return self._change
        return _band_post_step(new, old, obst, use_obstacle, hit, use_hit, t0, dt, self.segs, self.chunks)

    # ------------------------------------------------------------------ output
    def clamp_value(self, V):
        inside = self.mask.view(np.bool_)
        return float(np.abs(V[inside]).max()) if inside.any() else 0.0

    def output(self, V, dtype=None):
        """A grid-shaped copy of ``V`` with the nodes outside the band clamped to ``-c``
        (inside) or ``+c`` (outside), ``c`` the largest ``|V|`` over the band."""
        c = self.clamp_value(V)
        flat = np.array(V, copy=True)
        outside = self.mask == 0
        flat[outside] = np.where(flat[outside] <= 0.0, -c, c)
        return self.to_game(flat, dtype)

    def metadata(self, V):
        size = self.grid.size
        nodes = np.array(self.band_nodes, dtype=np.float64)
        return {"narrow_band": {
            "width_cells": self.width,
            "metric": self.metric,
            "chebyshev_cells": self.w_inf,
            "l1_cells": self.w_1,
            "rebuild_margin_cells": self.margin,
            "rebuilds": self.rebuilds,
            "steps_between_rebuilds_mean": float(np.mean(self.steps_between)) if self.steps_between else None,
            "band_share_mean": float(nodes.mean() / size) if nodes.size else 0.0,
            "band_share_max": float(nodes.max() / size) if nodes.size else 0.0,
            "clamp_value": self.clamp_value(V),
            "values_outside_band": "clamped to -clamp_value (inside, V <= 0) or +clamp_value: sign only",
        }}

    def warm_up(self):
        """Compile (or load) the band kernels on a tiny grid of the same kind."""
        with self.on_tiny_grid() as (v, bufs):
            self.segs = None
            self.band_nodes = []
            self.steps_between = []
            self.start(v, bufs)
            new, _dt, spare = self.step(v, bufs, 1e-3)
            hit = np.full(v.size, np.inf, dtype=self.dtype)
            self.post_step(new, v, v, True, hit, True, 0.0, 1e-3)
            self.post_step(new, v, v, False, hit, False, 0.0, 1e-3)
            self.fuse_post(v, True, hit, True)  # the tile kernel's last stage with the post-step pass
            self.step(v, bufs, 1e-3)
            self._post = None
            self.moved = self.moved_1 = 1e9
            self.after_step(new, spare)
            self.output(new)
