"""Slip-aware pursuit games: the pursuer's yaw rate as a state, the robot's mismatch as a disturbance.

The dissertation's games (chapter VI) give the slipping robot's part to the *equivalent kinematic
pursuer* (section 6.4), which turns at any rate up to ``v / R`` instantly and never slides.  Section
6.4 stops there because the dynamic pursuer would make a nine-dimensional game.  These games use
the reduced model of :mod:`wmr.reduced` instead, one state more than the kinematic games:

* ``w`` (rad/s): the pursuer's reference yaw rate, the state of the first-order prefilter
  ``w' = (w_c - w) / T_lag`` the robot tracks, with the pursuer's control ``|w_c| <= w1_max``;
* the robot's actual yaw rate ``w + e_w``, forward speed ``v1 + d_v`` and lateral slip of P0
  ``-k_eta w + d_eta``, with ``|e_w| <= D_w``, ``|d_v| <= D_v``, ``|d_eta| <= D_eta`` given to the
  **evader** (the maximising player), so that a state inside the set is captured whatever the
  identified mismatch does.

Two cars, the pursuer's body frame (:class:`SlipAwareTwoCars`, state ``(x, y, psi, w)``)
--------------------------------------------------------------------------------------
The evader at ``(x, y)`` in the frame of P0 with the body heading phi (``+x`` forward, ``+y`` left),
``psi = theta_E - phi``, evader speed ``v2`` and turn rate ``|w2| <= w2_max``::

    xdot   = (w + e_w) y + v2 cos psi - v1 - d_v
    ydot   = -(w + e_w) x + v2 sin psi + k_eta w - d_eta
    psidot = w2 - w - e_w
    wdot   = (w_c - w) / T_lag

With ``sigma = p_x y - p_y x - p_psi`` the Hamiltonian (pursuer minimises, evader maximises) is::

    H = p_x (w y + v2 cos psi - v1) + p_y (-w x + v2 sin psi + k_eta w) - p_psi w - p_w w / T_lag
        - (w1_max / T_lag) |p_w| + w2_max |p_psi| + D_v |p_x| + D_eta |p_y| + D_w |sigma|

For ``T_lag -> 0`` (``w`` following ``w_c`` at once) and no slip or disturbance this is the
two-cars Hamiltonian of :mod:`games.two_cars` in the pursuer's frame.

Homicidal Chauffeur (:class:`SlipAwareHomicidalChauffeur`, state ``(x, y, w)``)
----------------------------------------------------------------------------
The frame of :mod:`games.homicidal_chauffeur` (pursuer heading ``+y``, ``+x`` its right), the
evader free to move at ``v2`` in direction ``psi`` (``v2 (sin psi, cos psi)``).  The robot's
left is ``-x``, so its lateral slip ``eta`` moves the evader's relative position by ``+eta``::

    xdot = (w + e_w) y - k_eta w + d_eta + v2 sin psi
    ydot = -(w + e_w) x - v1 - d_v + v2 cos psi
    wdot = (w_c - w) / T_lag

    H = p_x (w y - k_eta w) + p_y (-w x - v1) - p_w w / T_lag - (w1_max / T_lag) |p_w|
        + v2 |(p_x, p_y)| + D_eta |p_x| + D_v |p_y| + D_w |p_x y - p_y x|

Both targets are the capture cylinder ``sqrt(x^2 + y^2) - l`` over all other axes.  The ``w`` axis
spans ``[-w1_max, w1_max]``: on its ends ``wdot`` points inwards for every control, so no
information enters from outside and the solver's extrapolating ghost cells are harmless.

Dissipation bounds (``|dH/dp_i|`` over all inputs, independent of the costate), two cars::

    a_x = |w y + v2 cos psi - v1| + D_v + D_w |y|,   a_y = |-w x + v2 sin psi + k_eta w| + D_eta + D_w |x|
    a_psi = |w| + w2_max + D_w,                      a_w = (|w| + w1_max) / T_lag

Modelling assumptions: see :mod:`wmr.reduced` (the disturbance bounds are observed maxima over
identification manoeuvres times a safety factor, not proofs).  The pursuer's speed is fixed.
The game's pursuer frame is the robot's *body* frame at P0 (heading phi, not the direction of
P0's velocity); its steady sideslip ``-k_eta w`` is part of the nominal dynamics.

Notes on the dissertation: section 6.4 (before (6.5)) dismisses the dynamic pursuer as a
nine-dimensional game; the reduced model here needs one state more than the kinematic games
because the robot's yaw rate is the only slow internal state that matters at game time scales
(the lateral slip settles within the prefilter lag and is bounded as a disturbance).  Two
findings against section 6.5-6.6: (6.7)'s whole-plane capture does not carry over to the robot
at 1 m/s on friction 0.3 (its torque bound forces a 0.3 s yaw-rate lag, and the half-speed
evader then escapes from most of the plane), and for growing friction the sets approach those
of the torque-limited rolling robot, not those of the kinematic car of (6.6), whose turn bound
grows without limit (see ``bench/slip_aware.py``).  No new typo found in chapter VI.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from hjreach import Dynamics
from hjreach import targets as _targets
from hjreach.errors import number

from . import _checks

__all__ = ["SlipAwareTwoCars", "SlipAwareHomicidalChauffeur", "cars_hamiltonian", "cars_partial_bounds",
           "hc_hamiltonian", "hc_partial_bounds", "default_w_shape"]

# params (two cars) = [v1, v2, w1_max, w2_max, lag, k_eta, D_w, D_eta, D_v, l]
_V1, _V2, _W1, _W2, _LAG, _KETA, _DW, _DETA, _DV, _L = range(10)


@njit(cache=True)
def cars_hamiltonian(x, p, params):
    """Slip-aware two cars in the pursuer's frame (module docstring)."""
    v1 = params[0]
    v2 = params[1]
    lag = params[4]
    k = params[5]
    w = x[3]
    c = math.cos(x[2])
    s = math.sin(x[2])
    sigma = p[0] * x[1] - p[1] * x[0] - p[2]
    return (p[0] * (w * x[1] + v2 * c - v1) + p[1] * (-w * x[0] + v2 * s + k * w) - p[2] * w
            - p[3] * w / lag - params[2] / lag * abs(p[3]) + params[3] * abs(p[2])
            + params[8] * abs(p[0]) + params[7] * abs(p[1]) + params[6] * abs(sigma))


@njit(cache=True)
def cars_partial_bounds(x, p_lo, p_hi, params):
    v1 = params[0]
    v2 = params[1]
    lag = params[4]
    k = params[5]
    dw = params[6]
    w = x[3]
    return (abs(w * x[1] + v2 * math.cos(x[2]) - v1) + params[8] + dw * abs(x[1]),
            abs(-w * x[0] + v2 * math.sin(x[2]) + k * w) + params[7] + dw * abs(x[0]),
            abs(w) + params[3] + dw,
            (abs(w) + params[2]) / lag)


# params (HC) = [v1, v2, w1_max, lag, k_eta, D_w, D_eta, D_v, l]


@njit(cache=True)
def hc_hamiltonian(x, p, params):
    """Slip-aware Homicidal Chauffeur (module docstring)."""
    v1 = params[0]
    lag = params[3]
    k = params[4]
    w = x[2]
    return (p[0] * (w * x[1] - k * w) + p[1] * (-w * x[0] - v1) - p[2] * w / lag
            - params[2] / lag * abs(p[2]) + params[1] * math.sqrt(p[0] * p[0] + p[1] * p[1])
            + params[6] * abs(p[0]) + params[7] * abs(p[1]) + params[5] * abs(p[0] * x[1] - p[1] * x[0]))


@njit(cache=True)
def hc_partial_bounds(x, p_lo, p_hi, params):
    v1 = params[0]
    v2 = params[1]
    lag = params[3]
    k = params[4]
    dw = params[5]
    w = x[2]
    return (abs(w * x[1] - k * w) + v2 + params[6] + dw * abs(x[1]),
            abs(w * x[0] + v1) + v2 + params[7] + dw * abs(x[0]),
            (abs(w) + params[2]) / lag)


def default_w_shape(n=None):
    """Points on the ``w`` axis (odd, so that ``w = 0`` is a node)."""
    n = 13 if n is None else int(n)
    if n < 5 or n % 2 == 0:
        raise ValueError(f"the w axis needs an odd number of points >= 5 (w = 0 a node), got {n}")
    return n


def _model_args(d):
    """Checked reduced-model numbers (dict with lag_s, k_eta, d_omega, d_eta, d_speed)."""
    return (number("lag_s", d["lag_s"], positive=True), number("k_eta", d["k_eta"]),
            number("d_omega", d["d_omega"], nonnegative=True),
            number("d_eta", d["d_eta"], nonnegative=True),
            number("d_speed", d["d_speed"], nonnegative=True))


def _rot_to_body(pursuer_pose, evader_pose):
    p = np.asarray(pursuer_pose, dtype=np.float64)
    e = np.asarray(evader_pose, dtype=np.float64)
    dx, dy = e[..., 0] - p[..., 0], e[..., 1] - p[..., 1]
    c, s = np.cos(p[..., 2]), np.sin(p[..., 2])
    return dx * c + dy * s, -dx * s + dy * c


class _SlipAwareBase(Dynamics):
    """Shared parts: reduced-model numbers, robot provenance, pursuer samples."""

    bounds_depend_on_p = False
    #: The game's pursuer control samples (fractions of w1_max) for look-ahead play.
    _PURSUER_SAMPLES = np.array([[-1.0], [0.0], [1.0]])

    def _set_model(self, v1, w1_max, lag_s, k_eta, d_omega, d_eta, d_speed, robot):
        self.v1 = number("v1", v1, positive=True)
        self.w1_max = number("w1_max", w1_max, positive=True)
        self.lag_s, self.k_eta, self.d_omega, self.d_eta, self.d_speed = _model_args(
            dict(lag_s=lag_s, k_eta=k_eta, d_omega=d_omega, d_eta=d_eta, d_speed=d_speed))
        self.robot = dict(robot) if robot else None

    def _model_parameters(self):
        d = dict(v1=self.v1, w1_max=self.w1_max, lag_s=self.lag_s, k_eta=self.k_eta, d_omega=self.d_omega,
                 d_eta=self.d_eta, d_speed=self.d_speed)
        if self.robot:
            d["speed_mps"] = self.robot.get("speed_mps")
            d["friction"] = self.robot.get("friction")
        return d

    @property
    def pursuer_turn_rate(self) -> float:
        return self.w1_max

    @property
    def capture_radius(self) -> float:
        return self.l

    def capture_distance(self, states) -> np.ndarray:
        """``hypot(x, y) - l`` (m), ``<= 0`` captured."""
        s = np.asarray(states, dtype=np.float64)
        return np.hypot(s[..., 0], s[..., 1]) - self.l

    @property
    def yaw_axis(self) -> int:
        return self.ndim - 1

    def target(self, grid) -> np.ndarray:
        """Capture cylinder ``sqrt(x^2 + y^2) - l`` on ``grid`` (negative inside)."""
        return _targets.ball(grid, (0.0, 0.0), self.l, axes=(0, 1))

    def yaw_domain(self):
        """``(lo, hi)`` of the ``w`` axis."""
        return -self.w1_max, self.w1_max

    def reduced_model(self):
        """The :class:`wmr.reduced.ReducedModel` behind the game (rebuilt from its numbers)."""
        from wmr.reduced import ReducedModel

        if not self.robot:
            raise ValueError("this game was not built from the slipping robot (no speed/friction recorded)")
        return ReducedModel(speed_mps=self.v1, friction=float(self.robot["friction"]), w_max_radps=self.w1_max,
                            lag_s=self.lag_s, k_eta_m=self.k_eta, d_omega_radps=self.d_omega,
                            d_eta_mps=self.d_eta, d_speed_mps=self.d_speed,
                            equivalent_turn_rate_radps=float(self.robot.get("equivalent_turn_rate_radps", math.nan)),
                            fraction=float(self.robot.get("fraction", math.nan)))

    def control_samples(self, role: str) -> np.ndarray:
        if role == "pursuer":
            return self._PURSUER_SAMPLES
        if role == "evader":
            return self._evader_samples()
        raise ValueError(f"role must be 'pursuer' or 'evader', got {role!r}")


def _robot_numbers(speed_mps, friction):
    from wmr.reduced import reduced_model

    m = reduced_model(speed_mps, friction)
    robot = dict(speed_mps=m.speed_mps, friction=m.friction, fraction=m.fraction,
                 equivalent_turn_rate_radps=m.equivalent_turn_rate_radps)
    return m, robot


class SlipAwareTwoCars(_SlipAwareBase):
    """Two cars with the slipping robot's reduced model as the pursuer (module docstring).

    Parameters
    ----------
    v1 : float
        Pursuer speed (m/s).
    w1_max : float
        Bound on the commanded yaw rate (rad/s).
    lag_s, k_eta, d_omega, d_eta, d_speed : float
        Reduced-model numbers (:class:`wmr.reduced.ReducedModel`): prefilter lag (s), nominal
        slip per yaw rate (m), disturbance bounds (rad/s, m/s, m/s).
    v2, l : float
        Evader speed (m/s) and capture radius (m).
    w2_max, R2 : float
        Evader turn bound (rad/s) or minimum radius (m); give one.
    robot : dict, optional
        Provenance (speed_mps, friction, ...) for metadata and validation.

    :meth:`from_robot` identifies the numbers from the slipping robot.
    """

    name = "two-cars-slip"
    state_names = ("x", "y", "psi", "w")
    parameter_names = ("v1", "v2", "w1_max", "w2_max", "R2", "l", "lag_s", "k_eta", "d_omega", "d_eta",
                       "d_speed", "speed_mps", "friction")
    hamiltonian = staticmethod(cars_hamiltonian)
    partial_bounds = staticmethod(cars_partial_bounds)

    def __init__(self, v1, w1_max, lag_s, k_eta, d_omega, d_eta, d_speed, v2, l, *, w2_max=None, R2=None,
                 robot=None):
        self._set_model(v1, w1_max, lag_s, k_eta, d_omega, d_eta, d_speed, robot)
        self.v2 = number("v2", v2, positive=True)
        self.l = number("l", l, positive=True)
        if (w2_max is None) == (R2 is None):
            raise ValueError(f"give exactly one of w2_max (rad/s) or R2 (m), got w2_max={w2_max!r}, R2={R2!r}")
        self.w2_max = (number("w2_max", w2_max, nonnegative=True) if w2_max is not None
                       else self.v2 / number("R2", R2, positive=True))
        super().__init__([self.v1, self.v2, self.w1_max, self.w2_max, self.lag_s, self.k_eta, self.d_omega,
                          self.d_eta, self.d_speed, self.l])

    @classmethod
    def from_robot(cls, speed_mps, friction, v2, l, *, w2_max=None, R2=None):
        """The game for the slipping robot at ``speed_mps`` on ``friction`` (identified by
        :func:`wmr.reduced.reduced_model`, cached)."""
        m, robot = _robot_numbers(speed_mps, friction)
        return cls(m.speed_mps, m.w_max_radps, m.lag_s, m.k_eta_m, m.d_omega_radps, m.d_eta_mps,
                   m.d_speed_mps, v2, l, w2_max=w2_max, R2=R2, robot=robot)

    def __repr__(self):
        return (f"SlipAwareTwoCars(v1={self.v1!r}, w1_max={self.w1_max:.4g}, lag_s={self.lag_s!r}, "
                f"v2={self.v2!r}, w2_max={self.w2_max:.4g}, l={self.l!r})")

    @property
    def evader_turn_rate(self) -> float:
        return self.w2_max

    @property
    def R2(self) -> float:
        return self.v2 / self.w2_max if self.w2_max > 0 else math.inf

    def parameters(self) -> dict:
        d = self._model_parameters()
        d.update(v2=self.v2, w2_max=self.w2_max, l=self.l)
        return d

    def _evader_samples(self):
        return np.array([[-1.0], [0.0], [1.0]])

    def nominal_kinematic(self):
        """The dissertation's kinematic two-cars game with this game's speeds and bounds
        (pursuer turn bound ``w1_max``)."""
        from .two_cars import TwoCars

        return TwoCars(self.v1, self.v2, self.l, w1_max=self.w1_max, w2_max=self.w2_max, frame="pursuer")

    # --------------------------------------------------------------- play
    def optimal_controls(self, x, p):
        """``(u_pursuer, u_evader)``: w_c / w1_max and w2 / w2_max, bang-bang."""
        x = np.asarray(x, dtype=np.float64)
        p = np.asarray(p, dtype=np.float64)
        return np.array([-np.sign(p[3])]), np.array([np.sign(p[2])])

    def dynamics(self, x, u_pursuer, u_evader, disturbance=None):
        """Nominal ``f(x, u_P, u_E)`` (disturbances 0 unless ``disturbance = (e_w, d_eta, d_v)``).
        Broadcasts; controls have the control on the last axis."""
        x = np.asarray(x, dtype=np.float64)
        wc = self.w1_max * np.asarray(u_pursuer, dtype=np.float64)[..., 0]
        w2 = self.w2_max * np.asarray(u_evader, dtype=np.float64)[..., 0]
        ew, de, dv = (0.0, 0.0, 0.0) if disturbance is None else disturbance
        w = x[..., 3]
        om = w + ew
        f = (om * x[..., 1] + self.v2 * np.cos(x[..., 2]) - self.v1 - dv,
             -om * x[..., 0] + self.v2 * np.sin(x[..., 2]) + self.k_eta * w - de,
             w2 - om, (wc - w) / self.lag_s)
        return np.stack(np.broadcast_arrays(*f), axis=-1)

    def to_game(self, pursuer_pose, evader_pose, yaw_rate=0.0):
        """Game state from world poses and the pursuer's prefilter state ``yaw_rate``."""
        x, y = _rot_to_body(pursuer_pose, evader_pose)
        p = np.asarray(pursuer_pose, dtype=np.float64)
        e = np.asarray(evader_pose, dtype=np.float64)
        psi = np.mod(e[..., 2] - p[..., 2], 2.0 * np.pi)
        return np.stack(np.broadcast_arrays(x, y, psi, np.asarray(yaw_rate, dtype=np.float64)), axis=-1)

    def from_game(self, state, reference_pose=(0.0, 0.0, 0.0)):
        """World poses ``(pursuer, evader)`` and the yaw rate ``w`` for game ``state``."""
        x, y, psi, w = (float(v) for v in np.asarray(state, dtype=np.float64).ravel()[:4])
        o = _checks.pose("reference_pose", reference_pose)
        c, s = math.cos(o[2]), math.sin(o[2])
        return o.copy(), np.array([o[0] + x * c - y * s, o[1] + x * s + y * c, o[2] + psi]), w

    def command_from_control(self, role, u, pursuer_pose, evader_pose):
        return float(np.asarray(u).ravel()[0])


class SlipAwareHomicidalChauffeur(_SlipAwareBase):
    """Homicidal Chauffeur with the slipping robot's reduced model as the pursuer.

    Parameters as :class:`SlipAwareTwoCars`, without the evader's turn bound (it is free).
    """

    name = "homicidal-chauffeur-slip"
    state_names = ("x", "y", "w")
    parameter_names = ("v1", "v2", "w1_max", "l", "lag_s", "k_eta", "d_omega", "d_eta", "d_speed",
                       "speed_mps", "friction")
    hamiltonian = staticmethod(hc_hamiltonian)
    partial_bounds = staticmethod(hc_partial_bounds)
    #: Evader headings sampled for look-ahead play (rad).
    n_evader_headings = 16

    def __init__(self, v1, w1_max, lag_s, k_eta, d_omega, d_eta, d_speed, v2, l, *, robot=None):
        self._set_model(v1, w1_max, lag_s, k_eta, d_omega, d_eta, d_speed, robot)
        self.v2 = number("v2", v2, positive=True)
        self.l = number("l", l, positive=True)
        super().__init__([self.v1, self.v2, self.w1_max, self.lag_s, self.k_eta, self.d_omega, self.d_eta,
                          self.d_speed, self.l])

    @classmethod
    def from_robot(cls, speed_mps, friction, v2, l):
        m, robot = _robot_numbers(speed_mps, friction)
        return cls(m.speed_mps, m.w_max_radps, m.lag_s, m.k_eta_m, m.d_omega_radps, m.d_eta_mps,
                   m.d_speed_mps, v2, l, robot=robot)

    def __repr__(self):
        return (f"SlipAwareHomicidalChauffeur(v1={self.v1!r}, w1_max={self.w1_max:.4g}, "
                f"lag_s={self.lag_s!r}, v2={self.v2!r}, l={self.l!r})")

    def parameters(self) -> dict:
        d = self._model_parameters()
        d.update(v2=self.v2, l=self.l)
        return d

    @property
    def R(self) -> float:
        return self.v1 / self.w1_max

    def _evader_samples(self):
        n = self.n_evader_headings
        return (2.0 * np.pi * np.arange(n) / n)[:, None]

    def nominal_kinematic(self):
        from .homicidal_chauffeur import HomicidalChauffeur

        return HomicidalChauffeur(self.v1, self.v2, self.v1 / self.w1_max, self.l)

    def optimal_controls(self, x, p):
        p = np.asarray(p, dtype=np.float64)
        return np.array([-np.sign(p[2])]), np.array([math.atan2(p[0], p[1])])

    def dynamics(self, x, u_pursuer, u_evader, disturbance=None):
        x = np.asarray(x, dtype=np.float64)
        wc = self.w1_max * np.asarray(u_pursuer, dtype=np.float64)[..., 0]
        psi = np.asarray(u_evader, dtype=np.float64)[..., 0]
        ew, de, dv = (0.0, 0.0, 0.0) if disturbance is None else disturbance
        w = x[..., 2]
        om = w + ew
        f = (om * x[..., 1] - self.k_eta * w + de + self.v2 * np.sin(psi),
             -om * x[..., 0] - self.v1 - dv + self.v2 * np.cos(psi), (wc - w) / self.lag_s)
        return np.stack(np.broadcast_arrays(*f), axis=-1)

    def to_game(self, pursuer_pose, evader_pose, yaw_rate=0.0):
        bx, by = _rot_to_body(pursuer_pose, evader_pose)
        # body (forward, left) -> HC frame (+x right, +y forward)
        return np.stack(np.broadcast_arrays(-by, bx, np.asarray(yaw_rate, dtype=np.float64)), axis=-1)

    def from_game(self, state, reference_pose=(0.0, 0.0, 0.0)):
        x, y, w = (float(v) for v in np.asarray(state, dtype=np.float64).ravel()[:3])
        o = _checks.pose("reference_pose", reference_pose)
        c, s = math.cos(o[2]), math.sin(o[2])
        return o.copy(), np.array([o[0] + x * s + y * c, o[1] - x * c + y * s, o[2]]), w

    def command_from_control(self, role, u, pursuer_pose, evader_pose):
        u = float(np.asarray(u).ravel()[0])
        return u if role == "pursuer" else float(pursuer_pose[2]) - u
