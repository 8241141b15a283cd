"""Checks shared by the envs: an action, the ``options`` of ``reset`` (no dependency on ``smc_marl``)."""

from __future__ import annotations

import math
import numbers

import numpy as np
from numba import njit

__all__ = ["check_action", "check_options", "check_real", "check_int", "check_flag", "interval_index"]


def check_action(action, who, low, high):
    """A real scalar or shape-``(1,)`` action as a float clipped to ``[low, high]``.

    Raises
    ------
    ValueError
        Naming ``who`` and the allowed range, for ``None``, a bool, a complex number, a string,
        another shape, NaN or infinity.
    """
    allowed = f"a finite real number or an array of shape (1,), in [{low:g}, {high:g}]"
    try:
        raw = np.asarray(action)
    except (TypeError, ValueError):
        raise ValueError(f"action for {who} must be {allowed}, got {action!r}") from None
    if raw.dtype.kind not in "fiu":  # bool, complex, str, object (None) ...
        raise ValueError(f"action for {who} must be {allowed}, got {action!r}")
    if raw.shape not in ((), (1,)):
        raise ValueError(f"action for {who} must be a scalar or an array of shape (1,), got shape {raw.shape}")
    x = float(raw.reshape(-1)[0])
    if not math.isfinite(x):
        raise ValueError(f"action for {who} must be finite (shape (1,), in [{low:g}, {high:g}]), got {x}")
    return min(max(x, low), high)


def check_options(options):
    """``options`` of ``reset``: None or a dict, else ``ValueError``."""
    if options is not None and not isinstance(options, dict):
        raise ValueError(f"options must be a dict or None, got {options!r}")
    return options


def check_real(name, value, low=-math.inf, high=math.inf, *, low_open=False, high_open=False):
    """Return ``value`` as a float, or raise ``ValueError`` naming ``name`` and the allowed range."""
    lb = "(" if low_open else "["
    rb = ")" if high_open else "]"
    allowed = f"{lb}{low:g}, {high:g}{rb}"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a real number in {allowed}, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{name} must be a finite number in {allowed}, got {value!r}")
    too_low = x <= low if low_open else x < low
    too_high = x >= high if high_open else x > high
    if too_low or too_high:
        raise ValueError(f"{name} must be a finite number in {allowed}, got {value!r}")
    return x


def check_int(name, value, low, high=None):
    """Return ``value`` as an int, or raise ``ValueError`` naming ``name`` and the allowed range."""
    allowed = f"[{low}, {'inf' if high is None else high}]"
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer in {allowed}, got {value!r}")
    if value < low or (high is not None and value > high):
        raise ValueError(f"{name} must be an integer in {allowed}, got {value!r}")
    return int(value)


def check_flag(name, value):
    """``value`` (a bool, or the integer 0 or 1) as 0.0 or 1.0, or ``ValueError``."""
    if isinstance(value, (bool, np.bool_)):
        return 1.0 if value else 0.0
    if isinstance(value, numbers.Integral) and int(value) in (0, 1):
        return float(int(value))
    raise ValueError(f"{name} must be a bool (or 0/1), got {value!r}")


@njit(cache=True, inline="always")
def interval_index(value, low, high, n):
    """Index ``min(max(floor((value - low) / (high - low) * n), 0), n - 1)`` of ``value`` among ``n``
    equal intervals of ``[low, high]`` (values outside fall in the first or last interval).

    The position is clipped to ``[0, n)`` *before* it is converted to an integer, so that any
    float (``inf``, ``1e300``) lands in the first or last interval; a float-to-int conversion of a
    value beyond the int64 range is undefined. NaN falls in the first interval (callers refuse NaN
    before they get here).
    """
    x = (value - low) / (high - low) * n
    if not x >= 0.0:  # negative, -inf or NaN
        return 0
    if x >= n:
        return n - 1
    i = int(np.floor(x))
    return i if i < n else n - 1
