"""Time per step of a 3-D solve at 101^3, with compile and cache-load times apart.

Run from the repository root::

    python -m bench.step_time                 # air3d, 101^3, WENO5 + RK3, horizon 0.3 s
    python -m bench.step_time --n 51 --integrator rk2 --dtype float32

Three measurements:

1. cold compile: a child process with empty numba and hjreach cache folders (as on a
   fresh install) solves a 9^3 problem and reports ``compile_time_s``;
2. cache load: a second child process with the same folders does the same; numba loads
   every kernel from the cache it wrote;
3. in this process: one solve at ``n^3`` to the horizon, reporting steps, time per step
   and nanoseconds per grid point per RK stage (compile excluded).

Prints a summary and writes ``bench/out/step_time-<time>.json``.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

OUT = ROOT / "bench" / "out"


def _solve(n, integrator, dtype, horizon):
    import hjreach
    from games.presets import get_preset

    grid, dyn, target, _ = get_preset("air3d").replace(shape=(n, n, n)).build()
    settings = hjreach.SolverSettings(scheme="weno5", time_integrator=integrator, dtype=dtype)
    t0 = time.perf_counter()
    res = hjreach.solve(grid, dyn, target, horizon, settings=settings)
    total = time.perf_counter() - t0
    md = res.metadata
    stages = {"rk1": 1, "rk2": 2, "rk3": 3}[integrator]
    return {"n": n, "integrator": integrator, "dtype": dtype, "horizon": horizon, "steps": md["steps"],
            "compile_s": md["compile_time_s"], "loop_s": md["wall_time_s"], "call_s": total,
            "s_per_step": md["wall_time_s"] / md["steps"],
            "ns_per_point_stage": md["wall_time_s"] / (md["steps"] * stages * grid.size) * 1e9}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=101)
    ap.add_argument("--integrator", default="rk3", choices=("rk1", "rk2", "rk3"))
    ap.add_argument("--dtype", default="float64", choices=("float64", "float32"))
    ap.add_argument("--horizon", type=float, default=0.3)
    ap.add_argument("--child", nargs=4, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        n, integ, dtype, horizon = args.child
        print("@@JSON@@" + json.dumps(_solve(int(n), integ, dtype, float(horizon))))
        return 0

    report = {"load_start": [round(x, 2) for x in os.getloadavg()]}
    with tempfile.TemporaryDirectory(prefix="hjreach-bench-cache-") as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache, "HJREACH_CACHE_DIR": cache}
        for key in ("cold", "cached"):
            t0 = time.perf_counter()
            out = subprocess.run([sys.executable, "-m", "bench.step_time", "--child", "9", args.integrator, args.dtype,
                                  "0.05"], cwd=ROOT, env=env, capture_output=True, text=True, check=True)
            rec = json.loads(out.stdout.split("@@JSON@@")[1])
            rec["process_s"] = time.perf_counter() - t0
            report[key] = rec
            print(f"{key:>6} process: compile_time_s {rec['compile_s']:.2f} s (whole process {rec['process_s']:.1f} s)",
                  flush=True)
    import hjreach  # noqa: F401

    _solve(9, args.integrator, args.dtype, 0.05)  # compile in this process (warm cache: a load)
    rec = _solve(args.n, args.integrator, args.dtype, args.horizon)
    report["solve"] = rec
    report["load_end"] = [round(x, 2) for x in os.getloadavg()]
    print(f"air3d {args.n}^3 WENO5+{args.integrator.upper()} {args.dtype}, horizon {args.horizon}: {rec['steps']} steps, "
          f"{rec['s_per_step'] * 1e3:.1f} ms per step, {rec['ns_per_point_stage']:.1f} ns per grid point per RK stage "
          f"(load {report['load_start']} -> {report['load_end']})")
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / f"step_time-{time.strftime('%Y%m%d-%H%M%S')}.json"
    path.write_text(json.dumps(report, indent=1))
    print(f"JSON: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
