"""The fused Lax-Friedrichs stage kernel, generated per game, dimension and axis order.

One call is one pass over the grid.  At each node it forms the one-sided derivatives along
every axis, evaluates the game's Hamiltonian at their average and its dissipation bounds,
and writes either the rate

    dV/dtau = H(x, (p+ + p-)/2) + sum_i alpha_i (p+_i - p-_i) / 2      (clamped to <= 0 for a tube)

or, when the time step is already known, a Runge-Kutta combination
``a y0 + b (v + dt rate)``: no per-stage temporaries beyond the RK buffers.  It also
returns, per work unit, the largest ``alpha_i`` along each axis for the CFL bound.

(The sign of the dissipation follows from writing the time-to-go equation
``V_tau - H = 0`` in the standard form ``phi_t + H~ = 0`` with ``H~ = -H``; the term is a
positive diffusion ``alpha dx/2 V_xx``.)

Work layout
-----------
The kernel sees the value array in an *internal axis order* (a permutation of the game's
axes chosen by the solver; the game's functions still receive ``x`` and ``p`` in the
game's order).  Call the last internal axis ``B`` (contiguous in memory), the one before it
``A`` and the one before that (3-D and up) the sweep axis ``K``; any axes before ``K`` are
the *pairwise* axes.  A parallel work unit is a block of planes along ``K`` times a block
of lines along ``A`` (for one index of the pairwise axes), processed plane by plane and line
by line:

* along ``B`` the line is copied with its ghost values into a small buffer and each WENO5
  interface is computed once and used by the nodes on both sides of it
  (:func:`hjreach.stencils.weno_interface`);
* along ``A`` the same interface sharing runs across consecutive lines, with a ring of five
  first-difference lines;
* along ``K`` it runs across consecutive planes, with a ring of five first-difference
  planes (restricted to the unit's lines);
* along each pairwise axis both sides are formed node by node (:func:`weno_pair`) from
  seven lines read in place (or rebuilt with ghost values next to a non-periodic edge);
* last, one loop over the line calls the game's functions and writes the result.

Schemes other than WENO5 use the same layout with node-by-node stencils on every axis but
``B``.

Each generated module holds one variant (WENO5 or the other schemes; the Lax-Friedrichs
variant; whether the largest ``alpha_i`` is recorded), so a solve compiles one loop body.

Every inner loop runs over contiguous memory without branches on the grid edge, so the
compiler vectorises it; the game's functions are inlined, and whatever they compute from
coordinates that are constant along the line (``cos(psi)`` when ``psi`` is not the last
internal axis) is hoisted out of the loop.
"""
from __future__ import annotations

import enum
import inspect
import os

from . import stencils
from .codegen import load_generated_module, source_hash
from .errors import InputError, InputTypeError

__all__ = ["stage_kernel", "bound_kernel", "KERNEL_VERSION", "Dissipation"]


class Dissipation(enum.IntEnum):
    """Lax-Friedrichs dissipation variants, as named in ToolboxLS.

    ``GLOBAL``: the bound ``alpha_i`` maximised over the costate range of the whole grid (it
    still varies with the state ``x``); ``LOCAL``: over the node's own one-sided derivatives
    along axis ``i`` and the global range along the others; ``LOCALLOCAL``: over the node's
    own derivatives along every axis.  The integer value is what the generated kernels are
    specialised on.
    """

    GLOBAL = 0
    LOCAL = 1
    LOCALLOCAL = 2

    @property
    def label(self) -> str:
        """The user-facing name (``SolverSettings(dissipation=...)``)."""
        return self.name.lower()

    @classmethod
    def from_label(cls, label) -> "Dissipation":
        for d in cls:
            if d.label == label:
                return d
        raise InputError(f"dissipation must be one of {', '.join(d.label for d in cls)}, got {label!r}")

# Numba's OpenMP threading layer (GNU libgomp on Linux) decides how a worker thread waits
# between parallel regions: spinning (``OMP_WAIT_POLICY=ACTIVE``), sleeping at once
# (``PASSIVE``) or spinning ``GOMP_SPINCOUNT`` times and then sleeping (libgomp's default,
# 300000).  A solve runs a few regions per time step (5-15 ms each at 101^3).  Measured on a
# 2-core virtual machine, Air3D 101^3 RK3 with 2 threads, ms per step: idle machine, passive
# 22-24, spin count 50000 20-22.6, active 23-25; with two other busy processes, passive
# 35-38 and 50000 spins 35.5-38.8 in one series, passive 44, 30000 spins 42-43, 200000 spins
# 50 and active 49-52 in another.  A sleeping thread is slow to wake in a virtual machine,
# an endlessly spinning one takes the time a busy machine's other work needs; a bounded spin
# (50000 pause loops: a fraction of a millisecond to a few, by CPU) does well in both.  The
# user's own setting of either variable wins.  It only takes effect if set before numba
# starts its thread pool, i.e. when hjreach is imported first.
if "OMP_WAIT_POLICY" not in os.environ and "GOMP_SPINCOUNT" not in os.environ:
    os.environ["GOMP_SPINCOUNT"] = "50000"

KERNEL_VERSION = "3"

_HEADER = '''"""Generated by hjreach (kernel version {version}): fused stage kernel for
{ham_mod}.{ham_name} in {ndim} dimension(s), internal axis order {order},
{variant}.  Safe to delete; it is regenerated."""
import numpy as np
from numba import njit, prange
from hjreach.stencils import (pad_line, line_weno, line_generic, rows_weno, rows_generic, diff_row,
                              rows_interface, _U)
from {ham_mod} import {ham_name} as _ham
from {pb_mod} import {pb_name} as _pb
'''


def _indent(lines, n):
    pad = " " * n
    return [pad + line if line else line for line in lines]


class _Layout:
    """Names of the axes' roles in the generated code (internal axis numbers)."""

    def __init__(self, ndim, weno):
        self.ndim = ndim
        self.B = ndim - 1
        self.A = ndim - 2 if ndim >= 2 else None
        # the sweep axis shares WENO5 interfaces between consecutive planes of a work unit
        self.K = ndim - 3 if ndim >= 3 else None
        # axes whose derivatives are formed node by node from seven lines
        self.P = list(range(ndim - 3)) if ndim >= 3 else []
        self.plane_axes = [] if self.K is None else list(range(ndim - 2))  # axes above the (A, B) plane
        self.pairwise = list(self.P) + ([] if (weno or self.K is None) else [self.K])
        self.ring = weno and self.K is not None


def _prologue(L, with_eps=True):
    lines = ["nB = shape[%d]" % L.B]
    for k in range(L.ndim):
        extra = f"; inv{k} = 1.0 / dx[{k}]; eps{k} = eps[{k}]; per{k} = periodic[{k}]" if with_eps else ""
        lines.append(f"lo{k} = lo[{k}]; dx{k} = dx[{k}]; n{k} = shape[{k}]; plo{k} = plo[{k}]; "
                     f"phi{k} = phi[{k}]" + extra)
    lines.append("nA = 1" if L.A is None else f"nA = shape[{L.A}]")
    lines.append("sA = nB")
    if L.plane_axes:
        last = L.plane_axes[-1]
        lines.append(f"s{last} = nA * nB")
        for k in reversed(L.plane_axes[:-1]):
            lines.append(f"s{k} = s{k + 1} * n{k + 1}")
    if L.P:
        lines.append(f"q{L.P[-1]} = 1")
        for k in reversed(L.P[:-1]):
            lines.append(f"q{k} = q{k + 1} * n{k + 1}")
    lines.append("n_outer = " + (" * ".join(f"n{k}" for k in L.P) if L.P else "1"))
    lines.append("nK = 1" if L.K is None else f"nK = n{L.K}")
    return _indent(lines, 4)


def _derivative_lines(L, weno):
    """Per line: one-sided derivatives along every axis into the line buffers."""
    A, B, K = L.A, L.B, L.K
    out = ["pad_line(v, rb, nB, per%d, w)" % B]
    if weno:
        out.append(f"line_weno(w, nB, inv{B}, eps{B}, dd, Ls, Rs)")
    else:
        out.append(f"line_generic(w, nB, inv{B}, dx{B}, scheme, eps{B}, Ls, Rs)")
    if A is not None:
        if weno:
            out += [f"diff_row(v, gbuf, obase, sA, r + 2, nA, per{A}, nB, inv{A}, DR, ((r + 17) % 5) * nB)",
                    "rows_interface(DR, ((r + 13) % 5) * nB, ((r + 14) % 5) * nB, ((r + 15) % 5) * nB,",
                    f"               ((r + 16) % 5) * nB, ((r + 17) % 5) * nB, nB, eps{A}, RA, 0, LA, "
                    f"((r + 1) & 1) * nB)"]
        else:
            out.append(f"rows_generic(v, gbuf, obase, sA, r, nA, per{A}, nB, inv{A}, dx{A}, scheme, eps{A}, "
                       f"LA, (r & 1) * nB, RA, 0)")
    if L.ring:
        ks = "nr * nB"
        out += [f"diff_row(v, gbuf, pbase + r * sA, s{K}, iK + 2, nK, per{K}, nB, inv{K}, DK, "
                f"((iK + 17) % 5) * {ks} + rk)",
                f"rows_interface(DK, ((iK + 13) % 5) * {ks} + rk, ((iK + 14) % 5) * {ks} + rk, "
                f"((iK + 15) % 5) * {ks} + rk,",
                f"               ((iK + 16) % 5) * {ks} + rk, ((iK + 17) % 5) * {ks} + rk, nB, eps{K}, RK, 0, "
                f"LK, ((iK + 1) & 1) * {ks} + rk)"]
    for j, k in enumerate(L.pairwise):
        ik = "iK" if k == K else f"i{k}"
        if weno:
            out.append(f"rows_weno(v, gbuf, rb - {ik} * s{k}, s{k}, {ik}, n{k}, per{k}, nB, inv{k}, eps{k}, "
                       f"LO, {j} * nB, RO, {j} * nB)")
        else:
            out.append(f"rows_generic(v, gbuf, rb - {ik} * s{k}, s{k}, {ik}, n{k}, per{k}, nB, inv{k}, dx{k}, "
                       f"scheme, eps{k}, LO, {j} * nB, RO, {j} * nB)")
    return out


def node_loop_lines(order, dmode, track, left, right, base, offset, count):
    """The generated loop over the nodes of one line (or line segment): the game's
    Hamiltonian at the average of the one-sided derivatives, its dissipation bounds, the
    rate and its RK combination, and (``track``) the largest ``alpha_i``.

    ``left[k]`` / ``right[k]``: expressions for the one-sided derivatives along internal
    axis ``k`` at node ``i`` of the line; ``base``: the flat index of node 0 of the line;
    ``offset``: the coordinate offset of node ``i`` along the last axis from ``lo``;
    ``count``: the number of nodes.  Needs ``x0..`` of the other axes, ``lo``, ``plo``,
    ``phi``, ``params``, ``clamp``, ``combine``, ``a``, ``b``, ``dt``, ``nB`` and the
    buffer ``AL`` and maxima ``m0..`` (``track``) in scope.
    """
    ndim = len(order)
    inv = [0] * ndim
    for m, g in enumerate(order):
        inv[g] = m
    r = range(ndim)
    B = ndim - 1

    def game(seq):  # internal-order names -> game-order tuple text
        return ", ".join(seq[inv[g]] for g in range(ndim))

    xs = game([f"x{k}" for k in r])
    body = [f"idx = _U({base} + i)", f"x{B} = lo{B} + {offset}"]
    for k in r:
        body += [f"L{k} = {left[k]}", f"R{k} = {right[k]}"]
    body.append(f"h = _ham(({xs},), ({game([f'0.5 * (L{k} + R{k})' for k in r])},), params)")
    if dmode == Dissipation.GLOBAL:
        alpha = [f"al = _pb(({xs},), ({game([f'plo{k}' for k in r])},), ({game([f'phi{k}' for k in r])},), "
                 f"params)"] + [f"a{k} = al[{order[k]}]" for k in r]
    elif dmode == Dissipation.LOCALLOCAL:
        alpha = [f"al = _pb(({xs},), ({game([f'min(L{k}, R{k})' for k in r])},), "
                 f"({game([f'max(L{k}, R{k})' for k in r])},), params)"] + [f"a{k} = al[{order[k]}]" for k in r]
    else:
        alpha = []
        for k in r:
            los = game([f"min(L{j}, R{j})" if j == k else f"plo{j}" for j in r])
            his = game([f"max(L{j}, R{j})" if j == k else f"phi{j}" for j in r])
            alpha.append(f"a{k} = _pb(({xs},), ({los},), ({his},), params)[{order[k]}]")
    # the dissipation sum in the game's axis order (as ToolboxLS adds it)
    diss = " + ".join(f"a{inv[g]} * (R{inv[g]} - L{inv[g]})" for g in range(ndim))
    tail = [f"rate = h + 0.5 * ({diss})",
            "if clamp and rate > 0.0:",
            "    rate = 0.0",
            "if combine:",
            "    out[idx] = a * y0[idx] + b * (v[idx] + dt * rate)",
            "else:",
            "    out[idx] = rate"]
    keep = [f"AL[_U({k} * nB + i)] = a{k}" for k in r] if track else []
    node_loop = [f"for i in range({count}):"] + _indent(body + alpha + tail + keep, 4)
    if track:
        # the largest alpha per axis, in a separate (scalar) loop so the node loop vectorises
        node_loop.append(f"for i in range({count}):")
        for k in r:
            node_loop += [f"    if AL[_U({k} * nB + i)] > m{k}:", f"        m{k} = AL[_U({k} * nB + i)]"]
    return node_loop


def _source(ham, pb, order, weno, dmode, track):
    ndim = len(order)
    inv = [0] * ndim
    for m, g in enumerate(order):
        inv[g] = m
    r = range(ndim)
    L = _Layout(ndim, weno)
    A, B, K = L.A, L.B, L.K

    def game(seq):  # internal-order names -> game-order tuple text
        return ", ".join(seq[inv[g]] for g in range(ndim))

    # ------------------------------------------------------------ the node loop
    # indices cast to unsigned: no negative-index wrap-around, so no gathers (see stencils)
    left = {B: "Ls[i]", **({A: "LA[_U(cur + i)]"} if A is not None else {})}
    right = {B: "Rs[i + 1]", **({A: "RA[i]"} if A is not None else {})}
    if L.ring:
        left[K] = "LK[_U(kcur + rk + i)]"
        right[K] = "RK[i]"
    for j, k in enumerate(L.pairwise):
        left[k] = f"LO[_U({j} * nB + i)]"
        right[k] = f"RO[_U({j} * nB + i)]"
    xs = game([f"x{k}" for k in r])
    node_loop = node_loop_lines(order, dmode, track, left, right, "rb", f"i * dx{B}", "nB")
    # ------------------------------------------------------------ the stage kernel
    st = ["", "", '@njit(cache=True, parallel=True, error_model="numpy")',
          "def stage(v, y0, out, shape, lo, dx, periodic, scheme, eps, plo, phi, params,",
          "          clamp, combine, dt, a, b, kblk, nblk, alpha_max):"]
    st += _prologue(L)
    st += _indent(["klen = (nK + kblk - 1) // kblk",
                   "blen = (nA + nblk - 1) // nblk",
                   "for unit in prange(n_outer * kblk * nblk):"], 4)
    u = ["o = unit // (kblk * nblk)",
         "k0 = ((unit // nblk) % kblk) * klen",
         "k1 = min(nK, k0 + klen)",
         "r0 = (unit % nblk) * blen",
         "r1 = min(nA, r0 + blen)",
         "nr = max(r1 - r0, 1)"]
    for k in L.P:
        u += [f"i{k} = (o // q{k}) % n{k}", f"x{k} = lo{k} + i{k} * dx{k}"]
    u.append("pbase = " + " + ".join([f"i{k} * s{k}" for k in L.P] + ["0"]))
    u += ["w = np.empty(nB + 6)", "dd = np.empty(nB + 5)", "Ls = np.empty(nB + 1)", "Rs = np.empty(nB + 1)",
          "LA = np.empty(2 * nB)", "RA = np.empty(nB)", "DR = np.empty(5 * nB)",
          "gbuf = np.empty(7 * nB, v.dtype)", f"LO = np.empty({max(1, len(L.pairwise))} * nB)",
          f"RO = np.empty({max(1, len(L.pairwise))} * nB)", f"AL = np.empty({ndim} * nB)"]
    if L.ring:
        u += ["DK = np.empty(5 * nr * nB)", "LK = np.empty(2 * nr * nB)", "RK = np.empty(nB)"]
    u += [f"m{k} = 0.0" for k in r]
    if L.ring:
        ks = "nr * nB"
        u += ["if k0 < k1:",
              "    for r in range(r0, r1):",
              "        rk = (r - r0) * nB",
              "        for j in range(k0 - 3, k0 + 2):",
              f"            diff_row(v, gbuf, pbase + r * sA, s{K}, j, nK, per{K}, nB, inv{K}, DK, "
              f"((j + 15) % 5) * {ks} + rk)",
              f"        rows_interface(DK, ((k0 + 12) % 5) * {ks} + rk, ((k0 + 13) % 5) * {ks} + rk, "
              f"((k0 + 14) % 5) * {ks} + rk,",
              f"                       ((k0 + 15) % 5) * {ks} + rk, ((k0 + 16) % 5) * {ks} + rk, nB, eps{K}, "
              f"RK, 0, LK, (k0 & 1) * {ks} + rk)"]
    plane = []
    if K is not None:
        plane += [f"x{K} = lo{K} + iK * dx{K}", f"obase = pbase + iK * s{K}"]
    else:
        plane += ["obase = pbase"]
    if L.ring:
        plane.append("kcur = (iK & 1) * nr * nB")
    if A is not None and weno:
        plane += ["if r0 < r1:",
                  "    for j in range(r0 - 3, r0 + 2):",
                  f"        diff_row(v, gbuf, obase, sA, j, nA, per{A}, nB, inv{A}, DR, ((j + 15) % 5) * nB)",
                  "    rows_interface(DR, ((r0 + 12) % 5) * nB, ((r0 + 13) % 5) * nB, ((r0 + 14) % 5) * nB,",
                  f"                   ((r0 + 15) % 5) * nB, ((r0 + 16) % 5) * nB, nB, eps{A}, RA, 0, LA, "
                  f"(r0 & 1) * nB)"]
    row = ["rb = obase + r * sA", "rk = (r - r0) * nB", "cur = (r & 1) * nB"]
    if A is not None:
        row.append(f"x{A} = lo{A} + r * dx{A}")
    row += _derivative_lines(L, weno) + node_loop
    plane += ["for r in range(r0, r1):"] + _indent(row, 4)
    u += ["for iK in range(k0, k1):"] + _indent(plane, 4)
    u += [f"alpha_max[unit, {k}] = m{k}" for k in r]
    st += _indent(u, 8)

    # ------------------------------------------------------------ the bound kernel
    bd = ["", "", '@njit(cache=True, parallel=True, error_model="numpy")',
          "def bound(shape, lo, dx, plo, phi, params, alpha_max):"]
    bd += _prologue(L, with_eps=False)
    bl = [f"m{k} = 0.0" for k in r]
    for k in L.P:
        bl += [f"i{k} = (o // q{k}) % n{k}", f"x{k} = lo{k} + i{k} * dx{k}"]
    inner = [f"x{B} = lo{B} + i * dx{B}",
             f"al = _pb(({xs},), ({game([f'plo{k}' for k in r])},), ({game([f'phi{k}' for k in r])},), params)"]
    for k in r:
        inner += [f"if al[{order[k]}] > m{k}:", f"    m{k} = al[{order[k]}]"]
    rows = ["for r in range(nA):"] + _indent(([f"x{A} = lo{A} + r * dx{A}"] if A is not None else [])
                                             + ["for i in range(nB):"] + _indent(inner, 4), 4)
    if K is not None:
        bl += ["for iK in range(nK):"] + _indent([f"x{K} = lo{K} + iK * dx{K}"] + rows, 4)
    else:
        bl += rows
    bl += [f"alpha_max[o, {k}] = m{k}" for k in r]
    bd += _indent(["for o in prange(n_outer):"] + _indent(bl, 4), 4)

    head = _HEADER.format(version=KERNEL_VERSION, ham_mod=ham.__module__, ham_name=ham.__name__,
                          pb_mod=pb.__module__, pb_name=pb.__name__, ndim=ndim, order=tuple(order),
                          variant=f"{'WENO5' if weno else 'generic'} scheme, dissipation "
                                  f"{Dissipation(dmode).label}, "
                                  f"{'tracked' if track else 'fixed'} CFL bound")
    return head + "\n".join(st + bd) + "\n"


def _check_kernel_function(fn, role):
    if fn is None or not hasattr(fn, "py_func"):
        raise InputTypeError(f"the dynamics' {role} must be a numba @njit function, got {fn!r}")
    mod = inspect.getmodule(fn.py_func)
    if mod is None or getattr(mod, fn.__name__, None) is not fn:
        raise InputTypeError(
            f"the dynamics' {role} {fn.__name__!r} must be a module-level function importable as "
            f"{fn.py_func.__module__}.{fn.__name__}"
        )


def _module(ham, pb, order, weno, dmode, track):
    _check_kernel_function(ham, "hamiltonian")
    _check_kernel_function(pb, "partial_bounds")
    order = tuple(int(k) for k in order)
    if sorted(order) != list(range(len(order))):
        raise InputError(f"order must be a permutation of 0..{len(order) - 1}, got {order}")
    if dmode not in tuple(Dissipation):
        raise InputError(f"dmode must be one of {[int(d) for d in Dissipation]}, got {dmode!r}")
    dmode = Dissipation(dmode)
    weno, track = bool(weno), bool(track) or dmode != Dissipation.GLOBAL
    src = _source(ham, pb, order, weno, dmode, track)
    deps = (source_hash(ham.py_func), source_hash(pb.py_func), source_hash(stencils))
    tag = "".join(str(k) for k in order) + ("w" if weno else "g") + str(int(dmode)) + ("t" if track else "f")
    return load_generated_module(f"stage{len(order)}d_{tag}", src, deps)


def stage_kernel(ham, pb, ndim, order=None, *, weno=True, dmode=0, track=True):
    """The generated stage kernel for a game's (hamiltonian, partial_bounds).

    Parameters
    ----------
    ham, pb : numba functions
        The game's Hamiltonian and dissipation bounds (see :class:`hjreach.Dynamics`).
    ndim : int
    order : tuple of int, optional
        Internal axis order (a permutation of the game's axes; default: the game's).
    weno : bool
        Compile the WENO5 path (True) or the path for the other schemes.
    dmode : {0, 1, 2}
        Lax-Friedrichs variant: global, local, local-local.
    track : bool
        Record the largest ``alpha_i`` per work unit (always on for local dissipation).
    """
    return _module(ham, pb, tuple(range(ndim)) if order is None else order, weno, dmode, track).stage


def bound_kernel(ham, pb, ndim, order=None):
    """The generated kernel that maximises the dissipation bounds over the grid (for games
    whose bounds do not depend on the costate)."""
    return _module(ham, pb, tuple(range(ndim)) if order is None else order, True, 0, False).bound
