"""The one error class for bad input, and the small checks every boundary shares.

:class:`InputError` (a :class:`ValueError`) is what a public function raises when the
caller's input is wrong: a parameter out of its bounds, an unknown name, a file that is not
what it should be.  The message names the parameter, the value and what is allowed.
:class:`InputTypeError` is the same error for a value of the wrong type (also a
:class:`TypeError`) and :class:`InputMemoryError` for a problem too large for the memory
(also a :class:`MemoryError`), so ``except TypeError`` / ``except MemoryError`` keep working.  The command line catches
``InputError`` only and reports it in one line; any other exception is a bug and keeps its
traceback.

The checks below are the single copies of the helpers the packages share:

* :func:`number`: a finite real (never a bool or a string), optionally ``> 0`` or ``>= 0``;
* :func:`parse_number`: a number written as text, also with ``pi`` (``"2pi"``, ``"-0.5*pi"``);
* :func:`wrap_angle`: angles to ``[-pi, pi)``.
"""
from __future__ import annotations

import math
import numbers

import numpy as np

__all__ = ["InputError", "InputTypeError", "InputMemoryError", "number", "parse_number", "wrap_angle"]


class InputError(ValueError):
    """Bad input from the caller (a parameter, a name, a file): the message says what is allowed."""


class InputTypeError(InputError, TypeError):
    """An input of the wrong type (also a :class:`TypeError`)."""


class InputMemoryError(InputError, MemoryError):
    """A problem too large for the memory available (also a :class:`MemoryError`)."""


def number(name: str, value, *, positive: bool = False, nonnegative: bool = False,
           finite: bool = True) -> float:
    """``value`` as a float, or :class:`InputError` naming ``name``.

    Booleans and strings are refused (``"0.3"`` is not a number here: text is parsed with
    :func:`parse_number` where text is expected).  ``positive`` requires ``> 0``,
    ``nonnegative`` ``>= 0``; ``finite=False`` lets ``inf`` through (never ``nan``).
    """
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_, str, bytes)) or not isinstance(value, (numbers.Real, np.generic)):
        raise InputTypeError(f"{name} must be a real number, got {value!r}")
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise InputTypeError(f"{name} must be a real number, got {value!r}") from None
    if math.isnan(out) or (finite and not math.isfinite(out)):
        bound = " > 0 and" if positive else " >= 0 and" if nonnegative else ""
        raise InputError(f"{name} must be{bound} finite, got {value!r}")
    if positive and not out > 0.0:
        raise InputError(f"{name} must be > 0, got {value!r}")
    if nonnegative and not out >= 0.0:
        raise InputError(f"{name} must be >= 0, got {value!r}")
    return out


def parse_number(text, name: str = "value") -> float:
    """A finite float from text, also written with ``pi`` (``pi``, ``2pi``, ``-0.5*pi``, ``0.5 pi``).

    ``"pi/2"`` is not accepted (write ``0.5pi``).  Raises :class:`InputError` naming ``name``.
    """
    if not isinstance(text, str):
        raise InputTypeError(f"{name}: expected text, got {text!r}")
    t = text.strip().lower().replace(" ", "")
    try:
        if t.endswith("pi"):
            coef = t[:-2].rstrip("*")
            value = (float(coef) if coef not in ("", "+", "-") else float(coef + "1")) * math.pi
        else:
            value = float(t)
    except ValueError:
        raise InputError(f"{name}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise InputError(f"{name}: {text!r} is not a finite number")
    return value


def wrap_angle(angle):
    """Wrap angles (rad) to ``[-pi, pi)``."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi
