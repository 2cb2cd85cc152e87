"""Whole jobs: the slipping pursuer as a game parameter, scenario files, and ``hjreach run``.

* :func:`slipping_pursuer_overrides` / :func:`with_slipping_pursuer`: replace a game's
  pursuer by the kinematic car equivalent to the slipping robot at speed ``v`` on friction
  ``mu`` (:func:`wmr.equivalent.equivalent_pursuer`: radius (6.6), turn bound ``v / R``).
* :func:`load_scenario_file`: a whole problem in a TOML file (format below).
* :func:`run_pipeline`: the main job, the seed's Fig. 6.16 case end to end: derive the
  pursuer, solve the two-cars tube, save the result, export the isosurface mesh, draw the
  figures, validate the set by closed-loop simulation with the kinematic and the slipping
  pursuer, and write ``validation.json``.

Scenario files
--------------
TOML (read with :mod:`tomllib`); every table and key is optional except that the file must
name a preset or a game.  Angles may be written as strings with ``pi`` (``"2pi"``,
``"pi/2"`` is not accepted, ``"0.5pi"`` is)::

    name = "my-fig6.16"            # label stored in the result
    preset = "two-cars-fig6.16"    # start from a preset (see `hjreach presets`) ...
    # game = "two-cars"            # ... or from a game's default problem
    description = "free text"

    [parameters]                   # game parameters, overriding the preset's
    v2 = 2.0                       # two-cars: v1, v2, w1_max | R1, w2_max | R2, l, frame
    R2 = 2.0                       # homicidal-chauffeur: v1, v2, R, l
    l = 0.48

    [pursuer]                      # optional: the pursuer is the slipping robot
    speed_mps = 2.0                #   (sets v1 and the pursuer's turn bound / radius)
    friction = 0.3

    [grid]
    lo = [-1.5, -3.5, 0.0]
    hi = [6.0, 3.5, "2pi"]
    shape = [51, 49, 40]           # or one integer for every axis
    periodic = [false, false, true]

    [solver]
    horizon = 3.0                  # s
    mode = "brt"                   # "brt" (tube) or "brs" (set)
    scheme = "weno5"               # upwind1, eno2, eno3, weno5
    time_integrator = "rk3"        # rk1, rk2, rk3
    cfl = 0.75

Unknown tables or keys are refused with an error naming them.
"""
from __future__ import annotations

import json
import math
import os
import time
import tomllib
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import hjreach
from hjreach.result import json_default as _json_default

from . import _checks
from .presets import GAMES, DomainClippingWarning, Scenario, get_preset, solve_scenario

__all__ = [
    "RUN_DEFAULTS",
    "ScenarioFile",
    "slipping_pursuer_overrides",
    "with_slipping_pursuer",
    "state_units",
    "load_scenario_file",
    "run_scenario",
    "run_pipeline",
    "format_run_summary",
]

#: The built-in job of :func:`run_pipeline` (the seed's Fig. 6.16 case).
#:
#: Grid, domain and horizon are chosen for a run of about a minute on two cores including
#: the first-run compilation (measured: 3 s of solving, 15 s of compiling, 30 s of
#: validation): 51 x 49 x 40 nodes (spacing about 0.15 m and 0.16 rad, three cells per
#: capture radius) on ``[-1.5, 6] x [-3.5, 3.5] x [0, 2 pi)``, which holds the set (it spans
#: about ``x in [-0.5, 4.8]``, ``|y| <= 2.5``) with room for outside samples; horizon 3 s, by
#: which the tube has converged (its volume changes by less than 0.1 % over the last
#: 0.75 s: with equal speeds an evader not caught within about 2.5 s is never caught).
#: WENO5 + TVD-RK3, the solver's default accuracy.  ``--grid``, ``--domain`` and
#: ``--horizon`` scale it up; the validation's cost does not grow with the grid.
RUN_DEFAULTS = dict(
    speed_mps=2.0, friction=0.3, v2=2.0, R2=2.0, l=0.48,
    lo=(-1.5, -3.5, 0.0), hi=(6.0, 3.5, 2.0 * math.pi), shape=(51, 49, 40),
    horizon=3.0, scheme="weno5", time_integrator="rk3", cfl=0.75,
    pursuers=("kinematic", "slipping-esc", "slipping-track"), samples=100, margin=0.1, band=1.0,
    seed=0, mesh="set.stl",
)


# --------------------------------------------------------------------------- the slipping pursuer


def slipping_pursuer_overrides(game: str, speed_mps, friction, method: str = "formula"):
    """Game parameters of the kinematic pursuer equivalent to the slipping robot.

    Parameters
    ----------
    game : str
        A :data:`games.presets.GAMES` name.
    speed_mps : float
        Robot speed (m/s), ``> 0``.
    friction : float
        Friction coefficient mu, ``> 0``.
    method : {"formula", "esc"}
        Radius by (6.6) or measured in a closed-loop ESC sharpest turn.

    Returns
    -------
    (dict, dict)
        The overrides (``v1`` and ``w1_max`` for two cars, ``v1`` and ``R`` for the
        Homicidal Chauffeur) and a description of the pursuer model (``speed_mps``,
        ``friction``, ``radius_m``, ``max_turn_rate_radps``, ``method``) for metadata.
    """
    from wmr.equivalent import equivalent_pursuer

    if game not in GAMES:
        raise ValueError(f"game must be one of {', '.join(GAMES)}, got {game!r}")
    v = _checks.number("pursuer speed", speed_mps, positive=True)
    mu = _checks.number("friction", friction, positive=True)
    eq = equivalent_pursuer(v, mu, method=method)
    model = dict(kind="slipping robot (equivalent kinematic pursuer)", speed_mps=eq.speed_mps,
                 friction=eq.friction, radius_m=eq.radius_m, max_turn_rate_radps=eq.max_turn_rate_radps,
                 method=eq.method)
    if game == "two-cars":
        return {"v1": eq.speed_mps, "w1_max": eq.max_turn_rate_radps}, model
    return {"v1": eq.speed_mps, "R": eq.radius_m}, model


def with_slipping_pursuer(scenario: Scenario, speed_mps, friction, method: str = "formula"):
    """``(scenario with the equivalent pursuer, pursuer model dict)``; see
    :func:`slipping_pursuer_overrides`."""
    overrides, model = slipping_pursuer_overrides(scenario.game, speed_mps, friction, method)
    return scenario.replace(**overrides), model


def state_units(game: str) -> dict:
    """Units of the state axes of a game, for figure labels (``metadata["units"]``)."""
    if game == "two-cars":
        return {"x": "m", "y": "m", "psi": "rad"}
    return {"x": "m", "y": "m"}


# --------------------------------------------------------------------------- scenario files

_FILE_KEYS = {"name", "preset", "game", "description", "parameters", "pursuer", "grid", "solver", "target",
              "obstacles"}
_GRID_KEYS = {"lo", "hi", "shape", "periodic"}
_SOLVER_KEYS = {"horizon", "mode", "scheme", "time_integrator", "rk", "cfl", "dissipation", "convergence_tol"}
_PURSUER_KEYS = {"speed_mps", "friction", "method"}


@dataclass(frozen=True)
class ScenarioFile:
    """What a scenario file describes.

    Attributes
    ----------
    scenario : Scenario
    cfl : float or None
    pursuer_model : dict or None
        Set when the file's ``[pursuer]`` table derived the pursuer from the slipping robot.
    path : str
    """

    scenario: Scenario
    cfl: float = None
    pursuer_model: dict = None
    path: str = ""


def _angle(value, where):
    if isinstance(value, bool):
        raise ValueError(f"{where}: expected a number, got {value!r}")
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str):
        t = value.strip().lower().replace(" ", "")
        try:
            if t.endswith("pi"):
                coef = t[:-2].rstrip("*")
                return (float(coef) if coef not in ("", "+", "-") else float(coef + "1")) * math.pi
            return float(t)
        except ValueError:
            pass
    raise ValueError(f"{where}: expected a number (or a string like '2pi'), got {value!r}")


def _table(data, key, allowed, where):
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise ValueError(f"{where}: [{key}] must be a table, got {value!r}")
    unknown = sorted(set(value) - allowed)
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {', '.join(unknown)} in [{key}]; allowed: {', '.join(sorted(allowed))}")
    return value


def load_scenario_file(path) -> ScenarioFile:
    """Read a TOML scenario file (format in the module notes).

    Raises
    ------
    ValueError
        Missing or unreadable file, TOML syntax error, unknown tables or keys, or values
        the scenario refuses (each message names the file and the entry).
    """
    path = Path(path)
    where = str(path)
    if not path.is_file():
        raise ValueError(f"scenario file {where!r} does not exist")
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{where}: not valid TOML ({exc})") from None
    except OSError as exc:
        raise ValueError(f"{where}: cannot be read ({exc.strerror})") from None
    unknown = sorted(set(data) - _FILE_KEYS)
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(sorted(_FILE_KEYS))}")
    if "preset" in data and "game" in data:
        raise ValueError(f"{where}: give either preset or game, not both")
    base_name = data.get("preset", data.get("game"))
    if base_name is None:
        raise ValueError(f"{where}: the file must name a preset (preset = ...) or a game (game = ...)")
    if not isinstance(base_name, str):
        raise ValueError(f"{where}: preset/game must be a string, got {base_name!r}")
    try:
        scenario = get_preset(base_name)
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None
    if "game" in data and data["game"] not in GAMES:
        raise ValueError(f"{where}: game must be one of {', '.join(GAMES)}, got {data['game']!r}")
    params = _table(data, "parameters", set(GAMES[scenario.game].parameter_names), where)
    grid = _table(data, "grid", _GRID_KEYS, where)
    solver = _table(data, "solver", _SOLVER_KEYS, where)
    pursuer = _table(data, "pursuer", _PURSUER_KEYS, where)
    overrides = dict(params)
    for key in ("lo", "hi"):
        if key in grid:
            if not isinstance(grid[key], list):
                raise ValueError(f"{where}: grid.{key} must be a list, got {grid[key]!r}")
            overrides[key] = tuple(_angle(v, f"{where}: grid.{key}") for v in grid[key])
    if "shape" in grid:
        shape = grid["shape"]
        if isinstance(shape, list):
            if not all(isinstance(n, int) and not isinstance(n, bool) for n in shape):
                raise ValueError(f"{where}: grid.shape must be integers, got {shape!r}")
            overrides["shape"] = tuple(shape)
        elif isinstance(shape, int) and not isinstance(shape, bool):
            overrides["shape"] = shape
        else:
            raise ValueError(f"{where}: grid.shape must be an integer or a list of integers, got {shape!r}")
    if "periodic" in grid:
        per = grid["periodic"]
        if not isinstance(per, list) or not all(isinstance(b, bool) for b in per):
            raise ValueError(f"{where}: grid.periodic must be a list of true/false, got {per!r}")
        overrides["periodic"] = tuple(per)
    if "rk" in solver and "time_integrator" in solver:
        raise ValueError(f"{where}: give either solver.rk or solver.time_integrator, not both")
    if "rk" in solver:
        if solver["rk"] not in (1, 2, 3):
            raise ValueError(f"{where}: solver.rk must be 1, 2 or 3, got {solver['rk']!r}")
        overrides["time_integrator"] = f"rk{solver['rk']}"
    for key in ("horizon", "mode", "scheme", "time_integrator", "dissipation", "convergence_tol"):
        if key in solver:
            overrides[key] = solver[key]
    if "target" in data:
        if not isinstance(data["target"], dict):
            raise ValueError(f"{where}: [target] must be a table (type = ..., see hjreach.shapes), got "
                             f"{data['target']!r}")
        overrides["target"] = data["target"]
    if "obstacles" in data:
        obs = data["obstacles"]
        if not isinstance(obs, list) or not all(isinstance(o, dict) for o in obs):
            raise ValueError(f"{where}: obstacles must be [[obstacles]] tables (type = ..., see hjreach.shapes)")
        overrides["obstacles"] = tuple(obs)
    for key in ("name", "description"):
        if key in data:
            overrides[key] = str(data[key])
    if "name" not in data:
        overrides["name"] = path.stem
    model = None
    try:
        scenario = scenario.replace(**overrides)
        if pursuer:
            missing = sorted({"speed_mps", "friction"} - set(pursuer))
            if missing:
                raise ValueError(f"[pursuer] needs {', '.join(missing)}")
            if "v1" in params:
                raise ValueError("give either parameters.v1 or a [pursuer] table, not both")
            scenario, model = with_slipping_pursuer(scenario, pursuer["speed_mps"], pursuer["friction"],
                                                    pursuer.get("method", "formula"))
        cfl = solver.get("cfl")
        if cfl is not None:
            hjreach.SolverSettings(cfl=cfl)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: {exc}") from None
    return ScenarioFile(scenario, cfl, model, where)


# --------------------------------------------------------------------------- solving with metadata


def run_scenario(scenario: Scenario, *, settings=None, pursuer_model=None, progress=None, times=None,
                 keep="last", hitting_time=False, warn=True):
    """:func:`games.presets.solve_scenario` plus the metadata the CLI files carry.

    Adds ``units`` (for figure labels) and, when given, ``pursuer_model`` (the slipping
    robot behind the pursuer, read back by validation) to ``result.metadata``.
    """
    result = solve_scenario(scenario, settings=settings, progress=progress, times=times, keep=keep,
                            hitting_time=hitting_time, warn=warn)
    result.metadata["units"] = state_units(scenario.game)
    if pursuer_model is not None:
        result.metadata["pursuer_model"] = dict(pursuer_model)
    return result


# --------------------------------------------------------------------------- the main job


def _check_out_dir(out_dir) -> Path:
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"output folder {str(out)!r} is a file")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"output folder {str(out)!r} cannot be created ({exc.strerror})") from None
    probe = out / f".hjreach-probe-{os.getpid()}"
    try:
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise ValueError(f"output folder {str(out)!r} is not writable ({exc.strerror})") from None
    return out


def default_run_scenario(*, speed_mps=None, friction=None, v2=None, R2=None, l=None, shape=None,
                         lo=None, hi=None, horizon=None, scheme=None, time_integrator=None):
    """The scenario of :func:`run_pipeline` (defaults :data:`RUN_DEFAULTS`) and its pursuer model."""
    d = RUN_DEFAULTS
    pick = lambda v, k: d[k] if v is None else v  # noqa: E731
    base = get_preset("two-cars-fig6.16")
    scenario = base.replace(
        name="run-fig6.16", v2=pick(v2, "v2"), R2=pick(R2, "R2"), l=pick(l, "l"), frame="pursuer",
        shape=pick(shape, "shape"), lo=pick(lo, "lo"), hi=pick(hi, "hi"), horizon=pick(horizon, "horizon"),
        scheme=pick(scheme, "scheme"), time_integrator=pick(time_integrator, "time_integrator"),
        description="hjreach run: seed Fig. 6.16, two cars with the slipping pursuer's equivalent "
                    "kinematic car")
    return with_slipping_pursuer(scenario, pick(speed_mps, "speed_mps"), pick(friction, "friction"))


def run_pipeline(out_dir="results", *, scenario=None, pursuer_model=None, cfl=None, pursuers=None,
                 samples=None, margin=None, band=None, seed=None, mesh=None, progress=None,
                 validation_progress=None, log=None, **scenario_options) -> dict:
    """The main job: solve, save, mesh, plot and validate (the seed's Fig. 6.16 by default).

    Parameters
    ----------
    out_dir : path-like
        Output folder (created if missing).  Receives ``result.npz``, the mesh (``mesh``,
        default ``set.stl``), ``set.png`` (slices and isosurface), ``validation-<pursuer>.png``
        and ``validation.json``.  Every file is written atomically.
    scenario : Scenario, optional
        Default :func:`default_run_scenario` with ``scenario_options`` (``speed_mps``,
        ``friction``, ``v2``, ``R2``, ``l``, ``shape``, ``lo``, ``hi``, ``horizon``,
        ``scheme``, ``time_integrator``).
    pursuer_model : dict, optional
        With ``scenario``: the slipping robot behind its pursuer (needed by the slipping
        validations).
    cfl : float, optional
    pursuers : sequence of str
        Validation pursuers (:data:`games.validate.PURSUERS`).
    samples, margin, band, seed
        See :func:`games.validate.validate_result`.
    progress : callable(tau, horizon, steps), optional
        Solver progress.
    validation_progress : callable(kind) -> callable(done, total) or None, optional
    log : callable(str), optional
        Called with a line at each stage.

    Returns
    -------
    dict
        JSON-ready summary (``pursuer``, ``scenario``, ``solve``, ``set``, ``validation``,
        ``files``, ``timings_s``).
    """
    from hjreach.mesh import MESH_FORMATS, export_zero_set
    from hjreach.plotting import plot_slices

    from .validate import PURSUERS, format_validation_table, plot_validation, validate_result

    d = RUN_DEFAULTS
    t_all = time.perf_counter()
    say = log or (lambda line: None)
    pursuers = tuple(d["pursuers"] if pursuers is None else pursuers)
    bad = [p for p in pursuers if p not in PURSUERS]
    if bad or not pursuers:
        raise ValueError(f"pursuers must be a non-empty list of {', '.join(PURSUERS)}, got {list(pursuers)!r}")
    mesh = d["mesh"] if mesh is None else str(mesh)
    if Path(mesh).suffix.lower() not in MESH_FORMATS or Path(mesh).name != mesh:
        raise ValueError(f"mesh must be a file name ending in {', '.join(MESH_FORMATS)}, got {mesh!r}")
    if scenario is None:
        scenario, pursuer_model = default_run_scenario(**scenario_options)
    elif scenario_options:
        raise TypeError(f"give either scenario or scenario options, not both (got {', '.join(scenario_options)})")
    if scenario.grid.ndim != 3:
        raise ValueError("run needs a 3-D (two-cars) scenario")
    settings = scenario.settings(cfl=d["cfl"] if cfl is None else cfl)
    samples = d["samples"] if samples is None else samples
    margin = d["margin"] if margin is None else margin
    band = d["band"] if band is None else band
    seed = d["seed"] if seed is None else seed
    out = _check_out_dir(out_dir)
    files = {}
    timings = {}

    # 1. solve (two output times: the last second shows whether the tube has converged)
    T = scenario.horizon
    t0 = time.perf_counter()
    check_time = T - min(1.0, 0.25 * T)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DomainClippingWarning)
        result = run_scenario(scenario, settings=settings, pursuer_model=pursuer_model, progress=progress,
                              times=[check_time, T], keep="all", hitting_time=True)
    timings["solve"] = time.perf_counter() - t0
    cell = result.grid.cell_volume
    vol_before = float(np.count_nonzero(result.values[-2] <= 0)) * cell
    volume = result.volume()
    growth = (volume - vol_before) / vol_before if vol_before > 0 else math.nan
    result.values = None
    result.times = np.array([result.times[-1]])
    result.metadata["volume_change_last_interval"] = dict(from_s=check_time, to_s=T, relative=growth)
    # the solve ran to the horizon (no tolerance), so its own "converged" flag is false; the
    # run decides from the last interval and the boundary's speed at T, and records that, so
    # that the file and the printed summary say the same thing
    rate = result.metadata.get("boundary_rate")
    still = rate is None or rate <= 0.1 * min(result.grid.spacing[:2])
    converged = bool(math.isfinite(growth) and abs(growth) < 1e-3 and still)
    result.metadata["converged"] = converged
    result.metadata["convergence_check"] = dict(
        converged=converged, volume_change_last_interval=growth, boundary_rate=rate,
        rule="volume change below 0.1 % over the last interval and the boundary moving less than a tenth "
             "of a cell per second at the horizon")
    files["result"] = str(result.save(out / "result.npz"))
    say(f"solved in {timings['solve']:.1f} s; wrote {files['result']}")

    # 2. mesh and figures
    t0 = time.perf_counter()
    zs = export_zero_set(result, out / mesh)
    files["mesh"] = zs.path
    game = scenario.dynamics
    files["figure"] = str(plot_slices(result, out / "set.png", capture_radius=game.l, pursuer=(0.0, 0.0, 0.0),
                                      title=f"{scenario.name}: two cars, tube to {T:g} s",
                                      frame_note="pursuer's frame: (x, y) is the evader's position relative to "
                                                 "the pursuer (at the origin, heading +x); psi = evader's heading "
                                                 "- pursuer's heading"))
    timings["mesh_and_figures"] = time.perf_counter() - t0
    say(f"mesh volume {zs.measure:.4g} (watertight: {zs.watertight}); wrote {files['mesh']}, {files['figure']}")

    # 3. validation
    reports = {}
    t0 = time.perf_counter()
    for kind in pursuers:
        cb = validation_progress(kind) if validation_progress is not None else None
        rep = validate_result(result, pursuer=kind, samples=samples, margin=margin, band=band, seed=seed,
                              progress=cb)
        reports[kind] = rep
        files[f"validation_figure {kind}"] = str(plot_validation(rep, out / f"validation-{kind}.png"))
        say(f"validated with the {kind} pursuer in {rep.data['wall_time_s']:.1f} s")
    timings["validation"] = time.perf_counter() - t0
    validation = {"result_file": files["result"], "pursuers": {k: r.to_dict() for k, r in reports.items()}}
    vpath = out / "validation.json"
    data = json.dumps(validation, indent=2, default=_json_default).encode("utf-8")
    files["validation"] = str(hjreach.atomic_write(vpath, lambda fh: fh.write(data), suffix=".json.tmp"))
    timings["total"] = time.perf_counter() - t_all

    meta = result.metadata
    summary = dict(
        pursuer=pursuer_model,
        evader=dict(speed_mps=game.v2, radius_m=game.R2, max_turn_rate_radps=game.w2_max),
        capture_radius_m=game.l,
        scenario=scenario.to_dict(),
        solve=dict(steps=meta["steps"], wall_time_s=meta["wall_time_s"], compile_time_s=meta["compile_time_s"],
                   scheme=settings.scheme, time_integrator=settings.time_integrator, cfl=settings.cfl),
        set=dict(volume=volume, mesh_volume=zs.measure, mesh_watertight=zs.watertight,
                 boundary_touch=meta["boundary_touch"], volume_change_last_interval=growth,
                 volume_change_interval_s=[check_time, T], converged=meta["converged"]),
        validation={k: dict(inside={x: r.inside[x] for x in ("samples", "agree", "rate")},
                            outside={x: r.outside[x] for x in ("samples", "agree", "rate")})
                    for k, r in reports.items()},
        validation_table=format_validation_table(reports),
        named=reports[pursuers[0]].data.get("named", []),
        named_by_pursuer={k: r.data.get("named", []) for k, r in reports.items()},
        files=files,
        timings_s=timings,
    )
    return summary



def format_run_summary(summary: dict) -> str:
    """The printed summary of :func:`run_pipeline`."""
    p = summary["pursuer"] or {}
    e = summary["evader"]
    sc = summary["scenario"]
    s = summary["solve"]
    st = summary["set"]
    lines = []
    if p:
        lines.append(f"pursuer: slipping robot at {p['speed_mps']:g} m/s on mu = {p['friction']:g} -> "
                     f"equivalent kinematic pursuer R1 = {p['radius_m']:.3f} m, turn bound "
                     f"{p['max_turn_rate_radps']:.3f} rad/s")
    lines.append(f"evader: v2 = {e['speed_mps']:g} m/s, R2 = {e['radius_m']:g} m "
                 f"(turn bound {e['max_turn_rate_radps']:.3g} rad/s); capture radius l = {summary['capture_radius_m']:g} m")
    dom = " x ".join(f"[{a:.4g}, {b:.4g}{')' if per else ']'}" for a, b, per in zip(sc["lo"], sc["hi"], sc["periodic"]))
    lines.append(f"solve: grid {'x'.join(map(str, sc['shape']))} on {dom}, "
                 f"{'tube' if sc['mode'] == 'brt' else 'set'} to {sc['horizon']:g} s, "
                 f"{s['scheme']} + {s['time_integrator']}, cfl {s['cfl']:g}: {s['steps']} steps in "
                 f"{s['wall_time_s']:.1f} s (compile {s['compile_time_s']:.1f} s)")
    touch = ", ".join(f"{t['name']} {t['side']}" for t in st["boundary_touch"]) or "none (the set lies inside the domain)"
    a, b = st["volume_change_interval_s"]
    lines.append(f"set volume: {st['volume']:.4g} m^2 rad (node count); mesh {st['mesh_volume']:.4g}, "
                 f"watertight: {'yes' if st['mesh_watertight'] else 'NO'}; change from {a:g} s to {b:g} s: "
                 f"{100 * st['volume_change_last_interval']:+.2f} %; tube converged by {b:g} s: "
                 f"{'yes' if st.get('converged') else 'no'} (metadata.converged)")
    lines.append(f"boundary touch: {touch}")
    lines.append("validation (closed-loop simulation vs the optimal evader):")
    lines.extend("  " + line for line in summary["validation_table"].splitlines())
    for kind, named in summary["named_by_pursuer"].items():
        for row in named:
            v = "off the grid" if row["value"] is None else f"V = {row['value']:+.3f}"
            o = row["optimal"]
            res = f"capture at {o['capture_time_s']:.2f} s" if o["captured"] else f"escape (closest {o['min_distance_m']:.2f} m)"
            lines.append(f"  {kind:<15} {row['name']}: {v}, optimal play: {res} (seed: {row['seed_outcome']})")
    lines.append("files:")
    width = max(len(k) for k in summary["files"])
    for key, path in summary["files"].items():
        lines.append(f"  {key.replace('_', ' '):<{width}}  {path}")
    t = summary["timings_s"]
    lines.append(f"time: solve {t['solve']:.1f} s, mesh and figures {t['mesh_and_figures']:.1f} s, "
                 f"validation {t['validation']:.1f} s, total {t['total']:.1f} s")
    return "\n".join(lines)
