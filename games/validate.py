"""Validate a computed reach set by closed-loop simulation of the game.

States are drawn at random *well inside* the set (``V < -margin``) and *well outside* it
(``V > margin``); from each, the game is played in the world frame
(:func:`games.simulate.simulate_game`) by a chosen pursuer model against the optimal evader,
both steering by the value function (:class:`games.simulate.OptimalStrategy`: the pursuer
descends ``V``, the evader ascends it).  The set is confirmed where the outcome agrees with
it:

inside
    ``V(x) < 0`` for a tube of horizon ``T`` means the pursuer can force capture within
    time-to-go ``T``.  A sample *agrees* when it is captured by ``T + tolerance``.  Both
    players steer by the value (the evader ascending ``V(., T - t)`` is the adversary of
    this claim: were the state escapable within ``T`` it would lift ``V`` above 0).
    When the result stores the hitting time (the earliest time-to-go at which a state
    enters the tube, ``hjreach solve --hitting-time``), the simulated capture time is
    reported next to it; ``inside_play="hit_time"`` plays the minimum-time game on it
    instead (the evader delays capture as long as it can), a sharper test of the capture
    times, which needs a hitting time resolved well enough to steer by.
outside
    ``V(x) > 0`` means the evader can avoid capture for the whole horizon.  A sample
    *agrees* when it is not captured within ``T``; each run goes on to ``long_factor * T``
    and the escapes over that longer run are reported too (for a converged tube the evader
    escapes for ever).

Sampling: uniform in the domain (``[lo, hi]`` per axis, ``[lo, hi)`` on a periodic axis),
``V`` interpolated multilinearly, accepted when ``margin < |V| <= margin + band`` on the
chosen side.  The band keeps the outside samples near the set, where the test means
something (far away every evader escapes); ``band=inf`` samples the whole domain.  Inside
samples that already lie in the capture circle are left out (they are "captured" at
``t = 0``).  The first two state axes of both games are the relative position, so the
capture circle is ``hypot(x, y) <= l``.

Pursuers (:data:`PURSUERS`): ``kinematic`` (the game's Dubins car), ``slipping-esc`` and
``slipping-track``: the slipping robot of :mod:`wmr` (:class:`wmr.pursuer.SlippingPursuer`)
at the game's pursuer speed on friction ``mu``, steered by the same turn commands, either
by the sliding-mode extremum-seeking sharpest turn (``esc``: a command beyond +-0.5 turns as
sharply as the road allows, anything else drives straight) or by yaw-rate tracking of the
commanded turn (``track``).  Its turn bound is that of the equivalent kinematic pursuer,
so a result computed for ``v1 = v`` and ``w1_max = v / R(v, mu)`` is the set this robot
should realise.

Both players steer from the value function.  When the result stores the tube at several
times-to-go (``Result.values``, e.g. ``hjreach solve --times ...``), at simulation time ``t``
they play on ``V(., T - t)``, the feedback that keeps an inside state in the shrinking tube
until capture and an outside state out of it up to the horizon; otherwise on the final
value ``V(., T)``, which for a converged tube (the usual case for the seed's games) is the
stationary value of the infinite-horizon game.  For a tube that has not converged (e.g. a
Homicidal Chauffeur game whose capture region is the whole plane) store the times.  Commands are held over each simulation step ``dt`` (zero-order hold) and capture is
detected along each step's chord, so capture instants are exact to ``O(v w dt^2)``.

Where a feedback from an interpolated gradient misleads: on *dispersal surfaces* (e.g. the
mirror plane ``y = 0, psi = pi`` of two cars head-on), the value has a kink, the central
difference gradient averages the two sides and neither player gets a clear direction; and
within about a cell of the set boundary the numerical value itself carries the scheme's
error.  The margin keeps samples away from the boundary; the misses listed in a report
show where the remaining disagreements lie.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

import hjreach

from . import _checks
from .play_policy import play_policy
from .reach_avoid import first_obstacle_entry, result_custom_target, result_obstacle
from .presets import GAMES, make_game
from .simulate import (
    KinematicCar,
    OptimalStrategy,
    PurePursuit,
    players_for,
    simulate_game,
)

__all__ = [
    "PURSUERS",
    "INSIDE_PLAYS",
    "SEED_INITIAL_CONDITIONS",
    "PRESET_FRICTION",
    "ValidationReport",
    "game_from_result",
    "result_friction",
    "make_pursuer",
    "sample_states",
    "JointOptimalPlay",
    "STRATEGIES",
    "named_initial_conditions",
    "validate_result",
    "format_validation",
    "format_validation_table",
    "plot_validation",
]

#: Pursuer models a validation can use.
PURSUERS = ("kinematic", "slipping-esc", "slipping-track")
#: What the players steer by from inside states (see :func:`validate_result`).
INSIDE_PLAYS = ("value", "hit_time")

#: Friction coefficient of the slipping robot behind presets whose pursuer is the seed's
#: equivalent kinematic pursuer (Table I: 2 m/s on mu 0.3 gives R = 1.3 m; 3 m/s on mu 0.1
#: gives R = 8.8 m).
PRESET_FRICTION = {"two-cars-fig6.16": 0.3, "two-cars-fig6.17": 0.1, "hc-limited": 0.3}

#: The seed's named starts (section 6.5): world poses with the pursuer at ``p0 = [0, 0, 0]``
#: and the evader at ``e0`` (the Homicidal Chauffeur's evader has no heading: 0 is used),
#: the seed's parameters for them and what the seed reports.
SEED_INITIAL_CONDITIONS = {
    "two-cars": (
        dict(name="e0=[3,0,pi] (seed Figs. 6.24-6.26)", pursuer=(0.0, 0.0, 0.0), evader=(3.0, 0.0, math.pi),
             seed_parameters=dict(v1=2.0, v2=2.0, R1=1.3, R2=2.0, l=0.48), seed_outcome="capture"),
        dict(name="e0=[5,0,pi] (seed Figs. 6.27-6.29)", pursuer=(0.0, 0.0, 0.0), evader=(5.0, 0.0, math.pi),
             seed_parameters=dict(v1=2.0, v2=2.0, R1=1.3, R2=2.0, l=0.48),
             seed_outcome="escape (against pure pursuit)"),
    ),
    "homicidal-chauffeur": (
        dict(name="e0=[2,0] (seed Figs. 6.18-6.20)", pursuer=(0.0, 0.0, 0.0), evader=(2.0, 0.0, 0.0),
             seed_parameters=dict(v1=1.0, v2=0.5, R=0.3, l=0.24),
             seed_outcome="capture (whole plane is capture)"),
        dict(name="e0=[0.5,0] (seed Figs. 6.21-6.23)", pursuer=(0.0, 0.0, 0.0), evader=(0.5, 0.0, 0.0),
             seed_parameters=dict(v1=2.0, v2=1.5, R=1.3, l=0.24),
             seed_outcome="escape (against pure pursuit)"),
    ),
}


# --------------------------------------------------------------------------- inputs


def game_from_result(result):
    """The game a result was computed for, rebuilt from its metadata.

    Raises
    ------
    ValueError
        The metadata names no game of :data:`games.presets.GAMES`, or its parameters do
        not build one, or the grid's dimension is not the game's.
    """
    meta = result.metadata if isinstance(result.metadata, dict) else {}
    name = meta.get("game")
    if name not in GAMES:
        raise ValueError(f"the result's metadata names no known game (game={name!r}; known: "
                         f"{', '.join(GAMES)}); it cannot be simulated")
    params = dict(meta.get("parameters") or {})
    game = make_game(name, params)
    if game.ndim != result.grid.ndim:
        raise ValueError(f"the result is {result.grid.ndim}-D but game {name} has {game.ndim} states")
    return game


def result_friction(result, friction=None):
    """Friction coefficient of the slipping pursuer behind ``result`` (or None).

    ``friction`` if given; else the result's ``metadata["pursuer_model"]["friction"]`` (set
    when the pursuer was derived from the slipping robot); else :data:`PRESET_FRICTION` for
    its preset; else None.
    """
    if friction is not None:
        return _checks.number("friction", friction, positive=True)
    meta = result.metadata if isinstance(result.metadata, dict) else {}
    model = meta.get("pursuer_model")
    if isinstance(model, dict) and model.get("friction") is not None:
        return float(model["friction"])
    return PRESET_FRICTION.get(meta.get("preset"))


def make_pursuer(kind: str, game, friction=None):
    """A pursuer player of kind ``kind`` (:data:`PURSUERS`) for ``game``.

    ``friction`` is needed for the slipping robot (``slipping-esc``, ``slipping-track``);
    its speed is the game's ``v1``.
    """
    if kind not in PURSUERS:
        raise ValueError(f"pursuer must be one of {', '.join(PURSUERS)}, got {kind!r}")
    if kind == "kinematic":
        return KinematicCar(game.v1, game.pursuer_turn_rate)
    if friction is None:
        raise ValueError(f"pursuer {kind} needs the friction coefficient of the slipping robot "
                         "(the result does not record one; give friction, e.g. --friction 0.3)")
    from wmr.pursuer import SlippingPursuer

    return SlippingPursuer(game.v1, _checks.number("friction", friction, positive=True),
                           mode=kind.split("-", 1)[1])


def _capture_distance(states, game):
    return np.hypot(states[:, 0], states[:, 1]) - game.capture_radius


def sample_states(result, side: str, n: int, *, margin: float = 0.1, band: float = 1.0, rng=None,
                  game=None, batch: int = 4096, max_draws: int = 200):
    """Random states with ``margin < |V| <= margin + band`` on ``side`` of the set.

    Parameters
    ----------
    result : hjreach.Result
    side : {"inside", "outside"}
    n : int
        Number of states wanted.
    margin, band : float
        In units of ``V`` (for the games here, metres of the capture distance).
    rng : numpy.random.Generator, optional
    game : Dynamics, optional
        Used to leave out inside states that already lie in the capture circle.
    batch, max_draws : int
        Candidates per draw and the most draws before giving up.

    Returns
    -------
    (states, values) : ndarray (m, ndim), ndarray (m,)
        ``m <= n``: fewer when the region is too thin to fill ``n`` in ``max_draws`` draws.
    """
    if side not in ("inside", "outside"):
        raise ValueError(f"side must be 'inside' or 'outside', got {side!r}")
    rng = np.random.default_rng() if rng is None else rng
    grid = result.grid
    lo, hi = np.array(grid.lo), np.array(grid.hi)
    value = np.asarray(result.value, dtype=np.float64)
    states, values = [], []
    count = 0
    for _ in range(max_draws):
        pts = lo + (hi - lo) * rng.random((batch, grid.ndim))
        v = grid.interpolate(value, pts)
        if side == "inside":
            keep = (v < -margin) & (v >= -margin - band)
            if game is not None:
                keep &= _capture_distance(pts, game) > 0.0
        else:
            keep = (v > margin) & (v <= margin + band)
        if keep.any():
            states.append(pts[keep])
            values.append(v[keep])
            count += int(keep.sum())
        if count >= n:
            break
    if not states:
        return np.empty((0, grid.ndim)), np.empty(0)
    return np.concatenate(states)[:n], np.concatenate(values)[:n]


# --------------------------------------------------------------------------- play


class JointOptimalPlay:
    """Both players' strategies from one value function, for :func:`simulate_game`.

    ``pursuer`` and ``evader`` are :class:`games.simulate.OptimalStrategy` objects of the
    two roles sharing the value (``method="lookahead"``: each player's one-step minimax on
    the interpolated value, right also on kinks of ``V`` such as dispersal surfaces, where
    the central-difference gradient averages two sides; ``"gradient"``: the game's
    closed-form optimal controls at the interpolated costate).  With values over time
    (``times``), at simulation time ``t`` both play on ``V(., horizon - t)``; once ``t``
    passes the horizon they go on with the value at the horizon (the stationary guess,
    exact for a converged tube) rather than with the bare target.  Off the grid the
    pursuer plays pure pursuit and the evader moves away.

    Parameters
    ----------
    game, grid, values, times, horizon
        As for :class:`games.simulate.OptimalStrategy`.
    method : {"lookahead", "gradient"}
    lookahead_s : float, optional
        Look-ahead time (s) of the ``lookahead`` method.
    """

    def __init__(self, game, grid, values, method: str = "lookahead", lookahead_s: float = None,
                 times=None, horizon: float = None):
        kw = dict(method=method, lookahead=lookahead_s, times=times, horizon=horizon)
        self._p = OptimalStrategy(game, grid, values, "pursuer", **kw)
        self._e = OptimalStrategy(game, grid, values, "evader", **kw)
        self.game = game
        self.horizon = self._p.horizon

    def reset(self):
        self._p.reset()
        self._e.reset()

    def _t(self, t):
        return 0.0 if self.horizon is not None and t >= self.horizon else t

    def controls(self, state, t: float = 0.0):
        """``(u_pursuer, u_evader)``: each player's own choice at game ``state`` and time
        ``t``, or None off the grid."""
        up = self._p.controls(state, self._t(t))
        if up is None:
            return None
        return up[0], self._e.controls(state, self._t(t))[1]

    def pursuer(self, t, pursuer_pose, evader_pose, player):
        return self._p(self._t(t), pursuer_pose, evader_pose, player)

    def evader(self, t, pursuer_pose, evader_pose, player):
        return self._e(self._t(t), pursuer_pose, evader_pose, player)


#: How the players turn the value into commands (``method`` of :class:`JointOptimalPlay`).
STRATEGIES = ("lookahead", "gradient")


def _simulate(game, play, pursuer, evader, state, duration, dt, pursuer_strategy=None):
    p_pose, e_pose = game.from_game(state)
    return simulate_game(pursuer, evader, pursuer_strategy or play.pursuer, play.evader,
                         p_pose, e_pose, game.capture_radius, duration, dt)


def _close(a, b, rel=0.1):
    return abs(a - b) <= rel * max(abs(a), abs(b))


def _seed_parameters_match(game, seed):
    mine = {"v1": game.v1, "v2": game.v2, "l": game.capture_radius}
    if "R" in seed:
        mine["R"] = game.R
    else:
        mine["R1"] = game.v1 / game.pursuer_turn_rate if game.pursuer_turn_rate > 0 else math.inf
        mine["R2"] = game.v2 / game.evader_turn_rate if game.evader_turn_rate > 0 else math.inf
    return all(_close(mine[k], float(v)) for k, v in seed.items())


def _inside_domain(grid, state):
    return all(per or lo <= s <= hi for s, lo, hi, per in zip(state, grid.lo, grid.hi, grid.periodic))


def _time_dependent(result):
    """Whether ``result`` stores its tube at several times-to-go (``values`` and ``times``)."""
    return (result.values is not None and np.ndim(result.values) == result.grid.ndim + 1
            and len(result.values) == len(result.times) >= 2 and bool(np.all(np.diff(result.times) > 0)))


def _hit_values(result, horizon):
    """The hitting time with ``inf`` (never captured) replaced by ``2 horizon + 1`` s."""
    h = np.asarray(result.hit_time, dtype=np.float64)
    return np.where(np.isfinite(h), h, 2.0 * horizon + 1.0)


def _make_play(strategy, game, result, lookahead_s, on="value", time_dep=None):
    """Both players' strategies on the value (``on="value"``) or on the hitting time."""
    if strategy not in STRATEGIES:
        raise ValueError(f"strategy must be one of {', '.join(STRATEGIES)}, got {strategy!r}")
    if on == "hit_time":
        horizon = float(result.metadata.get("horizon", result.times[-1]))
        return JointOptimalPlay(game, result.grid, _hit_values(result, horizon), strategy, lookahead_s)
    if (_time_dependent(result) if time_dep is None else time_dep):
        return JointOptimalPlay(game, result.grid, result.values, strategy, lookahead_s,
                                times=result.times, horizon=float(result.times[-1]))
    return JointOptimalPlay(game, result.grid, result.value, strategy, lookahead_s)


def named_initial_conditions(result, game=None, *, pursuer=None, duration=None, dt=0.01,
                             strategy="lookahead", lookahead_s=0.1, inside_play="value", time_dep=None):
    """The seed's named starts for the result's game, with their values and outcomes.

    Each start is simulated twice from the seed's world poses: optimal play of both players
    (``optimal``), and the seed's pure-pursuit pursuer against the optimal evader
    (``pure_pursuit``).  As in :func:`validate_result`, with ``inside_play="hit_time"`` a
    start inside the set is played on the hitting time (when the result has it).

    Returns
    -------
    list of dict
        ``name``, ``state`` (game coordinates), ``value`` (None off the grid),
        ``predicted`` ("capture" if ``V <= 0``), ``seed_outcome``, ``seed_parameters``,
        ``parameters_match`` (the result's game has the seed's numbers within 10 %: the seed
        rounds radii to one decimal, e.g. 0.3 m for (6.6)'s 0.327 m), and
        ``optimal`` / ``pure_pursuit``: ``captured``, ``capture_time_s``, ``min_distance_m``.
    """
    game = game_from_result(result) if game is None else game
    cases = SEED_INITIAL_CONDITIONS.get(game.name, ())
    horizon = float(result.metadata.get("horizon", result.times[-1]))
    duration = 2.0 * horizon if duration is None else duration
    play = _make_play(strategy, game, result, lookahead_s, time_dep=time_dep)
    play_capture = (_make_play(strategy, game, result, lookahead_s, "hit_time")
                    if inside_play == "hit_time" and result.hit_time is not None else play)
    out = []
    for case in cases:
        state = np.asarray(game.to_game(np.array(case["pursuer"]), np.array(case["evader"])), dtype=np.float64)
        inside_grid = _inside_domain(result.grid, state)
        value = float(result.value_at(state)) if inside_grid else None
        row = dict(name=case["name"], state=state.tolist(), value=value,
                   predicted=None if value is None else ("capture" if value <= 0 else "escape"),
                   seed_outcome=case["seed_outcome"], seed_parameters=case["seed_parameters"],
                   parameters_match=_seed_parameters_match(game, case["seed_parameters"]))
        this = play_capture if (value is not None and value <= 0) else play
        for label, strategy in (("optimal", None), ("pure_pursuit", PurePursuit())):
            p_player = pursuer if pursuer is not None else players_for(game)[0]
            evader = players_for(game)[1]
            sim = simulate_game(p_player, evader, strategy or this.pursuer, this.evader,
                                np.array(case["pursuer"]), np.array(case["evader"]),
                                game.capture_radius, duration, dt)
            row[label] = dict(captured=bool(sim.captured),
                              capture_time_s=None if not sim.captured else float(sim.capture_time),
                              min_distance_m=float(sim.min_distance), duration_s=duration)
        out.append(row)
    return out


# --------------------------------------------------------------------------- report


@dataclass
class ValidationReport:
    """Outcome of :func:`validate_result`.

    Attributes
    ----------
    data : dict
        JSON-ready: ``pursuer``, ``settings``, ``inside``, ``outside`` (each with
        ``samples``, ``agree``, ``rate`` and details), ``named``, ``wall_time_s``.
    trajectories : list of (label, Simulation)
        A few simulations (and the misses) for :func:`plot_validation`.
    """

    data: dict
    trajectories: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return self.data

    @property
    def inside(self) -> dict:
        return self.data["inside"]

    @property
    def outside(self) -> dict:
        return self.data["outside"]


def _stats(values):
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=np.float64)
    if v.size == 0:
        return None
    return dict(mean=float(v.mean()), median=float(np.median(v)), min=float(v.min()), max=float(v.max()))


def _by_predicted(rows, horizon, tolerance):
    """Inside agreement grouped by the solver's hitting time (predicted capture time)."""
    edges = [0.0, 0.5, 1.0, 2.0, math.inf]
    out = []
    for a, b in zip(edges[:-1], edges[1:]):
        sel = [r for r in rows if r[1] is not None and a <= r[1] < b]
        if not sel:
            continue
        ok = sum(1 for r in sel if r[0] is not None and r[0] <= horizon + tolerance)
        out.append(dict(predicted_from_s=a, predicted_to_s=None if math.isinf(b) else b,
                        samples=len(sel), agree=ok, rate=ok / len(sel)))
    return out


def _rate(agree, n):
    return None if n == 0 else agree / n


def validate_result(result, *, pursuer: str = "kinematic", samples: int = 100, margin: float = 0.1,
                    band: float = 1.0, seed: int = 0, dt: float = 0.01, tolerance: float = None,
                    long_factor: float = 2.0, friction: float = None, named: bool = True,
                    strategy: str = "lookahead", lookahead_s: float = 0.1, inside_play: str = "value",
                    keep_trajectories: int = 3, max_misses: int = 20, progress=None, policy: str = "auto",
                    path=None) -> ValidationReport:
    """Check a reach set by simulating the game from states inside and outside it.

    Parameters
    ----------
    result : hjreach.Result
        A solve of one of the games in :data:`games.presets.GAMES` (metadata ``game`` and
        ``parameters``).
    pursuer : {"kinematic", "slipping-esc", "slipping-track"}
        The pursuer model (see the module notes).
    samples : int
        States per side, ``>= 1``.
    margin, band : float
        Sampling band ``margin < |V| <= margin + band`` (units of ``V``); ``margin >= 0``,
        ``band > 0`` (``inf`` allowed).
    seed : int
        Random seed of the sampling.
    dt : float
        Simulation step (s), also the command hold time.
    tolerance : float, optional
        Slack on the horizon for an inside sample's capture (s); default
        ``max(0.05 T, 5 dt)``.
    long_factor : float
        Every run lasts ``long_factor * T`` (``>= 1``).
    friction : float, optional
        Friction of the slipping pursuer (default: from the result, see
        :func:`result_friction`).
    named : bool
        Also run the seed's named starts (:func:`named_initial_conditions`).
    strategy : {"lookahead", "gradient"}
        How both players turn the value function into commands (see
        :class:`JointOptimalPlay`); default the one-step look-ahead.
    lookahead_s : float
        Look-ahead time of the ``lookahead`` strategy (s).
    inside_play : {"value", "hit_time"}
        What the players steer by from inside states: the value (default; the game of the
        claim "captured within the horizon") or the hitting time (the minimum-time game:
        the evader delays capture as long as it can; needs ``result.hit_time``).
    keep_trajectories : int
        Simulations kept per side for plotting (misses are kept too, up to ``max_misses``).
    max_misses : int
        Misses listed per side in the report.
    progress : callable(done, total), optional
    policy : {"auto", "time-dependent", "stationary"}
        Which feedback the players use (:func:`games.play_policy.play_policy`): ``auto``
        plays on the stored times when there are several, on ``V(., T)`` when the tube had
        converged, and refuses (ValueError naming the fix) a one-time result whose tube was
        still growing.  The report's ``play`` says which was played and why.
    path : str, optional
        The result's file, named in the report and in the suggested fix.

    Returns
    -------
    ValidationReport
    """
    if not isinstance(result, hjreach.Result):
        raise TypeError(f"result must be a hjreach.Result, got {type(result).__name__}")
    if pursuer not in PURSUERS:
        raise ValueError(f"pursuer must be one of {', '.join(PURSUERS)}, got {pursuer!r}")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise ValueError(f"samples must be an integer >= 1, got {samples!r}")
    margin = _checks.number("margin", margin, nonnegative=True)
    band = float(band)
    if not band > 0:
        raise ValueError(f"band must be > 0, got {band!r}")
    dt = _checks.number("dt", dt, positive=True)
    long_factor = _checks.number("long_factor", long_factor, positive=True)
    if long_factor < 1.0:
        raise ValueError(f"long_factor must be >= 1, got {long_factor!r}")
    game = game_from_result(result)
    mu = result_friction(result, friction)
    player = make_pursuer(pursuer, game, mu)
    evader = players_for(game)[1]
    value = np.asarray(result.value, dtype=np.float64)
    if not np.all(np.isfinite(value)):
        raise ValueError("the result's value has non-finite entries; it cannot steer the players")
    meta = result.metadata if isinstance(result.metadata, dict) else {}
    horizon = float(meta.get("horizon", result.times[-1]))
    mode = meta.get("mode", "brt")
    tolerance = max(0.05 * horizon, 5 * dt) if tolerance is None else _checks.number(
        "tolerance", tolerance, nonnegative=True)
    long_duration = long_factor * horizon
    t_start = time.perf_counter()

    rng = np.random.default_rng(seed)
    ins, v_in = sample_states(result, "inside", samples, margin=margin, band=band, rng=rng, game=game)
    outs, v_out = sample_states(result, "outside", samples, margin=margin, band=band, rng=rng)
    hit = None
    if result.hit_time is not None:
        h = np.asarray(result.hit_time, dtype=np.float64)
        hit = np.where(np.isfinite(h), h, horizon)
    policy_info = play_policy(result, policy, path)
    if result_custom_target(result) is not None:
        raise ValueError("validate checks capture (distance <= the capture radius) and this result's target is a "
                         "custom set from its scenario; validating reach-custom-target results is not supported")
    obstacle = result_obstacle(result, list(game.state_names))
    through_obstacle = {"inside": 0, "outside": 0}
    time_dep = policy_info["time_dependent"]
    play = _make_play(strategy, game, result, lookahead_s, time_dep=time_dep)
    if inside_play not in INSIDE_PLAYS:
        raise ValueError(f"inside_play must be one of {', '.join(INSIDE_PLAYS)}, got {inside_play!r}")
    if inside_play == "hit_time" and hit is None:
        raise ValueError("inside_play='hit_time' needs a result with hitting times (solve with --hitting-time)")
    play_in = _make_play(strategy, game, result, lookahead_s, "hit_time") if inside_play == "hit_time" else play
    total = len(ins) + len(outs)
    done = 0
    trajectories = []
    side_reports = {}
    for side, states, values in (("inside", ins, v_in), ("outside", outs, v_out)):
        agree = 0
        rows = []
        misses = []
        kept = 0
        for state, v in zip(states, values):
            sim = _simulate(game, play_in if side == "inside" else play, player, evader, state,
                            long_duration, dt)
            t_cap = float(sim.capture_time) if sim.captured else None
            if obstacle is not None and t_cap is not None:
                states_run = game.to_game(sim.pursuer, sim.evader)
                if first_obstacle_entry(obstacle, result.grid, states_run, sim.times, horizon) < t_cap:
                    t_cap = None                 # captured only after the state crossed an obstacle
                    through_obstacle[side] += 1
            if side == "inside":
                ok = t_cap is not None and t_cap <= horizon + tolerance
            else:
                ok = t_cap is None or t_cap > horizon
            agree += ok
            predicted = float(result.grid.interpolate(hit, state)) if hit is not None else None
            rows.append((t_cap, predicted, sim.min_distance))
            if not ok:
                if len(misses) < max_misses:
                    misses.append(dict(state=[float(s) for s in state], value=float(v),
                                       capture_time_s=t_cap, predicted_capture_time_s=predicted,
                                       min_distance_m=float(sim.min_distance)))
                    trajectories.append((f"{side} miss", sim))
            elif kept < keep_trajectories:
                trajectories.append((side, sim))
                kept += 1
            done += 1
            if progress is not None:
                progress(done, total)
        n = len(states)
        rep = dict(samples=n, agree=int(agree), rate=_rate(agree, n),
                   value_range=[float(values.min()), float(values.max())] if n else None)
        if side == "inside":
            caps = [r[0] for r in rows]
            rep["captured_by_horizon"] = int(agree)
            rep["captured_later"] = int(sum(1 for t in caps if t is not None and t > horizon + tolerance))
            rep["never_captured"] = int(sum(1 for t in caps if t is None))
            rep["capture_time_s"] = _stats(caps)
            rep["predicted_capture_time_s"] = _stats([r[1] for r in rows]) if hit is not None else None
            if hit is not None:
                lag = [r[0] - r[1] for r in rows if r[0] is not None and r[1] is not None]
                rep["capture_minus_predicted_s"] = _stats(lag)
                rep["by_predicted_capture_time"] = _by_predicted(rows, horizon, tolerance)
        else:
            caps = [r[0] for r in rows]
            rep["escaped_horizon"] = int(agree)
            rep["escaped_long"] = int(sum(1 for t in caps if t is None))
            rep["long_duration_s"] = long_duration
            rep["min_distance_m"] = _stats([r[2] for r in rows])
            rep["capture_time_s"] = _stats(caps)
        rep["misses"] = misses
        rep["misses_total"] = int(n - agree)
        rep["misses_listed"] = len(misses)
        if obstacle is not None:
            rep["captures_through_obstacle"] = through_obstacle[side]
        side_reports[side] = rep

    data = dict(
        result_name=meta.get("preset") or meta.get("game"),
        result_file=None if path is None else str(path),
        game=game.name,
        parameters=game.parameters(),
        pursuer=dict(kind=pursuer, speed_mps=float(player.speed),
                     max_turn_rate_radps=float(player.max_turn_rate),
                     game_turn_rate_radps=float(game.pursuer_turn_rate),
                     friction=mu if pursuer != "kinematic" else None),
        settings=dict(samples=int(samples), margin=margin, band=band if math.isfinite(band) else None,
                      seed=int(seed), dt_s=dt, strategy=strategy,
                      time_dependent=time_dep, policy=policy,
                      inside_play=inside_play,
                      lookahead_s=lookahead_s if strategy == "lookahead" else None, horizon_s=horizon, mode=mode, tolerance_s=tolerance,
                      long_duration_s=long_duration),
        play=dict(policy="time-dependent" if time_dep else "stationary", reason=policy_info["reason"],
                  forced=policy_info["forced"]),
        inside=side_reports["inside"],
        outside=side_reports["outside"],
    )
    notes = []
    if pursuer != "kinematic" and not _close(player.max_turn_rate, game.pursuer_turn_rate, 0.02):
        notes.append(f"the slipping robot's equivalent turn bound {player.max_turn_rate:.4g} rad/s differs from "
                     f"the game's w1_max {game.pursuer_turn_rate:.4g} rad/s: the set was computed for another pursuer")
    if obstacle is not None:
        notes.append("reach-avoid: a run counts as a capture only if the capture comes before the game state "
                     f"first enters an obstacle ({through_obstacle['inside']} inside and {through_obstacle['outside']} "
                     "outside runs were captured only through one)")
    if mode == "brs":
        notes.append("the result is a reach set (BRS), not a tube: inside means capture at time-to-go T "
                     "exactly; the check uses capture by T")
    for side in ("inside", "outside"):
        found = side_reports[side]["samples"]
        if found < samples:
            hint = ""
            if side == "inside":
                hint = (" (inside the set but outside the capture circle, V < -margin: where the set is "
                        "thinner than the margin, give a smaller margin)")
            notes.append(f"only {found} {side} states found in the sampling band{hint}")
    for side in ("inside", "outside"):
        r = side_reports[side]
        if r["misses_total"] > r["misses_listed"]:
            notes.append(f"{side}: {r['misses_total']} disagreements, the first {r['misses_listed']} listed in "
                         f"'misses' (max_misses={max_misses})")
    data["notes"] = notes
    if named:
        data["named"] = named_initial_conditions(result, game, pursuer=player, duration=long_duration, dt=dt,
                                                 strategy=strategy, lookahead_s=lookahead_s,
                                                 inside_play=inside_play, time_dep=time_dep)
    data["wall_time_s"] = time.perf_counter() - t_start
    return ValidationReport(data, trajectories)


# --------------------------------------------------------------------------- text and figure


def _pct(rate):
    return "-" if rate is None else f"{100 * rate:.1f}%"


def format_validation_table(reports) -> str:
    """One line per pursuer: agreement inside and outside, capture times, long escapes.

    ``reports``: mapping pursuer kind -> :class:`ValidationReport` (or its dict).
    """
    head = (f"{'pursuer':<15} {'inside captured':>16} {'rate':>7} {'t_cap median':>12} "
            f"{'outside escaped':>16} {'rate':>7} {'escaped long':>13}")
    lines = [head, "-" * len(head)]
    for kind, rep in reports.items():
        d = rep.to_dict() if isinstance(rep, ValidationReport) else rep
        i, o = d["inside"], d["outside"]
        tc = i.get("capture_time_s")
        lines.append(f"{kind:<15} {i['agree']:>7d} of {i['samples']:<6d} {_pct(i['rate']):>7} "
                     f"{'-' if not tc else format(tc['median'], '.2f') + ' s':>12} "
                     f"{o['agree']:>7d} of {o['samples']:<6d} {_pct(o['rate']):>7} "
                     f"{o['escaped_long']:>5d} ({o['long_duration_s']:g} s)")
    return "\n".join(lines)


def format_validation(report) -> str:
    """A few lines for a terminal: the table, the settings, misses and named starts."""
    d = report.to_dict() if isinstance(report, ValidationReport) else report
    s = d["settings"]
    p = d["pursuer"]
    lines = [f"validation of {d.get('result_name', d.get('result'))} ({d['game']}) with the {p['kind']} pursuer "
             f"(v = {p['speed_mps']:g} m/s, turn bound {p['max_turn_rate_radps']:.4g} rad/s"
             + (f", mu = {p['friction']:g}" if p.get("friction") else "") + ")",
             f"  {s['samples']} samples per side, margin {s['margin']:g}, band {'inf' if s['band'] is None else format(s['band'], 'g')}, "
             f"horizon {s['horizon_s']:g} s (+{s['tolerance_s']:.3g} s), runs to {s['long_duration_s']:g} s, "
             f"dt {s['dt_s']:g} s, seed {s['seed']}"]
    if d.get("play"):
        lines.append(f"  play: {d['play']['policy']} ({d['play']['reason']})")
    lines.append(format_validation_table({p["kind"]: d}))
    i = d["inside"]
    if i.get("capture_minus_predicted_s"):
        lag = i["capture_minus_predicted_s"]
        lines.append(f"  inside: simulated minus predicted capture time: median {lag['median']:+.3f} s, "
                     f"max {lag['max']:+.3f} s; captured later {i['captured_later']}, never {i['never_captured']}")
    if i.get("by_predicted_capture_time"):
        parts = [f"{b['predicted_from_s']:g}-{'' if b['predicted_to_s'] is None else format(b['predicted_to_s'], 'g')} s: "
                 f"{b['agree']}/{b['samples']}" for b in i["by_predicted_capture_time"]]
        lines.append("  inside agreement by predicted capture time: " + ", ".join(parts))
    for side in ("inside", "outside"):
        for m in d[side]["misses"][:5]:
            st = ", ".join(f"{x:.3f}" for x in m["state"])
            tc = "no capture" if m["capture_time_s"] is None else f"captured at {m['capture_time_s']:.2f} s"
            lines.append(f"  {side} miss at [{st}] (V = {m['value']:+.3f}): {tc}, "
                         f"closest {m['min_distance_m']:.3f} m")
        total = d[side].get("misses_total", len(d[side]["misses"]))
        if total > 5:
            lines.append(f"  ... {total - 5} more {side} misses ({total} in all"
                         + (f", {d[side]['misses_listed']} listed in the JSON report)" if "misses_listed" in d[side]
                            else ")"))
    for row in d.get("named", []):
        v = "off the grid" if row["value"] is None else f"V = {row['value']:+.3f}"
        opt, pp = row["optimal"], row["pure_pursuit"]

        def outcome(r):
            return f"capture at {r['capture_time_s']:.2f} s" if r["captured"] else \
                f"escape (closest {r['min_distance_m']:.2f} m)"
        match = "" if row["parameters_match"] else " [the seed used other parameters]"
        lines.append(f"  {row['name']}: {v}; optimal play: {outcome(opt)}; pure pursuit: {outcome(pp)}; "
                     f"seed: {row['seed_outcome']}{match}")
    for n in d.get("notes", []):
        lines.append(f"  note: {n}")
    return "\n".join(lines)


def plot_validation(report, path, *, title=None, dpi=110, max_runs=8):
    """PNG of the kept trajectories (world frame), one panel per side (inside, outside).

    Each drawn run has its own colour and a number (at its pursuer's and evader's start and
    at its end), so runs can be told apart where they cross; runs whose outcome disagrees
    with the set are drawn thicker, numbered ``k ✗`` and listed in the legend as
    disagreements.  The panel title says how many runs are drawn out of how many were
    played, and how many of those agree.  Solid lines are pursuers, dashed lines evaders,
    circles of the capture radius mark captures.  Written atomically.
    """
    from pathlib import Path

    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    if not isinstance(report, ValidationReport):
        raise TypeError(f"report must be a ValidationReport, got {type(report).__name__}")
    path = Path(path)
    if path.suffix.lower() != ".png":
        raise ValueError(f"figure path must end in .png, got {str(path)!r}")
    fig = Figure(figsize=(12, 5.8))
    groups = (("inside", "started inside the set"), ("outside", "started outside the set"))
    colors = ["#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22",
              "#7f7f7f", "#aec7e8"]
    for k, (side, text) in enumerate(groups):
        ax = fig.add_subplot(1, 2, k + 1)
        sims = [(lab, s) for lab, s in report.trajectories if lab.split()[0] == side]
        # disagreements first, so they are drawn whatever max_runs is
        sims = sorted(sims, key=lambda item: "miss" not in item[0])[:max_runs]
        handles = []
        for j, (label, sim) in enumerate(sims):
            c = colors[j % len(colors)]
            miss = "miss" in label
            lw = 2.4 if miss else 1.2
            tag = f"{j + 1}{' ✗' if miss else ''}"
            ax.plot(sim.pursuer[:, 0], sim.pursuer[:, 1], "-", color=c, lw=lw)
            ax.plot(sim.evader[:, 0], sim.evader[:, 1], "--", color=c, lw=lw * 0.8)
            ax.plot(sim.pursuer[0, 0], sim.pursuer[0, 1], "o", color=c, ms=5)
            ax.plot(sim.evader[0, 0], sim.evader[0, 1], "s", color=c, ms=5)
            for pos in (sim.pursuer[0, :2], sim.evader[-1, :2]):
                ax.annotate(tag, pos, xytext=(3, 3), textcoords="offset points", fontsize=8, color=c,
                            fontweight="bold" if miss else "normal")
            if sim.captured:
                ax.add_patch(Circle(sim.pursuer[-1, :2], sim.capture_radius, fill=False, color=c, lw=0.8))
            outcome = f"captured at {sim.capture_time:.2f} s" if sim.captured else "not captured"
            handles.append(Line2D([], [], color=c, lw=lw,
                                  label=f"run {tag}: {outcome}{' (disagrees with the set)' if miss else ''}"))
        d = report.data[side]
        played = d["samples"]
        n_miss = played - d["agree"]
        ax.set_title(f"{text}: {len(sims)} of {played} runs drawn; {d['agree']} of {played} agree"
                     + (f", {n_miss} disagree" if n_miss else ""), fontsize=10)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (m), world frame")
        ax.set_ylabel("y (m)")
        ax.grid(True, lw=0.3, alpha=0.5)
        handles += [Line2D([], [], color="k", ls="-", label="pursuer path"),
                    Line2D([], [], color="k", ls="--", label="evader path"),
                    Line2D([], [], color="k", marker="o", ls="", label="pursuer start"),
                    Line2D([], [], color="k", marker="s", ls="", label="evader start"),
                    Line2D([], [], color="k", marker="o", ls="", mfc="none", ms=10, label="capture circle")]
        ax.legend(handles=handles, fontsize=6.5, loc="best", framealpha=0.85)
    p = report.data["pursuer"]
    name = report.data.get("result_name") or report.data.get("result")
    fig.suptitle(title or f"{name}: {p['kind']} pursuer vs optimal evader (world frame)")
    fig.tight_layout()
    return hjreach.atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=dpi), suffix=".png.tmp")
