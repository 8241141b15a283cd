"""Checks shared by the envs: an action, the ``options`` of ``reset`` (no dependency on ``smc_marl``)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["check_action", "check_options"]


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
