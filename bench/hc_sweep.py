"""Homicidal Chauffeur: bounded vs unbounded capture regions on both sides of (6.2), and the
converged ``hc-limited`` capture region at two resolutions against Isaacs' barrier.

Sweep: for g = v2/v1 in {0.4, ..., 0.9} and l/R at half and twice the threshold of (6.2)
(v1 = 1 m/s, l = 0.25 m), the tube on [-2, 2]^2 is compared at two horizons; a region that
stops growing without touching the domain is bounded.  hc-limited: area (sub-cell and node
count) and reach ahead of the pursuer on [-0.6, 0.6]^2, against the region enclosed by the
barrier curves integrated from the ends of the usable part.

Run from the repository root::

    python bench/hc_sweep.py                 # full sweep (161^2) and hc-limited at 241^2, 481^2
    python bench/hc_sweep.py --quick         # 81^2 sweep, hc-limited at 121^2, 241^2
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from games.homicidal_chauffeur import isaacs_capture_region, polygon_area, whole_plane_threshold  # noqa: E402
from games.presets import format_hc_sweep, hc_sweep, reach_along, solve_preset, subcell_volume  # noqa: E402

G_VALUES = (0.4, 0.5, 0.6, 0.7, 0.8, 0.9)
FACTORS = (0.5, 2.0)


def hc_limited(n: int, half_width: float = 0.6, horizon: float = 1.2) -> dict:
    """The converged hc-limited region on an n x n grid: area, reach, convergence, barrier fit."""
    t0 = time.perf_counter()
    res = solve_preset("hc-limited", lo=(-half_width, -half_width), hi=(half_width, half_width),
                       shape=(n, n), horizon=horizon, hitting_time=True)
    g, V = res.grid, res.value
    poly = isaacs_capture_region(2.0, 1.5, 1.3, 0.24)
    return {"n": n, "dx": g.spacing[0], "wall_s": time.perf_counter() - t0,
            "subcell_area": subcell_volume(g, V), "node_area": res.volume(),
            "nodes_joined_last_quarter": int(np.count_nonzero((res.hit_time > 0.75 * horizon) & (V <= 0))),
            "reach_ahead": reach_along(g, V, (0.0, 1.0)), "reach_side": reach_along(g, V, (1.0, 0.0)),
            "reach_behind": reach_along(g, V, (0.0, -1.0)),
            "barrier_area": polygon_area(poly), "barrier_reach": float(poly[:, 1].max()),
            "max_abs_V_on_barrier": float(np.max(np.abs(g.interpolate(V, poly)))),
            "boundary_touch": res.metadata["boundary_touch"]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="coarser grids")
    ap.add_argument("--json", help="also write the numbers to this file")
    args = ap.parse_args(argv)
    pairs = [(g, f * whole_plane_threshold(g)) for g in G_VALUES for f in FACTORS]
    t0 = time.perf_counter()
    rows = hc_sweep(pairs, shape=81 if args.quick else 161,
                    progress=lambda r: print(f"  g={r['g']:.2f} l/R={r['l_over_R']:.4f}: {r['verdict']} "
                                             f"({time.perf_counter() - t0:.0f} s)", flush=True))
    print(f"sweep: {len(rows)} pairs in {time.perf_counter() - t0:.0f} s, v1 = 1 m/s, l = 0.25 m, "
          f"domain [-2, 2]^2, areas at 3 s and 6 s")
    print(format_hc_sweep(rows))
    print(f"agreement with (6.2): {sum(r['agrees'] for r in rows)} of {len(rows)}")
    limited = [hc_limited(n) for n in ((121, 241) if args.quick else (241, 481))]
    for r in limited:
        print(f"hc-limited {r['n']}^2 (dx {r['dx']:.4f} m): area {r['subcell_area']:.5f} m^2 (node count "
              f"{r['node_area']:.5f}), reach ahead {r['reach_ahead']:.4f} m, side {r['reach_side']:.4f} m, "
              f"behind {r['reach_behind']:.4f} m, nodes joined in the last quarter {r['nodes_joined_last_quarter']}; "
              f"barrier: area {r['barrier_area']:.5f}, reach {r['barrier_reach']:.4f}; max |V| on the barrier "
              f"{r['max_abs_V_on_barrier']:.2e}; touch {r['boundary_touch'] or 'none'}; {r['wall_s']:.0f} s")
    if args.json:
        Path(args.json).write_text(json.dumps({"sweep": rows, "hc_limited": limited}, indent=2, default=str))


if __name__ == "__main__":
    main()
