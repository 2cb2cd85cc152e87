"""Physical parameters of the two-wheeled differential-drive robot.

The default robot is the one of the dissertation's section 3.1.2: half track b = 0.24 m, axle offset
d = 0.05 m (the centre of mass Pc lies d ahead of the axle centre P0), wheel radius r = 0.095 m,
body mass m_r = 16 kg, wheel mass m_w = 0.5 kg, body yaw inertia I_rz = 0.537 kg m^2, wheel spin
inertia I_wy = 0.0023 kg m^2, wheel yaw inertia I_wz = 0.0011 kg m^2, and the wheel-torque bound
1.24 N m used in the dissertation's game chapter (6.2.1).

Total mass and yaw inertia used by the equations of motion (2.1a)
------------------------------------------------------------------
* ``M = m_r + 2 m_w`` = 17 kg, the value the dissertation's game chapter (6.4.1) uses.
* ``I`` is the yaw inertia of the whole robot about the *total* centre of mass Pc. The wheels sit
  on the axle, a distance d behind Pc and b to either side, so each contributes
  ``I_wz + m_w (b^2 + d^2)``. With the wheels on the axle, the body's own centre of mass must lie
  ``e = 2 m_w d / m_r`` ahead of Pc (so that Pc is the centre of mass of body plus wheels), which adds
  the parallel-axis term ``m_r e^2``. Hence::

      I = I_rz + m_r e^2 + 2 (I_wz + m_w (b^2 + d^2)),   e = 2 m_w d / m_r

  = 0.5995 kg m^2 for the default robot (I_rz is taken about the body's own centre of mass).
* ``I_w = I_wy``, the spin inertia of one wheel about its axle, enters the wheel equations (2.1b).

Everything is in SI units: metres, kilograms, seconds, newtons, radians.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace


from .shared import real

__all__ = ["RobotParams", "DEFAULT", "GRAVITY_MPS2"]

GRAVITY_MPS2 = 9.81
"""Gravitational acceleration used for normal loads, m/s^2."""


def _check_real(name: str, value) -> float:
    return real(name, value)


@dataclass(frozen=True)
class RobotParams:
    """Frozen, validated physical parameters of the slipping differential-drive robot.

    Parameters
    ----------
    half_track_m : float
        b, distance from each wheel centre to the axle centre P0, m (> 0).
    axle_offset_m : float
        d, distance from P0 forward to the centre of mass Pc, m (>= 0).
    wheel_radius_m : float
        r, wheel radius, m (> 0).
    body_mass_kg : float
        m_r, mass of the body without wheels, kg (> 0).
    wheel_mass_kg : float
        m_w, mass of one wheel, kg (>= 0).
    body_yaw_inertia_kgm2 : float
        I_rz, yaw inertia of the body about its own centre of mass, kg m^2 (> 0).
    wheel_spin_inertia_kgm2 : float
        I_wy, spin inertia of one wheel about its axle, kg m^2 (> 0).
    wheel_yaw_inertia_kgm2 : float
        I_wz, yaw inertia of one wheel about its vertical diameter, kg m^2 (>= 0).
    torque_limit_Nm : float
        Bound on the magnitude of each wheel torque, N m (> 0).

    Notes
    -----
    Derived quantities (see the module docstring): :attr:`mass_kg` (M), :attr:`yaw_inertia_kgm2`
    (I about Pc), :attr:`weight_N` (M g). Short aliases ``b, d, r, M, I, Iw`` are provided for
    writing equations.

    Examples
    --------
    >>> from wmr.params import DEFAULT, RobotParams
    >>> round(DEFAULT.mass_kg, 3)
    17.0
    >>> heavy = DEFAULT.replace(body_mass_kg=30.0)
    """

    half_track_m: float = 0.24
    axle_offset_m: float = 0.05
    wheel_radius_m: float = 0.095
    body_mass_kg: float = 16.0
    wheel_mass_kg: float = 0.5
    body_yaw_inertia_kgm2: float = 0.537
    wheel_spin_inertia_kgm2: float = 0.0023
    wheel_yaw_inertia_kgm2: float = 0.0011
    torque_limit_Nm: float = 1.24

    _STRICT = ("half_track_m", "wheel_radius_m", "body_mass_kg", "body_yaw_inertia_kgm2",
               "wheel_spin_inertia_kgm2", "torque_limit_Nm")

    def __post_init__(self):
        for f in fields(self):
            value = _check_real(f.name, getattr(self, f.name))
            object.__setattr__(self, f.name, value)
            if f.name in self._STRICT:
                if not value > 0.0:
                    raise ValueError(f"{f.name} must be > 0, got {value}")
            elif value < 0.0:
                raise ValueError(f"{f.name} must be >= 0, got {value}")

    # ----------------------------------------------------------------- derived quantities
    @property
    def mass_kg(self) -> float:
        """Total mass M = m_r + 2 m_w, kg."""
        return self.body_mass_kg + 2.0 * self.wheel_mass_kg

    @property
    def yaw_inertia_kgm2(self) -> float:
        """Yaw inertia I of body plus wheels about the total centre of mass Pc, kg m^2."""
        b, d = self.half_track_m, self.axle_offset_m
        e = 2.0 * self.wheel_mass_kg * d / self.body_mass_kg
        return (self.body_yaw_inertia_kgm2 + self.body_mass_kg * e * e
                + 2.0 * (self.wheel_yaw_inertia_kgm2 + self.wheel_mass_kg * (b * b + d * d)))

    @property
    def weight_N(self) -> float:
        """Total weight M g, N."""
        return self.mass_kg * GRAVITY_MPS2

    @property
    def max_wheel_force_N(self) -> float:
        """Largest longitudinal force a saturated wheel torque can balance, tau_max / r, N."""
        return self.torque_limit_Nm / self.wheel_radius_m

    # short aliases for equations
    @property
    def b(self) -> float:
        return self.half_track_m

    @property
    def d(self) -> float:
        return self.axle_offset_m

    @property
    def r(self) -> float:
        return self.wheel_radius_m

    @property
    def M(self) -> float:
        return self.mass_kg

    @property
    def I(self) -> float:  # noqa: E743 - the symbol of the equations
        return self.yaw_inertia_kgm2

    @property
    def Iw(self) -> float:
        return self.wheel_spin_inertia_kgm2

    def replace(self, **changes) -> RobotParams:
        """Return a validated copy with some fields changed (unknown names raise TypeError)."""
        names = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise TypeError(f"unknown RobotParams field(s) {unknown}; allowed: {sorted(names)}")
        return replace(self, **changes)

    def as_dict(self) -> dict:
        """Plain dict of the primary fields plus the derived M and I."""
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["mass_kg"] = self.mass_kg
        out["yaw_inertia_kgm2"] = self.yaw_inertia_kgm2
        return out


DEFAULT = RobotParams()
"""The robot of the dissertation's section 3.1.2 with the 1.24 N m torque bound (M = 17 kg)."""
