"""The 6-D two-pursuers game (:mod:`games.two_pursuers`): time, ns per point-stage, memory.

Run from the repository root::

    python -m bench.six_d --n 13,15            # N^6 nodes each, float32, WENO5 + RK3
    python -m bench.six_d --n 25 --horizon 1   # the 25^6 = 244 M node goal (long)
    python -m bench.six_d --fit 24             # the largest N^6 whose solve fits in 24 GiB
    python -m bench.six_d --compare 11         # hjreach and hj_reachability on 11^6, same process

Each N runs in a child process (so its peak resident memory, ``ru_maxrss``, is its own):
compile first on a 7^6 grid, then one solve.  Reported: steps, wall time of the solve
(compile excluded), ns per grid point per RK stage, peak RSS, and the arrays of the grid's
size that peak stands for.  ``--fit`` only does arithmetic: the bytes per node a float32
solve holds (measured at the largest N run, or 26 by default: the float64 target the game
builds, its float32 internal copy, two RK buffers and the output copy) into the budget.
``--compare N`` solves the same problem (float32 storage, WENO5, TVD-RK3, global
Lax-Friedrichs, CFL 0.75, the same grid and target) with hjreach and with hj_reachability
(:func:`hj_dynamics`, the game written for it) in one process, compile timed apart, and
reports the time ratio and the share of nodes where the two sets agree in sign (all nodes,
and those more than one cell from hjreach's zero level, :func:`hjreach.measures.near_front`);
run it under ``/usr/bin/time -v`` for the peak resident memory of both solves together.
Writes ``bench/out/six_d-<time>.json``.  CI never runs this.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
OUT = ROOT / "bench" / "out"


def child(n, horizon, band):
    from hjreach.runtime import configure_threads

    configure_threads()
    import hjreach
    from games.two_pursuers import DOMAIN, TwoPursuers

    lo, hi, per = DOMAIN
    game = TwoPursuers()
    settings = hjreach.SolverSettings(dtype="float32", narrow_band=band)
    small = hjreach.Grid(lo, hi, (7,) * 6, per)
    hjreach.solve(small, game, game.target(small), 0.01, settings=settings)  # compile / load
    g = hjreach.Grid(lo, hi, (n,) * 6, per)
    g.check_memory("float32")
    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    r = hjreach.solve(g, game, game.target(g), horizon, settings=settings)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    m = r.metadata
    out = {"n": n, "nodes": g.size, "horizon": horizon, "steps": m["steps"], "wall_s": m["wall_time_s"],
           "compile_s": m["compile_time_s"], "ns_per_point_stage": m["wall_time_s"] / (g.size * 3 * m["steps"]) * 1e9,
           "peak_rss_bytes": peak, "rss_before_bytes": base,
           "grid_arrays_at_peak_float32": (peak - base) / (4 * g.size) if peak > base else None,
           "volume_nodes": int((r.value <= 0).sum()), "narrow_band": m.get("narrow_band")}
    print(json.dumps(out))


def hj_dynamics(v1=5.0, v2=5.0, w1_max=1.0, w2_max=1.0):
    """The two-pursuers game for hj_reachability: the evader (its control, maximising) turns
    at ``|w2| <= w2_max``; the pursuers (the disturbance, minimising) at ``|w1| <= w1_max``."""
    import hj_reachability as hj
    import jax.numpy as jnp

    class _TwoPursuers(hj.ControlAndDisturbanceAffineDynamics):
        def __init__(self):
            super().__init__("max", "min", hj.sets.Box(jnp.array([-w2_max]), jnp.array([w2_max])),
                             hj.sets.Box(jnp.array([-w1_max, -w1_max]), jnp.array([w1_max, w1_max])))

        def open_loop_dynamics(self, state, time):
            return jnp.array([-v2 + v1 * jnp.cos(state[2]), v1 * jnp.sin(state[2]), 0.0,
                              -v2 + v1 * jnp.cos(state[5]), v1 * jnp.sin(state[5]), 0.0])

        def control_jacobian(self, state, time):
            return jnp.array([[state[1]], [-state[0]], [-1.0], [state[4]], [-state[3]], [-1.0]])

        def disturbance_jacobian(self, state, time):
            return jnp.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 1.0]])

    return _TwoPursuers()


def compare(n, horizon):
    """hjreach and hj_reachability on n^6 nodes, one process (module docstring)."""
    import hj_reachability as hj
    import jax.numpy as jnp
    import numpy as np
    from hj_reachability import time_integration
    from hj_reachability.finite_differences import upwind_first

    import hjreach
    from games.two_pursuers import DOMAIN, TwoPursuers

    lo, hi, per = DOMAIN
    game = TwoPursuers()
    g = hjreach.Grid(lo, hi, (n,) * 6, per)
    target = game.target(g)
    settings = hjreach.SolverSettings(dtype="float32", cfl=0.75)
    small = hjreach.Grid(lo, hi, (7,) * 6, per)
    hjreach.solve(small, game, game.target(small), 0.01, settings=settings)  # compile / load
    t0 = time.perf_counter()
    mine = hjreach.solve(g, game, target, horizon, settings=settings)
    mine_total = time.perf_counter() - t0
    m = mine.metadata
    rss_after_hjreach = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024

    hgrid = hj.Grid.from_lattice_parameters_and_boundary_conditions(
        hj.sets.Box(np.array(lo), np.array(hi)), (n,) * 6, periodic_dims=(2, 5))
    assert np.allclose(np.asarray(hgrid.coordinate_vectors[0]), g.axes[0])
    assert np.allclose(np.asarray(hgrid.coordinate_vectors[2]), g.axes[2])
    dyn = hj_dynamics()
    hs = hj.SolverSettings(upwind_scheme=upwind_first.WENO5,
                           artificial_dissipation_scheme=hj.artificial_dissipation.global_lax_friedrichs,
                           hamiltonian_postprocessor=hj.solver.backwards_reachable_tube,
                           time_integrator=time_integration.third_order_total_variation_diminishing_runge_kutta,
                           CFL_number=0.75)
    values = jnp.asarray(target, dtype=jnp.float32)
    t0 = time.perf_counter()
    compiled = hj.solver.step.lower(hs, dyn, hgrid, 0.0, values, -horizon, progress_bar=False).compile()
    hj_compile = time.perf_counter() - t0
    t0 = time.perf_counter()
    out = compiled(hs, hgrid, 0.0, values, -horizon)
    out.block_until_ready()
    hj_s = time.perf_counter() - t0
    theirs = np.asarray(out)
    alpha = hj.utils.multivmap(lambda x: dyn.partial_max_magnitudes(x, 0.0, 0.0, None), np.arange(6))(hgrid.states)
    bound = float(np.max(np.sum(np.asarray(alpha, dtype=np.float64) / np.array(hgrid.spacings, dtype=np.float64),
                                axis=-1)))
    hj_steps = int(np.ceil(horizon / (0.75 / bound) - 1e-9))
    agree = float(np.mean((mine.value <= 0) == (theirs <= 0)))
    from hjreach.measures import near_front

    far = ~near_front(mine.value, g.periodic)
    agree_far = float(np.mean((mine.value[far] <= 0) == (theirs[far] <= 0)))
    row = {"n": n, "nodes": g.size, "horizon": horizon,
           "hjreach": {"steps": m["steps"], "solve_s": m["wall_time_s"], "compile_s": m["compile_time_s"],
                       "solve_call_s": mine_total,
                       "ns_per_point_stage": m["wall_time_s"] / (g.size * 3 * m["steps"]) * 1e9},
           "hj_reachability": {"steps": hj_steps, "solve_s": hj_s, "compile_s": hj_compile,
                               "ns_per_point_stage": hj_s / (g.size * 3 * hj_steps) * 1e9},
           "time_ratio_hj_over_hjreach": hj_s / m["wall_time_s"],
           "peak_rss_bytes": {"after_hjreach": rss_after_hjreach,
                              "end": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024},
           "sign_agreement": agree, "sign_agreement_far": agree_far, "nodes_far": int(far.sum()),
           "volume_nodes": [int((mine.value <= 0).sum()), int((theirs <= 0).sum())]}
    print(json.dumps(row))
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", default="13", help="comma list of points per axis")
    ap.add_argument("--horizon", type=float, default=None, help="default: the game's benchmark horizon (1 s)")
    ap.add_argument("--narrow-band", type=int, default=None)
    ap.add_argument("--fit", type=float, default=None, help="memory budget in GiB for the largest-grid estimate")
    ap.add_argument("--compare", type=int, default=None, help="N: hjreach vs hj_reachability on N^6 nodes")
    ap.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.compare:
        from hjreach.runtime import configure_threads

        configure_threads()
        from games.two_pursuers import HORIZON

        row = compare(args.compare, args.horizon or HORIZON)
        OUT.mkdir(parents=True, exist_ok=True)
        path = OUT / f"six_d-compare-{time.strftime('%Y%m%d-%H%M%S')}.json"
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps({"load": os.getloadavg(), "compare": row,
                                   "note": "machine shared with other processes"}, indent=2))
        os.replace(tmp, path)
        print(f"hjreach {row['hjreach']['solve_s']:.1f} s, hj_reachability {row['hj_reachability']['solve_s']:.1f} s: "
              f"{row['time_ratio_hj_over_hjreach']:.2f}x; sign agreement {100 * row['sign_agreement']:.4f} % "
              f"(> 1 cell from hjreach's front {100 * row['sign_agreement_far']:.4f} %)")
        return 0
    if args.child:
        n, horizon, band = args.child
        child(int(n), float(horizon), None if band == "none" else int(band))
        return 0
    from games.two_pursuers import HORIZON

    horizon = args.horizon or HORIZON
    rows = []
    for n in [int(x) for x in args.n.split(",") if x]:
        cmd = [sys.executable, "-m", "bench.six_d", "--child", str(n), str(horizon),
               "none" if args.narrow_band is None else str(args.narrow_band)]
        p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        if p.returncode:
            print(p.stderr[-2000:], file=sys.stderr)
            continue
        row = json.loads(p.stdout.strip().splitlines()[-1])
        rows.append(row)
        print(f"6-D {n}^6 = {row['nodes']:,} nodes: {row['steps']} steps, {row['wall_s']:.1f} s, "
              f"{row['ns_per_point_stage']:.1f} ns/point-stage, peak RSS {row['peak_rss_bytes'] / 2**30:.2f} GiB",
              flush=True)
    report = {"load": os.getloadavg(), "rows": rows,
              "note": "machine shared with other processes; absolute times are noisy"}
    if args.fit:
        per_node = 26.0
        if rows and rows[-1]["peak_rss_bytes"] > rows[-1]["rss_before_bytes"]:
            per_node = (rows[-1]["peak_rss_bytes"] - rows[-1]["rss_before_bytes"]) / rows[-1]["nodes"]
        budget = args.fit * 2**30
        n = 1
        while (n + 1) ** 6 * per_node <= budget:
            n += 1
        report["fit"] = {"budget_gib": args.fit, "bytes_per_node": per_node, "largest_n": n, "nodes": n ** 6}
        print(f"largest N^6 in {args.fit:g} GiB at {per_node:.1f} bytes/node: N = {n} ({n ** 6:,} nodes)")
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / f"six_d-{time.strftime('%Y%m%d-%H%M%S')}.json"
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(report, indent=2))
    os.replace(tmp, path)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
