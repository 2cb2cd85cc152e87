"""ToolboxLS's Air3D game written independently of games/, for the kernel comparison tests.

State: the pursuer relative to the evader, in the evader's frame; the evader (a, speed va,
turn bound ua) maximises, the pursuer (b, vb, ub) minimises.  params = (va, vb, ua, ub).
"""
import math

import numpy as np
from numba import njit

import hjreach


@njit(cache=True)
def air3d_hamiltonian(x, p, prm):
    va, vb, ua, ub = prm[0], prm[1], prm[2], prm[3]
    return (p[0] * (-va + vb * math.cos(x[2])) + p[1] * vb * math.sin(x[2])
            + ua * abs(x[1] * p[0] - x[0] * p[1] - p[2]) - ub * abs(p[2]))


@njit(cache=True)
def air3d_bounds(x, p_lo, p_hi, prm):
    va, vb, ua, ub = prm[0], prm[1], prm[2], prm[3]
    return (abs(-va + vb * math.cos(x[2])) + abs(ua * x[1]),
            abs(vb * math.sin(x[2])) + abs(ua * x[0]),
            ua + ub)


class Air3DReference(hjreach.Dynamics):
    name = "air3d-reference"
    state_names = ("x", "y", "psi")
    hamiltonian = air3d_hamiltonian
    partial_bounds = air3d_bounds
    bounds_depend_on_p = False

    def __init__(self, va=5.0, vb=5.0, ua=1.0, ub=1.0):
        super().__init__(np.array([va, vb, ua, ub]))


# The same game through the generic control-affine route.
from hjreach.control_affine import ControlAffineDynamics, box_inputs  # noqa: E402


@njit(cache=True)
def air3d_drift(x, prm):
    return (-prm[0] + prm[1] * math.cos(x[2]), prm[1] * math.sin(x[2]), 0.0)


@njit(cache=True)
def air3d_pursuer_matrix(x, prm):  # the pursuer b turns the relative heading
    return ((0.0,), (0.0,), (1.0,))


@njit(cache=True)
def air3d_evader_matrix(x, prm):  # the evader a owns the frame
    return ((x[1],), (-x[0],), (-1.0,))


class Air3DControlAffine(ControlAffineDynamics):
    state_names = ("x", "y", "psi")
    drift = air3d_drift
    pursuer_matrix = air3d_pursuer_matrix
    evader_matrix = air3d_evader_matrix

    def __init__(self, va=5.0, vb=5.0, ua=1.0, ub=1.0):
        super().__init__([va, vb], box_inputs([-ub], [ub]), box_inputs([-ua], [ua]))
