"""Sigma-process discontinuous regulation of the slipping robot (dissertation section 3.1).

Plant: the slipping robot with the linear small-slip traction (3.1) (``alpha = 20``,
``beta = -12``) and the wheel speeds theta_i' as inputs (:class:`wmr.model.SlippingRobot` with
``input="wheel_speed", traction="linear"``): ``F_i = alpha (r theta_i' - v_i) / |v_i|``,
``F3 = beta eta' (1 / |v1| + 1 / |v2|)``, speeds regularised as the model does.

Coordinates (3.4)-(3.5)
-----------------------
With ``nu = (eta', v1, v2)`` (lateral slip velocity of P0 and the wheel-centre speeds) the body
dynamics read ``M nu' = F + M c``; the inverse mass matrix of Appendix A is
``[[A, -bB, bB], [-bB, E - bD, E + bD], [bB, E + bD, E - bD]]`` with ``A = (m d^2 + I)/(m I)``,
``B = d / I``, ``D = -b / I``, ``E = 1 / m``. The new coordinates are::

    z1 = -x0 sin phi + y0 cos phi - (b B / D) phi,   z2 = x0 cos phi + y0 sin phi,   z3 = phi
    (z4, z5, z6) = M nu

(P0 = (x0, y0), the state's position). Differentiating along the dynamics (derived here, the
printed forms have typos, see below)::

    z1' = (A + b B^2 / D + B z2) z4 + D z2 (z5 - z6)
    z2' = -B (z1 + (b B / D) z3) z4 + E (z5 + z6) - (D z1 + b B z3)(z5 - z6)
    z3' = -B z4 - D (z5 - z6)
    z4' = F3 - m phi' v
    z5' = F1 + (m / 2) phi' (eta' - (d / b) v2) = u1
    z6' = F2 + (m / 2) phi' (eta' + (d / b) v1) = u2

The wheel speeds set F_i, hence u1, u2, directly: ``r theta_i' = v_i + |v_i| F_i / alpha``.

Control law (3.23)-(3.24), (3.39)-(3.40)
----------------------------------------
Reduced-system laws for ``(z5 + z6, z5 - z6)``::

    n1 = (-l1 z2 - l2 z1 / z3) / E,     n2 = (k1 z3 - B z4) / D

implemented through the integrators::

    u1 + u2 = -K (z5 + z6 - n1) + n1',     u1 - u2 = -L (z5 - z6 - n2) + n2'

where n1', n2' are the exact time derivatives of n1, n2 along the dynamics at the current state
(the dissertation's s1, s2). Then ``z3' = -k1 z3 - D w2`` with ``w2 = z5 - z6 - n2 -> 0`` at rate L, so the
heading decays monotonically once w2 has died out.

The start at z3 = 0 (documented handling)
-----------------------------------------
The sigma-process ``x3 = z1 / z3`` needs ``z3 != 0``, and the dissertation's start [-2, -1, 0] has
``z3 = phi = 0``; on ``z3 = 0`` the law above cannot even be evaluated (and with ``n2 = 0`` the
heading would stay 0). The controller therefore begins with a **pre-rotation**: the same integrator
structure with ``n1 = 0`` (no forward motion) and ``n2 = (k_pre (z3 - phi_start) - B z4) / D``
turns the robot on the spot until ``|z3 - phi_start| <= tol * |phi_start|`` with the yaw rate
below ``0.05 k1 |phi_start|``, then switches (once, for good) to the sigma-process law. The default ``phi_start = 1.0`` rad satisfies the dissertation's
sufficient condition for convergence ``y10 w10 >= 0``, i.e.
``z3 (z5 + z6 + (l1 z2 + l2 z1 / z3) / E) >= 0``, at the switch from the dissertation's start (at rest at
(-2, -1) it needs ``phi_start >~ 0.87`` rad); :func:`start_condition` evaluates it. After the switch
the heading decreases monotonically to zero, as the dissertation reports.

The dissertation's law stops short of the origin (and the correction used by default)
------------------------------------------------------------------------------
The dissertation argues that the term ``|gamma1|^-1 + |gamma2|^-1`` of h1 (3.32) (the lateral traction)
disappears as z3 -> 0. It does not: it is ``1/|v1| + 1/|v2|``, which grows as the robot stops
(bounded only by the speed regularisation). With it the x-dynamics (3.29) keep a constant input
and settle where ``l1 x2 + l2 x3 = 0`` and ``x2 + x3 = d`` (the third row forces
``x4 -> -k1 d m``: at the end Pc moves sideways at ``d phi'`` while the heading decays and P0 does
not slip). The robot therefore stops with P0 at ``x0 = d l2 / (l2 - l1)`` (0.1 m for the dissertation's
robot and gains) instead of the origin (:func:`printed_law_offset_m`; ``variant="as-printed"`` reproduces it).
Replacing ``z1 / z3`` by ``z1 / z3 - d`` in n1 moves that equilibrium to ``x2 = 0, x3 = d``,
i.e. P0 at the origin (``z1 - d z3 = -x0 sin phi + y0 cos phi`` is the plain lateral coordinate of
P0); n1' is unchanged. This is ``variant="corrected"``, the default.

Dissertation typos found here
---------------------
* (3.6) prints ``D z2 (z5 + z6)``; the derivation (and the reduced form (3.14)) give
  ``D z2 (z5 - z6)``.
* The matrix C of (3.4) and the inputs (3.12) omit the factors d/b: the exact velocity terms are
  ``(m/2) phi' (eta' - (d/b) v2)`` and ``(m/2) phi' (eta' + (d/b) v1)``; the printed
  ``(m/2) phi' (eta' - v2)``, ``(m/2) phi' (eta' + v1)`` hold only for d = b. (The first row,
  ``-m phi' v``, is right.)
* s1 as printed has the opposite sign to n1' and a factor ``1 / z3`` where ``1 / z3^2`` belongs
  (``d/dt (z1 / z3) = z1' / z3 - z1 z3' / z3^2``); n1', n2' are computed exactly instead.
* (3.12) writes ``alpha (r theta' - v_i) / v_i``; the model (and (3.9)) use ``|v_i|``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .shared import real
from .model import SlippingRobot

__all__ = ["SigmaProcessController", "GAINS", "VARIANTS", "z_coordinates", "start_condition",
           "sigma_model", "printed_law_offset_m"]

VARIANTS = ("corrected", "as-printed")
"""``"as-printed"``: n1 exactly as the dissertation prints (3.23); ``"corrected"``: n1 with ``z1 / z3 - d`` (module docstring)."""

GAINS = dict(K=0.5, L=0.5, k1=0.044, l1=1.0, l2=2.0)
"""The dissertation's gains (section 3.1.2)."""

# parameter vector layout
from .shared import SIGMA_AL as _AL  # noqa: E402
from .shared import SIGMA_B as _B  # noqa: E402
from .shared import SIGMA_BE as _BE  # noqa: E402
from .shared import SIGMA_D as _D  # noqa: E402
from .shared import SIGMA_EPS as _EPS  # noqa: E402
from .shared import SIGMA_I as _I  # noqa: E402
from .shared import SIGMA_K as _K  # noqa: E402
from .shared import SIGMA_K1 as _K1  # noqa: E402
from .shared import SIGMA_KPRE as _KPRE  # noqa: E402
from .shared import SIGMA_L as _L  # noqa: E402
from .shared import SIGMA_L1 as _L1  # noqa: E402
from .shared import SIGMA_L2 as _L2  # noqa: E402
from .shared import SIGMA_M as _M  # noqa: E402
from .shared import SIGMA_PHIS as _PHIS  # noqa: E402
from .shared import SIGMA_R as _R  # noqa: E402
from .shared import SIGMA_SIZE as _NP  # noqa: E402
from .shared import SIGMA_X3OFF as _X3OFF  # noqa: E402


def sigma_model(params=None, *, alpha=20.0, beta=-12.0):
    """The plant of section 3.1: slipping robot, linear traction, wheel-speed inputs."""
    from .params import DEFAULT

    return SlippingRobot(DEFAULT if params is None else params, friction=1.0,
                         input="wheel_speed", traction="linear", alpha=alpha, beta=beta)


@njit(cache=True)
def _abde(p):
    m, inertia, b, d = p[_M], p[_I], p[_B], p[_D]
    return (m * d * d + inertia) / (m * inertia), d / inertia, -b / inertia, 1.0 / m


@njit(cache=True)
def _z_and_rates(x, p):
    """z1..z6, z1'..z4', the forces and phi', v at state x (linear traction)."""
    m, b = p[_M], p[_B]
    A, Bc, Dc, E = _abde(p)
    x0, y0, phi, v, eta, om = x[0], x[1], x[2], x[3], x[4], x[5]
    v1 = v + b * om
    v2 = v - b * om
    eps2 = p[_EPS] * p[_EPS]
    n1 = math.sqrt(v1 * v1 + eps2)
    n2 = math.sqrt(v2 * v2 + eps2)
    f3 = p[_BE] * eta * (1.0 / n1 + 1.0 / n2)
    c, s = math.cos(phi), math.sin(phi)
    kk = b * Bc / Dc
    z1 = -x0 * s + y0 * c - kk * phi
    z2 = x0 * c + y0 * s
    z3 = phi
    # M nu with nu = (eta, v1, v2): invert the Appendix-A matrix
    minv = np.empty((3, 3))
    minv[0, 0], minv[0, 1], minv[0, 2] = A, -b * Bc, b * Bc
    minv[1, 0], minv[1, 1], minv[1, 2] = -b * Bc, E - b * Dc, E + b * Dc
    minv[2, 0], minv[2, 1], minv[2, 2] = b * Bc, E + b * Dc, E - b * Dc
    zz = np.linalg.solve(minv, np.array([eta, v1, v2]))
    z4, z5, z6 = zz[0], zz[1], zz[2]
    dz1 = (A + kk * Bc + Bc * z2) * z4 + Dc * z2 * (z5 - z6)
    dz2 = -Bc * (z1 + kk * z3) * z4 + E * (z5 + z6) - (Dc * z1 + b * Bc * z3) * (z5 - z6)
    dz3 = -Bc * z4 - Dc * (z5 - z6)
    dz4 = f3 - m * om * v
    return z1, z2, z3, z4, z5, z6, dz1, dz2, dz3, dz4, v1, v2, n1, n2, eta, om


@njit(cache=True)
def _sigma_kernel(x, p, mode):
    """Wheel speeds (theta1', theta2') and (n1, n2, z3) for mode 0 (pre-rotation) or 1 (sigma)."""
    m, r, b, d = p[_M], p[_R], p[_B], p[_D]
    A, Bc, Dc, E = _abde(p)
    (z1, z2, z3, z4, z5, z6, dz1, dz2, dz3, dz4, v1, v2, n1s, n2s, eta, om) = _z_and_rates(x, p)
    if mode == 0:
        nu1 = 0.0
        dnu1 = 0.0
        nu2 = (p[_KPRE] * (z3 - p[_PHIS]) - Bc * z4) / Dc
        dnu2 = (p[_KPRE] * dz3 - Bc * dz4) / Dc
    else:
        l1, l2, k1 = p[_L1], p[_L2], p[_K1]
        nu1 = (-l1 * z2 - l2 * (z1 / z3 - p[_X3OFF])) / E
        dnu1 = (-l1 * dz2 - l2 * (dz1 / z3 - z1 * dz3 / (z3 * z3))) / E
        nu2 = (k1 * z3 - Bc * z4) / Dc
        dnu2 = (k1 * dz3 - Bc * dz4) / Dc
    usum = -p[_K] * (z5 + z6 - nu1) + dnu1
    udif = -p[_L] * (z5 - z6 - nu2) + dnu2
    u1 = 0.5 * (usum + udif)
    u2 = 0.5 * (usum - udif)
    f1 = u1 - 0.5 * m * om * (eta - (d / b) * v2)
    f2 = u2 - 0.5 * m * om * (eta + (d / b) * v1)
    w1 = (v1 + n1s * f1 / p[_AL]) / r
    w2 = (v2 + n2s * f2 / p[_AL]) / r
    return w1, w2, nu1, nu2, z3


class SigmaProcessController:
    """Sigma-process regulation to the origin (section 3.1), with a pre-rotation off z3 = 0.

    Parameters
    ----------
    model : SlippingRobot
        Wheel-speed driven, linear traction (see :func:`sigma_model`).
    K, L, k1, l1, l2 : float
        Gains (the dissertation's: 0.5, 0.5, 0.044, 1, 2); need K > k1 > 0, 0 < l1 < l2, L > 0.
    phi_start_rad : float
        Heading reached by the pre-rotation before the sigma-process starts (nonzero), rad.
    k_pre : float
        Rate of the pre-rotation, 1/s (> 0).
    variant : {"corrected", "as-printed"}
        ``"as-printed"`` uses (3.23) as printed and stops ``d l2 / (l2 - l1)`` ahead of the origin;
        ``"corrected"`` (default) uses ``z1 / z3 - d`` in n1 and reaches the origin (module
        docstring).
    switch_tol : float
        The switch happens when ``|phi - phi_start| <= switch_tol * |phi_start|`` and the yaw
        rate is below ``0.05 k1 |phi_start|`` (the pre-rotation has come to rest).

    Notes
    -----
    ``controller(t, state) -> (theta1', theta2')`` in rad/s. :meth:`outputs` gives ``mode``
    (0 pre-rotation, 1 sigma-process), ``nu1``, ``nu2`` and ``z3``; :attr:`switch_time` is the
    time of the switch (None before).
    """

    def __init__(self, model, *, K=0.5, L=0.5, k1=0.044, l1=1.0, l2=2.0, phi_start_rad=1.0,
                 k_pre=1.0, switch_tol=1e-3, variant="corrected"):
        if not isinstance(model, SlippingRobot):
            raise TypeError(f"model must be a SlippingRobot, got {type(model).__name__}")
        if model.input != "wheel_speed" or model.traction != "linear":
            raise ValueError(f"model must have input='wheel_speed' and traction='linear', got "
                             f"input={model.input!r}, traction={model.traction!r}")
        K, L, k1 = (real(n, v, positive=True) for n, v in (("K", K), ("L", L), ("k1", k1)))
        l1, l2 = real("l1", l1, positive=True), real("l2", l2, positive=True)
        if not K > k1:
            raise ValueError(f"K must be > k1 = {k1}, got {K}")
        if not l2 > l1:
            raise ValueError(f"l2 must be > l1 = {l1}, got {l2}")
        phi_start_rad = real("phi_start_rad", phi_start_rad)
        if phi_start_rad == 0.0:
            raise ValueError("phi_start_rad must be nonzero (the sigma-process needs z3 != 0)")
        k_pre = real("k_pre", k_pre, positive=True)
        switch_tol = real("switch_tol", switch_tol, positive=True)
        if not switch_tol < 1.0:
            raise ValueError(f"switch_tol must be < 1, got {switch_tol}")
        if variant not in VARIANTS:
            raise ValueError(f"variant must be one of {VARIANTS}, got {variant!r}")
        self.variant = variant
        self.model = model
        self.switch_tol = switch_tol
        pr = model.params
        p = np.zeros(_NP)
        p[_M], p[_I], p[_R], p[_B], p[_D] = pr.M, pr.I, pr.r, pr.b, pr.d
        p[_AL], p[_BE], p[_EPS] = model.alpha, model.beta, model.v_eps_mps
        p[_K], p[_L], p[_K1], p[_L1], p[_L2] = K, L, k1, l1, l2
        p[_KPRE], p[_PHIS] = k_pre, phi_start_rad
        p[_X3OFF] = pr.d if variant == "corrected" else 0.0
        self._p = p
        self.reset()

    def reset(self):
        """Start again with the pre-rotation."""
        self._mode = 0
        self._last_t = -math.inf
        self.switch_time = None
        self._out = {}

    def __call__(self, t, state):
        if t < self._last_t:
            self.reset()
        self._last_t = t
        x = np.asarray(state, dtype=float)
        phis = self._p[_PHIS]
        if self._mode == 0 and abs(x[2] - phis) <= self.switch_tol * abs(phis) \
                and abs(x[5]) <= 0.05 * self._p[_K1] * abs(phis):
            self._mode = 1
            self.switch_time = float(t)
        if self._mode == 1 and x[2] == 0.0:
            # exactly on z3 = 0 (the set the closed loop avoids): hold the wheels still
            self._out = {"mode": 1.0, "nu1": 0.0, "nu2": 0.0, "z3": 0.0}
            return 0.0, 0.0
        w1, w2, nu1, nu2, z3 = _sigma_kernel(x, self._p, self._mode)
        self._out = {"mode": float(self._mode), "nu1": nu1, "nu2": nu2, "z3": z3}
        return w1, w2

    def outputs(self) -> dict:
        """Latest mode (0 pre-rotation, 1 sigma-process), nu1, nu2 (kg m/s) and z3 (rad)."""
        return dict(self._out)


def printed_law_offset_m(params=None, *, l1=1.0, l2=2.0) -> float:
    """Where the dissertation's law (3.23) leaves P0 on the x axis: ``x0 = d l2 / (l2 - l1)`` m (module
    docstring; 0.1 m for the dissertation's robot and gains)."""
    from .params import DEFAULT

    d = (DEFAULT if params is None else params).d
    return d * l2 / (l2 - l1)


def z_coordinates(state, model) -> np.ndarray:
    """The coordinates z1..z6 of (3.5) at a state (8,) of ``model`` (a linear-traction
    :class:`SlippingRobot`), SI units (m, m, rad, kg m/s x3)."""
    ctl = SigmaProcessController(model) if not isinstance(model, SigmaProcessController) else model
    o = _z_and_rates(np.asarray(state, dtype=float), ctl._p)
    return np.array(o[:6])


def start_condition(state, model, *, l1=1.0, l2=2.0) -> float:
    """The dissertation's sufficient start condition ``y10 w10 = z3 (z5 + z6 + (l1 z2 + l2 z1 / z3) / E)``
    at ``state`` (convergence is guaranteed when it is >= 0 and z3 != 0)."""
    z = z_coordinates(state, model)
    if z[2] == 0.0:
        raise ValueError("the start condition needs z3 = phi != 0")
    E = 1.0 / model.params.M
    return float(z[2] * (z[4] + z[5] + (l1 * z[1] + l2 * z[0] / z[2]) / E))
