"""The dissertation's chapter VI scenarios: sets computed, then checked by closed-loop simulation.

* two-cars-fig6.16: convergence over the horizon, the values at the dissertation's starts
  e0 = [3, 0, pi] (capture) and [5, 0, pi] (the dissertation reports escape), simulations from both
  with several strategy pairs, and the agreement of simulations from sampled states;
* two-cars-fig6.17: convergence over the horizon and the domain check;
* hc-whole-plane, Fig. 6.2: time to capture from the dissertation's start and optimal play on the
  tube's value at the current time-to-go;
* hc-limited, dissertation section 6.5.1: the escape start e0 = [0.5, 0] (p0 = [0, 0, 0]) against pure
  pursuit and the optimal pursuer.

Run from the repository root: ``python bench/dissertation_scenarios.py [--quick]``.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from games.presets import DomainClippingWarning, get_preset, solve_preset, subcell_volume  # noqa: E402
from games.simulate import (  # noqa: E402
    MoveAway, OptimalStrategy, PurePursuit, Sinusoidal, Straight, players_for, simulate_from_state, simulate_game)


def _sim_row(label, sim):
    return {"pair": label, "captured": bool(sim.captured),
            "capture_time_s": None if not sim.captured else round(float(sim.capture_time), 3),
            "min_distance_m": round(float(sim.min_distance), 4)}


def two_cars(name, shape, starts, n_samples):
    t0 = time.perf_counter()
    sc = get_preset(name)
    horizon = sc.horizon
    res = solve_preset(name, shape=shape, times=[horizon - 2.0, horizon - 1.0], keep="all", hitting_time=True)
    game, g = sc.dynamics, res.grid
    vols = [subcell_volume(g, v) for v in res.values]
    out = {"preset": name, "shape": list(g.shape), "wall_s": None, "times": list(map(float, res.times)),
           "subcell_volumes": vols, "boundary_touch": res.metadata["boundary_touch"], "starts": []}
    P = OptimalStrategy(game, g, res.value, "pursuer")
    E = OptimalStrategy(game, g, res.value, "evader")
    hit = np.where(np.isfinite(res.hit_time), res.hit_time, np.inf)
    pursuer, evader = players_for(game)
    for e0 in starts:
        row = {"e0": e0, "V": float(g.interpolate(res.value, e0)),
               "hit_time_s": float(g.interpolate(np.where(np.isfinite(hit), hit, 1e9), e0)), "sims": []}
        row["hit_time_s"] = None if row["hit_time_s"] > 1e8 else row["hit_time_s"]
        for label, ps, es in (("optimal vs optimal", P, E), ("pure pursuit vs optimal", PurePursuit(), E),
                              ("optimal vs straight", P, Straight()), ("pure pursuit vs straight", PurePursuit(), Straight()),
                              ("pure pursuit vs move away", PurePursuit(), MoveAway())):
            sim = simulate_game(pursuer, evader, ps, es, [0, 0, 0], e0, game.l, duration=2 * horizon, dt=0.01)
            row["sims"].append(_sim_row(label, sim))
        out["starts"].append(row)
    # agreement from sampled states: well inside (V < -dx, clear of the capture circle) and
    # outside (V > dx, including a band dx < V < 3 dx near the boundary)
    dx = max(g.spacing[:2])
    rng = np.random.default_rng(0)
    pts = rng.uniform(np.array(g.lo) + [0.5, 0.5, 0], np.array(g.hi) - [0.5, 0.5, 0], size=(20000, 3))
    v = g.interpolate(res.value, pts)
    r = np.hypot(pts[:, 0], pts[:, 1])
    groups = {"inside": pts[(v < -dx) & (r > game.l + 2 * dx)][:n_samples],
              "outside_near": pts[(v > dx) & (v < 3 * dx)][:n_samples],
              "outside": pts[v > dx][:n_samples]}
    agree = {}
    for key, states in groups.items():
        if key == "inside":
            ok = [simulate_from_state(game, s, P, E, duration=horizon, dt=0.01).captured for s in states]
            agree[key] = {"samples": len(ok), "captured_by_optimal": int(sum(ok))}
        else:
            a = [not simulate_from_state(game, s, P, E, duration=2 * horizon, dt=0.01).captured for s in states]
            b = [not simulate_from_state(game, s, PurePursuit(), E, duration=2 * horizon, dt=0.01).captured
                 for s in states]
            agree[key] = {"samples": len(a), "escaped_optimal": int(sum(a)), "escaped_pure_pursuit": int(sum(b))}
    out["agreement"] = agree
    out["wall_s"] = time.perf_counter() - t0
    return out


def fig62(shape, half_width):
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DomainClippingWarning)
        res = solve_preset("hc-whole-plane", lo=(-half_width,) * 2, hi=(half_width,) * 2, shape=shape,
                           hitting_time=True, times=list(np.arange(0.1, 12.0, 0.1)), keep="all")
    game, g = get_preset("hc-whole-plane").dynamics, res.grid
    t_cap = float(g.interpolate(res.hit_time, [0.0, -1.0]))
    pursuer, evader = players_for(game)
    p0, e0 = [0.0, 1.0, math.pi / 2], [0.0, 0.0, math.pi / 2]
    out = {"shape": list(shape), "domain": half_width, "time_to_capture_s": t_cap, "sims": []}
    for method in ("gradient", "lookahead"):
        kw = dict(times=res.times, horizon=t_cap + 0.3, method=method)
        P = OptimalStrategy(game, g, res.values, "pursuer", **kw)
        E = OptimalStrategy(game, g, res.values, "evader", **kw)
        for label, ps, es in (("optimal vs optimal", P, E), ("optimal vs straight", P, Straight()),
                              ("optimal vs move away", P, MoveAway()), ("pure pursuit vs optimal", PurePursuit(), E)):
            sim = simulate_game(pursuer, evader, ps, es, p0, e0, game.l, duration=20.0, dt=0.01)
            d = sim.distance
            row = _sim_row(f"{label} ({method})", sim)
            row.update(max_distance_m=round(float(d.max()), 3), at_s=round(float(sim.times[d.argmax()]), 2))
            out["sims"].append(row)
    out["wall_s"] = time.perf_counter() - t0
    return out


def hc_limited_sims(shape, half_width):
    t0 = time.perf_counter()
    res = solve_preset("hc-limited", lo=(-half_width,) * 2, hi=(half_width,) * 2, shape=shape)
    game, g = get_preset("hc-limited").dynamics, res.grid
    pursuer, evader = players_for(game)
    out = {"shape": list(shape), "domain": half_width, "starts": []}
    for s in ([0.0, 0.5], [0.0, 0.3], [0.2, 0.2], [-0.5, -0.5], [1.0, 1.0]):
        row = {"state": s, "V": float(g.interpolate(res.value, s)), "sims": []}
        for method in ("gradient", "lookahead"):
            P = OptimalStrategy(game, g, res.value, "pursuer", method=method)
            E = OptimalStrategy(game, g, res.value, "evader", method=method)
            for label, ps, es in (("optimal vs optimal", P, E), ("pure pursuit vs optimal", PurePursuit(), E),
                                  ("pure pursuit vs sinusoidal", PurePursuit(), Sinusoidal())):
                sim = simulate_from_state(game, s, ps, es, duration=15.0, dt=0.005)
                row["sims"].append(_sim_row(f"{label} ({method})", sim))
        out["starts"].append(row)
    out["wall_s"] = time.perf_counter() - t0
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="coarser grids")
    ap.add_argument("--only", choices=["fig6.16", "fig6.17", "fig6.2", "hc-limited"], action="append")
    ap.add_argument("--json", help="also write the numbers to this file")
    args = ap.parse_args(argv)
    only = set(args.only or ["fig6.16", "fig6.17", "fig6.2", "hc-limited"])
    report = {}
    if "fig6.16" in only:
        report["fig6.16"] = two_cars("two-cars-fig6.16", (41, 33, 32) if args.quick else (101, 81, 64),
                                     [[3.0, 0.0, math.pi], [5.0, 0.0, math.pi]], 10 if args.quick else 40)
    if "fig6.17" in only:
        report["fig6.17"] = two_cars("two-cars-fig6.17", (41, 33, 32) if args.quick else (101, 81, 64),
                                     [[3.0, 0.0, math.pi], [5.0, 0.0, math.pi]], 10 if args.quick else 40)
    if "fig6.2" in only:
        report["fig6.2"] = fig62((121, 121) if args.quick else (201, 201), 10.0)
    if "hc-limited" in only:
        report["hc-limited"] = hc_limited_sims((151, 151) if args.quick else (301, 301), 3.0)
    print(json.dumps(report, indent=1, default=str))
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2, default=str))


if __name__ == "__main__":
    main()
