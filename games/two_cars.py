"""The game of two cars (the dissertation, section 6.1.2, equations (6.3)-(6.4)), in either player's frame.

Two Dubins cars: the pursuer (player 1) with speed ``v1`` (m/s) and turn rate
``|w1| <= w1_max = v1 / R1`` (rad/s), the evader (player 2) with ``v2`` and
``|w2| <= w2_max = v2 / R2``.  Capture occurs when their distance falls to ``l`` (m).
Parameter names always refer to the players (1 = pursuer, 2 = evader), whichever frame is
used.

Frames
------
``frame="pursuer"`` (the dissertation's convention, Fig. 6.3): the state ``(x, y, psi)`` is the
evader's position in the pursuer's body frame (pursuer at the origin heading ``+x``,
``+y`` to its left) and ``psi = theta_E - theta_P`` (rad)::

    xdot = -v1 + v2 cos psi + w1 y,   ydot = v2 sin psi - w1 x,   psidot = w2 - w1

``frame="evader"`` (Mitchell's Air3D, as in ToolboxLS): the state is the pursuer's position
in the evader's body frame and ``psi = theta_P - theta_E``::

    xdot = -v2 + v1 cos psi + w2 y,   ydot = v1 sin psi - w2 x,   psidot = w1 - w2

The dissertation's printed (6.3) has ``v1 sin psi`` in ``ydot``; the evader's speed ``v2`` is right
(the erratum noted in the project's design notes).

Hamiltonian
-----------
Write ``a`` for the frame's owner and ``b`` for the other player, and
``sigma = p_x y - p_y x - p_psi``.  With the pursuer minimising and the evader maximising
``p . f``::

    H = p_x (-v_a + v_b cos psi) + p_y v_b sin psi + c_a |sigma| + c_b |p_psi|

where ``c = -w1_max`` for the pursuer and ``c = +w2_max`` for the evader.  One kernel serves
both frames; its parameter vector is ``params = [v_a, v_b, c_a, c_b, l]``.  Optimal turn
fractions: the owner's ``sign(c_a) sign(sigma)``, the other's ``sign(c_b) sign(p_psi)``.
The target is the capture cylinder ``sqrt(x^2 + y^2) - l`` (all ``psi``).

Notes on the dissertation
-------------------------
* (6.4) writes ``H = max_w1 min_w2 p . f`` with ``w1`` the pursuer's, i.e. the pursuer
  maximising, next to the tube ``D_t V + min[0, H] = 0`` whose set is ``V <= 0``.  With the
  target negative inside, the capturing player must minimise (as in Mitchell, Bayen and
  Tomlin 2005, where it is the minimising disturbance); this module does that.
* The text of Fig. 6.3 calls ``x, y`` the evader's position relative to the pursuer, but the
  ToolboxLS example it reproduces (air3D) uses the pursuer relative to the evader; both
  frames are provided and map onto each other (:func:`swap_frame`).
* Section 6.1.2: the evader "tries to move away from the evader" means from the pursuer.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from hjreach.errors import InputError

from . import _checks
from .base import Game, NamedStart, Parameter, check_role

__all__ = ["TwoCars", "hamiltonian", "partial_bounds", "swap_frame", "frame_agreement", "FRAMES"]

FRAMES = ("pursuer", "evader")


# --------------------------------------------------------------------------- kernels
# params = [v_a, v_b, c_a, c_b, l] (see the module docstring)


@njit(cache=True)
def hamiltonian(x, p, params):
    """H = p_x(-v_a + v_b cos psi) + p_y v_b sin psi + c_a|sigma| + c_b|p_psi|."""
    va = params[0]
    vb = params[1]
    sigma = p[0] * x[1] - p[1] * x[0] - p[2]
    return (p[0] * (-va + vb * math.cos(x[2])) + p[1] * vb * math.sin(x[2])
            + params[2] * abs(sigma) + params[3] * abs(p[2]))


@njit(cache=True)
def partial_bounds(x, p_lo, p_hi, params):
    """Bounds on |dH/dp_i| over all costates: the largest |xdot_i| over both players' inputs."""
    va = params[0]
    vb = params[1]
    ca = abs(params[2])
    cb = abs(params[3])
    return (abs(-va + vb * math.cos(x[2])) + ca * abs(x[1]),
            abs(vb * math.sin(x[2])) + ca * abs(x[0]),
            ca + cb)


# --------------------------------------------------------------------------- frames


def swap_frame(states) -> np.ndarray:
    """Map states between the pursuer's and the evader's frame (the map is its own inverse).

    A state ``(x, y, psi)`` of one frame (the other player at ``(x, y)`` with relative
    heading ``psi``) becomes ``(-x cos psi - y sin psi, x sin psi - y cos psi, -psi)`` in the
    other frame, with ``psi`` wrapped to ``[0, 2 pi)``.

    Parameters
    ----------
    states : array_like, shape (..., 3)
    """
    s = np.asarray(states, dtype=np.float64)
    if s.shape[-1:] != (3,):
        raise InputError(f"states must have 3 entries (x, y, psi) on the last axis, got shape {s.shape}")
    x, y, psi = s[..., 0], s[..., 1], s[..., 2]
    c, sn = np.cos(psi), np.sin(psi)
    return np.stack([-x * c - y * sn, x * sn - y * c, np.mod(-psi, 2.0 * np.pi)], axis=-1)


def frame_agreement(result, other, margin=0.0) -> dict:
    """Sign agreement of two 3-D results of the same game solved in opposite frames.

    Every node of ``result`` whose image under :func:`swap_frame` lies inside ``other``'s
    (x, y) domain is compared with ``other``'s value interpolated there, counting only nodes
    with ``|V| > margin`` in ``result`` (a margin of a cell or two leaves out the zero level,
    where interpolation decides the sign).

    Returns ``{"nodes": nodes of result, "mapped": nodes mapped inside other's domain,
    "cells": nodes compared, "agree": share of them with the same sign of V}``.
    """
    g, go = result.grid, other.grid
    pts = np.stack([c.ravel() for c in g.coordinates()], axis=1)
    mapped = swap_frame(pts)
    inside = np.all((mapped[:, :2] >= go.lo[:2]) & (mapped[:, :2] <= go.hi[:2]), axis=1)
    v = result.value.ravel()[inside]
    vo = go.interpolate(other.value, mapped[inside])
    away = np.abs(v) > margin
    agree = float(np.mean(np.sign(v[away]) == np.sign(vo[away]))) if away.any() else float("nan")
    return {"nodes": int(len(pts)), "mapped": int(inside.sum()), "cells": int(away.sum()), "agree": agree}


# --------------------------------------------------------------------------- game


def _turn_bound(cls, w_name, w, r_name, r, v):
    if w is not None and r is not None:
        raise InputError(f"give either {w_name} or {r_name}, not both (got {w_name}={w!r}, {r_name}={r!r})")
    if w is None and r is None:
        raise InputError(f"one of {w_name} (rad/s) or {r_name} (m) is required")
    if w is not None:
        return cls.check(w_name, w)
    return v / cls.check(r_name, r)


class TwoCars(Game):
    """The game of two cars in the pursuer's or the evader's frame.

    Parameters
    ----------
    v1, v2 : float
        Pursuer and evader speed (m/s), ``> 0``.
    l : float
        Capture radius (m), ``> 0``.
    w1_max, w2_max : float, optional
        Turn-rate bounds (rad/s), ``>= 0``.  Give each either directly or as a radius.
    R1, R2 : float, optional
        Minimum turning radii (m), ``> 0``; ``w_max = v / R``.
    frame : {"pursuer", "evader"}
        Whose body frame the state lives in (see the module docstring).
    """

    name = "two-cars"
    title = "two cars"
    state_names = ("x", "y", "psi")
    state_units = ("m", "m", "rad")
    PARAMETERS = (
        Parameter("v1", "pursuer speed", "m/s", 2.0, minimum=0.0, player="pursuer"),
        Parameter("v2", "evader speed", "m/s", 2.0, minimum=0.0, player="evader"),
        Parameter("w1_max", "pursuer turn-rate bound", "rad/s", minimum=0.0, inclusive=True,
                  alternative="R1", player="pursuer"),
        Parameter("w2_max", "evader turn-rate bound", "rad/s", minimum=0.0, inclusive=True,
                  alternative="R2", player="evader"),
        Parameter("R1", "pursuer turning radius", "m", 1.3, minimum=0.0, alternative="w1_max", player="pursuer"),
        Parameter("R2", "evader turning radius", "m", 2.0, minimum=0.0, alternative="w2_max", player="evader"),
        Parameter("l", "capture radius", "m", 0.48, minimum=0.0),
        Parameter("frame", "whose body frame the state uses", default="pursuer", choices=FRAMES),
    )
    default_preset = "two-cars-fig6.16"
    slip_aware_game = "two-cars-slip"    # games/slip_aware.py
    named_starts = (
        NamedStart("e0=[3,0,pi] (dissertation Figs. 6.24-6.26)", (0.0, 0.0, 0.0), (3.0, 0.0, math.pi),
                   dict(v1=2.0, v2=2.0, R1=1.3, R2=2.0, l=0.48), "capture"),
        NamedStart("e0=[5,0,pi] (dissertation Figs. 6.27-6.29)", (0.0, 0.0, 0.0), (5.0, 0.0, math.pi),
                   dict(v1=2.0, v2=2.0, R1=1.3, R2=2.0, l=0.48), "escape (against pure pursuit)"),
    )
    bounds_depend_on_p = False
    periods = {"psi": 2 * math.pi}  # psi is a relative heading (checked against a periodic axis)
    control_bounds = ("pursuer: turn fraction u1 in [-1, 1], w1 = w1_max u1; "
                      "evader: u2 in [-1, 1], w2 = w2_max u2 (+ counter-clockwise)")
    hamiltonian = staticmethod(hamiltonian)
    partial_bounds = staticmethod(partial_bounds)

    def __init__(self, v1: float, v2: float, l: float, *, w1_max: float = None, w2_max: float = None,
                 R1: float = None, R2: float = None, frame: str = "pursuer"):
        self.v1 = self.check("v1", v1)
        self.v2 = self.check("v2", v2)
        self.l = self.check("l", l)
        self.w1_max = _turn_bound(type(self), "w1_max", w1_max, "R1", R1, self.v1)
        self.w2_max = _turn_bound(type(self), "w2_max", w2_max, "R2", R2, self.v2)
        self.frame = self.check("frame", frame)
        if frame == "pursuer":
            row = [self.v1, self.v2, -self.w1_max, self.w2_max, self.l]
        else:
            row = [self.v2, self.v1, self.w2_max, -self.w1_max, self.l]
        super().__init__(row)

    def __repr__(self):
        return (f"TwoCars(v1={self.v1!r}, v2={self.v2!r}, l={self.l!r}, w1_max={self.w1_max!r}, "
                f"w2_max={self.w2_max!r}, frame={self.frame!r})")

    # ------------------------------------------------------------------ facts
    def parameters(self) -> dict:
        """The game parameters as a plain dict (m/s, rad/s, m)."""
        return {"v1": self.v1, "v2": self.v2, "w1_max": self.w1_max, "w2_max": self.w2_max,
                "l": self.l, "frame": self.frame}

    @property
    def R1(self) -> float:
        """Pursuer's minimum turning radius (m), ``inf`` for a straight-only car."""
        return self.v1 / self.w1_max if self.w1_max > 0 else math.inf

    @property
    def R2(self) -> float:
        """Evader's minimum turning radius (m)."""
        return self.v2 / self.w2_max if self.w2_max > 0 else math.inf

    pursuer_speed = property(lambda self: self.v1, doc="Pursuer speed v1 (m/s).")
    evader_speed = property(lambda self: self.v2, doc="Evader speed v2 (m/s).")
    pursuer_turn_rate = property(lambda self: self.w1_max, doc="Pursuer turn-rate bound w1_max (rad/s).")
    evader_turn_rate = property(lambda self: self.w2_max, doc="Evader turn-rate bound w2_max (rad/s).")
    capture_radius = property(lambda self: self.l, doc="Capture radius l (m).")

    @classmethod
    def pursuer_overrides(cls, speed, turn_rate) -> dict:
        """``v1`` and ``w1_max`` of a pursuer with this speed and turn-rate bound."""
        return {"v1": speed, "w1_max": turn_rate}

    def plot_markers(self) -> dict:
        """The capture circle, the frame's owner at the origin heading ``+x``, and what the
        frame's coordinates and ``psi`` mean (``frame_note``)."""
        if self.frame == "evader":
            note = ("evader's frame (Air3D): (x, y) is the pursuer's position relative to the evader (at the "
                    "origin, heading +x); psi = pursuer's heading - evader's heading")
        else:
            note = ("pursuer's frame: (x, y) is the evader's position relative to the pursuer (at the origin, "
                    "heading +x); psi = evader's heading - pursuer's heading")
        return dict(capture_radius=self.l, pursuer=(0.0, 0.0, 0.0), pursuer_label=self.frame, frame_note=note)

    # ------------------------------------------------------------------ parameter sweeps
    def sweep_measures(self, result, summary) -> dict:
        """Both turning radii (m) next to the turn-rate bounds."""
        return dict(R1=self.R1, R2=self.R2)

    @classmethod
    def sweep_limits(cls) -> dict:
        """Where the friction atlas' volumes go as friction grows (:mod:`games.two_cars_limits`)."""
        from .base import SweepLimit
        from .two_cars_limits import holonomic_limit, torque_limited_limit

        return {"torque-limited": SweepLimit("pursuer at the wheel-torque bound of its yaw rate",
                                             torque_limited_limit),
                "holonomic-pursuer": SweepLimit("pursuer that turns at will (the limit of (6.6))",
                                                holonomic_limit, keys=("shape", "half_width"))}

    def in_frame(self, frame: str) -> TwoCars:
        """The same game in ``frame``."""
        return TwoCars(self.v1, self.v2, self.l, w1_max=self.w1_max, w2_max=self.w2_max, frame=frame)

    # ------------------------------------------------------------------ controls
    def optimal_controls(self, x, p):
        """Optimal turn fractions ``(u1,)`` of the pursuer and ``(u2,)`` of the evader."""
        x = np.asarray(x, dtype=np.float64)
        p = np.asarray(p, dtype=np.float64)
        sigma = p[0] * x[1] - p[1] * x[0] - p[2]
        u_owner = np.sign(self.params[2]) * np.sign(sigma)
        u_other = np.sign(self.params[3]) * np.sign(p[2])
        if self.frame == "pursuer":
            return np.array([u_owner]), np.array([u_other])
        return np.array([u_other]), np.array([u_owner])

    def dynamics(self, x, u_pursuer, u_evader) -> np.ndarray:
        """``(xdot, ydot, psidot)`` for turn fractions ``u_pursuer``, ``u_evader`` in [-1, 1].

        Broadcasts: controls may be arrays with the control on the last axis.
        """
        x = np.asarray(x, dtype=np.float64)
        w1 = self.w1_max * np.asarray(u_pursuer, dtype=np.float64)[..., 0]
        w2 = self.w2_max * np.asarray(u_evader, dtype=np.float64)[..., 0]
        if self.frame == "pursuer":
            va, vb, wa, wb = self.v1, self.v2, w1, w2
        else:
            va, vb, wa, wb = self.v2, self.v1, w2, w1
        f = (-va + vb * np.cos(x[..., 2]) + wa * x[..., 1], vb * np.sin(x[..., 2]) - wa * x[..., 0], wb - wa)
        return np.stack(np.broadcast_arrays(*f), axis=-1)

    def control_samples(self, role: str) -> np.ndarray:
        """Sampled admissible turn fractions, shape (3, 1): {-1, 0, 1} for either player
        (the optimum is bang-bang or straight)."""
        check_role(role)
        return np.array([[-1.0], [0.0], [1.0]])

    # ------------------------------------------------------------------ world frame
    def to_game(self, pursuer_pose, evader_pose) -> np.ndarray:
        """Game state from world poses ``(x, y, heading)`` (heading from +x, CCW, rad).

        Accepts arrays of poses with the pose on the last axis; ``psi`` is in ``[0, 2 pi)``.
        """
        p = np.asarray(pursuer_pose, dtype=np.float64)
        e = np.asarray(evader_pose, dtype=np.float64)
        owner, other = (p, e) if self.frame == "pursuer" else (e, p)
        dx = other[..., 0] - owner[..., 0]
        dy = other[..., 1] - owner[..., 1]
        c, s = np.cos(owner[..., 2]), np.sin(owner[..., 2])
        psi = np.mod(other[..., 2] - owner[..., 2], 2.0 * np.pi)
        return np.stack([dx * c + dy * s, -dx * s + dy * c, psi], axis=-1)

    def from_game(self, state, reference_pose=(0.0, 0.0, 0.0)):
        """World poses ``(pursuer, evader)`` for game ``state``, with the frame's owner at
        ``reference_pose``."""
        x, y, psi = (float(v) for v in np.asarray(state, dtype=np.float64).ravel()[:3])
        o = _checks.pose("reference_pose", reference_pose)
        c, s = math.cos(o[2]), math.sin(o[2])
        other = np.array([o[0] + x * c - y * s, o[1] + x * s + y * c, o[2] + psi])
        return (o.copy(), other) if self.frame == "pursuer" else (other, o.copy())

    def command_from_control(self, role: str, u, pursuer_pose, evader_pose):
        """World command for a player: its turn fraction in [-1, 1] (+1 = CCW)."""
        check_role(role)
        return float(np.asarray(u).ravel()[0])
