"""Why the friction atlas' volumes did not reach the kinematic limit: radii, grids, headings.

The previous friction atlas (two cars, Fig. 6.16 setting, pursuer = the (6.6) car, 49x49x24 on
+-6 m, 5 s) levelled off at 73-77 % of its "kinematic limit" (a pursuer that turns at will,
2 pi times the area of a two-state set solved on 161^2 over +-7 m).  Three candidate causes,
each measured here (run from the repository root; the machine is shared, so only the
numbers, not the times, are the point):

``radii``
    The equivalent pursuer's radius against friction: (6.6), the closed-loop ESC sharpest turn
    (:func:`wmr.equivalent.min_turn_radius_esc`, the robot with its 1.24 N m torque bound), the
    torque-bound radius of a steady turn without slip
    (:func:`wmr.equivalent.min_turn_radius_torque`) and ``max((6.6), torque)``.
``grids``
    The same limit measured like with like: solved with the case grid's spacing and measured on
    the case grid (interpolated onto its ``(x, y, psi)`` nodes, :mod:`games.two_cars_limits`)
    against the old figure (2 pi x area on its own 161^2 grid).
``psi``
    Heading resolution: the (6.6) car at a high friction (near-holonomic, ``w1 = v / R`` large)
    and the torque-limited car solved with 24, 48 and 96 headings, next to the holonomic limit on
    the same grid.

    python bench/sweep_atlas_limits.py radii
    python bench/sweep_atlas_limits.py torque     # the torque bound against the closed loop
    python bench/sweep_atlas_limits.py grids
    python bench/sweep_atlas_limits.py psi --speed 1 --friction 3 --headings 24 48 96
"""
from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

FRICTIONS = (0.05, 0.0992, 0.1966, 0.3873, 0.766, 1.516, 3.0)


def radii(args):
    from wmr.equivalent import min_turn_radius_esc, min_turn_radius_formula, min_turn_radius_torque

    print("speed m/s | friction | R (6.6) m | R closed-loop ESC m | R torque m | max((6.6), torque) m | "
          "v/R (6.6) rad/s | v/max rad/s")
    for v in args.speeds:
        rt = min_turn_radius_torque(v)
        for mu in FRICTIONS:
            rf = min_turn_radius_formula(v, mu)
            re = min_turn_radius_esc(v, mu) if not args.no_esc else math.nan
            rm = max(rf, rt)
            print(f"{v:g} | {mu:.3g} | {rf:.3f} | {re:.3f} | {rt:.3f} | {rm:.3f} | {v / rf:.2f} | {v / rm:.2f}")


def torque(args):
    """The closed-form torque bound against the robot's own yaw-rate tracking (wmr.esc, mode
    "track") commanded at 0.9, 1.0, 1.1 and 1.3 times it, measured over 5-8 s."""

    from wmr.esc import run_turn
    from wmr.equivalent import torque_limited_turn_rate

    for v in args.speeds:
        w = torque_limited_turn_rate(v)
        print(f"v = {v:g} m/s: torque-bound yaw rate {w:.3f} rad/s (R = {v / w:.3f} m)")
        for mu in (3.0, 30.0):
            for f in (0.9, 1.0, 1.1, 1.3):
                rec = run_turn(v, mu, 8.0, mode="track", yaw_rate_radps=f * w)
                m = rec.t > 5.0
                om, vv = rec.states[m, 5].mean(), rec.states[m, 3].mean()
                print(f"  friction {mu:g}, command {f:.1f} x: yaw rate {om:.3f} rad/s ({om / w:.3f} x), "
                      f"speed {vv:.3f} m/s")


def _scenario(v, w1, half_width, shape, horizon):
    from games.scenario import get_preset

    sc = get_preset("two-cars-fig6.16")
    return sc.replace(v1=v, w1_max=w1, v2=2.0, R2=2.0, l=0.48, lo=(-half_width, -half_width, 0.0),
                      hi=(half_width, half_width, 2 * math.pi), shape=shape, horizon=horizon)


def grids(args):
    """The old atlas' limit (2 pi area on 161^2 over +-7) against the same limit measured on the
    old case grid (49x49x24 over +-6, 5 s)."""
    from games.two_cars_limits import holonomic_limit

    for v in args.speeds:
        sc = _scenario(v, 1.0, 6.0, (49, 49, 24), 5.0)
        own = holonomic_limit(sc, {"shape": 161, "half_width": 7.0}, {"subdivisions": 4}, v)
        same = holonomic_limit(sc, {}, {"subdivisions": 4}, v)
        print(f"v = {v:g} m/s: 2 pi area on 161^2 +-7 m = {own['volume_2pi_area']:.2f} (touch: "
              f"{own['boundary_touch'] or 'none'}); on the case grid's spacing, measured on the case grid "
              f"49x49x24 = {same['volume']:.2f} (2 pi area {same['volume_2pi_area']:.2f}; touch "
              f"{same['boundary_touch'] or 'none'})")


def psi(args):
    from hjreach.measures import DomainClippingWarning, subcell_volume
    from wmr.equivalent import min_turn_radius_formula, torque_limited_turn_rate

    from games.scenario import solve_scenario
    from games.two_cars_limits import holonomic_limit

    v, mu = args.speed, args.friction
    for label, w1 in (("(6.6)", v / min_turn_radius_formula(v, mu)), ("torque-limited", torque_limited_turn_rate(v))):
        if args.only and args.only != label:
            continue
        for n in args.headings:
            sc = _scenario(v, w1, args.half_width, (args.points, args.points, n), args.horizon)
            t = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DomainClippingWarning)
                res = solve_scenario(sc, warn=False)
            vol = subcell_volume(res.grid, res.value, 4)
            lim = holonomic_limit(sc, {}, {"subdivisions": 4}, v)
            print(f"v = {v:g}, mu = {mu:g}, {label} pursuer w1 = {w1:.2f} rad/s, grid {args.points}^2 x {n} "
                  f"(+-{args.half_width:g} m, {args.horizon:g} s): volume {vol:.2f}; holonomic limit on this grid "
                  f"{lim['volume']:.2f}; ratio {vol / lim['volume']:.3f}; steps {res.metadata['steps']}, "
                  f"{time.perf_counter() - t:.0f} s; touch {res.metadata.get('boundary_touch') or 'none'}",
                  flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("radii")
    a.add_argument("--speeds", type=float, nargs="+", default=[1.0, 2.0, 3.0])
    a.add_argument("--no-esc", action="store_true")
    a.set_defaults(func=radii)
    t = sub.add_parser("torque")
    t.add_argument("--speeds", type=float, nargs="+", default=[1.0, 2.0, 3.0])
    t.set_defaults(func=torque)
    b = sub.add_parser("grids")
    b.add_argument("--speeds", type=float, nargs="+", default=[1.0, 2.0])
    b.set_defaults(func=grids)
    c = sub.add_parser("psi")
    c.add_argument("--speed", type=float, default=1.0)
    c.add_argument("--friction", type=float, default=3.0)
    c.add_argument("--headings", type=int, nargs="+", default=[24, 48, 96])
    c.add_argument("--points", type=int, default=25)
    c.add_argument("--half-width", type=float, default=3.0)
    c.add_argument("--horizon", type=float, default=5.0)
    c.add_argument("--only", choices=["(6.6)", "torque-limited"])
    c.set_defaults(func=psi)
    args = ap.parse_args(argv)
    from hjreach.runtime import configure_threads

    configure_threads()
    args.func(args)


if __name__ == "__main__":
    main()
