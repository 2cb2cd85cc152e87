"""Reference limits of the two-cars game for sweeps: where the friction atlas' volumes should go.

The friction atlas (:mod:`games.sweep`, ``friction-atlas``) gives the two-cars pursuer the turn
bound of the slipping robot's equivalent kinematic car at growing friction.  Two limits are
offered to it (:meth:`games.two_cars.TwoCars.sweep_limits`), each solved on **the grid of the
sweep's own cases** at that pursuer speed (same domain, spacing, horizon, scheme) and measured
with the same sub-cell volume, so that a case and its limit are compared like with like:

``torque-limited`` (the physically right limit)
    The equivalent radius of (6.6) falls like ``1 / mu``, but the wheels' torque bound caps the
    yaw rate the robot can hold whatever the friction (:func:`wmr.equivalent.torque_limited_turn_rate`:
    3.84, 2.77, 2.10 rad/s at 1, 2, 3 m/s).  As friction grows the equivalent pursuer
    (``method = "formula+torque"``) therefore tends to the two-cars pursuer with that turn
    bound: this limit is that game, solved by the same solver on the same grid.
``holonomic-pursuer`` (the limit of (6.6) alone)
    With (6.6) alone ``R -> 0``: the pursuer turns at will (simple motion at ``v1``) while the
    evader is still a car.  That game needs two states, the pursuer's position ``q`` relative
    to the evader in the evader's frame::

        qdot_x = v1 a_x - v2 + w2 u q_y,      qdot_y = v1 a_y - w2 u q_x,

    ``|a| <= 1`` (pursuer, minimising), ``|u| <= 1`` (evader, maximising), capture at
    ``|q| <= l`` (:class:`HolonomicPursuer`, written with
    :class:`hjreach.control_affine.ControlAffineDynamics`, independent of :mod:`games.two_cars`).
    The pursuer-frame state ``(x, y, psi)`` of the three-state game maps to
    ``q = -Rot(-psi) (x, y)``, so each ``psi``-slice of the limit is the two-state set rotated and
    reflected.  It is solved on a square grid with the cases' ``x`` spacing that covers the
    rotated case domain, then interpolated onto the cases' three-state grid and measured there
    (``volume``); ``volume_2pi_area`` is ``2 pi`` times its own area, the exact relation
    without the interpolation (larger when the limit set reaches beyond the cases' domain:
    ``boundary_touch`` then names the cases' edges it reaches).

    On a grid the three-state game can only approach this limit slowly: the turn bound
    ``v / R`` grows without bound, and with it the Lax-Friedrichs dissipation on the ``psi``
    axis (the ``w1 |sigma|`` term) and the number of time steps.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from hjreach.control_affine import ControlAffineDynamics, ball_inputs, box_inputs

__all__ = ["HolonomicPursuer", "holonomic_limit", "torque_limited_limit"]


@njit(cache=True)
def _drift(x, prm):
    return (-prm[1], 0.0)


@njit(cache=True)
def _pursuer(x, prm):
    return ((prm[0], 0.0), (0.0, prm[0]))


@njit(cache=True)
def _evader(x, prm):
    return ((prm[2] * x[1],), (-prm[2] * x[0],))


class HolonomicPursuer(ControlAffineDynamics):
    """Simple-motion pursuer (speed ``v1``, any heading) against a car evader (``v2``,
    ``|w2| <= w2_max``), in the evader's frame; states ``(x, y)`` (m)."""

    state_names = ("x", "y")
    drift = _drift
    pursuer_matrix = _pursuer
    evader_matrix = _evader
    name = "holonomic-pursuer"

    def __init__(self, v1: float, v2: float, w2_max: float, l: float):
        for key, value in (("v1", v1), ("v2", v2), ("w2_max", w2_max), ("l", l)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{key} must be a finite number > 0, got {value!r}")
        self.l = float(l)
        super().__init__([v1, v2, w2_max], ball_inputs(1.0, 2), box_inputs([-1.0], [1.0]))

    def parameters(self):
        return {"v1": float(self.params[0]), "v2": float(self.params[1]), "w2_max": float(self.params[2]),
                "l": self.l}


def _touch_text(touches):
    return ";".join(f"{t['name']} {t['side']}" if isinstance(t, dict) else f"axis {t[0]} {t[1]}" for t in touches)


def holonomic_limit(scenario, cfg, measures, speed, threads=1) -> dict:
    """The ``holonomic-pursuer`` limit for pursuer speed ``speed`` on ``scenario``'s grid
    (the module notes); ``cfg`` may set ``shape`` (points per axis of the two-state grid) and
    ``half_width`` (m) instead of the defaults."""
    import hjreach
    from scipy.interpolate import RegularGridInterpolator

    from hjreach.measures import subcell_volume

    dyn3 = scenario.dynamics
    v2, w2, l = float(dyn3.v2), float(dyn3.w2_max), float(dyn3.l)
    if getattr(dyn3, "frame", "pursuer") != "pursuer":
        raise ValueError("the holonomic-pursuer limit is written for the pursuer's frame")
    grid3 = scenario.grid
    reach = max(math.hypot(a, b) for a in (grid3.lo[0], grid3.hi[0]) for b in (grid3.lo[1], grid3.hi[1]))
    dx = float(min(grid3.spacing[0], grid3.spacing[1]))
    hw = float(cfg.get("half_width", reach + 2.0 * dx))
    n = int(cfg.get("shape", 2 * int(math.ceil(hw / dx)) + 1))
    dyn = HolonomicPursuer(float(speed), v2, w2, l)
    grid = hjreach.Grid((-hw, -hw), (hw, hw), (n, n), (False, False))
    T = float(scenario.horizon)
    res = hjreach.solve(grid, dyn, hjreach.targets.ball(grid, (0.0, 0.0), l), T,
                        settings=hjreach.SolverSettings(scheme=scenario.scheme,
                                                        time_integrator=scenario.time_integrator),
                        metadata={"game": "holonomic-pursuer", "parameters": dyn.parameters()})
    sub = int(measures.get("subdivisions", 4))
    area = subcell_volume(grid, res.value, 8)
    axes = [np.linspace(grid.lo[k], grid.hi[k], grid.shape[k]) for k in range(2)]
    interp = RegularGridInterpolator(axes, res.value, bounds_error=False, fill_value=float(np.max(res.value)))
    X, Y, P = grid3.coordinates()
    c, s = np.cos(P), np.sin(P)
    qx, qy = -(c * X + s * Y), -(-s * X + c * Y)      # q = -Rot(-psi) (x, y)
    V3 = interp(np.stack([qx.ravel(), qy.ravel()], axis=1)).reshape(grid3.shape)
    touch = [{"name": f"own {res.metadata.get('state_names', ('x', 'y'))[k]}", "side": side}
             for k, side in res.boundary_touch()]
    for k in (0, 1):                        # the limit set reaching the edge of the cases' domain
        for side, idx in (("lo", 0), ("hi", -1)):
            if np.any(np.take(V3, idx, axis=k) <= 0.0):
                touch.append({"name": f"cases' {dyn3.state_names[k]}", "side": side})
    return {"speed_mps": float(speed), "v1": float(speed), "v2": v2, "w2_max": w2, "l": l,
            "volume": subcell_volume(grid3, V3, sub), "volume_2pi_area": 2.0 * math.pi * area,
            "grid": f"{n}x{n} on +-{hw:.3g} m (cases: {'x'.join(str(k) for k in grid3.shape)})",
            "boundary_touch": _touch_text(touch), "horizon": T, "solve_s": res.metadata["wall_time_s"],
            "status": "ok"}


def torque_limited_limit(scenario, cfg, measures, speed, threads=1) -> dict:
    """The ``torque-limited`` limit for pursuer speed ``speed``: the case's scenario with the
    pursuer's turn bound set to :func:`wmr.equivalent.torque_limited_turn_rate` (the module
    notes), solved and measured like a case."""
    import warnings

    from hjreach.measures import DomainClippingWarning, subcell_volume
    from wmr.equivalent import torque_limited_turn_rate

    from .scenario import solve_scenario

    w1 = torque_limited_turn_rate(float(speed))
    sc = scenario.replace(**type(scenario.dynamics).pursuer_overrides(float(speed), w1))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DomainClippingWarning)
        res = solve_scenario(sc, warn=False)
    touches = res.metadata.get("boundary_touch", [])
    return {"speed_mps": float(speed), "v1": float(speed), "w1_max": w1, "pursuer_radius_m": float(speed) / w1,
            "volume": subcell_volume(res.grid, res.value, int(measures.get("subdivisions", 4))),
            "grid": "x".join(str(k) for k in res.grid.shape) + " (the cases' grid)",
            "boundary_touch": _touch_text(touches), "horizon": float(sc.horizon),
            "solve_s": res.metadata["wall_time_s"], "status": "ok"}
