"""Validation helpers shared by the game modules (messages name the parameter)."""
from __future__ import annotations

import math

import numpy as np


def number(name: str, value, *, positive: bool = False, nonnegative: bool = False) -> float:
    """Return ``value`` as a finite float, or raise naming ``name``.

    Parameters
    ----------
    name : str
        Parameter name used in the error message.
    value : object
        Candidate value; booleans are refused.
    positive, nonnegative : bool
        Require ``value > 0`` or ``value >= 0``.
    """
    if isinstance(value, (bool, np.bool_)) or isinstance(value, str):
        raise TypeError(f"{name} must be a number, got {value!r}")
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(out):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if positive and not out > 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    if nonnegative and not out >= 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return out


def pose(name: str, value) -> np.ndarray:
    """Return a world-frame pose ``(x, y, heading)`` as a float array of shape (3,)."""
    try:
        arr = np.asarray(value, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a pose (x, y, heading), got {value!r}") from None
    if arr.shape != (3,):
        raise ValueError(f"{name} must have 3 entries (x, y, heading), got {arr.size}: {value!r}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def wrap_angle(angle):
    """Wrap angles (rad) to ``[-pi, pi)``."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi
