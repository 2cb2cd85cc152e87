"""Named problems (presets) of the seed's chapter VI, and solving them.

A :class:`Scenario` is a whole reachability problem as data: the game and its parameters,
the grid, the horizon, the mode and the numerical scheme.  :data:`PRESETS` maps names to
scenarios; :func:`solve_preset` and :func:`solve_scenario` build the grid, game and target,
call :func:`hjreach.solve`, record the game in the result's metadata and then check whether
the computed set touches a non-periodic domain edge (the usual silent error of grid-based
reachability).  A touch is reported as a :class:`DomainClippingWarning` and in
``result.metadata["boundary_touch"]``.

Presets and the choices behind them
-----------------------------------
``air3d``
    Exactly ToolboxLS's ``air3D`` example: evader frame, speeds 5 and 5 m/s, turn bounds 1
    and 1 rad/s, capture radius 5 m, domain ``[-6, 20] x [-10, 10] x [0, 2 pi)``, grid
    51 x 40 x 50, tube to horizon 2.8 s.  (ToolboxLS runs it at its "medium" accuracy; the
    preset uses WENO5 + TVD-RK3.)  The set lies inside that domain, and with equal speeds it
    has practically stopped growing by 2.1 s.
``two-cars-fig6.3``
    The same game in the pursuer's frame (the seed's Fig. 6.3).  In this frame the set
    reaches ``|y| = 11.2`` m, past ToolboxLS's ``|y| <= 10``, so the domain is widened to
    ``[-6, 20] x [-14, 14]`` with the same spacing (51 x 56 x 50).
``two-cars-fig6.16``
    Fig. 6.16: ``v1 = v2 = 2`` m/s, ``R1 = 1.3`` m, ``R2 = 2`` m, ``l = 0.48`` m, pursuer's frame.
    The seed gives no horizon.  With equal speeds the tube converges (an evader not caught
    early turns away for good); it stops growing by about 4 s, so the horizon is 5 s, the
    converged set.  It spans about ``-0.5 <= x <= 4.3``, ``|y| <= 2`` m; the domain
    ``[-3, 7] x [-4, 4]`` leaves at least 2 m on every side.
``two-cars-fig6.17``
    Fig. 6.17: ``v1 = 3``, ``v2 = 2`` m/s, ``R1 = 8.8`` m, ``R2 = 2`` m, ``l = 0.48`` m.  Although
    the pursuer is faster, the evader out-turns it every time it comes close, and this tube
    converges too (by about 3 s); horizon 4 s, the same domain as Fig. 6.16, which again
    holds the set (about ``-0.3 <= x <= 3.7``, ``|y| <= 2`` m) with a 2 m margin.
``hc-whole-plane``
    Section 6.1.1: ``v1 = 2``, ``v2 = 0.5`` m/s, ``R = 2`` m, ``l = 0.5`` m.  Criterion (6.2)
    holds, so the tube grows until it fills any bounded domain and the touch report is then
    expected.  The domain must leave room for the pursuer's swerve: on ``[-5, 5]^2`` the tube
    stalls at a third of the domain, and the time to capture from the seed's Fig. 6.2 start
    (evader 1 m behind the pursuer, about 9.3 s) only stops changing at ``[-10, 10]^2``.  The
    horizon of 12 s covers that start and fills the domain.
``hc-limited``
    Fig. 6.15: ``v1 = 2``, ``v2 = 1.5`` m/s, ``R = 1.3`` m, ``l = 0.24`` m.  (6.2) fails and the
    capture region is bounded by Isaacs' barrier (:func:`~games.homicidal_chauffeur.isaacs_capture_region`):
    only a little larger than the capture circle, reaching 0.38 m ahead of the pursuer.  The
    domain ``[-0.8, 0.8]^2`` at 0.01 m spacing resolves it, and it has converged by 1 s;
    horizon 1.5 s.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, fields, replace
from types import MappingProxyType
from typing import Mapping

import numpy as np

import hjreach
from hjreach import shapes as _shapes

from .homicidal_chauffeur import HomicidalChauffeur
from .two_cars import TwoCars

__all__ = [
    "GAMES",
    "PRESETS",
    "Scenario",
    "DomainClippingWarning",
    "make_game",
    "get_preset",
    "list_presets",
    "solve_scenario",
    "solve_preset",
    "check_boundary",
    "hc_sweep",
    "subcell_volume",
    "reach_along",
    "format_hc_sweep",
]

#: Game registry: name -> Dynamics class (constructed with keyword parameters).
GAMES = {"homicidal-chauffeur": HomicidalChauffeur, "two-cars": TwoCars}

#: Keyword pairs of which a game accepts only one (a turn bound as a rate or a radius).
_ALTERNATIVES = {"R1": "w1_max", "w1_max": "R1", "R2": "w2_max", "w2_max": "R2"}

#: Keywords of :func:`solve_scenario` that :func:`solve_preset` passes through.
SOLVE_OPTIONS = ("settings", "progress", "times", "keep", "convergence_tol", "hitting_time",
                 "obstacle", "max_steps", "warn")


class DomainClippingWarning(UserWarning):
    """The computed set reaches a non-periodic edge of the domain."""


def make_game(game: str, parameters: Mapping):
    """Construct game ``game`` (a :data:`GAMES` name) from keyword ``parameters``."""
    if game not in GAMES:
        raise ValueError(f"game must be one of {', '.join(GAMES)}, got {game!r}")
    cls = GAMES[game]
    unknown = sorted(set(parameters) - set(cls.parameter_names))
    if unknown:
        raise ValueError(f"unknown parameter(s) {', '.join(unknown)} for game {game}; "
                         f"allowed: {', '.join(cls.parameter_names)}")
    return cls(**dict(parameters))


@dataclass(frozen=True)
class Scenario:
    """A reachability problem as data.

    Parameters
    ----------
    name : str
        Preset name (or a label).
    game : str
        A :data:`GAMES` name.
    parameters : mapping
        Keyword parameters of the game (see its class).
    lo, hi, shape, periodic : sequences
        The grid (see :class:`hjreach.Grid`), in the game's state order.
    horizon : float
        Time-to-go (s) the set is computed to.
    mode : {"brt", "brs"}
        Tube or set.
    scheme, time_integrator : str
        Spatial scheme and TVD Runge-Kutta order (see :class:`hjreach.SolverSettings`).
    description : str
    target : dict, optional
        A shape spec (:mod:`hjreach.shapes`) replacing the game's capture set; ``{type =
        "game"}`` inside it stands for the game's own target (e.g. a union with it).
    obstacles : sequence of dict
        Shape specs of states the pursuer may not enter (reach-avoid); their union is the
        obstacle.  Shapes may move (``velocity``).
    dissipation : {"global", "local", "locallocal"}
        Lax-Friedrichs variant (:class:`hjreach.SolverSettings`).
    convergence_tol : float, optional
        Stop once the largest change of ``V`` per second falls below this (the tube has
        converged; the result's metadata then says ``converged``).
    """

    name: str
    game: str
    parameters: Mapping
    lo: tuple
    hi: tuple
    shape: tuple
    periodic: tuple
    horizon: float
    mode: str = "brt"
    scheme: str = "weno5"
    time_integrator: str = "rk3"
    description: str = ""
    target: object = None
    obstacles: tuple = ()
    dissipation: str = "global"
    convergence_tol: float = None
    _dynamics: object = field(default=None, init=False, repr=False, compare=False)
    _grid: object = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        params = MappingProxyType(dict(self.parameters))
        object.__setattr__(self, "parameters", params)
        dyn = make_game(self.game, params)
        ndim = dyn.ndim
        shape = self.shape
        if isinstance(shape, (int, np.integer)) and not isinstance(shape, bool):
            shape = (int(shape),) * ndim
        for key, value in (("shape", shape), ("lo", self.lo), ("hi", self.hi), ("periodic", self.periodic)):
            if np.ndim(value) != 1 or len(value) != ndim:
                raise ValueError(f"{key} must have {ndim} entries ({', '.join(dyn.state_names)}) for game "
                                 f"{self.game}, got {value!r}")
        grid = hjreach.Grid(self.lo, self.hi, shape, self.periodic)
        if grid.ndim != ndim:
            raise ValueError(f"the grid has {grid.ndim} axes but game {self.game} has {ndim} states "
                             f"({', '.join(dyn.state_names)})")
        try:
            horizon = float(self.horizon)
        except (TypeError, ValueError):
            raise TypeError(f"horizon must be a number of seconds, got {self.horizon!r}") from None
        if not (math.isfinite(horizon) and horizon > 0):
            raise ValueError(f"horizon must be a finite number > 0, got {self.horizon!r}")
        if self.mode not in hjreach.MODES:
            raise ValueError(f"mode must be one of {', '.join(hjreach.MODES)}, got {self.mode!r}")
        hjreach.SolverSettings(scheme=self.scheme, time_integrator=self.time_integrator,
                               dissipation=self.dissipation)
        if self.convergence_tol is not None:
            try:
                tol = float(self.convergence_tol)
            except (TypeError, ValueError):
                tol = math.nan
            if not (math.isfinite(tol) and tol > 0):
                raise ValueError(f"convergence_tol must be a number > 0 (per second), got {self.convergence_tol!r}")
            object.__setattr__(self, "convergence_tol", tol)
        obstacles = self.obstacles
        if isinstance(obstacles, dict):
            obstacles = (obstacles,)
        object.__setattr__(self, "obstacles", tuple(dict(o) if isinstance(o, Mapping) else o
                                                    for o in (obstacles or ())))
        if self.target is not None and not isinstance(self.target, Mapping):
            raise ValueError(f"target must be a shape table (see hjreach.shapes), got {self.target!r}")
        if (self.target is not None or self.obstacles) and self.mode != "brt" and (
                _shapes.is_moving(self.target) or any(_shapes.is_moving(o) for o in self.obstacles)):
            raise ValueError("moving targets or obstacles need mode = 'brt' (a tube)")
        for name, value in (("lo", grid.lo), ("hi", grid.hi), ("shape", grid.shape),
                            ("periodic", grid.periodic), ("horizon", horizon),
                            ("_dynamics", dyn), ("_grid", grid)):
            object.__setattr__(self, name, value)
        if self.target is not None or self.obstacles:
            self.sets()                                   # refuse bad shapes now, naming them

    # ------------------------------------------------------------------ building
    @property
    def dynamics(self):
        """The game object (validated on construction)."""
        return self._dynamics

    @property
    def grid(self) -> hjreach.Grid:
        return self._grid

    def settings(self, **kwargs) -> hjreach.SolverSettings:
        """Solver settings with this scenario's scheme, integrator and dissipation (``kwargs``
        add e.g. ``cfl``)."""
        kwargs.setdefault("dissipation", self.dissipation)
        return hjreach.SolverSettings(scheme=self.scheme, time_integrator=self.time_integrator, **kwargs)

    def sets(self):
        """``(target, obstacle or None)``: arrays, or :class:`hjreach.TimeVarying` for moving ones."""
        grid, names = self._grid, self._dynamics.state_names
        game_target = self._dynamics.target(grid)
        if self.target is None:
            target = game_target
        else:
            target = _shapes.build_set(self.target, grid, state_names=names, horizon=self.horizon,
                                       game_target=game_target, where="target")
        obstacle = None
        if self.obstacles:
            spec = (self.obstacles[0] if len(self.obstacles) == 1
                    else {"type": "union", "sets": [dict(o) for o in self.obstacles]})
            obstacle = _shapes.build_set(spec, grid, state_names=names, horizon=self.horizon, where="obstacles")
        return target, obstacle

    def build(self):
        """``(grid, dynamics, target, horizon)`` ready for :func:`hjreach.solve` (the target
        may be a :class:`hjreach.TimeVarying`; the obstacle comes from :meth:`sets`)."""
        return self._grid, self._dynamics, self.sets()[0], self.horizon

    def replace(self, **overrides) -> "Scenario":
        """A copy with scenario fields (``lo``, ``hi``, ``shape``, ``periodic``, ``horizon``,
        ``mode``, ``scheme``, ``time_integrator``, ``name``, ``description``) or game
        parameters replaced.  Giving ``R1`` drops a preset's ``w1_max`` and vice versa."""
        own = {f.name for f in fields(self) if f.init and f.name not in ("game", "parameters")}
        allowed = set(GAMES[self.game].parameter_names)
        unknown = sorted(set(overrides) - own - allowed)
        if unknown:
            raise TypeError(f"unknown override(s) {', '.join(unknown)} for a {self.game} scenario; "
                            f"allowed: {', '.join(sorted(own | allowed))}")
        params = dict(self.parameters)
        for key in sorted(overrides.keys() & allowed):
            alt = _ALTERNATIVES.get(key)
            if alt in overrides:
                raise ValueError(f"give either {key} or {alt}, not both "
                                 f"(got {key}={overrides[key]!r}, {alt}={overrides[alt]!r})")
            params.pop(alt, None)
            params[key] = overrides[key]
        changes = {k: v for k, v in overrides.items() if k in own}
        return replace(self, parameters=params, **changes)

    def to_dict(self) -> dict:
        """JSON-friendly description (for metadata and scenario files)."""
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.init}
        out["parameters"] = dict(self.parameters)
        for k in ("lo", "hi", "shape", "periodic"):
            out[k] = list(out[k])
        out["obstacles"] = [dict(o) for o in self.obstacles]
        return out


# --------------------------------------------------------------------------- presets

_TWO_PI = 2.0 * math.pi
_AIR3D = dict(v1=5.0, v2=5.0, w1_max=1.0, w2_max=1.0, l=5.0)

PRESETS = MappingProxyType({s.name: s for s in (
    Scenario("air3d", "two-cars", {**_AIR3D, "frame": "evader"},
             lo=(-6.0, -10.0, 0.0), hi=(20.0, 10.0, _TWO_PI), shape=(51, 40, 50),
             periodic=(False, False, True), horizon=2.8,
             description="ToolboxLS air3D: two cars in the evader's frame, speeds 5, 5 m/s, "
                         "turn bounds 1, 1 rad/s, capture radius 5 m"),
    Scenario("two-cars-fig6.3", "two-cars", {**_AIR3D, "frame": "pursuer"},
             lo=(-6.0, -14.0, 0.0), hi=(20.0, 14.0, _TWO_PI), shape=(51, 56, 50),
             periodic=(False, False, True), horizon=2.8,
             description="seed Fig. 6.3: the air3d numbers in the pursuer's frame"),
    Scenario("two-cars-fig6.16", "two-cars",
             dict(v1=2.0, v2=2.0, R1=1.3, R2=2.0, l=0.48, frame="pursuer"),
             lo=(-3.0, -4.0, 0.0), hi=(7.0, 4.0, _TWO_PI), shape=(61, 49, 40),
             periodic=(False, False, True), horizon=5.0,
             description="seed Fig. 6.16: slipping pursuer at 2 m/s on mu 0.3 (R1 = 1.3 m) "
                         "vs evader 2 m/s, R2 = 2 m, l = 0.48 m"),
    Scenario("two-cars-fig6.17", "two-cars",
             dict(v1=3.0, v2=2.0, R1=8.8, R2=2.0, l=0.48, frame="pursuer"),
             lo=(-3.0, -4.0, 0.0), hi=(7.0, 4.0, _TWO_PI), shape=(61, 49, 40),
             periodic=(False, False, True), horizon=4.0,
             description="seed Fig. 6.17: slipping pursuer at 3 m/s on mu 0.1 (R1 = 8.8 m) "
                         "vs evader 2 m/s, R2 = 2 m, l = 0.48 m"),
    Scenario("hc-whole-plane", "homicidal-chauffeur", dict(v1=2.0, v2=0.5, R=2.0, l=0.5),
             lo=(-10.0, -10.0), hi=(10.0, 10.0), shape=(201, 201), periodic=(False, False), horizon=12.0,
             description="seed 6.1.1: v1 = 2, v2 = 0.5 m/s, R = 2 m, l = 0.5 m; (6.2) holds, "
                         "the whole plane is capture"),
    Scenario("hc-limited", "homicidal-chauffeur", dict(v1=2.0, v2=1.5, R=1.3, l=0.24),
             lo=(-0.8, -0.8), hi=(0.8, 0.8), shape=(161, 161), periodic=(False, False), horizon=1.5,
             description="seed Fig. 6.15: v1 = 2, v2 = 1.5 m/s, R = 1.3 m, l = 0.24 m; (6.2) fails, "
                         "a bounded capture region"),
)})

#: Which preset a bare game name stands for (its default problem).
GAME_DEFAULTS = {"homicidal-chauffeur": "hc-whole-plane", "two-cars": "two-cars-fig6.16"}


def list_presets() -> list:
    """Preset names, in registry order."""
    return list(PRESETS)


def get_preset(name: str) -> Scenario:
    """The scenario of preset ``name``; a bare game name gives that game's default problem."""
    if name in PRESETS:
        return PRESETS[name]
    if name in GAME_DEFAULTS:
        return replace(PRESETS[GAME_DEFAULTS[name]], name=name)
    raise ValueError(f"unknown preset or game {name!r}; presets: {', '.join(PRESETS)}; "
                     f"games: {', '.join(GAMES)}")


# --------------------------------------------------------------------------- solving


def check_boundary(result, state_names=None, warn: bool = True) -> list:
    """Report where ``result``'s set touches a non-periodic domain edge.

    Returns a list of ``{"axis": k, "name": state, "side": "lo" | "hi"}`` (also stored in
    ``result.metadata["boundary_touch"]``) and, if ``warn`` and the list is not empty,
    issues a :class:`DomainClippingWarning` naming them.
    """
    names = state_names or result.metadata.get("state_names") or [f"axis {k}" for k in range(result.grid.ndim)]
    touches = [{"axis": int(k), "name": str(names[k]), "side": side} for k, side in result.boundary_touch()]
    result.metadata["boundary_touch"] = touches
    if touches and warn:
        where = ", ".join(f"{t['name']} {t['side']} (axis {t['axis']}, "
                          f"{t['name']} = {result.grid.lo[t['axis']] if t['side'] == 'lo' else result.grid.hi[t['axis']]:g})"
                          for t in touches)
        warnings.warn(f"the computed set touches the domain boundary at {where}: it may be clipped; "
                      "enlarge the domain or shorten the horizon", DomainClippingWarning, stacklevel=3)
    return touches


def solve_scenario(scenario: Scenario, *, settings=None, progress=None, times=None, keep="last",
                   convergence_tol=None, hitting_time=False, obstacle=None, max_steps=None,
                   warn: bool = True):
    """Solve ``scenario`` with :func:`hjreach.solve` and check the domain boundary.

    Parameters
    ----------
    scenario : Scenario
    settings : hjreach.SolverSettings, optional
        Default: the scenario's scheme and integrator with the solver's default CFL.
    progress, times, keep, convergence_tol, hitting_time, obstacle, max_steps
        Passed to :func:`hjreach.solve`.
    warn : bool
        Warn (:class:`DomainClippingWarning`) when the set touches the domain boundary.

    Returns
    -------
    hjreach.Result
        ``metadata`` holds ``game``, ``parameters``, ``preset``, ``scenario`` and
        ``boundary_touch``.
    """
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario must be a Scenario, got {type(scenario).__name__}")
    grid, dyn, target, horizon = scenario.build()
    _, own_obstacle = scenario.sets() if scenario.obstacles else (None, None)
    if own_obstacle is not None:
        if obstacle is not None:
            raise ValueError("the scenario has obstacles; give them there, not also as obstacle=")
        obstacle = own_obstacle
    if convergence_tol is None:
        convergence_tol = scenario.convergence_tol
    if settings is None:
        settings = scenario.settings()
    extra = {} if max_steps is None else {"max_steps": max_steps}
    result = hjreach.solve(grid, dyn, target, horizon, settings=settings, mode=scenario.mode,
                           obstacle=obstacle, times=times, keep=keep, convergence_tol=convergence_tol,
                           hitting_time=hitting_time, progress=progress,
                           metadata={"game": scenario.game, "parameters": dyn.parameters(),
                                     "preset": scenario.name, "scenario": scenario.to_dict()},
                           **extra)
    check_boundary(result, dyn.state_names, warn=warn)
    return result


def subcell_volume(grid, value, subdivisions: int = 8) -> float:
    """Measure of ``{V <= 0}`` for the multilinear interpolant of ``value``.

    Every grid cell is sampled at ``subdivisions`` points per axis (cell-centred), the
    interpolant is evaluated there and the samples with ``V <= 0`` are counted.  Unlike the
    node count of :meth:`hjreach.Result.volume`, whose staircase error is of the order of one
    cell layer over the set's surface and changes erratically with the grid, this measure
    follows the sub-cell position of the zero level and converges smoothly under refinement.

    Parameters
    ----------
    grid : hjreach.Grid
    value : ndarray, grid shape
    subdivisions : int
        Samples per cell and axis, ``>= 1``.

    Returns
    -------
    float
        Volume (area) in the grid's units.
    """
    k = int(subdivisions)
    if k < 1:
        raise ValueError(f"subdivisions must be an integer >= 1, got {subdivisions!r}")
    V = np.asarray(grid.check_values(value), dtype=np.float64)
    for ax, per in enumerate(grid.periodic):
        if per:
            V = np.concatenate([V, np.take(V, [0], axis=ax)], axis=ax)
    offs = (np.arange(k) + 0.5) / k

    def upsample(a, axis):
        lo = np.take(a, range(a.shape[axis] - 1), axis=axis)
        hi = np.take(a, range(1, a.shape[axis]), axis=axis)
        lo, hi = np.expand_dims(lo, axis + 1), np.expand_dims(hi, axis + 1)
        shape = [1] * (a.ndim + 1)
        shape[axis + 1] = k
        o = offs.reshape(shape)
        out = lo * (1.0 - o) + hi * o
        new_shape = list(a.shape)
        new_shape[axis] = (a.shape[axis] - 1) * k
        return out.reshape(new_shape)

    count = 0
    for i in range(V.shape[0] - 1):
        slab = upsample(V[i:i + 2], 0)
        for ax in range(1, V.ndim):
            slab = upsample(slab, ax)
        count += int(np.count_nonzero(slab <= 0))
    return count / k ** V.ndim * grid.cell_volume


def reach_along(grid, value, direction, origin=None, step: float = None) -> float:
    """Distance from ``origin`` along ``direction`` to where the set ``V <= 0`` ends.

    ``V`` is interpolated (multilinearly) along the ray and the first crossing from
    ``V <= 0`` to ``V > 0`` is located by linear interpolation between samples.

    Parameters
    ----------
    grid : hjreach.Grid
    value : ndarray, grid shape
    direction : array_like, shape (ndim,)
        Ray direction (normalised here).
    origin : array_like, optional
        Ray start, inside the set (default: the origin).
    step : float, optional
        Sample spacing along the ray (default: a tenth of the smallest grid spacing).

    Returns
    -------
    float
        The distance, or ``nan`` if the origin is outside the set or the ray leaves the
        domain before the set ends.
    """
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    o = np.zeros(grid.ndim) if origin is None else np.asarray(origin, dtype=np.float64)
    h = min(grid.spacing) / 10 if step is None else float(step)
    span = max(hi - lo for hi, lo in zip(grid.hi, grid.lo))
    s = np.arange(0.0, 2 * span, h)
    pts = o[None, :] + s[:, None] * d[None, :]
    inside_domain = np.all([(p >= lo) & (p <= hi) | per for p, lo, hi, per in
                            zip(pts.T, grid.lo, grid.hi, grid.periodic)], axis=0)
    n = int(np.argmin(inside_domain)) if not inside_domain.all() else len(s)
    v = grid.interpolate(value, pts[:n])
    if v[0] > 0:
        return math.nan
    out = np.nonzero(v > 0)[0]
    if len(out) == 0:
        return math.nan
    j = out[0]
    return float(s[j - 1] + h * v[j - 1] / (v[j - 1] - v[j]))


def hc_sweep(pairs, *, v1: float = 1.0, l: float = 0.25, half_width: float = 2.0, shape: int = 161,
             horizons=(3.0, 6.0), scheme: str = "weno5", time_integrator: str = "rk3",
             growth_tol: float = 0.02, progress=None) -> list:
    """Tell bounded from unbounded Homicidal Chauffeur capture regions over parameter pairs.

    For each ``(g, l/R)`` the tube is computed on ``[-half_width, half_width]^2`` with
    ``v1``, ``v2 = g v1``, capture radius ``l`` and ``R = l / (l/R)``, and its area is taken
    at the two ``horizons``.  The region is called *bounded* when it grew by less than
    ``growth_tol`` (relative) between them without touching the domain edge, *unbounded*
    otherwise.  Criterion (6.2) and Isaacs' barrier (:func:`isaacs_capture_region`) give the
    predictions to compare with.

    Parameters
    ----------
    pairs : iterable of (float, float)
        ``(g, l/R)`` with ``0 < g < 1``, ``l/R > 0``.
    v1, l : float
        Pursuer speed (m/s) and capture radius (m) shared by all pairs.
    half_width : float
        Half side of the square domain (m).
    shape : int
        Points per axis.
    horizons : (float, float)
        The two time-to-go values (s) compared, increasing.
    scheme, time_integrator : str
    growth_tol : float
        Relative area growth below which the region counts as converged.
    progress : callable(row), optional
        Called with each finished row.

    Returns
    -------
    list of dict
        Per pair: ``g``, ``l_over_R``, ``R``, ``margin`` (``l/R`` minus the (6.2) threshold),
        ``criterion`` ("whole plane" or "limited"), ``area_t1``, ``area_t2``, ``growth``,
        ``touches``, ``verdict`` ("unbounded" or "bounded"), ``agrees`` (verdict matches
        (6.2)), ``barrier_area`` and ``barrier_reach`` (None where the barrier does not
        close), ``reach`` (how far ahead of the pursuer, along ``+y``, the computed region
        reaches; ``nan`` if it leaves the domain).
    """
    from .homicidal_chauffeur import capture_margin, isaacs_capture_region, polygon_area

    t1, t2 = (float(t) for t in horizons)
    if not 0 < t1 < t2:
        raise ValueError(f"horizons must be two increasing times > 0, got {horizons!r}")
    rows = []
    for g, l_over_R in pairs:
        margin = capture_margin(g, l_over_R)
        R = l / l_over_R
        sc = Scenario("hc-sweep", "homicidal-chauffeur", dict(v1=v1, v2=g * v1, R=R, l=l),
                      lo=(-half_width, -half_width), hi=(half_width, half_width), shape=shape,
                      periodic=(False, False), horizon=t2, scheme=scheme, time_integrator=time_integrator)
        res = solve_scenario(sc, hitting_time=True, warn=False)
        cell = res.grid.cell_volume
        # nodes reached by t1 are those with hitting time <= t1
        a1 = float(np.count_nonzero(res.hit_time <= t1)) * cell
        a2 = float(np.count_nonzero(res.value <= 0)) * cell
        growth = a2 / a1 - 1.0
        touches = bool(res.metadata["boundary_touch"])
        verdict = "unbounded" if (touches or growth > growth_tol) else "bounded"
        poly = isaacs_capture_region(v1, g * v1, R, l)
        row = dict(g=float(g), l_over_R=float(l_over_R), R=R, margin=margin,
                   criterion="whole plane" if margin > 0 else "limited",
                   area_t1=a1, area_t2=a2, growth=growth, touches=touches, verdict=verdict,
                   agrees=(verdict == "unbounded") == (margin > 0),
                   barrier_area=None if poly is None else polygon_area(poly),
                   barrier_reach=None if poly is None else float(poly[:, 1].max()),
                   reach=reach_along(res.grid, res.value, (0.0, 1.0)))
        rows.append(row)
        if progress is not None:
            progress(row)
    return rows


def format_hc_sweep(rows) -> str:
    """The rows of :func:`hc_sweep` as a plain-text table."""
    head = (f"{'g':>5} {'l/R':>7} {'margin':>8} {'(6.2) says':>11} {'A(t1)':>8} {'A(t2)':>8} "
            f"{'growth':>7} {'edge':>5} {'computed':>9} {'agree':>5} {'barrier A':>9} {'reach':>6} {'b.reach':>7}")
    lines = [head, "-" * len(head)]
    for r in rows:
        ba = "-" if r["barrier_area"] is None else f"{r['barrier_area']:.4f}"
        br = "-" if r["barrier_reach"] is None else f"{r['barrier_reach']:.3f}"
        lines.append(f"{r['g']:5.2f} {r['l_over_R']:7.4f} {r['margin']:+8.4f} {r['criterion']:>11} "
                     f"{r['area_t1']:8.4f} {r['area_t2']:8.4f} {100 * r['growth']:6.1f}% "
                     f"{'yes' if r['touches'] else 'no':>5} {r['verdict']:>9} {'yes' if r['agrees'] else 'NO':>5} "
                     f"{ba:>9} {r['reach']:6.3f} {br:>7}".replace("   nan", "     -"))
    return "\n".join(lines)


def solve_preset(name: str, **overrides):
    """Solve preset ``name`` with overrides.

    Keyword arguments named in :data:`SOLVE_OPTIONS` go to :func:`solve_scenario`; the others
    override scenario fields or game parameters (see :meth:`Scenario.replace`), e.g.
    ``solve_preset("air3d", shape=(75, 58, 73), w1_max=1.5)``.
    """
    solve_kw = {k: overrides.pop(k) for k in list(overrides) if k in SOLVE_OPTIONS}
    scenario = get_preset(name)
    if overrides:
        scenario = scenario.replace(**overrides)
    return solve_scenario(scenario, **solve_kw)
