"""The ``hjreach`` command line: thin glue over the library.

Every subcommand parses its options, calls public library functions (the same a Python
user would call) and prints a short report.  A mistake a user can make ends the command
with one line on stderr, ``hjreach: error: ...``, and exit status 2, before any heavy work;
Ctrl-C ends it with status 130 and leaves no partial output file (every file is written to
a temporary name and renamed when complete).

Subcommands and the functions behind them:

``run``       :func:`games.pipeline.run_pipeline` (the seed's Fig. 6.16 case end to end)
``solve``     :func:`games.pipeline.run_scenario` on a preset, a game or a TOML scenario file
``presets``   :data:`games.presets.PRESETS`
``mesh``      :func:`hjreach.mesh.export_zero_set`
``plot``      :func:`hjreach.plotting.plot_result`
``validate``  :func:`games.validate.validate_result`
``pursuer``   :func:`wmr.equivalent.equivalent_pursuer`
``table``     :func:`wmr.equivalent.table_one`
``export``    :func:`hjreach.matlab.export_mat`
``compare``   :func:`hjreach.compare.compare_results`

Adding a subcommand: write ``_add_<name>(subparsers)`` that creates its parser and sets
``func`` (a function of the parsed namespace returning the exit status), and append it to
:data:`SUBCOMMANDS`.  Raise :class:`UsageError` (or ``ValueError``/``TypeError``) for user
errors.
"""
from __future__ import annotations

import argparse
import dataclasses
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
    """A finite float, also written with ``pi`` (``pi``, ``2pi``, ``-0.5*pi``)."""
    t = text.strip().lower()
    try:
        if t.endswith("pi"):
            coef = t[:-2].rstrip("*").strip()
            value = (float(coef) if coef not in ("", "+", "-") else float(coef + "1")) * math.pi
        else:
            value = float(t)
    except ValueError:
        raise UsageError(f"{name}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise UsageError(f"{name}: {text!r} is not a finite number")
    return value


def positive(name: str):
    """An argparse type: a number > 0 (``pi`` allowed)."""
    def convert(text):
        value = parse_number(text, name)
        if not value > 0:
            raise UsageError(f"{name} must be > 0, got {text!r}")
        return value
    return convert


def nonnegative(name: str):
    """An argparse type: a number >= 0."""
    def convert(text):
        value = parse_number(text, name)
        if value < 0:
            raise UsageError(f"{name} must be >= 0, got {text!r}")
        return value
    return convert


def band(name: str):
    """An argparse type: a number > 0, or ``inf``."""
    def convert(text):
        if text.strip().lower() in ("inf", "infinity"):
            return math.inf
        return positive(name)(text)
    return convert


def count(name: str, minimum: int = 1):
    """An argparse type: an integer >= ``minimum``."""
    def convert(text):
        try:
            value = int(text)
        except ValueError:
            raise UsageError(f"{name}: {text!r} is not an integer") from None
        if value < minimum:
            raise UsageError(f"{name} must be an integer >= {minimum}, got {text!r}")
        return value
    return convert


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


def parse_list(name: str, allowed):
    """An argparse type: a comma-separated list of names from ``allowed``."""
    def convert(text):
        items = [t.strip() for t in text.split(",") if t.strip()]
        bad = [t for t in items if t not in allowed]
        if bad or not items:
            raise UsageError(f"{name}: expected a comma-separated list of {', '.join(allowed)}, got {text!r}")
        return tuple(items)
    return convert


def _folder_of(path: str, option: str) -> str:
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise UsageError(f"{option}: folder {folder!r} does not exist")
    if not os.access(folder, os.W_OK):
        raise UsageError(f"{option}: folder {folder!r} is not writable")
    if os.path.isdir(path):
        raise UsageError(f"{option}: {path!r} is a folder")
    return folder


def check_output_path(path: str, suffix, option: str = "--out") -> str:
    """Refuse an output path with the wrong suffix or in a folder that cannot be written.

    ``suffix``: one suffix or a tuple of allowed suffixes (compared in lower case).
    """
    suffixes = (suffix,) if isinstance(suffix, str) else tuple(suffix)
    if not path.lower().endswith(suffixes):
        raise UsageError(f"{option} must end in {' or '.join(suffixes)}, got {path!r}")
    _folder_of(path, option)
    return path


def check_output_dir(path: str, option: str = "--out") -> str:
    """An output folder: existing and writable, or creatable (its parent writable)."""
    absolute = os.path.abspath(path)
    if os.path.exists(absolute):
        if not os.path.isdir(absolute):
            raise UsageError(f"{option}: {path!r} exists and is not a folder")
        if not os.access(absolute, os.W_OK):
            raise UsageError(f"{option}: folder {path!r} is not writable")
        return path
    parent = absolute
    while not os.path.exists(parent):
        parent = os.path.dirname(parent)
    if not os.path.isdir(parent) or not os.access(parent, os.W_OK):
        raise UsageError(f"{option}: cannot create folder {path!r} ({parent!r} is not a writable folder)")
    return path


def load_result(path: str):
    """An hjreach result from a ``.npz`` file, or a one-line usage error."""
    import hjreach

    if not path.lower().endswith(".npz"):
        raise UsageError(f"{path!r} is not an hjreach result (expected a .npz file)")
    try:
        return hjreach.Result.load(path)
    except hjreach.ResultFileError as exc:
        raise UsageError(str(exc)) from None


def _progress_bar(quiet: bool):
    """A tqdm bar over time-to-go on a terminal, else None (and a no-op closer)."""
    if quiet or not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=1.0, unit="s", desc="time-to-go", file=sys.stderr,
               bar_format="{desc} {percentage:3.0f}%|{bar}| [{elapsed} elapsed, ETA {remaining}]")

    def progress(tau, horizon, steps):
        bar.total = horizon
        bar.n = tau
        bar.set_description_str(f"time-to-go {tau:.3f}/{horizon:g} s, {steps} steps", refresh=False)
        bar.refresh()

    return progress, bar.close


def _count_bar(quiet: bool, desc: str):
    """A tqdm bar over a number of items on a terminal: ``(progress(done, total), close)``."""
    if quiet or not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=1, desc=desc, file=sys.stderr, unit="run")

    def progress(done, total):
        bar.total = total
        bar.n = done
        bar.refresh()

    return progress, bar.close


def _fmt(v):
    return f"{v:g}" if isinstance(v, float) else str(v)


def _json_default(obj):
    from hjreach.result import json_default

    return json_default(obj)


def _print_json(data):
    print(json.dumps(data, indent=2, default=_json_default, allow_nan=False) if _finite(data)
          else json.dumps(_clean(data), indent=2, default=_json_default))


def _finite(obj):
    if isinstance(obj, float):
        return math.isfinite(obj)
    if isinstance(obj, dict):
        return all(_finite(v) for v in obj.values())
    if isinstance(obj, (list, tuple)):
        return all(_finite(v) for v in obj)
    return True


def _clean(obj):
    """Non-finite floats become None (JSON has no NaN)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    return obj


# --------------------------------------------------------------------------- solve

#: Game-parameter options: option dest -> keyword of the game constructors.
GAME_OPTIONS = {"v1": "v1", "v2": "v2", "R": "R", "R1": "R1", "R2": "R2", "w1_max": "w1_max",
                "w2_max": "w2_max", "l": "l", "frame": "frame"}
#: Options that set the pursuer (they replace a pursuer derived from the slipping robot).
PURSUER_OPTIONS = ("v1", "R", "R1", "w1_max")


def _add_numerics(p, horizon_help="time-to-go (s)"):
    import hjreach

    p.add_argument("--grid", type=parse_shape, help="points per axis, e.g. 51,40,50 (one number: every axis)")
    p.add_argument("--domain", type=parse_domain,
                   help="LO:HI per axis, e.g. --domain=-6:20,-10:10,0:2pi (use '=' when LO is negative)")
    p.add_argument("--horizon", type=positive("--horizon"), help=horizon_help)
    p.add_argument("--scheme", choices=list(hjreach.SCHEME_REGISTRY),
                   help="spatial scheme: " + "; ".join(f"{s.name}: {s.description}"
                                                      for s in hjreach.SCHEME_REGISTRY.values()))
    p.add_argument("--rk", type=int, choices=[1, 2, 3], help="TVD Runge-Kutta order")
    p.add_argument("--cfl", type=positive("--cfl"), help="CFL number in (0, 1]")


def _add_solve(subparsers):
    from games.presets import GAMES, PRESETS

    p = subparsers.add_parser(
        "solve", help="compute the reach set of a preset, a game or a scenario file",
        description="Compute the backward reachable tube (or set) of a preset, of a game with "
                    f"its default problem, or of a TOML scenario file. Presets: {', '.join(PRESETS)}. "
                    f"Games: {', '.join(GAMES)}. Options override the preset or file.")
    p.add_argument("name", nargs="?", help="preset or game name (see `hjreach presets`)")
    p.add_argument("--scenario", metavar="FILE.toml", help="a whole problem in a TOML file "
                   "(format: games/scenarios/example.toml)")
    p.add_argument("--out", required=True, help="result file (.npz)")
    _add_numerics(p)
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--tube", dest="mode", action="store_const", const="brt", help="reach tube (default)")
    mode.add_argument("--set", dest="mode", action="store_const", const="brs", help="reach set at the horizon")
    p.add_argument("--times", type=parse_times, help="extra output times (s), comma separated; keeps all")
    p.add_argument("--hitting-time", action="store_true", help="also store the time to capture per node")
    p.add_argument("--float32", action="store_true", help="store values in float32")
    p.add_argument("--narrow-band", dest="narrow_band", nargs="?", const=10, default=None, metavar="CELLS",
                   type=count("--narrow-band", 5),
                   help="update only the nodes within CELLS cells of the zero level set (default 10 when "
                        "given without a number; at least the scheme's stencil half-width + 2); values away "
                        "from the front are then clamped (sign only)")
    g = p.add_argument_group("game parameters (override the preset)")
    g.add_argument("--v1", type=positive("--v1"), help="pursuer speed (m/s)")
    g.add_argument("--v2", type=positive("--v2"), help="evader speed (m/s)")
    g.add_argument("--R", type=positive("--R"), help="pursuer turning radius (m), Homicidal Chauffeur")
    g.add_argument("--R1", type=positive("--R1"), help="pursuer turning radius (m), two cars")
    g.add_argument("--R2", type=positive("--R2"), help="evader turning radius (m), two cars")
    g.add_argument("--w1-max", dest="w1_max", type=nonnegative("--w1-max"),
                   help="pursuer turn-rate bound (rad/s), two cars")
    g.add_argument("--w2-max", dest="w2_max", type=nonnegative("--w2-max"),
                   help="evader turn-rate bound (rad/s), two cars")
    g.add_argument("--l", type=positive("--l"), help="capture radius (m)")
    g.add_argument("--frame", choices=["pursuer", "evader"], help="two cars: whose frame the state uses")
    s = p.add_argument_group("slipping pursuer (sets v1 and the pursuer's turn bound)")
    s.add_argument("--pursuer-speed", type=positive("--pursuer-speed"), metavar="V",
                   help="speed of the slipping robot (m/s)")
    s.add_argument("--friction", type=positive("--friction"), metavar="MU", help="friction coefficient")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_cmd_solve)


def scenario_from_args(args):
    """``(scenario, pursuer_model, cfl)`` that a ``solve``-style namespace describes
    (validated, nothing solved)."""
    from games.pipeline import load_scenario_file, with_slipping_pursuer
    from games.presets import GAMES, get_preset

    model, cfl = None, None
    if args.scenario is not None:
        if args.name is not None:
            raise UsageError(f"give a preset/game name or --scenario, not both (got {args.name!r} and "
                             f"--scenario {args.scenario!r})")
        loaded = load_scenario_file(args.scenario)
        scenario, model, cfl = loaded.scenario, loaded.pursuer_model, loaded.cfl
    elif args.name is None:
        raise UsageError("solve: give a preset or game name (see `hjreach presets`) or --scenario FILE.toml")
    else:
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
    speed, mu = getattr(args, "pursuer_speed", None), getattr(args, "friction", None)
    if (speed is None) != (mu is None):
        raise UsageError("--pursuer-speed and --friction go together (the slipping robot's speed and "
                         "the road's friction coefficient)")
    if speed is not None:
        clash = [f"--{k.replace('_', '-')}" for k in PURSUER_OPTIONS if k in overrides]
        if clash:
            raise UsageError(f"{', '.join(clash)} and --pursuer-speed/--friction both set the pursuer; give one")
    if any(k in overrides for k in PURSUER_OPTIONS):
        model = None                     # the pursuer is no longer the robot's equivalent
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
    if getattr(args, "mode", None) is not None:
        overrides["mode"] = args.mode
    if overrides:
        scenario = scenario.replace(**overrides)
    if speed is not None:
        scenario, model = with_slipping_pursuer(scenario, speed, mu)
    if args.cfl is not None:
        cfl = args.cfl
    return scenario, model, cfl


def _cmd_solve(args) -> int:
    from games.pipeline import run_scenario
    from games.presets import DomainClippingWarning

    scenario, model, cfl = scenario_from_args(args)
    out = check_output_path(args.out, ".npz")
    settings = scenario.settings(**({"cfl": cfl} if cfl is not None else {}),
                                 dtype="float32" if args.float32 else "float64", narrow_band=args.narrow_band)
    scenario.grid.check_memory(settings.dtype)
    if args.times is not None:
        bad = [t for t in args.times if not 0 < t <= scenario.horizon]
        if bad:
            raise UsageError(f"--times must lie in (0, horizon={scenario.horizon:g}], got {bad}")
    progress, close = _progress_bar(args.quiet)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", DomainClippingWarning)
            result = run_scenario(scenario, settings=settings, pursuer_model=model, progress=progress,
                                  times=args.times, keep="all" if args.times else "last",
                                  hitting_time=args.hitting_time)
    finally:
        close()
    for w in caught:
        if issubclass(w.category, DomainClippingWarning):
            print(f"{PROG}: warning: {w.message}", file=sys.stderr)
    path = result.save(out)
    meta = result.metadata
    summary = {
        "preset": scenario.name, "game": scenario.game, "parameters": meta["parameters"],
        "pursuer_model": model,
        "grid": list(scenario.shape), "lo": list(scenario.lo), "hi": list(scenario.hi),
        "horizon_s": scenario.horizon, "mode": scenario.mode, "scheme": settings.scheme,
        "time_integrator": settings.time_integrator, "cfl": settings.cfl, "steps": meta["steps"],
        "wall_time_s": meta["wall_time_s"], "compile_time_s": meta["compile_time_s"],
        "volume": result.volume(), "boundary_touch": meta["boundary_touch"], "out": str(path),
    }
    if args.json:
        _print_json(summary)
        return 0
    params = ", ".join(f"{k}={_fmt(v)}" for k, v in meta["parameters"].items())
    touch = ", ".join(f"{t['name']} {t['side']}" for t in meta["boundary_touch"]) or "none"
    print(f"{scenario.name}: {scenario.game} ({params})")
    if model is not None:
        print(f"  pursuer: slipping robot at {model['speed_mps']:g} m/s on mu = {model['friction']:g} -> "
              f"R = {model['radius_m']:.4g} m, turn bound {model['max_turn_rate_radps']:.4g} rad/s")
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


# --------------------------------------------------------------------------- run


def _add_run(subparsers):
    from games.pipeline import RUN_DEFAULTS
    from games.validate import PURSUERS

    d = RUN_DEFAULTS
    p = subparsers.add_parser(
        "run", help="the main job: the seed's Fig. 6.16 case end to end",
        description="Derive the pursuer from the slipping robot (2 m/s on friction 0.3 by default), "
                    "compute the two-cars reach tube against the evader (v2 = 2 m/s, R2 = 2 m, "
                    "capture radius 0.48 m), save it, export its isosurface mesh, draw the figures "
                    "and validate the set by closed-loop simulation with the kinematic and the "
                    "slipping pursuer. Defaults: grid " + "x".join(map(str, d["shape"])) +
                    f", horizon {d['horizon']:g} s, {d['scheme']} + {d['time_integrator']} "
                    "(about a minute on two cores); --grid, --domain and --horizon scale it up.")
    p.add_argument("--out", default="results", metavar="DIR", help="output folder (default: results)")
    _add_numerics(p, horizon_help=f"time-to-go (s), default {d['horizon']:g}")
    g = p.add_argument_group("the game")
    g.add_argument("--speed", type=positive("--speed"), help=f"robot (pursuer) speed, m/s (default {d['speed_mps']:g})")
    g.add_argument("--friction", type=positive("--friction"), help=f"friction coefficient (default {d['friction']:g})")
    g.add_argument("--v2", type=positive("--v2"), help=f"evader speed, m/s (default {d['v2']:g})")
    g.add_argument("--R2", type=positive("--R2"), help=f"evader turning radius, m (default {d['R2']:g})")
    g.add_argument("--l", type=positive("--l"), help=f"capture radius, m (default {d['l']:g})")
    v = p.add_argument_group("validation")
    v.add_argument("--pursuers", type=parse_list("--pursuers", PURSUERS),
                   help=f"pursuer models, comma separated (default {','.join(d['pursuers'])})")
    v.add_argument("--samples", type=count("--samples"), help=f"states per side (default {d['samples']})")
    v.add_argument("--margin", type=nonnegative("--margin"), help=f"|V| margin (default {d['margin']:g})")
    v.add_argument("--band", type=band("--band"), help=f"sampling band above the margin, or inf (default {d['band']:g})")
    v.add_argument("--seed", type=count("--seed", 0), help="random seed (default 0)")
    p.add_argument("--mesh", metavar="NAME", help=f"mesh file name in DIR: .stl, .ply, .obj or .glb "
                   f"(default {d['mesh']})")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_cmd_run)


def _cmd_run(args) -> int:
    from games.pipeline import RUN_DEFAULTS, default_run_scenario, format_run_summary, run_pipeline
    from hjreach.mesh import MESH_FORMATS

    out = check_output_dir(args.out)
    mesh = args.mesh or RUN_DEFAULTS["mesh"]
    if os.path.basename(mesh) != mesh or os.path.splitext(mesh)[1].lower() not in MESH_FORMATS:
        raise UsageError(f"--mesh must be a file name ending in {', '.join(MESH_FORMATS)}, got {mesh!r}")
    options = dict(speed_mps=args.speed, friction=args.friction, v2=args.v2, R2=args.R2, l=args.l,
                   shape=(args.grid[0] if args.grid and len(args.grid) == 1 else args.grid),
                   horizon=args.horizon, scheme=args.scheme,
                   time_integrator=None if args.rk is None else f"rk{args.rk}")
    if args.domain is not None:
        options["lo"], options["hi"] = args.domain
    scenario, model = default_run_scenario(**options)        # validates before any work
    settings = scenario.settings(**({"cfl": args.cfl} if args.cfl is not None else {}))
    scenario.grid.check_memory(settings.dtype)
    progress, close = _progress_bar(args.quiet)
    bars = []

    def validation_progress(kind):
        cb, closer = _count_bar(args.quiet, f"validate {kind}")
        bars.append(closer)
        return cb

    def log(line):
        for c in bars:
            c()
        bars.clear()
        if not args.json and not args.quiet:
            print(f"{PROG} run: {line}", file=sys.stderr)

    try:
        summary = run_pipeline(out, scenario=scenario, pursuer_model=model, cfl=args.cfl,
                               pursuers=args.pursuers, samples=args.samples, margin=args.margin,
                               band=args.band, seed=args.seed, mesh=mesh, progress=progress,
                               validation_progress=validation_progress, log=log)
    finally:
        close()
        for c in bars:
            c()
    if args.json:
        _print_json(summary)
    else:
        print(format_run_summary(summary))
    return 0


# --------------------------------------------------------------------------- mesh


def _add_mesh(subparsers):
    p = subparsers.add_parser(
        "mesh", help="export the zero level set: a surface (3-D) or contours (2-D)",
        description="Write the boundary of a result's set: for a 3-D result the closed isosurface "
                    "(marching cubes, closed across periodic axes and capped on the domain faces) as "
                    "STL, PLY, OBJ or GLB; for a 2-D result the zero contour as CSV or GeoJSON. "
                    "The format follows the extension. Prints the enclosed volume (area) and "
                    "whether the surface is watertight.")
    p.add_argument("result", help="result file (.npz)")
    p.add_argument("--out", required=True, help="output file (.stl .ply .obj .glb | .csv .geojson)")
    p.add_argument("--level", type=lambda t: parse_number(t, "--level"), default=0.0,
                   help="level of the set boundary (default 0)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_cmd_mesh)


def _cmd_mesh(args) -> int:
    from hjreach.mesh import CONTOUR_FORMATS, MESH_FORMATS, export_zero_set

    result = load_result(args.result)
    ndim = result.grid.ndim
    suffix = os.path.splitext(args.out)[1].lower()
    if ndim == 3:
        if suffix not in MESH_FORMATS:
            hint = " (CSV/GeoJSON are for 2-D results)" if suffix in CONTOUR_FORMATS else ""
            raise UsageError(f"mesh: a 3-D result is written as a surface: --out must end in "
                             f"{', '.join(MESH_FORMATS)}, got {args.out!r}{hint}")
    elif ndim == 2:
        if suffix not in CONTOUR_FORMATS:
            what = "a surface mesh" if suffix in MESH_FORMATS else "that format"
            raise UsageError(f"mesh: {args.result!r} is a 2-D result, which has a contour, not {what}: "
                             f"use --out FILE.csv or FILE.geojson")
    else:
        raise UsageError(f"mesh: needs a 2-D or 3-D result, {args.result!r} is {ndim}-D")
    check_output_path(args.out, tuple(MESH_FORMATS if ndim == 3 else CONTOUR_FORMATS))
    summary = export_zero_set(result, args.out, level=args.level)
    data = summary.to_dict()
    if args.json:
        _print_json(data)
        return 0
    unit = "volume" if ndim == 3 else "area"
    print(f"{summary.kind} of {args.result} at V = {args.level:g}: {summary.vertices} vertices"
          + (f", {summary.faces} faces" if ndim == 3 else f" in {summary.contours} contour(s)"))
    print(f"  enclosed {unit}: {summary.measure:.6g} (grid cells with V <= {args.level:g}: "
          f"{summary.grid_measure:.6g}; with boundary nodes halved: {summary.domain_measure:.6g})")
    print(f"  watertight: {'yes' if summary.watertight else 'NO'}")
    if summary.caps:
        caps = ", ".join(f"axis {c['axis']} {c['side']}" + (" (periodic seam)" if c.get("periodic_seam") else "")
                         for c in summary.caps)
        print(f"  closed by caps on: {caps}")
    print(f"  wrote {summary.path}")
    return 0


# --------------------------------------------------------------------------- plot


def _markers(result):
    """``dict(capture_radius, pursuer, pursuer_label)`` for a result of a known game."""
    from games.presets import GAMES

    meta = result.metadata if isinstance(result.metadata, dict) else {}
    params = meta.get("parameters") or {}
    if meta.get("game") not in GAMES or "l" not in params:
        return {}
    if meta["game"] == "homicidal-chauffeur":            # pursuer heads +y in the game frame
        return dict(capture_radius=params["l"], pursuer=(0.0, 0.0, math.pi / 2))
    label = "evader" if params.get("frame") == "evader" else "pursuer"
    return dict(capture_radius=params["l"], pursuer=(0.0, 0.0, 0.0), pursuer_label=label)


def _add_plot(subparsers):
    p = subparsers.add_parser(
        "plot", help="draw a result as PNG",
        description="2-D result: the capture region filled, with the capture circle and the pursuer. "
                    "3-D result: slices at chosen values of the third axis (default 0, pi/2, pi, "
                    "3pi/2) and a render of the isosurface.")
    p.add_argument("result", help="result file (.npz)")
    p.add_argument("--out", required=True, help="figure file (.png)")
    p.add_argument("--slices", type=lambda t: [parse_number(x, "--slices") for x in t.split(",") if x.strip()],
                   help="3-D: third-axis values, comma separated, e.g. 0,0.5pi,pi (at most 9)")
    p.add_argument("--no-surface", action="store_true", help="3-D: leave out the isosurface render")
    p.add_argument("--level", type=lambda t: parse_number(t, "--level"), default=0.0, help="set level (default 0)")
    p.add_argument("--title", help="figure title")
    p.set_defaults(func=_cmd_plot)


def _cmd_plot(args) -> int:
    from hjreach.plotting import plot_result

    result = load_result(args.result)
    check_output_path(args.out, ".png")
    ndim = result.grid.ndim
    if ndim not in (2, 3):
        raise UsageError(f"plot: needs a 2-D or 3-D result, {args.result!r} is {ndim}-D")
    options = dict(_markers(result), level=args.level, title=args.title)
    if ndim == 3:
        options.update(slices=args.slices, surface=not args.no_surface)
    elif args.slices is not None or args.no_surface:
        raise UsageError("plot: --slices and --no-surface apply to 3-D results; this result is 2-D")
    path = plot_result(result, args.out, **options)
    print(f"wrote {path}")
    return 0


# --------------------------------------------------------------------------- validate


def _add_validate(subparsers):
    from games.validate import PURSUERS, STRATEGIES

    p = subparsers.add_parser(
        "validate", help="check a reach set by closed-loop simulation",
        description="Sample states well inside (V < -margin) and well outside (V > margin) the set, "
                    "play the game from each with the chosen pursuer against the optimal evader (both "
                    "steering by the value function) and report how often the outcome agrees with the "
                    "set: captured within the horizon inside, not captured within it outside (runs go "
                    "on to --long-factor times the horizon). Also runs the seed's named starts.")
    p.add_argument("result", help="result file (.npz)")
    p.add_argument("--pursuer", choices=PURSUERS, default="kinematic",
                   help="pursuer model (default kinematic; slipping-* is the wheel-slip robot under "
                        "ESC or yaw-rate tracking control)")
    p.add_argument("--friction", type=positive("--friction"),
                   help="friction of the slipping robot (default: from the result)")
    p.add_argument("--samples", type=count("--samples"), default=100, help="states per side (default 100)")
    p.add_argument("--margin", type=nonnegative("--margin"), default=0.1, help="|V| margin (default 0.1)")
    p.add_argument("--band", type=band("--band"), default=1.0,
                   help="samples have margin < |V| <= margin + band (default 1; 'inf' for anywhere)")
    p.add_argument("--seed", type=count("--seed", 0), default=0, help="random seed (default 0)")
    p.add_argument("--dt", type=positive("--dt"), default=0.01, help="simulation step, s (default 0.01)")
    p.add_argument("--long-factor", type=positive("--long-factor"), default=2.0,
                   help="runs last this many horizons (default 2)")
    p.add_argument("--strategy", choices=list(STRATEGIES), default="lookahead",
                   help="how the players use the value function (default lookahead)")
    p.add_argument("--inside-play", choices=["value", "hit-time"], default="value",
                   help="inside states: steer by the value (default) or play the minimum-time game on "
                        "the hitting time (needs a result solved with --hitting-time)")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--plot", metavar="FILE.png", help="draw a few trajectories")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_validate)


def _cmd_validate(args) -> int:
    from games.validate import format_validation, game_from_result, plot_validation, result_friction, validate_result

    result = load_result(args.result)
    if args.plot is not None:
        check_output_path(args.plot, ".png", "--plot")
    if args.long_factor < 1:
        raise UsageError(f"--long-factor must be >= 1, got {args.long_factor:g}")
    game_from_result(result)
    inside_play = args.inside_play.replace("-", "_")
    if inside_play == "hit_time" and result.hit_time is None:
        raise UsageError(f"validate: --inside-play hit-time needs hitting times, which {args.result!r} does not "
                         "store: solve with --hitting-time")
    if args.pursuer != "kinematic" and result_friction(result, args.friction) is None:
        raise UsageError(f"validate: the {args.pursuer} pursuer needs the road's friction and {args.result!r} "
                         "does not record one: give --friction MU")
    progress, close = _count_bar(args.quiet, f"validate {args.pursuer}")
    try:
        report = validate_result(result, pursuer=args.pursuer, samples=args.samples, margin=args.margin,
                                 band=args.band, seed=args.seed, dt=args.dt, long_factor=args.long_factor,
                                 friction=args.friction, strategy=args.strategy, inside_play=inside_play,
                                 progress=progress)
    finally:
        close()
    if args.plot is not None:
        plot_validation(report, args.plot)
    if args.json:
        _print_json(report.to_dict())
    else:
        print(format_validation(report))
        if args.plot is not None:
            print(f"  wrote {args.plot}")
    return 0


# --------------------------------------------------------------------------- pursuer and table


def _add_pursuer(subparsers):
    p = subparsers.add_parser(
        "pursuer", help="the kinematic pursuer equivalent to the slipping robot",
        description="Minimum turning radius (6.6) and turn-rate bound v/R of the kinematic car "
                    "equivalent to the slipping robot at speed V on friction MU; --esc also measures "
                    "the radius in a closed-loop sharpest turn (a few seconds).")
    p.add_argument("--speed", type=positive("--speed"), required=True, help="robot speed (m/s)")
    p.add_argument("--friction", type=positive("--friction"), required=True, help="friction coefficient")
    p.add_argument("--esc", action="store_true", help="also measure the radius by a closed-loop ESC turn")
    p.add_argument("--json", action="store_true", help="print as JSON")
    p.set_defaults(func=_cmd_pursuer)


def _cmd_pursuer(args) -> int:
    from wmr.equivalent import equivalent_pursuer, max_lateral_force, min_turn_radius_esc, optimal_lateral_slip

    eq = equivalent_pursuer(args.speed, args.friction)
    data = dict(speed_mps=eq.speed_mps, friction=eq.friction, max_lateral_force_N=max_lateral_force(eq.friction),
                eta_opt_mps=optimal_lateral_slip(eq.speed_mps, eq.friction), radius_formula_m=eq.radius_m,
                max_turn_rate_radps=eq.max_turn_rate_radps)
    if args.esc:
        r = min_turn_radius_esc(eq.speed_mps, eq.friction)
        data.update(radius_esc_m=r, max_turn_rate_esc_radps=eq.speed_mps / r)
    if args.json:
        _print_json(data)
        return 0
    print(f"slipping robot at {eq.speed_mps:g} m/s on friction {eq.friction:g}:")
    print(f"  peak lateral force {data['max_lateral_force_N']:.4g} N at lateral slip "
          f"eta_opt = {data['eta_opt_mps']:.4g} m/s")
    print(f"  equivalent kinematic pursuer: R = {eq.radius_m:.4f} m, turn bound v/R = "
          f"{eq.max_turn_rate_radps:.4f} rad/s")
    if args.esc:
        print(f"  closed-loop ESC sharpest turn: R = {data['radius_esc_m']:.4f} m "
              f"({100 * (data['radius_esc_m'] / eq.radius_m - 1):+.2f} % of (6.6)), turn bound "
              f"{data['max_turn_rate_esc_radps']:.4f} rad/s")
    return 0


#: Keys of each row of ``hjreach table --json``.
TABLE_KEYS = ("speed_mps", "friction", "max_lateral_force_N", "eta_opt_mps", "radius_formula_m", "radius_esc_m")


def _add_table(subparsers):
    p = subparsers.add_parser(
        "table", help="the seed's Table I, recomputed",
        description="Table I: the equivalent kinematic pursuer at 1, 2 and 3 m/s on friction 0.1 and "
                    "0.3: peak lateral force, optimal lateral slip, minimum radius by (6.6) and by a "
                    "closed-loop ESC sharpest turn (the slow column: about ten seconds in all), with "
                    "the seed's printed radius.")
    p.add_argument("--no-esc", action="store_true", help="leave out the closed-loop column (fast)")
    p.add_argument("--json", action="store_true", help="print a list of rows as JSON")
    p.set_defaults(func=_cmd_table)


def _cmd_table(args) -> int:
    from wmr.equivalent import SEED_TABLE_I, table_one

    rows = table_one(esc=not args.no_esc)
    if args.json:
        _print_json([{k: row[k] for k in TABLE_KEYS} for row in rows])
        return 0
    seed = {(r["speed_mps"], r["friction"]): r for r in SEED_TABLE_I}
    head = (f"{'v (m/s)':>7} {'mu':>4} {'max F3 (N)':>10} {'eta_opt (m/s)':>13} {'R (6.6) (m)':>11} "
            f"{'R ESC (m)':>9} {'ESC/(6.6)':>9} {'seed R (m)':>10}")
    print(head)
    print("-" * len(head))
    for r in rows:
        s = seed.get((r["speed_mps"], r["friction"]), {})
        esc = r["radius_esc_m"]
        ratio = "-" if not math.isfinite(esc) else f"{100 * (esc / r['radius_formula_m'] - 1):+.1f}%"
        esc_text = "-" if not math.isfinite(esc) else f"{esc:.3f}"
        print(f"{r['speed_mps']:7g} {r['friction']:4g} {r['max_lateral_force_N']:10.2f} {r['eta_opt_mps']:13.3f} "
              f"{r['radius_formula_m']:11.3f} {esc_text:>9} {ratio:>9} {s.get('radius_m', math.nan):10g}")
    print("seed Table I prints eta_opt = 1.1 m/s at 3 m/s; a constant optimal slip angle gives 0.54 m/s, "
          "which reproduces its radii 8.8 and 2.9 m")
    return 0


# --------------------------------------------------------------------------- export and compare


def _add_export(subparsers):
    p = subparsers.add_parser(
        "export", help="write a result as a ToolboxLS / helperOC .mat file",
        description="Write the value function and its grid in the layout ToolboxLS and helperOC "
                    "users load: a grid struct g (dim, min, max, N, dx, vs, bdry, ...) and data "
                    "(time last when the result stores several times), tau, and the metadata.")
    p.add_argument("result", help="result file (.npz)")
    p.add_argument("--mat", required=True, metavar="FILE.mat", help="output file (.mat)")
    p.add_argument("--last-only", action="store_true", help="write only the final value, not every stored time")
    p.set_defaults(func=_cmd_export)


def _cmd_export(args) -> int:
    from hjreach.matlab import export_mat

    result = load_result(args.result)
    check_output_path(args.mat, ".mat", "--mat")
    path = export_mat(result, args.mat, all_times=not args.last_only)
    times = "every stored time" if (result.values is not None and not args.last_only) else "the final value"
    print(f"wrote {path}: g (grid struct, {result.grid.ndim}-D, N = {list(result.grid.shape)}) and data ({times})")
    print("  in MATLAB: load(file); g.bdry = cellfun(@str2func, g.bdry, 'UniformOutput', false); g = processGrid(g);")
    return 0


def _add_compare(subparsers):
    p = subparsers.add_parser(
        "compare", help="compare two results (ours or ToolboxLS .mat)",
        description="Compare result B with the reference A: the fraction of A's nodes where both agree "
                    "on V <= level (B interpolated onto A's grid if the grids differ), the volume "
                    "difference, and the largest distance between the two zero level sets.")
    p.add_argument("a", help="reference result (.npz or .mat)")
    p.add_argument("b", help="result to compare (.npz or .mat)")
    p.add_argument("--level", type=lambda t: parse_number(t, "--level"), default=0.0, help="set level (default 0)")
    p.add_argument("--periodic", help="periodic axes of a .mat file without boundary names, e.g. 0,0,1")
    p.add_argument("--json", action="store_true", help="print as JSON")
    p.set_defaults(func=_cmd_compare)


def _cmd_compare(args) -> int:
    from hjreach import ResultFileError
    from hjreach.compare import compare_results, load_any

    periodic = None
    if args.periodic is not None:
        try:
            periodic = [bool(int(x)) for x in args.periodic.split(",")]
        except ValueError:
            raise UsageError(f"--periodic: expected 0/1 per axis, e.g. 0,0,1, got {args.periodic!r}") from None
    loaded = []
    for path in (args.a, args.b):
        if not path.lower().endswith((".npz", ".mat")):
            raise UsageError(f"compare: {path!r} must be an hjreach .npz or a ToolboxLS/helperOC .mat file")
        try:
            loaded.append(load_any(path, periodic=periodic))
        except ResultFileError as exc:
            raise UsageError(str(exc)) from None
    comp = compare_results(loaded[0], loaded[1], level=args.level)
    comp = dataclasses.replace(comp, a_label=args.a, b_label=args.b)
    if args.json:
        _print_json(comp.to_dict())
    else:
        print(comp.summary())
    return 0


# --------------------------------------------------------------------------- entry point

#: Functions that add one subcommand each to the subparsers.
SUBCOMMANDS = [_add_run, _add_solve, _add_presets, _add_mesh, _add_plot, _add_validate, _add_pursuer,
               _add_table, _add_export, _add_compare]


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog=PROG, description="Level-set Hamilton-Jacobi-Isaacs reachability for "
                                            "pursuit-evasion games, with a wheel-slip robot pursuer.")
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
        msg = " ".join(str(exc).split())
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
