"""Air3D (ToolboxLS's air3D, the ``air3d`` preset) under grid refinement, and its checks.

For 51 -> 75 -> 101 points along x (the other axes scaled with ToolboxLS's 51 x 40 x 50
proportions), WENO5 + TVD-RK3, tube to 2.8 s: the set's volume as a node count and as the
sub-cell volume of the multilinear interpolant, the Richardson-extrapolated limit, the
mirror-symmetry error ``max |V(x, y, psi) - V(x, -y, -psi)|``, and at the coarsest grid
the agreement with the same game solved in the pursuer's frame (``two-cars-fig6.3``).

Run from the repository root::

    python bench/air3d_refinement.py            # 51, 75, 101 (several minutes on 2 cores)
    python bench/air3d_refinement.py 31 41 51   # quicker
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from games.presets import solve_preset, subcell_volume  # noqa: E402
from games import two_cars  # noqa: E402


def air3d_shape(n: int) -> tuple:
    """ToolboxLS's 51 x 40 x 50 Air3D grid scaled to ``n`` points along x."""
    return (n, round(1 + 39 * (n - 1) / 50), round(50 * (n - 1) / 50))


def extrapolate(ns, vols):
    """Limit and order of ``V(h) = V0 + C h^p`` through three (n, V) pairs, h = 1 / (n - 1).

    Returns ``(V0, p)``, or ``(nan, nan)`` when the changes do not shrink monotonically.
    """
    h = 1.0 / (np.asarray(ns, dtype=float) - 1.0)
    v = np.asarray(vols, dtype=float)
    ratio = (v[1] - v[0]) / (v[2] - v[1])
    if not ratio > 1.0:
        return float("nan"), float("nan")
    f = lambda p: (h[0] ** p - h[1] ** p) / (h[1] ** p - h[2] ** p) - ratio  # noqa: E731
    try:
        p = brentq(f, 0.05, 12.0)
    except ValueError:
        return float("nan"), float("nan")
    c = (v[1] - v[0]) / (h[1] ** p - h[0] ** p)
    return float(v[2] - c * h[2] ** p), float(p)


def mirror_error(value) -> float:
    """``max |V(x, y, psi) - V(x, -y, -psi)|`` on a y-symmetric grid with periodic psi."""
    return float(np.max(np.abs(value - np.roll(value[:, ::-1, ::-1], 1, axis=2))))


def frame_agreement(pursuer, evader) -> dict:
    """Sign agreement of a pursuer-frame result mapped into an evader-frame result, on all
    mapped nodes and on those more than one cell from the zero level."""
    one_cell = max(pursuer.grid.spacing[:2])
    return {label: {k: r[k] for k in ("cells", "agree")}
            for label, r in (("all", two_cars.frame_agreement(pursuer, evader)),
                             ("away_1dx", two_cars.frame_agreement(pursuer, evader, one_cell)))}


def _mesh_volume(res) -> float:
    """Volume enclosed by the zero isosurface (marching cubes, closed and capped), or nan."""
    try:
        from hjreach.mesh import isosurface
    except ImportError:
        return float("nan")
    return float(isosurface(res).volume)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sizes", nargs="*", type=int, default=[51, 75, 101], help="points along x (three)")
    ap.add_argument("--json", help="also write the numbers to this file")
    ap.add_argument("--save-dir", help="also save each result as air3d_N.npz in this folder")
    args = ap.parse_args(argv)
    rows = []
    first = None
    for n in args.sizes:
        t0 = time.perf_counter()
        res = solve_preset("air3d", shape=air3d_shape(n))
        first = first or res
        wall = time.perf_counter() - t0
        if args.save_dir:
            res.save(Path(args.save_dir) / f"air3d_{n}.npz")
        rows.append({"n": n, "shape": air3d_shape(n), "steps": res.metadata["steps"],
                     "wall_s": wall, "node_volume": res.volume(),
                     "subcell_volume": subcell_volume(res.grid, res.value),
                     "subcell_volume_16": subcell_volume(res.grid, res.value, 16),
                     "mesh_volume": _mesh_volume(res),
                     "mirror_error": mirror_error(res.value), "max_abs_V": float(np.abs(res.value).max()),
                     "boundary_touch": res.metadata["boundary_touch"]})
        r = rows[-1]
        print(f"n={n:4d} {str(r['shape']):>15} steps {r['steps']:5d} {r['wall_s']:7.1f} s  "
              f"node volume {r['node_volume']:9.3f}  sub-cell volume {r['subcell_volume']:9.3f} "
              f"(16/cell: {r['subcell_volume_16']:9.3f})  mesh volume {r['mesh_volume']:9.3f}  "
              f"mirror error {r['mirror_error']:.2e}  touch {r['boundary_touch'] or 'none'}", flush=True)
    summary = {"rows": rows}
    if len(rows) == 3:
        for key in ("node_volume", "subcell_volume", "subcell_volume_16", "mesh_volume"):
            v = [r[key] for r in rows]
            limit, order = extrapolate(args.sizes, v)
            summary[key] = {"changes": [v[1] - v[0], v[2] - v[1]], "limit": limit, "order": order}
            print(f"{key}: changes {v[1] - v[0]:+.3f}, {v[2] - v[1]:+.3f}; extrapolated limit {limit:.3f} "
                  f"(observed order {order:.2f})")
    n0 = args.sizes[0]
    shape_p = (n0, round(1 + 55 * (n0 - 1) / 50), round(50 * (n0 - 1) / 50))
    pursuer = solve_preset("two-cars-fig6.3", shape=shape_p)
    agree = frame_agreement(pursuer, first)
    summary["frames"] = {"pursuer_shape": shape_p, **agree,
                         "pursuer_subcell_volume": subcell_volume(pursuer.grid, pursuer.value),
                         "boundary_touch": pursuer.metadata["boundary_touch"]}
    print(f"frames at n={n0}: pursuer-frame grid {shape_p}, sign agreement {100 * agree['all']['agree']:.3f} % of "
          f"{agree['all']['cells']} cells, {100 * agree['away_1dx']['agree']:.3f} % of {agree['away_1dx']['cells']} "
          f"cells more than one cell from the zero level; pursuer-frame sub-cell volume "
          f"{summary['frames']['pursuer_subcell_volume']:.3f}")
    if args.json:
        Path(args.json).write_text(json.dumps(summary, indent=2, default=str))


if __name__ == "__main__":
    main()
