"""Wheeled mobile robot subject to wheel slip: parameters, traction, dynamics, controllers, and the
equivalent kinematic pursuer used by the games.

Modules: :mod:`wmr.params` (robot parameters), :mod:`wmr.traction` (Magic formula and linear
traction), :mod:`wmr.model` (slipping and rolling robots, :func:`wmr.model.simulate`),
:mod:`wmr.esc` (sliding-mode extremum-seeking turn, velocity control, lateral traction observer,
force tracking), :mod:`wmr.equivalent` (minimum turning radius, Table I), :mod:`wmr.pursuer`
(slipping pursuer for game simulations), :mod:`wmr.scenarios` (named, runnable seed scenarios).
"""

from .params import DEFAULT, RobotParams
from .traction import LATERAL, LONGITUDINAL, MagicFormula
from .model import STATE_NAMES, RollingRobot, SimRecord, SlippingRobot, simulate

__all__ = ["DEFAULT", "RobotParams", "LATERAL", "LONGITUDINAL", "MagicFormula", "STATE_NAMES",
           "RollingRobot", "SimRecord", "SlippingRobot", "simulate"]
