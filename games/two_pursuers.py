"""Two pursuers against one evader: a 6-D game of Dubins cars in the evader's frame.

Two pursuers (players 1a and 1b, each a Dubins car with speed ``v1`` and turn rate
``|w1| <= w1_max``) chase one evader (player 2, speed ``v2``, ``|w2| <= w2_max``).  Capture
occurs when *either* pursuer comes within ``l`` of the evader.  It extends the two-cars game
(:mod:`games.two_cars`, the dissertation's section 6.1.2) in its evader frame (ToolboxLS's
Air3D) to a second pursuer; it is a benchmark of the solver in six dimensions (OptimizedDP's
authors report a 6-D two-versus-one game at 25^6 nodes).

State ``(x1, y1, psi1, x2, y2, psi2)``: each pursuer's position in the evader's body frame
(evader at the origin heading ``+x``) and its heading relative to the evader's::

    xdot_i = -v2 + v1 cos psi_i + w2 y_i,   ydot_i = v1 sin psi_i - w2 x_i,   psidot_i = w1_i - w2

Both pursuers' coordinates turn with the evader's one control ``w2``.  With the pursuers
minimising and the evader maximising ``p . f``, and
``sigma = sum_i (p_xi y_i - p_yi x_i - p_psii)``::

    H = sum_i [p_xi (-v2 + v1 cos psi_i) + p_yi v1 sin psi_i - w1_max |p_psii|] + w2_max |sigma|

The target is the union of the two capture cylinders,
``min(sqrt(x1^2 + y1^2), sqrt(x2^2 + y2^2)) - l``.  With one pursuer out of reach the
value near the other's capture set does not depend on the far pursuer's coordinates
(``p`` of those axes is zero), ``sigma`` reduces to the two-cars one and the 6-D set's
slice is the 3-D Air3D set of the near pursuer (checked in ``tests/test_two_pursuers.py``).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from hjreach import Dynamics

from . import _checks

__all__ = ["TwoPursuers", "hamiltonian", "partial_bounds", "DOMAIN", "HORIZON"]

#: The benchmark problem: Air3D's numbers (speeds 5 and 5 m/s, turn bounds 1 and 1 rad/s,
#: capture radius 5 m) and each pursuer on Air3D's domain, tube to 1 s.
DOMAIN = ((-6.0, -10.0, 0.0, -6.0, -10.0, 0.0),
          (20.0, 10.0, 2 * math.pi, 20.0, 10.0, 2 * math.pi),
          (False, False, True, False, False, True))
HORIZON = 1.0

# params = [v1, v2, w1_max, w2_max, l]


@njit(cache=True)
def hamiltonian(x, p, params):
    v1 = params[0]
    v2 = params[1]
    sigma = (p[0] * x[1] - p[1] * x[0] - p[2]) + (p[3] * x[4] - p[4] * x[3] - p[5])
    return (p[0] * (-v2 + v1 * math.cos(x[2])) + p[1] * v1 * math.sin(x[2])
            + p[3] * (-v2 + v1 * math.cos(x[5])) + p[4] * v1 * math.sin(x[5])
            - params[2] * (abs(p[2]) + abs(p[5])) + params[3] * abs(sigma))


@njit(cache=True)
def partial_bounds(x, p_lo, p_hi, params):
    """The largest ``|xdot_i|`` over all inputs (the bounds ignore the costate)."""
    v1 = params[0]
    v2 = params[1]
    w1 = params[2]
    w2 = params[3]
    return (abs(-v2 + v1 * math.cos(x[2])) + w2 * abs(x[1]), abs(v1 * math.sin(x[2])) + w2 * abs(x[0]), w1 + w2,
            abs(-v2 + v1 * math.cos(x[5])) + w2 * abs(x[4]), abs(v1 * math.sin(x[5])) + w2 * abs(x[3]), w1 + w2)


class TwoPursuers(Dynamics):
    """Two Dubins pursuers against one Dubins evader, evader's frame (6-D).

    Parameters
    ----------
    v1, v2 : float
        Speed of each pursuer and of the evader (m/s), ``> 0``.
    w1_max, w2_max : float
        Turn-rate bounds of each pursuer and of the evader (rad/s), ``>= 0``.
    l : float
        Capture radius (m), ``> 0``.
    """

    name = "two-pursuers"
    state_names = ("x1", "y1", "psi1", "x2", "y2", "psi2")
    parameter_names = ("v1", "v2", "w1_max", "w2_max", "l")
    bounds_depend_on_p = False
    hamiltonian = staticmethod(hamiltonian)
    partial_bounds = staticmethod(partial_bounds)

    def __init__(self, v1: float = 5.0, v2: float = 5.0, w1_max: float = 1.0, w2_max: float = 1.0,
                 l: float = 5.0):
        self.v1 = _checks.number("v1", v1, positive=True)
        self.v2 = _checks.number("v2", v2, positive=True)
        self.w1_max = _checks.number("w1_max", w1_max, nonnegative=True)
        self.w2_max = _checks.number("w2_max", w2_max, nonnegative=True)
        self.l = _checks.number("l", l, positive=True)
        super().__init__([self.v1, self.v2, self.w1_max, self.w2_max, self.l])

    def parameters(self) -> dict:
        return {"v1": self.v1, "v2": self.v2, "w1_max": self.w1_max, "w2_max": self.w2_max, "l": self.l}

    @property
    def capture_radius(self) -> float:
        return self.l

    def target(self, grid) -> np.ndarray:
        """Union of the two capture cylinders (negative inside), on a 6-D grid."""
        if grid.ndim != 6:
            raise ValueError(f"the two-pursuers game needs a 6-D grid, got {grid.ndim}-D")
        ax = grid.axes
        x1, y1 = ax[0][:, None, None, None, None, None], ax[1][None, :, None, None, None, None]
        x2, y2 = ax[3][None, None, None, :, None, None], ax[4][None, None, None, None, :, None]
        d1 = np.hypot(x1, y1)
        d2 = np.hypot(x2, y2)
        return np.broadcast_to(np.minimum(d1, d2) - self.l, grid.shape).astype(np.float64)
