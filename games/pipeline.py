"""Former home of the scenario-file loader, the slipping-pursuer substitution and the ``run``
job, kept so that existing imports work; new code imports from the modules named here.

* :mod:`games.scenario_file`: :func:`load_scenario_file`, :class:`ScenarioFile`;
* :mod:`games.pursuers`: :func:`slipping_pursuer_overrides`, :func:`with_slipping_pursuer`;
* :mod:`games.scenario`: :func:`run_scenario`;
* :mod:`games.run_job`: :data:`RUN_DEFAULTS`, :func:`default_run_scenario`,
  :func:`run_pipeline`, :func:`format_run_summary`.
"""
from .pursuers import slipping_pursuer_overrides, with_slipping_pursuer
from .run_job import RUN_DEFAULTS, default_run_scenario, format_run_summary, run_pipeline
from .scenario import run_scenario
from .scenario_file import ScenarioFile, load_scenario_file

__all__ = ["RUN_DEFAULTS", "ScenarioFile", "slipping_pursuer_overrides", "with_slipping_pursuer",
           "load_scenario_file", "run_scenario", "default_run_scenario", "run_pipeline", "format_run_summary",
           "state_units"]


def state_units(game: str) -> dict:
    """Units of the state axes of a registered game: ``{state name: unit}``."""
    from .base import get_game

    cls = get_game(game)
    return dict(zip(cls.state_names, cls.state_units))
