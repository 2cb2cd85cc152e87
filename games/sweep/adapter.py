"""The sweep's only contact with the games: build a case's scenario from a base and axis values.

Everything the sweep needs to know about a game goes through this module, so that a change of
the games' API (a registry with parameter metadata) is absorbed here and nowhere else:

* :func:`resolve_base` reads a sweep's ``[base]`` table (the scenario-file format of
  :mod:`games.scenario_file`, or ``scenario = "file.toml"``) into a JSON-ready *base* dict: the
  scenario's fields, the slipping pursuer (speed and friction, when there is one) and the CFL
  number.
* :func:`axis_names` lists what a sweep may vary for a game: the game's parameters under their
  game names (``v1``, ``v2``, ``R``, ``l``, ...), the game's derived axes
  (:meth:`games.base.Game.sweep_axes`, e.g. a speed ratio), the slipping pursuer
  (``speed_mps``, ``friction``, ``method``), the grid (``shape``, ``lo``, ``hi``,
  ``half_width``), the horizon and the solver (``mode``, ``scheme``, ``time_integrator``,
  ``cfl``).
* :func:`build_case` turns a base dict plus one case's axis values into a
  :class:`games.scenario.Scenario`, the pursuer model and the CFL number.  It runs on the
  worker, so a case with impossible values fails there, as that case's error.

The slipping pursuer is substituted by :func:`games.pursuers.with_slipping_pursuer` (the game's
``pursuer_overrides`` of the equivalent kinematic car of (6.6), or the game's own
``slipping_robot_overrides``, as a slip-aware game has).

Order in :func:`build_case`: game parameters and scenario fields first, then the slipping
pursuer (it sets the pursuer's speed and turn bound through the game's ``pursuer_overrides``),
then the game's derived axes (:meth:`games.base.Game.apply_sweep_axes`, which see the final
pursuer).
"""
from __future__ import annotations

from hjreach.errors import InputError

import math
from pathlib import Path

from ..base import GAMES
from ..scenario import Scenario, get_preset
from ..scenario_file import read_table

__all__ = ["resolve_base", "axis_names", "build_case", "game_of", "SCENARIO_AXES", "PURSUER_AXES"]

#: Scenario fields an axis may set (besides the game's parameters).
SCENARIO_AXES = ("shape", "lo", "hi", "half_width", "periodic", "horizon", "mode", "scheme",
                 "time_integrator", "cfl")
#: Axes of the slipping-robot pursuer (its equivalent kinematic car, (6.6)).
PURSUER_AXES = ("speed_mps", "friction", "method")

_BASE_KEYS = {"name", "preset", "game", "scenario", "description", "parameters", "pursuer", "grid",
              "solver"}
_GRID_KEYS = {"lo", "hi", "shape", "periodic"}
_SOLVER_KEYS = {"horizon", "mode", "scheme", "time_integrator", "cfl"}


def scenario_defaults() -> dict:
    """Scenario fields that have a default value, with it (JSON-like: tuples as lists)."""
    import dataclasses

    out = {}
    for f in dataclasses.fields(Scenario):
        if not f.init:
            continue
        if f.default is not dataclasses.MISSING:
            d = f.default
        elif f.default_factory is not dataclasses.MISSING:
            d = f.default_factory()
        else:
            continue
        out[f.name] = list(d) if isinstance(d, tuple) else d
    return out


def game_of(base: dict) -> str:
    """The game name of a resolved base."""
    return base["scenario"]["game"]


def parameter_names(game: str) -> tuple:
    """A game's parameter names: its ``PARAMETERS`` metadata (the Game registry), or the older
    class attribute ``parameter_names``."""
    cls = GAMES[game]
    meta = getattr(cls, "PARAMETERS", None)
    if meta:
        return tuple(p.name for p in meta)
    return tuple(cls.parameter_names)


def axis_names(game: str) -> tuple:
    """Everything a sweep may vary for ``game``."""
    return parameter_names(game) + tuple(GAMES[game].sweep_axes()) + PURSUER_AXES + SCENARIO_AXES


def _number(value, where):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{where} must be a number, got {value!r}")
    return float(value)


def _angle(value, where):
    """A number, or a string with ``pi`` (``"2pi"``, ``"0.5pi"``) as in scenario files."""
    if isinstance(value, str):
        t = value.strip().lower().replace(" ", "")
        if t.endswith("pi"):
            coef = t[:-2].rstrip("*")
            try:
                return (float(coef) if coef not in ("", "+", "-") else float(coef + "1")) * math.pi
            except ValueError:
                pass
        raise InputError(f"{where} must be a number or a string like '2pi', got {value!r}")
    return _number(value, where)


def resolve_base(data: dict, where: str = "[base]", folder: Path = None) -> dict:
    """Read a sweep's ``[base]`` table into a base dict (see the module notes).

    ``data`` is either ``{"scenario": "file.toml"}`` (a scenario file, relative to ``folder``)
    or the scenario-file format itself: ``preset`` or ``game``, ``[parameters]``,
    ``[pursuer]`` (``speed_mps``, ``friction``, ``method``), ``[grid]`` and ``[solver]``.
    Raises ValueError naming the entry at fault.
    """
    if not isinstance(data, dict):
        raise InputError(f"{where} must be a table, got {data!r}")
    unknown = sorted(set(data) - _BASE_KEYS)
    if unknown:
        raise InputError(f"{where}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(sorted(_BASE_KEYS))}")
    if "scenario" in data:
        others = sorted(set(data) - {"scenario"})
        if others:
            raise InputError(f"{where}: scenario = ... names a whole scenario file; give no other keys "
                             f"(got {', '.join(others)})")
        from ..scenario_file import load_scenario_file

        path = Path(data["scenario"])
        if not path.is_absolute() and folder is not None:
            path = Path(folder) / path
        sf = load_scenario_file(path)
        pursuer = None
        if sf.pursuer_model:
            pursuer = {"speed_mps": sf.pursuer_model["speed_mps"], "friction": sf.pursuer_model["friction"],
                       "method": sf.pursuer_model.get("method", "formula")}
        return {"scenario": sf.scenario.to_dict(), "pursuer": pursuer, "cfl": sf.cfl}
    if ("preset" in data) == ("game" in data):
        raise InputError(f"{where}: name exactly one of preset = ... or game = ... (or scenario = \"file.toml\")")
    name = data.get("preset", data.get("game"))
    if not isinstance(name, str):
        raise InputError(f"{where}: preset/game must be a string, got {name!r}")
    if "game" in data and name not in GAMES:
        raise InputError(f"{where}: game must be one of {', '.join(GAMES)}, got {name!r}")
    try:
        scenario = get_preset(name)
    except ValueError as exc:
        raise InputError(f"{where}: {exc}") from None
    params = read_table(data, "parameters", set(parameter_names(scenario.game)), where)
    grid = read_table(data, "grid", _GRID_KEYS, where)
    solver = read_table(data, "solver", _SOLVER_KEYS, where)
    pursuer = read_table(data, "pursuer", set(PURSUER_AXES), where)
    overrides = dict(params)
    for key in ("lo", "hi"):
        if key in grid:
            if not isinstance(grid[key], list):
                raise InputError(f"{where}: grid.{key} must be a list, got {grid[key]!r}")
            overrides[key] = tuple(_angle(v, f"{where}: grid.{key}") for v in grid[key])
    if "shape" in grid:
        overrides["shape"] = _shape(grid["shape"], f"{where}: grid.shape")
    if "periodic" in grid:
        overrides["periodic"] = tuple(grid["periodic"])
    for key in ("horizon", "mode", "scheme", "time_integrator"):
        if key in solver:
            overrides[key] = solver[key]
    for key in ("name", "description"):
        if key in data:
            overrides[key] = str(data[key])
    try:
        scenario = scenario.replace(**overrides) if overrides else scenario
    except (TypeError, ValueError) as exc:
        raise InputError(f"{where}: {exc}") from None
    pmodel = None
    if pursuer:
        missing = sorted({"speed_mps", "friction"} - set(pursuer))
        if missing:
            raise InputError(f"{where}: [pursuer] needs {', '.join(missing)}")
        pmodel = {"speed_mps": _number(pursuer["speed_mps"], f"{where}: pursuer.speed_mps"),
                  "friction": _number(pursuer["friction"], f"{where}: pursuer.friction"),
                  "method": str(pursuer.get("method", "formula"))}
    cfl = solver.get("cfl")
    base = {"scenario": scenario.to_dict(), "pursuer": pmodel, "cfl": None if cfl is None else float(cfl)}
    build_case(base, {})  # the base itself must be a valid problem
    return base


def _shape(value, where):
    if isinstance(value, int) and not isinstance(value, bool):
        return value
    if isinstance(value, (list, tuple)) and value and all(isinstance(n, int) and not isinstance(n, bool)
                                                         for n in value):
        return tuple(value)
    raise InputError(f"{where} must be an integer or a list of integers, got {value!r}")


def build_case(base: dict, values: dict):
    """``(scenario, pursuer_model or None, cfl or None)`` for one case.

    ``values`` maps axis names (:func:`axis_names`) to this case's values.  Raises
    ValueError/TypeError naming the parameter and the value when they make no valid problem.
    """
    sc_dict = dict(base["scenario"])
    game = sc_dict["game"]
    cls = GAMES[game]
    allowed = set(axis_names(game))
    unknown = sorted(set(values) - allowed)
    if unknown:
        raise InputError(f"unknown axis {', '.join(unknown)} for game {game}; allowed: {', '.join(sorted(allowed))}")
    scenario = Scenario(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in sc_dict.items()})
    names = set(parameter_names(game))
    overrides = {k: v for k, v in values.items() if k in names}
    for key in ("shape", "lo", "hi", "periodic"):
        if key in values:
            v = values[key]
            if key == "shape":
                v = _shape(v, "shape")
            elif isinstance(v, (list, tuple)):
                v = tuple(_angle(x, key) if key != "periodic" else x for x in v)
            else:
                raise InputError(f"{key} must be a list with one entry per state, got {v!r}")
            overrides[key] = v
    if "half_width" in values:
        hw = _number(values["half_width"], "half_width")
        if not (math.isfinite(hw) and hw > 0):
            raise InputError(f"half_width must be a number > 0 (m), got {values['half_width']!r}")
        lo, hi = list(overrides.get("lo", scenario.lo)), list(overrides.get("hi", scenario.hi))
        for k in range(min(2, len(lo))):
            lo[k], hi[k] = -hw, hw
        overrides["lo"], overrides["hi"] = tuple(lo), tuple(hi)
    for key in ("horizon", "mode", "scheme", "time_integrator"):
        if key in values:
            overrides[key] = values[key]
    if overrides:
        scenario = scenario.replace(**overrides)
    pursuer = dict(base["pursuer"]) if base.get("pursuer") else {}
    for key in PURSUER_AXES:
        if key in values and key not in names:  # a game whose own parameters are the robot's
            pursuer[key] = values[key]         # speed and friction (slip-aware) takes them as such
    model = None
    if pursuer:
        missing = sorted({"speed_mps", "friction"} - set(pursuer))
        if missing:
            raise InputError(f"the slipping pursuer needs {', '.join(missing)} (give them in [base.pursuer] "
                             "or as axes)")
        clash = sorted((set(cls.pursuer_parameters()) - set(PURSUER_AXES)) & set(values))
        if clash:
            raise InputError(f"give either the slipping pursuer (speed_mps, friction) or {', '.join(clash)}, not both")
        from ..pursuers import with_slipping_pursuer

        scenario, model = with_slipping_pursuer(scenario, pursuer["speed_mps"], pursuer["friction"],
                                                pursuer.get("method", "formula"))
        model = dict(model)
    if set(cls.sweep_axes()) & set(values):
        derived = cls.apply_sweep_axes(dict(scenario.parameters), dict(values), model is not None)
        if derived:
            scenario = scenario.replace(**derived)
    cfl = values.get("cfl", base.get("cfl"))
    if cfl is not None:
        import hjreach

        hjreach.SolverSettings(cfl=cfl)
    return scenario, model, cfl
