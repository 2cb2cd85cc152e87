"""Pursuit-evasion games for hjreach: the seed's chapter VI.

* :mod:`games.homicidal_chauffeur`: the Homicidal Chauffeur (6.1), criterion (6.2)/(6.7) and
  Isaacs' barrier;
* :mod:`games.two_cars`: the game of two cars (6.3) in the pursuer's or the evader's frame
  (ToolboxLS's Air3D);
* :mod:`games.presets`: named problems (``air3d``, ``two-cars-fig6.16``, ``hc-limited``, ...)
  and :func:`solve_preset`, with the domain boundary-touch check;
* :mod:`games.simulate`: both players in the world frame, strategies and capture detection.
"""
from .homicidal_chauffeur import HomicidalChauffeur, whole_plane_capture, whole_plane_capture_slip
from .presets import GAMES, PRESETS, Scenario, get_preset, solve_preset, solve_scenario
from .simulate import KinematicCar, HolonomicPlayer, simulate_game, simulate_from_state
from .two_cars import TwoCars

__all__ = [
    "HomicidalChauffeur", "TwoCars", "whole_plane_capture", "whole_plane_capture_slip",
    "GAMES", "PRESETS", "Scenario", "get_preset", "solve_preset", "solve_scenario",
    "KinematicCar", "HolonomicPlayer", "simulate_game", "simulate_from_state",
]
