"""Solve and validate the slip-aware games (:mod:`games.slip_aware`) with the full slipping robot.

Validation plays the world-frame game of :func:`games.simulate.simulate_game` (its capture
detection along step chords) with

* the pursuer: ``slipping-lag``, the full slipping robot of :mod:`wmr` tracking the prefiltered
  yaw-rate command (:class:`wmr.reduced.LaggedYawRatePursuer`), or ``kinematic-lag``, the
  reduced model without disturbance (:class:`wmr.reduced.LaggedKinematicCar`), or
  ``kinematic``, the dissertation's equivalent kinematic Dubins car (turn bound ``v / R`` of
  (6.6), instant turns) steering by the same value with its own turn rate as ``w``;
* the evader: the game's kinematic evader (a Dubins car for two cars, a holonomic player for the
  Homicidal Chauffeur);
* both steering by the slip-aware value with a one-step look-ahead min-max (:class:`SlipAwarePlay`):
  each candidate pair of controls advances the game state ``lookahead_s`` (the prefilter
  exactly, positions with the midpoint yaw rate) and the value is interpolated there.  The game
  state's ``w`` is read from the pursuer (its prefilter state).

Samples are drawn on the slice ``w = w0`` (default 0: the robot starts driving straight, as in
the dissertation) with ``margin < |V| <= margin + band`` on each side, like
:func:`games.validate.sample_states`.  A sample inside agrees when it is captured by the horizon
(+ tolerance), outside when it is not captured within the horizon.
"""
from __future__ import annotations

import math
import time
from types import SimpleNamespace

import numpy as np

import hjreach
from hjreach.errors import number

from .sampling import sample_states
from .simulate import (
    HolonomicPlayer,
    KinematicCar,
    MoveAway,
    PurePursuit,
    simulate_game,
)
from .slip_aware import SlipAwareHomicidalChauffeur, SlipAwareTwoCars

__all__ = ["SLIP_PURSUERS", "SlipAwarePlay", "default_grid", "solve_slip_aware", "slice_at_yaw_rate",
           "validate_slip_aware", "make_slip_pursuer", "game_from_slip_result"]

#: Pursuer kinds for the slip-aware sets.
SLIP_PURSUERS = ("slipping-lag", "kinematic-lag", "kinematic")


class _KinematicAsLag(KinematicCar):
    """The equivalent kinematic car with its last turn rate exposed as ``yaw_rate_state``."""

    def __init__(self, speed, max_turn_rate, w_clip):
        super().__init__(speed, max_turn_rate)
        self._w = 0.0
        self._clip = w_clip

    def reset(self, pose, yaw_rate=0.0):
        super().reset(pose)
        self._w = float(yaw_rate)

    @property
    def yaw_rate_state(self):
        return max(-self._clip, min(self._clip, self._w))

    def step(self, dt, turn_command):
        self._w = float(np.clip(turn_command, -1.0, 1.0)) * self.max_turn_rate
        super().step(dt, turn_command)


def make_slip_pursuer(kind, game):
    """Pursuer player of ``kind`` (:data:`SLIP_PURSUERS`) for a slip-aware game."""
    from wmr.equivalent import max_turn_rate
    from wmr.reduced import LaggedKinematicCar, LaggedYawRatePursuer

    if kind == "slipping-lag":
        return LaggedYawRatePursuer(game.reduced_model())
    if kind == "kinematic-lag":
        return LaggedKinematicCar(game.reduced_model())
    if kind == "kinematic":
        if not game.robot:
            raise ValueError("the kinematic comparison pursuer needs the robot's friction")
        w_eq = max_turn_rate(game.v1, float(game.robot["friction"]))
        return _KinematicAsLag(game.v1, w_eq, game.w1_max)
    raise ValueError(f"pursuer must be one of {', '.join(SLIP_PURSUERS)}, got {kind!r}")


class SlipAwarePlay:
    """Both players' look-ahead min-max strategies on a slip-aware value.

    Parameters
    ----------
    game : SlipAwareTwoCars or SlipAwareHomicidalChauffeur
    grid : hjreach.Grid
    values : ndarray, grid shape, or (n_times, *grid shape) with ``times``
    pursuer_player : player with ``yaw_rate_state``
    lookahead_s : float, optional
        Default: the time the faster player needs to cross two cells of the finest position axis.
    times, horizon : as for :class:`games.simulate.OptimalStrategy`.
    """

    def __init__(self, game, grid, values, pursuer_player, lookahead_s=None, times=None, horizon=None):
        self.game, self.grid, self.player = game, grid, pursuer_player
        values = np.asarray(values, dtype=np.float64)
        if values.shape == grid.shape:
            values, self.times = values[None], None
        else:
            self.times = np.asarray(times, dtype=np.float64)
        self.values = values
        self.horizon = None if self.times is None else float(self.times[-1] if horizon is None else horizon)
        if lookahead_s is None:
            lookahead_s = 2.0 * min(grid.spacing[:2]) / max(game.v1, game.v2)
        self.lookahead = number("lookahead_s", lookahead_s, positive=True)
        self._up = game.play_samples("pursuer")
        self._ue = game.play_samples("evader")
        self._lo = np.array([lo if not per else -np.inf for lo, per in zip(grid.lo, grid.periodic)])
        self._hi = np.array([hi if not per else np.inf for hi, per in zip(grid.hi, grid.periodic)])
        self._cache = (None, None)
        self._pp = PurePursuit()
        self._away = MoveAway("evader")

    def reset(self):
        self._cache = (None, None)

    def _value(self, pts, t):
        if self.times is None:
            return self.grid.interpolate(self.values[0], pts)
        tau = self.horizon - min(t, self.horizon)
        k = int(np.searchsorted(self.times, tau))
        if k == 0:
            return self.grid.interpolate(self.values[0], pts)
        if k >= len(self.times):
            return self.grid.interpolate(self.values[-1], pts)
        a = (tau - self.times[k - 1]) / (self.times[k] - self.times[k - 1])
        return ((1 - a) * self.grid.interpolate(self.values[k - 1], pts)
                + a * self.grid.interpolate(self.values[k], pts))

    def _advance(self, state, h):
        g = self.game
        ax = g.yaw_axis
        up = self._up[:, None, :]
        ue = self._ue[None, :, :]
        z = state[ax]                       # the yaw rate as a fraction of w1_max
        uc = up[..., 0]
        z_next = uc + (z - uc) * math.exp(-h / g.lag_s)
        mid = np.broadcast_to(state, (len(self._up), len(self._ue), state.size)).copy()
        mid[..., ax] = 0.5 * (z + z_next)
        f = g.dynamics(mid, up, ue)
        nxt = mid + h * f
        nxt[..., ax] = np.clip(np.broadcast_to(z_next, nxt.shape[:2]), -1.0, 1.0)
        return nxt.reshape(-1, state.size)

    def controls(self, state, t=0.0):
        """``(u_pursuer, u_evader)`` at game ``state`` (each player's own min-max choice), or
        None off the grid."""
        state = np.asarray(state, dtype=np.float64)
        if np.any(state < self._lo) or np.any(state > self._hi):
            return None
        v = self._value(self._advance(state, self.lookahead), t).reshape(len(self._up), len(self._ue))
        i = int(np.argmin(v.max(axis=1)))
        j = int(np.argmax(v.min(axis=0)))
        return self._up[i], self._ue[j]

    def _both(self, t, pursuer_pose, evader_pose):
        key = (t, tuple(pursuer_pose), tuple(evader_pose))
        if self._cache[0] != key:
            if self.horizon is not None and t >= self.horizon:
                t = self.horizon
            state = self.game.to_game(pursuer_pose, evader_pose, self.player.yaw_rate_state)
            self._cache = (key, self.controls(state, t))
        return self._cache[1]

    def pursuer(self, t, pursuer_pose, evader_pose, player):
        u = self._both(t, pursuer_pose, evader_pose)
        if u is None:
            # off the grid: steer towards the evader with the turn fraction of pure pursuit
            return self._pp(t, pursuer_pose, evader_pose, player)
        return self.game.command_from_control("pursuer", u[0], pursuer_pose, evader_pose)

    def evader(self, t, pursuer_pose, evader_pose, player):
        u = self._both(t, pursuer_pose, evader_pose)
        if u is None:
            return self._away(t, pursuer_pose, evader_pose, player)
        return self.game.command_from_control("evader", u[1], pursuer_pose, evader_pose)


def default_grid(game, shape=None, lo=None, hi=None):
    """The grid of a slip-aware game: the dissertation's Fig. 6.16 domain for two cars
    (``[-1.5, 6] x [-3.5, 3.5] x [0, 2 pi) x [-1, 1]``), ``[-4, 4] x [-3, 5] x [-1, 1]`` for the
    Homicidal Chauffeur (the last axis is ``w / w1_max``, see :mod:`games.slip_aware`)."""
    wl, wh = game.yaw_domain()
    if isinstance(game, SlipAwareTwoCars):
        lo = (-1.5, -3.5, 0.0) if lo is None else tuple(lo)
        hi = (6.0, 3.5, 2.0 * math.pi) if hi is None else tuple(hi)
        shape = (35, 33, 28, 9) if shape is None else tuple(shape)
        periodic = (False, False, True, False)
    elif isinstance(game, SlipAwareHomicidalChauffeur):
        lo = (-4.0, -3.0) if lo is None else tuple(lo)
        hi = (4.0, 5.0) if hi is None else tuple(hi)
        shape = (81, 81, 15) if shape is None else tuple(shape)
        periodic = (False, False, False)
    else:
        raise TypeError(f"game must be a slip-aware game, got {type(game).__name__}")
    n = len(periodic)
    if len(shape) != n:
        raise ValueError(f"shape must have {n} entries for {game.name}, got {shape!r}")
    if shape[-1] % 2 == 0:
        raise ValueError(f"the w axis needs an odd number of points (w = 0 a node), got {shape[-1]}")
    return hjreach.Grid(tuple(lo[: n - 1]) + (wl,), tuple(hi[: n - 1]) + (wh,), shape, periodic)


def solve_slip_aware(game, grid=None, horizon=3.0, *, settings=None, times=None, keep="last", progress=None):
    """Solve the slip-aware game's capture tube (BRT) on ``grid`` (default :func:`default_grid`)."""
    grid = default_grid(game) if grid is None else grid
    meta = dict(game=game.name, parameters=game.parameters(), horizon=float(horizon), mode="brt",
                units=dict(zip(game.state_names, game.state_units)))
    return hjreach.solve(grid, game, game.target(grid), horizon, settings=settings, times=times, keep=keep,
                         progress=progress, metadata=meta)


def slice_at_yaw_rate(result, w0=0.0, w_max=None):
    """``(grid, value, index)`` of the slice ``w = w0`` (rad/s; ``w0 / w_max`` must be a node of the
    solver's axis ``w / w_max``; ``w_max`` default: the result's ``w1_max``)."""
    g = result.grid
    ax = g.ndim - 1
    if w0 != 0.0 and w_max is None:
        meta = result.metadata if isinstance(result.metadata, dict) else {}
        w_max = float((meta.get("parameters") or {})["w1_max"])
    z0 = 0.0 if w0 == 0.0 else w0 / w_max
    k = (z0 - g.lo[ax]) / g.spacing[ax]
    ki = int(round(k))
    if abs(k - ki) > 1e-6 or not (0 <= ki < g.shape[ax]):
        raise ValueError(f"w0 = {w0} (w / w_max = {z0:.4g}) is not a node of the w / w_max axis "
                         f"[{g.lo[ax]:.4g}, {g.hi[ax]:.4g}] ({g.shape[ax]} points)")
    sub = hjreach.Grid(g.lo[:ax], tuple(g.hi[:ax]), g.shape[:ax], g.periodic[:ax])
    return sub, np.take(np.asarray(result.value), ki, axis=ax), ki


def _rate(a, n):
    return None if n == 0 else a / n


def validate_slip_aware(result, game, pursuer="slipping-lag", *, samples=100, margin=0.1, band=1.0, seed=0,
                        dt=0.01, long_factor=2.0, tolerance=None, yaw_rate=0.0, sides=("inside", "outside"),
                        lookahead_s=None, max_misses=10, progress=None) -> dict:
    """Closed-loop validation of a slip-aware tube by the slipping robot (module docstring).

    Returns the report dict (``pursuer``, ``settings``, ``inside``/``outside`` with
    ``samples``, ``agree``, ``rate``, misses, ``wall_time_s``).
    """
    if pursuer not in SLIP_PURSUERS:
        raise ValueError(f"pursuer must be one of {', '.join(SLIP_PURSUERS)}, got {pursuer!r}")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise ValueError(f"samples must be an integer >= 1, got {samples!r}")
    margin = number("margin", margin, nonnegative=True)
    dt = number("dt", dt, positive=True)
    t_start = time.perf_counter()
    meta = result.metadata if isinstance(result.metadata, dict) else {}
    horizon = float(meta.get("horizon", result.times[-1]))
    tolerance = max(0.05 * horizon, 5 * dt) if tolerance is None else float(tolerance)
    long_duration = long_factor * horizon
    sub, v_slice, _ = slice_at_yaw_rate(result, yaw_rate)
    rng = np.random.default_rng(seed)
    player = make_slip_pursuer(pursuer, game)
    evader = (KinematicCar(game.v2, game.w2_max) if isinstance(game, SlipAwareTwoCars)
              else HolonomicPlayer(game.v2))
    tdep = (result.values is not None and np.ndim(result.values) == result.grid.ndim + 1
            and len(result.values) == len(result.times) >= 2)
    if tdep:
        play = SlipAwarePlay(game, result.grid, result.values, player, lookahead_s, times=result.times)
    else:
        play = SlipAwarePlay(game, result.grid, result.value, player, lookahead_s)
    w0 = float(yaw_rate)
    z0 = w0 / game.w1_max
    reports = {}
    fake = SimpleNamespace(grid=sub, value=v_slice)
    todo = {}
    for side in sides:
        pts, vals = sample_states(fake, side, samples, margin=margin, band=band, rng=rng,
                                  game=game if side == "inside" else None)
        todo[side] = (pts, vals)
    total = sum(len(p) for p, _ in todo.values())
    done = 0
    for side, (pts, vals) in todo.items():
        agree = 0
        misses = []
        caps = []
        for st, v in zip(pts, vals):
            state = np.append(st, z0)
            p_pose, e_pose = game.from_game(state)
            w = float(game.yaw_rate(state))
            player.reset(p_pose, w)
            play.reset()
            sim = simulate_game(_Keep(player, w), evader, play.pursuer, play.evader, p_pose, e_pose,
                                game.capture_radius, long_duration, dt)
            t_cap = float(sim.capture_time) if sim.captured else None
            caps.append(t_cap)
            ok = (t_cap is not None and t_cap <= horizon + tolerance) if side == "inside" else \
                (t_cap is None or t_cap > horizon)
            agree += ok
            if not ok and len(misses) < max_misses:
                misses.append(dict(state=[float(s) for s in st] + [w0], value=float(v), capture_time_s=t_cap,
                                   min_distance_m=float(sim.min_distance)))
            done += 1
            if progress is not None:
                progress(done, total)
        n = len(pts)
        rep = dict(samples=n, agree=int(agree), rate=_rate(agree, n),
                   value_range=[float(vals.min()), float(vals.max())] if n else None, misses=misses)
        finite = [c for c in caps if c is not None]
        rep["capture_time_s"] = (dict(median=float(np.median(finite)), max=float(np.max(finite)))
                                 if finite else None)
        if side == "outside":
            rep["escaped_long"] = int(sum(c is None for c in caps))
            rep["long_duration_s"] = long_duration
        reports[side] = rep
    data = dict(game=game.name, parameters=game.parameters(),
                pursuer=dict(kind=pursuer, speed_mps=float(player.speed),
                             max_turn_rate_radps=float(player.max_turn_rate),
                             friction=(game.robot or {}).get("friction")),
                settings=dict(samples=int(samples), margin=margin, band=band, seed=int(seed), dt_s=dt,
                              strategy="lookahead", lookahead_s=play.lookahead, horizon_s=horizon,
                              tolerance_s=tolerance, long_duration_s=long_duration, yaw_rate_slice=w0,
                              time_dependent=bool(tdep)),
                **reports)
    data["wall_time_s"] = time.perf_counter() - t_start
    return data


class _Keep:
    """Wraps a yaw-rate player so that ``reset(pose)`` (from ``simulate_game``) keeps the
    initial prefilter state."""

    holonomic = False

    def __init__(self, player, w):
        self._p, self._w = player, w
        self.speed, self.max_turn_rate = player.speed, player.max_turn_rate

    def reset(self, pose):
        self._p.reset(pose, self._w)

    def pose(self):
        return self._p.pose()

    def step(self, dt, cmd):
        self._p.step(dt, cmd)

    @property
    def yaw_rate_state(self):
        return self._p.yaw_rate_state


def game_from_slip_result(result):
    """The slip-aware game a result was computed for, rebuilt from its metadata (or None when the
    result is not of a slip-aware game).  A result whose yaw-rate axis is in rad/s (written before
    the axis became ``w / w1_max``) is refused: its grid would be misread."""
    meta = result.metadata if isinstance(result.metadata, dict) else {}
    name = meta.get("game")
    if name not in (SlipAwareTwoCars.name, SlipAwareHomicidalChauffeur.name):
        return None
    cls = SlipAwareTwoCars if name == SlipAwareTwoCars.name else SlipAwareHomicidalChauffeur
    unit = (meta.get("units") or {}).get(cls.state_names[-1])
    if unit is not None and unit != cls.state_units[-1]:
        raise ValueError(f"this {name} result has its yaw-rate axis in {unit}, from an older version; "
                         f"solve it again (the axis is now w / w1_max)")
    p = {k: v for k, v in dict(meta.get("parameters") or {}).items() if v is not None}
    return cls.create(**p)
