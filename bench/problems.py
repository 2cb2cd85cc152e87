"""The benchmark problems, built the same way for hjreach and for hj_reachability.

Every problem uses the same grid for both tools (same bounds, node counts and periodic
axes; both tools place a non-periodic axis's nodes on ``[lo, hi]`` with both ends and a
periodic axis's on ``[lo, hi)``), the same target (signed distance), the same horizon,
WENO5 in space, TVD-RK2 or RK3 in time, global Lax-Friedrichs dissipation, and the same CFL
number.  hjreach stores float64 (optionally float32); hj_reachability runs in JAX's default
float32.

``air3d``
    The ``air3d`` preset (ToolboxLS's Air3D: two cars in the evader's frame, speeds 5 and
    5 m/s, turn bounds 1 and 1 rad/s, capture radius 5 m) on ``[-6, 20] x [-10, 10] x
    [0, 2 pi)`` with ``n^3`` nodes, tube to 2.8 s; hj_reachability's ``systems.Air3d()`` is
    the same game.
``hc``
    The Homicidal Chauffeur of the ``hc-whole-plane`` preset (v1 = 2, v2 = 0.5 m/s, R = 2 m,
    l = 0.5 m) on ``[-6, 6]^2`` with ``n^2`` nodes, tube to 2 s (the preset's 10 s only fills
    the domain; 2 s keeps the run short and the set inside it).
``car4d``
    The 4-D car of :mod:`bench.car4d` on ``n^4`` nodes, tube to 2 s.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

CFL = 0.75
HC_HORIZON = 2.0
CAR4D_HORIZON = 2.0
INTEGRATORS = {"rk2": 2, "rk3": 3}


@dataclass
class Problem:
    game: str
    n: int
    integrator: str
    lo: tuple
    hi: tuple
    periodic: tuple
    horizon: float

    @property
    def shape(self):
        return (self.n,) * len(self.lo)

    @property
    def size(self):
        return int(np.prod(self.shape))

    @property
    def stages(self):
        return INTEGRATORS[self.integrator]

    def label(self):
        return f"{self.game} {'x'.join(map(str, self.shape))} {self.integrator}"


def problem(game, n, integrator):
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator must be one of {', '.join(INTEGRATORS)}, got {integrator!r}")
    if game == "air3d":
        return Problem(game, n, integrator, (-6.0, -10.0, 0.0), (20.0, 10.0, 2 * math.pi), (False, False, True), 2.8)
    if game == "hc":
        return Problem(game, n, integrator, (-6.0, -6.0), (6.0, 6.0), (False, False), HC_HORIZON)
    if game == "car4d":
        from .car4d import DOMAIN

        return Problem(game, n, integrator, DOMAIN[0], DOMAIN[1], DOMAIN[2], CAR4D_HORIZON)
    raise ValueError(f"game must be air3d, hc or car4d, got {game!r}")


# ----------------------------------------------------------------------------- hjreach
def hjreach_setup(prob, dtype="float64"):
    """``(grid, dynamics, target, horizon, settings)`` for :func:`hjreach.solve`."""
    import hjreach
    from games.presets import get_preset

    settings = hjreach.SolverSettings(scheme="weno5", time_integrator=prob.integrator, cfl=CFL,
                                      dissipation="global", dtype=dtype)
    if prob.game == "air3d":
        grid, dyn, target, _ = get_preset("air3d").replace(shape=prob.shape).build()
    elif prob.game == "hc":
        grid, dyn, target, _ = get_preset("hc-whole-plane").replace(shape=prob.shape, lo=prob.lo, hi=prob.hi).build()
    else:
        from .car4d import Car4D, target as car_target

        grid = hjreach.Grid(prob.lo, prob.hi, prob.shape, prob.periodic)
        dyn = Car4D()
        target = car_target(grid.coordinates())
    assert grid.shape == prob.shape and tuple(grid.periodic) == tuple(prob.periodic)
    return grid, dyn, target, prob.horizon, settings


# ----------------------------------------------------------------------------- hj_reachability
def _hc_dynamics(v1=2.0, v2=0.5, R=2.0):
    import hj_reachability as hj
    import jax.numpy as jnp

    w = v1 / R

    class _HomicidalChauffeur(hj.ControlAndDisturbanceAffineDynamics):
        """The evader (the control, maximising) picks a velocity in the disc of radius v2;
        the pursuer (the disturbance, minimising) turns, |phi| <= 1."""

        def __init__(self):
            super().__init__("max", "min", hj.sets.Ball(jnp.zeros(2), v2),
                             hj.sets.Box(jnp.array([-1.0]), jnp.array([1.0])))

        def open_loop_dynamics(self, state, time):
            return jnp.array([0.0, -v1])

        def control_jacobian(self, state, time):
            return jnp.eye(2)

        def disturbance_jacobian(self, state, time):
            return jnp.array([[w * state[1]], [-w * state[0]]])

    return _HomicidalChauffeur()


def hj_setup(prob):
    """``(settings, dynamics, grid, values)`` for ``hj_reachability.step`` (float32)."""
    import hj_reachability as hj
    import jax.numpy as jnp
    from hj_reachability import time_integration
    from hj_reachability.finite_differences import upwind_first

    periodic = tuple(k for k, p in enumerate(prob.periodic) if p)
    grid = hj.Grid.from_lattice_parameters_and_boundary_conditions(
        hj.sets.Box(np.array(prob.lo), np.array(prob.hi)), prob.shape, periodic_dims=periodic or None)
    if prob.game == "air3d":
        dyn = hj.systems.Air3d()
        values = jnp.linalg.norm(grid.states[..., :2], axis=-1) - 5.0
    elif prob.game == "hc":
        dyn = _hc_dynamics()
        values = jnp.linalg.norm(grid.states[..., :2], axis=-1) - 0.5
    else:
        from .car4d import hj_dynamics

        dyn = hj_dynamics()
        values = jnp.linalg.norm(grid.states[..., :2], axis=-1) - 1.0
    integrator = {"rk2": time_integration.second_order_total_variation_diminishing_runge_kutta,
                  "rk3": time_integration.third_order_total_variation_diminishing_runge_kutta}[prob.integrator]
    settings = hj.SolverSettings(upwind_scheme=upwind_first.WENO5,
                                 artificial_dissipation_scheme=hj.artificial_dissipation.global_lax_friedrichs,
                                 hamiltonian_postprocessor=hj.solver.backwards_reachable_tube,
                                 time_integrator=integrator, CFL_number=CFL)
    return settings, dyn, grid, values


def hj_steps(prob, dyn, grid):
    """Steps hj_reachability takes: its step is ``CFL / max_x sum_i alpha_i(x) / dx_i`` (the
    bounds of these games do not depend on V), the last one shortened to land on the
    horizon."""
    import hj_reachability as hj

    alpha = hj.utils.multivmap(lambda s: dyn.partial_max_magnitudes(s, 0.0, 0.0, None),
                               np.arange(grid.ndim))(grid.states)
    bound = float(np.max(np.sum(np.asarray(alpha, dtype=np.float64) / np.array(grid.spacings, dtype=np.float64),
                                axis=-1)))
    return int(math.ceil(prob.horizon / (CFL / bound) - 1e-9))
