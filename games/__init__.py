"""Pursuit-evasion games for hjreach: the dissertation's chapter VI.

* :mod:`games.base`: the :class:`~games.base.Game` contract every game follows and the
  registry (:data:`~games.base.GAMES`); a new game is one file;
* :mod:`games.homicidal_chauffeur`: the Homicidal Chauffeur (6.1), criterion (6.2)/(6.7) and
  Isaacs' barrier; :mod:`games.hc_sweep`: its bounded/unbounded sweep;
* :mod:`games.two_cars`: the game of two cars (6.3) in the pursuer's or the evader's frame
  (ToolboxLS's Air3D);
* :mod:`games.scenario`: a problem as data (:class:`~games.scenario.Scenario`), the preset
  registry and solving; :mod:`games.presets`: the built-in presets (data);
  :mod:`games.scenario_file`: TOML scenario files;
* :mod:`games.pursuers`: substituting the pursuer (the slipping robot's equivalent car) and
  the validation pursuer models;
* :mod:`games.simulate`: both players in the world frame, strategies and capture detection;
* :mod:`games.validate` (with :mod:`~games.sampling`, :mod:`~games.joint_play`,
  :mod:`~games.validation_report`): checking a set by closed-loop simulation;
* :mod:`games.run_job`: the ``hjreach run`` job.

A new game is one file: a module of this package whose class sets ``PARAMETERS`` (the
:class:`~games.base.Game` contract) is imported here when the package is, so its game and
presets are registered without editing this file (:func:`_discover_games`).
"""
import re as _re
from pathlib import Path as _Path

from .base import GAMES, Game, NamedStart, Parameter, get_game, load_plugins, make_game, register
from .homicidal_chauffeur import HomicidalChauffeur, whole_plane_capture, whole_plane_capture_slip
from .two_cars import TwoCars
from .scenario import PRESETS, Scenario, get_preset, solve_preset, solve_scenario  # noqa: E402
from . import presets  # noqa: E402,F401  (registers the built-in presets)
from .simulate import KinematicCar, HolonomicPlayer, simulate_game, simulate_from_state  # noqa: E402

_GAME_MODULE = _re.compile(r"^[ \t]+PARAMETERS[ \t]*=", _re.M)


def _discover_games() -> list:
    """Import every module of this package that defines a game (a class body setting
    ``PARAMETERS``); returns their names.  Only the text is read to decide, so modules that
    define no game are not imported."""
    import importlib

    found = []
    for path in sorted(_Path(__file__).resolve().parent.glob("*.py")):
        if path.stem.startswith("_") or path.stem == "base":
            continue
        try:
            text = path.read_text(encoding="utf-8")
        except OSError:
            continue
        if _GAME_MODULE.search(text):
            importlib.import_module(f"{__name__}.{path.stem}")
            found.append(path.stem)
    return found


_discover_games()

__all__ = [
    "Game", "Parameter", "NamedStart", "GAMES", "register", "get_game", "make_game", "load_plugins",
    "HomicidalChauffeur", "TwoCars", "whole_plane_capture", "whole_plane_capture_slip",
    "PRESETS", "Scenario", "get_preset", "solve_preset", "solve_scenario",
    "KinematicCar", "HolonomicPlayer", "simulate_game", "simulate_from_state",
]
