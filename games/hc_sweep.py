"""Bounded or unbounded? The Homicidal Chauffeur's capture region over parameter pairs.

:func:`hc_sweep` solves the game for pairs ``(g, l/R)`` and calls the region bounded when
its area stops growing without touching the domain edge; criterion (6.2) and Isaacs'
barrier (:func:`games.homicidal_chauffeur.isaacs_capture_region`) are the predictions it is
compared with.  :func:`format_hc_sweep` prints the rows.
"""
from __future__ import annotations

import numpy as np

from hjreach.errors import InputError
from hjreach.measures import reach_along

from .homicidal_chauffeur import HomicidalChauffeur, capture_margin, isaacs_capture_region, polygon_area
from .scenario import Scenario, solve_scenario

__all__ = ["hc_sweep", "format_hc_sweep"]


def hc_sweep(pairs, *, v1: float = 1.0, l: float = 0.25, half_width: float = 2.0, shape: int = 161,
             horizons=(3.0, 6.0), scheme: str = "weno5", time_integrator: str = "rk3",
             growth_tol: float = 0.02, progress=None) -> list:
    """Tell bounded from unbounded Homicidal Chauffeur capture regions over parameter pairs.

    For each ``(g, l/R)`` the tube is computed on ``[-half_width, half_width]^2`` with
    ``v1``, ``v2 = g v1``, capture radius ``l`` and ``R = l / (l/R)``, and its area is taken
    at the two ``horizons``.  The region is called *bounded* when it grew by less than
    ``growth_tol`` (relative) between them without touching the domain edge, *unbounded*
    otherwise.  Criterion (6.2) and Isaacs' barrier (:func:`isaacs_capture_region`) give the
    predictions to compare with.

    Parameters
    ----------
    pairs : iterable of (float, float)
        ``(g, l/R)`` with ``0 < g < 1``, ``l/R > 0``.
    v1, l : float
        Pursuer speed (m/s) and capture radius (m) shared by all pairs.
    half_width : float
        Half side of the square domain (m).
    shape : int
        Points per axis.
    horizons : (float, float)
        The two time-to-go values (s) compared, increasing.
    scheme, time_integrator : str
    growth_tol : float
        Relative area growth below which the region counts as converged.
    progress : callable(row), optional
        Called with each finished row.

    Returns
    -------
    list of dict
        Per pair: ``g``, ``l_over_R``, ``R``, ``margin`` (``l/R`` minus the (6.2) threshold),
        ``criterion`` ("whole plane" or "limited"), ``area_t1``, ``area_t2``, ``growth``,
        ``touches``, ``verdict`` ("unbounded" or "bounded"), ``agrees`` (verdict matches
        (6.2)), ``barrier_area`` and ``barrier_reach`` (None where the barrier does not
        close), ``reach`` (how far ahead of the pursuer, along ``+y``, the computed region
        reaches; ``nan`` if it leaves the domain).
    """
    t1, t2 = (float(t) for t in horizons)
    if not 0 < t1 < t2:
        raise InputError(f"horizons must be two increasing times > 0, got {horizons!r}")
    rows = []
    for g, l_over_R in pairs:
        margin = capture_margin(g, l_over_R)
        R = l / l_over_R
        sc = Scenario("hc-sweep", HomicidalChauffeur.name, dict(v1=v1, v2=g * v1, R=R, l=l),
                      lo=(-half_width, -half_width), hi=(half_width, half_width), shape=shape,
                      periodic=(False, False), horizon=t2, scheme=scheme, time_integrator=time_integrator)
        res = solve_scenario(sc, hitting_time=True, warn=False)
        cell = res.grid.cell_volume
        # nodes reached by t1 are those with hitting time <= t1
        a1 = float(np.count_nonzero(res.hit_time <= t1)) * cell
        a2 = float(np.count_nonzero(res.value <= 0)) * cell
        growth = a2 / a1 - 1.0
        touches = bool(res.metadata["boundary_touch"])
        verdict = "unbounded" if (touches or growth > growth_tol) else "bounded"
        poly = isaacs_capture_region(v1, g * v1, R, l)
        row = dict(g=float(g), l_over_R=float(l_over_R), R=R, margin=margin,
                   criterion="whole plane" if margin > 0 else "limited",
                   area_t1=a1, area_t2=a2, growth=growth, touches=touches, verdict=verdict,
                   agrees=(verdict == "unbounded") == (margin > 0),
                   barrier_area=None if poly is None else polygon_area(poly),
                   barrier_reach=None if poly is None else float(poly[:, 1].max()),
                   reach=reach_along(res.grid, res.value, (0.0, 1.0)))
        rows.append(row)
        if progress is not None:
            progress(row)
    return rows


def format_hc_sweep(rows) -> str:
    """The rows of :func:`hc_sweep` as a plain-text table."""
    head = (f"{'g':>5} {'l/R':>7} {'margin':>8} {'(6.2) says':>11} {'A(t1)':>8} {'A(t2)':>8} "
            f"{'growth':>7} {'edge':>5} {'computed':>9} {'agree':>5} {'barrier A':>9} {'reach':>6} {'b.reach':>7}")
    lines = [head, "-" * len(head)]
    for r in rows:
        ba = "-" if r["barrier_area"] is None else f"{r['barrier_area']:.4f}"
        br = "-" if r["barrier_reach"] is None else f"{r['barrier_reach']:.3f}"
        lines.append(f"{r['g']:5.2f} {r['l_over_R']:7.4f} {r['margin']:+8.4f} {r['criterion']:>11} "
                     f"{r['area_t1']:8.4f} {r['area_t2']:8.4f} {100 * r['growth']:6.1f}% "
                     f"{'yes' if r['touches'] else 'no':>5} {r['verdict']:>9} {'yes' if r['agrees'] else 'NO':>5} "
                     f"{ba:>9} {r['reach']:6.3f} {br:>7}".replace("   nan", "     -"))
    return "\n".join(lines)
