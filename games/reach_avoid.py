"""Reach-avoid results in validation and simulation: the obstacle along a simulated run.

A result solved with obstacles (scenario ``[[obstacles]]`` or ``hjreach solve --obstacle``)
claims: from inside the set the pursuer can force capture *without the game state entering
an obstacle first*.  A simulated run therefore counts as a capture only when the capture
comes before the state's first entry into an obstacle (a "legal" capture); a capture after
the state crossed an obstacle is no capture.  The obstacle specs travel in the result's
metadata (``metadata["scenario"]["obstacles"]``) and are rebuilt on the result's grid with
:mod:`hjreach.shapes`; a moving obstacle is read at the time-to-go ``T - t`` (at ``T``
beyond the horizon, as the players' feedback).
"""
from __future__ import annotations

import math

import numpy as np

from hjreach import shapes as _shapes
from hjreach.moving import TimeVarying

__all__ = ["result_obstacle", "result_custom_target", "first_obstacle_entry"]


def _scenario(result):
    meta = result.metadata if isinstance(result.metadata, dict) else {}
    sc = meta.get("scenario")
    return sc if isinstance(sc, dict) else {}


def result_custom_target(result):
    """The result's custom target spec (a scenario's ``[target]``), or None."""
    return _scenario(result).get("target")


def result_obstacle(result, state_names=None):
    """The result's obstacle (array or :class:`~hjreach.moving.TimeVarying`), or None."""
    obstacles = _scenario(result).get("obstacles") or []
    if not obstacles:
        return None
    meta = result.metadata if isinstance(result.metadata, dict) else {}
    names = state_names or meta.get("state_names")
    horizon = float(meta.get("horizon", np.asarray(result.times).ravel()[-1]))
    spec = obstacles[0] if len(obstacles) == 1 else {"type": "union", "sets": list(obstacles)}
    return _shapes.build_set(spec, result.grid, state_names=names, horizon=horizon, where="obstacles")


def first_obstacle_entry(obstacle, grid, states, times, horizon) -> float:
    """First time (s) at which ``states`` (game coordinates, one row per sample time) lie in
    ``obstacle`` (value < 0); ``inf`` if never.  Samples off the grid count as outside."""
    states = np.asarray(states, dtype=np.float64).reshape(len(times), -1)
    inside = np.ones(len(states), dtype=bool)
    for k in range(grid.ndim):
        if not grid.periodic[k]:
            inside &= (states[:, k] >= grid.lo[k]) & (states[:, k] <= grid.hi[k])
    if not np.any(inside):
        return math.inf
    idx = np.flatnonzero(inside)
    if isinstance(obstacle, TimeVarying):
        vals = np.array([float(grid.interpolate(obstacle.at(horizon - t if t <= horizon else horizon), s))
                         for s, t in zip(states[idx], np.asarray(times)[idx])])
    else:
        vals = np.asarray(grid.interpolate(np.asarray(obstacle, dtype=np.float64), states[idx])).ravel()
    hit = np.flatnonzero(vals < 0.0)
    return float(np.asarray(times)[idx[hit[0]]]) if hit.size else math.inf
