"""Both players' strategies from one value function (or from the hitting time).

:class:`JointOptimalPlay` pairs a pursuer and an evader :class:`games.simulate.OptimalStrategy`
on the same value; :func:`make_play` builds it for a result: on the value over time when the
result stores the tube at several times-to-go, on the final value otherwise, or on the
hitting time (the minimum-time game).  Hitting times follow :func:`hit_time_values`
(one policy for ``inf``, "never captured").
"""
from __future__ import annotations

import numpy as np

from hjreach.errors import InputError
from hjreach.result import finite_hit_time

from .simulate import OptimalStrategy

__all__ = ["STRATEGIES", "JointOptimalPlay", "make_play", "time_dependent", "hit_time_values"]

#: How the players turn the value into commands (``method`` of :class:`JointOptimalPlay`).
STRATEGIES = ("lookahead", "gradient")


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


def time_dependent(result):
    """Whether ``result`` stores its tube at several times-to-go (``values`` and ``times``)."""
    return (result.values is not None and np.ndim(result.values) == result.grid.ndim + 1
            and len(result.values) == len(result.times) >= 2 and bool(np.all(np.diff(result.times) > 0)))


def hit_time_values(result, horizon):
    """The hitting time with ``inf`` (never captured) replaced by the stand-in of
    :func:`hjreach.result.finite_hit_time`."""
    return finite_hit_time(result.hit_time, horizon)


def make_play(strategy, game, result, lookahead_s, on="value", time_dep=None):
    """Both players' strategies on the value (``on="value"``) or on the hitting time.

    ``time_dep``: play on the stored times (True) or on the final value (False); default:
    whenever the result stores several times (:func:`games.play_policy.play_policy` decides
    for validation and simulation)."""
    if strategy not in STRATEGIES:
        raise InputError(f"strategy must be one of {', '.join(STRATEGIES)}, got {strategy!r}")
    if on == "hit_time":
        horizon = float(result.metadata.get("horizon", result.times[-1]))
        return JointOptimalPlay(game, result.grid, hit_time_values(result, horizon), strategy, lookahead_s)
    if (time_dependent(result) if time_dep is None else time_dep):
        return JointOptimalPlay(game, result.grid, result.values, strategy, lookahead_s,
                                times=result.times, horizon=float(result.times[-1]))
    return JointOptimalPlay(game, result.grid, result.value, strategy, lookahead_s)
