"""Control-affine games: write the dynamics, get the Hamiltonian.

For dynamics ``xdot = f(x) + G_P(x) u_P + G_E(x) u_E`` with each player's input in a box
``lo <= u <= hi`` or a ball ``|u| <= r``, the Hamiltonian

    H(x, p) = p . f(x) + min_{u_P} (G_P^T p) . u_P + max_{u_E} (G_E^T p) . u_E

has a closed form (a box picks a vertex coordinate by coordinate, a ball gives
``-/+ r |G^T p|``), and so do the dissipation bounds
``|dH/dp_i| <= |f_i| + sum_j |G_ij| max(|lo_j|, |hi_j|)`` (box) or ``|f_i| + r |G_i.|``
(ball), independent of the costate.

A user writes three module-level ``@njit(cache=True)`` functions of ``(x, params)``:
``drift`` returning a tuple of ``n`` floats and ``pursuer_matrix`` / ``evader_matrix``
returning ``n`` rows, each a tuple of the player's input count, and subclasses
:class:`ControlAffineDynamics`.  The Hamiltonian module is generated and cached like the
solver's kernel.  :class:`DubinsPursuit` below is a complete example (the game of two
identical-kind cars in the pursuer's frame) in a dozen lines.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .codegen import load_generated_module, source_hash
from .dynamics import Dynamics
from .errors import InputError, InputTypeError

__all__ = ["ControlAffineDynamics", "box_inputs", "ball_inputs", "DubinsPursuit"]


def box_inputs(lo, hi):
    """Input set ``lo <= u <= hi`` (sequences, one entry per input)."""
    lo = np.atleast_1d(np.asarray(lo, dtype=np.float64))
    hi = np.atleast_1d(np.asarray(hi, dtype=np.float64))
    if lo.shape != hi.shape:
        raise InputError(f"box lo and hi must have the same length, got {lo.size} and {hi.size}")
    if np.any(~np.isfinite(lo)) or np.any(~np.isfinite(hi)) or np.any(lo > hi):
        raise InputError(f"box inputs need finite lo <= hi, got lo={lo.tolist()}, hi={hi.tolist()}")
    return ("box", lo, hi)


def ball_inputs(radius, n_inputs):
    """Input set ``|u| <= radius`` in ``n_inputs`` dimensions."""
    radius = float(radius)
    if not (math.isfinite(radius) and radius >= 0):
        raise InputError(f"ball radius must be finite and >= 0, got {radius}")
    if int(n_inputs) < 1:
        raise InputError(f"n_inputs must be >= 1, got {n_inputs}")
    return ("ball", np.array([radius]), int(n_inputs))


def _set_size(spec):
    return spec[1].size if spec[0] == "box" else spec[2]


def _set_params(spec):
    return np.concatenate([spec[1], spec[2]]) if spec[0] == "box" else spec[1]


def _player_terms(kind, m, n, matrix, offset, sign):
    """Source lines adding one player's optimal term to ``h`` and to the bounds ``b_i``."""
    lines = []
    for j in range(m):
        lines.append(f"    c{j} = " + " + ".join(f"p[{i}] * {matrix}[{i}][{j}]" for i in range(n)))
    if kind == "box":
        for j in range(m):
            lo, hi = f"prm[{offset + j}]", f"prm[{offset + m + j}]"
            # the pursuer (sign -1) minimises, the evader maximises
            first, second = (lo, hi) if sign < 0 else (hi, lo)
            lines.append(f"    h += c{j} * {first} if c{j} > 0.0 else c{j} * {second}")
    else:
        op = "-" if sign < 0 else "+"
        lines.append(f"    h {op}= prm[{offset}] * math.sqrt(" + " + ".join(f"c{j} * c{j}" for j in range(m)) + ")")
    return lines


def _bound_terms(kind, m, n, matrix, offset):
    lines = []
    for i in range(n):
        if kind == "box":
            terms = [f"abs({matrix}[{i}][{j}]) * max(abs(prm[{offset + j}]), abs(prm[{offset + m + j}]))"
                     for j in range(m)]
            lines.append(f"    b{i} += " + " + ".join(terms))
        else:
            lines.append(f"    b{i} += prm[{offset}] * math.sqrt(" +
                         " + ".join(f"{matrix}[{i}][{j}] ** 2" for j in range(m)) + ")")
    return lines


class ControlAffineDynamics(Dynamics):
    """Base class of control-affine games with box- or ball-bounded inputs.

    Subclasses set the class attributes ``state_names``, ``drift``, ``pursuer_matrix`` and
    ``evader_matrix`` (module-level numba functions of ``(x, params)``), and call
    ``super().__init__(params, pursuer_set, evader_set)`` with sets from
    :func:`box_inputs` / :func:`ball_inputs`.
    """

    drift = None
    pursuer_matrix = None
    evader_matrix = None
    bounds_depend_on_p = False
    name = "control-affine"

    def __init__(self, params, pursuer_set, evader_set):
        self.user_params = np.asarray(params, dtype=np.float64).ravel()
        self.pursuer_set = pursuer_set
        self.evader_set = evader_set
        super().__init__(np.concatenate([self.user_params, _set_params(pursuer_set), _set_params(evader_set)]))
        self._ham, self._bounds = self._generate()

    def _functions(self):
        cls = type(self)
        fns = (cls.drift, cls.pursuer_matrix, cls.evader_matrix)
        for role, fn in zip(("drift", "pursuer_matrix", "evader_matrix"), fns):
            if fn is None or not hasattr(fn, "py_func"):
                raise InputTypeError(f"{cls.__name__}.{role} must be a module-level numba @njit function, got {fn!r}")
        return fns

    def _generate(self):
        f, gp, ge = self._functions()
        n = len(self.state_names)
        mp, me = _set_size(self.pursuer_set), _set_size(self.evader_set)
        off_p = self.user_params.size
        off_e = off_p + _set_params(self.pursuer_set).size
        head = [
            '"""Generated by hjreach.control_affine: closed-form Hamiltonian and bounds."""',
            "import math",
            "from numba import njit",
            f"from {f.__module__} import {f.__name__} as _f",
            f"from {gp.__module__} import {gp.__name__} as _gp",
            f"from {ge.__module__} import {ge.__name__} as _ge",
            "",
            "",
            "@njit(cache=True)",
            "def hamiltonian(x, p, prm):",
            "    f = _f(x, prm)",
            "    gp = _gp(x, prm)",
            "    ge = _ge(x, prm)",
            "    h = " + " + ".join(f"p[{i}] * f[{i}]" for i in range(n)),
        ]
        body = head + _player_terms(self.pursuer_set[0], mp, n, "gp", off_p, -1)
        body += _player_terms(self.evader_set[0], me, n, "ge", off_e, +1)
        body += ["    return h", "", "", "@njit(cache=True)", "def partial_bounds(x, p_lo, p_hi, prm):",
                 "    f = _f(x, prm)", "    gp = _gp(x, prm)", "    ge = _ge(x, prm)"]
        body += [f"    b{i} = abs(f[{i}])" for i in range(n)]
        body += _bound_terms(self.pursuer_set[0], mp, n, "gp", off_p)
        body += _bound_terms(self.evader_set[0], me, n, "ge", off_e)
        body += ["    return (" + ", ".join(f"b{i}" for i in range(n)) + ",)", ""]
        deps = tuple(source_hash(fn.py_func) for fn in (f, gp, ge))
        module = load_generated_module("control_affine", "\n".join(body), deps)
        return module.hamiltonian, module.partial_bounds

    def kernel_functions(self):
        return self._ham, self._bounds

    def _matrices(self, x):
        f, gp, ge = self._functions()
        xt = tuple(float(v) for v in x)
        return (np.array(f(xt, self.params)), np.array(gp(xt, self.params), dtype=np.float64),
                np.array(ge(xt, self.params), dtype=np.float64))

    @staticmethod
    def _best(spec, c, minimise):
        if spec[0] == "box":
            lo, hi = spec[1], spec[2]
            pick_lo = (c > 0) if minimise else (c < 0)
            return np.where(pick_lo, lo, hi)
        norm = np.linalg.norm(c)
        if norm == 0:
            return np.zeros_like(c)
        return (-1.0 if minimise else 1.0) * spec[1][0] * c / norm

    def optimal_controls(self, x, p):
        _, gp, ge = self._matrices(x)
        p = np.asarray(p, dtype=np.float64)
        return self._best(self.pursuer_set, gp.T @ p, True), self._best(self.evader_set, ge.T @ p, False)

    def dynamics(self, x, u_pursuer, u_evader):
        f, gp, ge = self._matrices(x)
        return f + gp @ np.atleast_1d(u_pursuer) + ge @ np.atleast_1d(u_evader)


# --------------------------------------------------------------------------- example
@njit(cache=True)
def _dubins_drift(x, prm):
    v1, v2 = prm[0], prm[1]
    return (-v1 + v2 * math.cos(x[2]), v2 * math.sin(x[2]), 0.0)


@njit(cache=True)
def _dubins_pursuer(x, prm):
    return ((x[1],), (-x[0],), (-1.0,))


@njit(cache=True)
def _dubins_evader(x, prm):
    return ((0.0,), (0.0,), (1.0,))


class DubinsPursuit(ControlAffineDynamics):
    """Two Dubins cars in the pursuer's frame: the evader at (x, y) with relative heading
    psi; the pursuer (speed v1) turns at ``|w1| <= w1_max``, the evader (v2) at
    ``|w2| <= w2_max``.  ``xdot = -v1 + v2 cos psi + w1 y``, ``ydot = v2 sin psi - w1 x``,
    ``psidot = w2 - w1``."""

    state_names = ("x", "y", "psi")
    drift = _dubins_drift
    pursuer_matrix = _dubins_pursuer
    evader_matrix = _dubins_evader
    name = "dubins-pursuit"

    def __init__(self, v1=1.0, v2=1.0, w1_max=1.0, w2_max=1.0):
        for name, value in (("v1", v1), ("v2", v2), ("w1_max", w1_max), ("w2_max", w2_max)):
            if not (math.isfinite(value) and value >= 0):
                raise InputError(f"{name} must be a finite number >= 0, got {value}")
        super().__init__([v1, v2], box_inputs([-w1_max], [w1_max]), box_inputs([-w2_max], [w2_max]))

    def parameters(self):
        return {"v1": self.params[0], "v2": self.params[1], "w1_max": self.params[3], "w2_max": self.params[5]}
