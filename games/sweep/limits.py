"""The kinematic limit of the two-cars game as friction grows: a pursuer that turns at will.

The equivalent kinematic pursuer of the dissertation's (6.6) has turning radius
``R = M v sqrt(v^2 + eta_opt^2) / max F3``; ``max F3`` grows in proportion to the friction
coefficient, so ``R -> 0`` and the turn-rate bound ``v / R -> infinity`` as friction grows.  In
that limit the pursuer moves at speed ``v1`` in any direction it likes (simple motion) while
the evader is still a car (speed ``v2``, turn bound ``w2_max``).  The game then needs only two
states: the pursuer's position ``q`` relative to the evader in the evader's frame,

    qdot_x = v1 a_x - v2 + w2 u q_y,      qdot_y = v1 a_y - w2 u q_x,

with ``|a| <= 1`` (the pursuer, minimising) and ``|u| <= 1`` (the evader, maximising), capture
at ``|q| <= l``.  For each relative heading ``psi`` the pursuer-frame slice ``(x, y)`` of the
three-state two-cars set is this set rotated (and reflected through the origin), so the
three-state tube's volume in the limit is ``2 pi`` times this tube's area: the value the
friction atlas' volumes tend to.  With ``v1 > v2`` the limit tube grows without bound (the
pursuer runs everything down): its area then depends on the horizon and the domain, and its row
says it touches the domain edge.

:func:`run_limit` solves it with :class:`hjreach.control_affine.ControlAffineDynamics` (an
implementation independent of :mod:`games.two_cars`) for one pursuer speed.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from hjreach.control_affine import ControlAffineDynamics, ball_inputs, box_inputs

__all__ = ["HolonomicPursuer", "run_limit", "limit_values", "write_limits", "read_limits", "LIMITS_CSV"]

LIMITS_CSV = "limits.csv"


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


def limit_values(spec) -> list:
    """The distinct values of the limit's ``by`` axis (default ``speed_mps``) in the sweep."""
    by = spec.limit.get("by", "speed_mps")
    if spec.combine == "product":
        vals = spec.axes.get(by)
    else:
        vals = [c[by] for c in spec.cases if by in c]
    if not vals:
        pursuer = spec.base.get("pursuer") or {}
        vals = [pursuer.get(by, spec.base["scenario"]["parameters"].get("v1"))]
    return sorted(set(float(v) for v in vals))


def run_limit(base: dict, cfg: dict, speed: float, threads: int = 1) -> dict:
    """Solve the limit game for pursuer speed ``speed`` with the base's evader, capture radius
    and horizon; returns a row (``speed_mps``, ``area``, ``volume = 2 pi area``, ...)."""
    import hjreach

    from hjreach.measures import subcell_volume
    from .task import set_threads

    set_threads(threads)
    sc = base["scenario"]
    p = sc["parameters"]
    v2 = float(p["v2"])
    w2 = float(p["w2_max"]) if "w2_max" in p else v2 / float(p["R2"])
    l = float(p["l"])
    hw = float(cfg.get("half_width", max(abs(sc["lo"][0]), abs(sc["hi"][0]), abs(sc["lo"][1]), abs(sc["hi"][1]))))
    n = int(cfg.get("shape", 201))
    dyn = HolonomicPursuer(float(speed), v2, w2, l)
    grid = hjreach.Grid((-hw, -hw), (hw, hw), (n, n), (False, False))
    T = float(sc["horizon"])
    res = hjreach.solve(grid, dyn, hjreach.targets.ball(grid, (0.0, 0.0), l), T, hitting_time=True,
                        settings=hjreach.SolverSettings(scheme=sc["scheme"], time_integrator=sc["time_integrator"]),
                        metadata={"game": "holonomic-pursuer", "parameters": dyn.parameters()})
    area = subcell_volume(grid, res.value)
    hit = res.hit_time[np.isfinite(res.hit_time)]
    n_end = hit.size
    n_from = int(np.count_nonzero(hit <= 0.75 * T))
    touch = res.boundary_touch()
    return {"speed_mps": float(speed), "v1": float(speed), "v2": v2, "w2_max": w2, "l": l, "area": area,
            "volume": 2.0 * math.pi * area, "growth_last": n_end / n_from - 1.0 if n_from else math.inf,
            "boundary_touch": ";".join(f"axis {a} {s}" for a, s in touch), "horizon": T,
            "shape": f"{n}x{n}", "half_width": hw, "solve_s": res.metadata["wall_time_s"], "status": "ok"}


def write_limits(out_dir, rows):
    from .table import _csv_text, column_order
    from hjreach import atomic_write
    from pathlib import Path

    rows = sorted(rows, key=lambda r: r.get("speed_mps", 0.0))
    text = _csv_text(rows, column_order(rows)).encode()
    return atomic_write(Path(out_dir) / LIMITS_CSV, lambda fh: fh.write(text), suffix=".csv.tmp")


def read_limits(out_dir) -> list:
    import csv
    from pathlib import Path

    from .table import _parse

    path = Path(out_dir) / LIMITS_CSV
    if not path.is_file():
        return []
    with open(path, newline="") as fh:
        return [{k: _parse(v) for k, v in r.items()} for r in csv.DictReader(fh)]
