"""A 4-D control-affine reach game for the scaling benchmark: a car with speed control.

State ``(x, y, theta, v)``: position (m), heading (rad, periodic) and speed (m/s).  The car
(the minimising player) steers and accelerates, ``|u1|, |u2| <= 1``; a bounded disturbance
(the maximising player) pushes its position, ``|d1|, |d2| <= d_max``::

    xdot = v cos(theta) + d1,  ydot = v sin(theta) + d2,  thetadot = w_max u1,  vdot = a_max u2

Target: the disc of radius ``r`` around the origin (all headings and speeds).  The tube is
the set of states from which the car reaches the disc within the horizon whatever the
disturbance does.  :class:`Car4D` is the hjreach game (through
:class:`hjreach.control_affine.ControlAffineDynamics`); :func:`hj_dynamics` builds the same
game for hj_reachability.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from hjreach.control_affine import ControlAffineDynamics, box_inputs

__all__ = ["Car4D", "DOMAIN", "hj_dynamics"]

#: Domain of the benchmark: x, y in [-5, 5] m, theta in [0, 2 pi), v in [0.5, 2.5] m/s.
DOMAIN = ((-5.0, -5.0, 0.0, 0.5), (5.0, 5.0, 2.0 * math.pi, 2.5), (False, False, True, False))


@njit(cache=True)
def car4d_drift(x, prm):
    return (x[3] * math.cos(x[2]), x[3] * math.sin(x[2]), 0.0, 0.0)


@njit(cache=True)
def car4d_control(x, prm):
    return ((0.0, 0.0), (0.0, 0.0), (prm[0], 0.0), (0.0, prm[1]))


@njit(cache=True)
def car4d_disturbance(x, prm):
    return ((1.0, 0.0), (0.0, 1.0), (0.0, 0.0), (0.0, 0.0))


class Car4D(ControlAffineDynamics):
    """The 4-D car of the module docstring; ``w_max`` (rad/s), ``a_max`` (m/s^2), ``d_max`` (m/s)."""

    state_names = ("x", "y", "theta", "v")
    drift = car4d_drift
    pursuer_matrix = car4d_control
    evader_matrix = car4d_disturbance
    name = "car4d"

    def __init__(self, w_max=1.0, a_max=1.0, d_max=0.2):
        self.w_max, self.a_max, self.d_max = float(w_max), float(a_max), float(d_max)
        super().__init__([self.w_max, self.a_max], box_inputs([-1.0, -1.0], [1.0, 1.0]),
                         box_inputs([-self.d_max] * 2, [self.d_max] * 2))

    def parameters(self):
        return {"w_max": self.w_max, "a_max": self.a_max, "d_max": self.d_max}


def hj_dynamics(w_max=1.0, a_max=1.0, d_max=0.2):
    """The same game as an ``hj_reachability`` control- and disturbance-affine system."""
    import hj_reachability as hj
    import jax.numpy as jnp

    class _Car4D(hj.ControlAndDisturbanceAffineDynamics):
        def __init__(self):
            super().__init__("min", "max", hj.sets.Box(jnp.array([-1.0, -1.0]), jnp.array([1.0, 1.0])),
                             hj.sets.Box(jnp.array([-d_max, -d_max]), jnp.array([d_max, d_max])))

        def open_loop_dynamics(self, state, time):
            return jnp.array([state[3] * jnp.cos(state[2]), state[3] * jnp.sin(state[2]), 0.0, 0.0])

        def control_jacobian(self, state, time):
            return jnp.array([[0.0, 0.0], [0.0, 0.0], [w_max, 0.0], [0.0, a_max]])

        def disturbance_jacobian(self, state, time):
            return jnp.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0]])

    return _Car4D()


def target(coords, radius=1.0):
    """Signed distance to the target disc from coordinate arrays ``(x, y, ...)``."""
    return np.sqrt(coords[0] ** 2 + coords[1] ** 2) - radius
