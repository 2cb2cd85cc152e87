"""The ``hjreach`` command line: thin glue over the library.

Every subcommand parses its options, calls public library functions (the same a Python
user would call) and prints a short report.  A mistake a user can make ends the command
with one line on stderr, ``hjreach: error: ...``, and exit status 2, before any heavy work;
Ctrl-C ends it with status 130 and leaves no partial output file.

Adding a subcommand: write ``_add_<name>(subparsers)`` that creates its parser and sets
``func`` (a function of the parsed namespace returning the exit status), and append it to
:data:`SUBCOMMANDS`.  Raise :class:`UsageError` (or ``ValueError``/``TypeError``) for user
errors.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import warnings

PROG = "hjreach"
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


class UsageError(Exception):
    """A mistake in the command line or its inputs: reported in one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        command = self.prog[len(PROG):].strip()
        raise UsageError(f"{command}: {message}" if command else message)


# --------------------------------------------------------------------------- parsing helpers


def parse_number(text: str, name: str) -> float:
    """A float, also written with ``pi`` (``pi``, ``2pi``, ``-0.5*pi``)."""
    t = text.strip().lower()
    try:
        if t.endswith("pi"):
            coef = t[:-2].rstrip("*").strip()
            return (float(coef) if coef not in ("", "+", "-") else float(coef + "1")) * math.pi
        return float(t)
    except ValueError:
        raise UsageError(f"{name}: {text!r} is not a number") from None


def parse_shape(text: str) -> tuple:
    """``51,40,50`` or ``51x40x50`` (one number: every axis)."""
    parts = text.replace("x", ",").split(",")
    try:
        shape = tuple(int(p) for p in parts)
    except ValueError:
        raise UsageError(f"--grid: {text!r} is not a list of integers like 51,40,50") from None
    if any(n < 3 for n in shape):
        raise UsageError(f"--grid: every axis needs at least 3 points, got {text!r}")
    return shape


def parse_domain(text: str) -> tuple:
    """``LO:HI,LO:HI,...`` per axis, e.g. ``--domain=-6:20,-10:10,0:2pi``."""
    lo, hi = [], []
    for item in text.split(","):
        bounds = item.split(":")
        if len(bounds) != 2:
            raise UsageError(f"--domain: expected LO:HI per axis separated by commas, got {text!r}")
        lo.append(parse_number(bounds[0], "--domain"))
        hi.append(parse_number(bounds[1], "--domain"))
    return tuple(lo), tuple(hi)


def parse_times(text: str) -> list:
    return [parse_number(t, "--times") for t in text.split(",") if t.strip()]


def check_output_path(path: str, suffix: str) -> str:
    """Refuse an output path with the wrong suffix or in a folder that cannot be written."""
    if not path.endswith(suffix):
        raise UsageError(f"--out must end in {suffix}, got {path!r}")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise UsageError(f"--out: folder {folder!r} does not exist")
    if not os.access(folder, os.W_OK):
        raise UsageError(f"--out: folder {folder!r} is not writable")
    if os.path.isdir(path):
        raise UsageError(f"--out: {path!r} is a folder")
    return path


def _progress_bar(quiet: bool):
    """A tqdm bar over time-to-go on a terminal, else None (and a no-op closer)."""
    if quiet or not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=1.0, unit="s", desc="time-to-go", file=sys.stderr,
               bar_format="{desc}: {percentage:3.0f}%|{bar}| tau {postfix} [{elapsed}<{remaining}]")

    def progress(tau, horizon, steps):
        bar.total = horizon
        bar.n = tau
        bar.set_postfix_str(f"{tau:.3f}/{horizon:g} s, {steps} steps", refresh=False)
        bar.refresh()

    return progress, bar.close


# --------------------------------------------------------------------------- solve

#: Game-parameter options: option dest -> keyword of the game constructors.
GAME_OPTIONS = {"v1": "v1", "v2": "v2", "R": "R", "R1": "R1", "R2": "R2", "w1_max": "w1_max",
                "w2_max": "w2_max", "l": "l", "frame": "frame"}


def _add_solve(subparsers):
    from games.presets import GAMES, PRESETS
    import hjreach

    p = subparsers.add_parser(
        "solve", help="compute the reach set of a preset or game",
        description="Compute the backward reachable tube (or set) of a preset or of a game with "
                    f"its default problem. Presets: {', '.join(PRESETS)}. Games: {', '.join(GAMES)}.")
    p.add_argument("name", help="preset or game name (see `hjreach presets`)")
    p.add_argument("--out", required=True, help="result file (.npz)")
    p.add_argument("--grid", type=parse_shape, help="points per axis, e.g. 51,40,50 (one number: every axis)")
    p.add_argument("--domain", type=parse_domain,
                   help="LO:HI per axis, e.g. --domain=-6:20,-10:10,0:2pi (use '=' when LO is negative)")
    p.add_argument("--horizon", type=lambda t: parse_number(t, "--horizon"), help="time-to-go (s)")
    p.add_argument("--scheme", choices=list(hjreach.SCHEMES), help="spatial scheme")
    p.add_argument("--rk", type=int, choices=[1, 2, 3], help="TVD Runge-Kutta order")
    p.add_argument("--cfl", type=lambda t: parse_number(t, "--cfl"), help="CFL number in (0, 1]")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--tube", dest="mode", action="store_const", const="brt", help="reach tube (default)")
    mode.add_argument("--set", dest="mode", action="store_const", const="brs", help="reach set at the horizon")
    p.add_argument("--times", type=parse_times, help="extra output times (s), comma separated; keeps all")
    p.add_argument("--hitting-time", action="store_true", help="also store the time to capture per node")
    p.add_argument("--float32", action="store_true", help="store values in float32")
    g = p.add_argument_group("game parameters (override the preset)")
    g.add_argument("--v1", type=float, help="pursuer speed (m/s)")
    g.add_argument("--v2", type=float, help="evader speed (m/s)")
    g.add_argument("--R", type=float, help="pursuer turning radius (m), Homicidal Chauffeur")
    g.add_argument("--R1", type=float, help="pursuer turning radius (m), two cars")
    g.add_argument("--R2", type=float, help="evader turning radius (m), two cars")
    g.add_argument("--w1-max", dest="w1_max", type=float, help="pursuer turn-rate bound (rad/s), two cars")
    g.add_argument("--w2-max", dest="w2_max", type=float, help="evader turn-rate bound (rad/s), two cars")
    g.add_argument("--l", type=float, help="capture radius (m)")
    g.add_argument("--frame", choices=["pursuer", "evader"], help="two cars: whose frame the state uses")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_cmd_solve)


def scenario_from_args(args):
    """The scenario a ``solve``-style namespace describes (validated, nothing solved)."""
    from games.presets import GAMES, get_preset

    scenario = get_preset(args.name)
    overrides = {}
    allowed = set(GAMES[scenario.game].parameter_names)
    for dest, key in GAME_OPTIONS.items():
        value = getattr(args, dest, None)
        if value is None:
            continue
        if key not in allowed:
            raise UsageError(f"--{dest.replace('_', '-')} does not apply to game {scenario.game} "
                             f"(its parameters: {', '.join(sorted(allowed))})")
        overrides[key] = value
    if args.grid is not None:
        overrides["shape"] = args.grid[0] if len(args.grid) == 1 else args.grid
    if args.domain is not None:
        overrides["lo"], overrides["hi"] = args.domain
    if args.horizon is not None:
        overrides["horizon"] = args.horizon
    if args.scheme is not None:
        overrides["scheme"] = args.scheme
    if args.rk is not None:
        overrides["time_integrator"] = f"rk{args.rk}"
    if args.mode is not None:
        overrides["mode"] = args.mode
    return scenario.replace(**overrides) if overrides else scenario


def _cmd_solve(args) -> int:
    from games.presets import DomainClippingWarning, solve_scenario

    scenario = scenario_from_args(args)
    out = check_output_path(args.out, ".npz")
    settings = scenario.settings(**({"cfl": args.cfl} if args.cfl is not None else {}),
                                 dtype="float32" if args.float32 else "float64")
    if args.times is not None:
        bad = [t for t in args.times if not 0 < t <= scenario.horizon]
        if bad:
            raise UsageError(f"--times must lie in (0, horizon={scenario.horizon:g}], got {bad}")
    progress, close = _progress_bar(args.quiet)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", DomainClippingWarning)
            result = solve_scenario(scenario, settings=settings, progress=progress,
                                    times=args.times, keep="all" if args.times else "last",
                                    hitting_time=args.hitting_time)
    finally:
        close()
    for w in caught:
        print(f"{PROG}: warning: {w.message}", file=sys.stderr)
    path = result.save(out)
    meta = result.metadata
    summary = {
        "preset": scenario.name, "game": scenario.game, "parameters": meta["parameters"],
        "grid": list(scenario.shape), "lo": list(scenario.lo), "hi": list(scenario.hi),
        "horizon_s": scenario.horizon, "mode": scenario.mode, "scheme": settings.scheme,
        "time_integrator": settings.time_integrator, "cfl": settings.cfl, "steps": meta["steps"],
        "wall_time_s": meta["wall_time_s"], "compile_time_s": meta["compile_time_s"],
        "volume": result.volume(), "boundary_touch": meta["boundary_touch"], "out": str(path),
    }
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    params = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in meta["parameters"].items())
    touch = ", ".join(f"{t['name']} {t['side']}" for t in meta["boundary_touch"]) or "none"
    print(f"{scenario.name}: {scenario.game} ({params})")
    print(f"  grid {'x'.join(map(str, scenario.shape))} on "
          f"{' x '.join(f'[{a:g}, {b:g}]' for a, b in zip(scenario.lo, scenario.hi))}, "
          f"{'tube' if scenario.mode == 'brt' else 'set'} to {scenario.horizon:g} s, "
          f"{settings.scheme} + {settings.time_integrator}, cfl {settings.cfl:g}")
    print(f"  {meta['steps']} steps in {meta['wall_time_s']:.2f} s (compile {meta['compile_time_s']:.2f} s)")
    print(f"  volume of the set: {summary['volume']:.6g}")
    print(f"  set touches the domain boundary: {touch}")
    print(f"  wrote {path}")
    return 0


# --------------------------------------------------------------------------- presets


def _add_presets(subparsers):
    p = subparsers.add_parser("presets", help="list the built-in problems",
                              description="List the built-in presets with their game, grid and horizon.")
    p.add_argument("--json", action="store_true", help="print as JSON")
    p.set_defaults(func=_cmd_presets)


def _cmd_presets(args) -> int:
    from games.presets import GAME_DEFAULTS, PRESETS

    if args.json:
        print(json.dumps({name: s.to_dict() for name, s in PRESETS.items()}, indent=2))
        return 0
    width = max(map(len, PRESETS))
    for name, s in PRESETS.items():
        print(f"{name:<{width}}  {s.game:<19} grid {'x'.join(map(str, s.shape)):<10} "
              f"T = {s.horizon:g} s  {s.description}")
    print("games: " + ", ".join(f"{g} (default problem: {p})" for g, p in GAME_DEFAULTS.items()))
    return 0


# --------------------------------------------------------------------------- entry point

#: Functions that add one subcommand each to the subparsers.
SUBCOMMANDS = [_add_solve, _add_presets]


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog=PROG, description="Level-set Hamilton-Jacobi-Isaacs reachability for "
                                            "pursuit-evasion games.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for add in SUBCOMMANDS:
        add(sub)
    return parser


def main(argv=None) -> int:
    """Run the command line; returns the exit status."""
    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args) or 0)
    except UsageError as exc:
        msg = str(exc)
        print(f"{PROG}: error: {msg}", file=sys.stderr)
        return EXIT_USAGE
    except (ValueError, TypeError, MemoryError) as exc:
        print(f"{PROG}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as exc:
        print(f"{PROG}: error: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "), file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
