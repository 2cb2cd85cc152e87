"""Sweep scaling: the same sweep of 16 Homicidal Chauffeur cases on a LocalCluster of 1 and of 2
worker processes (one numba thread each), alternating, medians of the wall times and their ratio.

Each case solves the tube on [-2, 2]^2 at 121^2 to 6 s (a few seconds).  The wall time of a
run includes starting its LocalCluster (and each new worker process loading the kernels from
numba's disk cache); the per-case solve times are reported separately.  A first, untimed run
fills the disk cache.  Run from the repository root::

    python bench/sweep_scaling.py              # 16 cases, 2 rounds
    python bench/sweep_scaling.py --rounds 3 --json scaling.json
"""
from __future__ import annotations

import argparse
import json
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from games.sweep.engine import run_sweep  # noqa: E402
from games.sweep.spec import spec_from_dict  # noqa: E402


def scaling_spec(shape: int = 121, n: int = 4):
    return spec_from_dict({
        "name": "scaling",
        "base": {"game": "homicidal-chauffeur", "parameters": {"v1": 1.0, "v2": 0.5, "R": 1.0, "l": 0.25},
                 "grid": {"lo": [-2.0, -2.0], "hi": [2.0, 2.0], "shape": shape}, "solver": {"horizon": 6.0}},
        "axes": {"g": {"linspace": [0.3, 0.9, n]}, "l_over_R": {"linspace": [0.05, 0.5, n]}},
        "measures": {"boundary": "record", "growth_interval_s": 3.0},
    })


def one(spec, workers):
    out = Path(tempfile.mkdtemp(prefix=f"hjreach-scaling-{workers}-"))
    try:
        t0 = time.perf_counter()
        outcome = run_sweep(spec, out, workers=workers, progress=False, plots=False)
        wall = time.perf_counter() - t0
    finally:
        shutil.rmtree(out, ignore_errors=True)
    assert all(r["status"] == "ok" for r in outcome.rows), [r for r in outcome.rows if r["status"] != "ok"]
    return {"workers": workers, "wall_s": wall, "solve_s_sum": sum(r["solve_s"] for r in outcome.rows),
            "compile_s_sum": sum(r["compile_s"] for r in outcome.rows),
            "volumes": [r["volume"] for r in outcome.rows]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--shape", type=int, default=121)
    ap.add_argument("--json")
    args = ap.parse_args(argv)
    spec = scaling_spec(args.shape)
    print(f"{len(spec.expand())} cases at {args.shape}^2; warm-up run (fills the disk cache) ...", flush=True)
    one(spec, 2)
    runs = []
    for k in range(args.rounds):
        for w in ((1, 2) if k % 2 == 0 else (2, 1)):
            r = one(spec, w)
            runs.append(r)
            print(f"  round {k + 1}: {w} worker(s): wall {r['wall_s']:.1f} s (sum of solves {r['solve_s_sum']:.1f} s, "
                  f"compile {r['compile_s_sum']:.2f} s)", flush=True)
    med = {w: statistics.median(r["wall_s"] for r in runs if r["workers"] == w) for w in (1, 2)}
    same = all(a == b for a, b in zip(runs[0]["volumes"], runs[1]["volumes"]))
    print(f"median wall: 1 worker {med[1]:.1f} s, 2 workers {med[2]:.1f} s, speed-up {med[1] / med[2]:.2f}x; "
          f"identical volumes across runs: {same}")
    if args.json:
        Path(args.json).write_text(json.dumps({"runs": runs, "median_wall_s": med, "speedup": med[1] / med[2]},
                                              indent=2))


if __name__ == "__main__":
    main()
