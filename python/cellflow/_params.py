"""Keyword-argument parsing and validation shared by the user-facing classes.

Every class checks its keyword arguments here, so that a misspelt or missing
name, or a value of the wrong shape, gets the same kind of message everywhere.
Range checks of physical parameters live in the C++ constructors (one place
for C++ and Python users); they arrive here as ``ValueError``.
"""

import math

import numpy as np


class ParameterError(ValueError, TypeError):
    """A wrong, unknown or missing parameter (a ``ValueError`` and a ``TypeError``)."""


def parse(obj, kwargs, required=(), optional=None):
    """Return a dict with the ``required`` names and the ``optional`` defaults.

    Raises ParameterError naming unknown or missing keyword arguments.
    """
    optional = optional or {}
    allowed = list(required) + list(optional)
    unknown = sorted(set(kwargs) - set(allowed))
    if unknown:
        raise ParameterError(
            f"{obj}: unknown parameter(s) {', '.join(repr(u) for u in unknown)}; "
            f"allowed: {', '.join(allowed)}")
    missing = [name for name in required if name not in kwargs]
    if missing:
        raise ParameterError(
            f"{obj}: missing required parameter(s) {', '.join(repr(m) for m in missing)}")
    values = dict(optional)
    values.update(kwargs)
    return values


def vector3(obj, name, value):
    """Three finite floats as a numpy array, or ParameterError naming ``name``."""
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ParameterError(f"{obj}: '{name}' must be three numbers (got {value!r})") from None
    if arr.size != 3:
        raise ParameterError(f"{obj}: '{name}' must be three numbers (got {value!r})")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{obj}: '{name}' must be finite (got {value!r})")
    return arr


def real(obj, name, value, allow_inf=False):
    """A float, or ParameterError naming ``name``."""
    if isinstance(value, bool):
        raise ParameterError(f"{obj}: '{name}' must be a number (got {value!r})")
    try:
        result = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{obj}: '{name}' must be a number (got {value!r})") from None
    if math.isnan(result) or (math.isinf(result) and not allow_inf):
        raise ParameterError(f"{obj}: '{name}' must be finite (got {value!r})")
    return result


def integer(obj, name, value, minimum=None, maximum=2 ** 31 - 1):
    """An int (no bools, no floats with a fraction) within [minimum, maximum]
    (by default what the core's 32-bit indices hold), or ParameterError."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise ParameterError(f"{obj}: '{name}' must be an integer (got {value!r})")
    value = int(value)
    if minimum is not None and value < minimum:
        raise ParameterError(f"{obj}: '{name}' must be >= {minimum} (got {value})")
    if maximum is not None and value > maximum:
        raise ParameterError(f"{obj}: '{name}' must be <= {maximum} (got {value})")
    return value
