"""Argument checks shared by the agents: clear errors that name the value and the allowed range."""

from __future__ import annotations

import math
import numbers

import numpy as np

# one definition of each, shared with the envs (which import nothing of smc_marl)
from envs._checks import check_flag, check_int, check_real  # noqa: F401


def check_choice(name, value, choices):
    """Return ``value`` if it is one of ``choices``, else raise ``ValueError`` listing them."""
    if value not in choices:
        raise ValueError(f"{name} must be one of {sorted(choices)}, got {value!r}")
    return value


def action_bounds(action_space):
    """``(low, high)`` of a bounded 1-D ``gymnasium.spaces.Box`` of shape ``(1,)``, else ``ValueError``."""
    from gymnasium import spaces

    if not isinstance(action_space, spaces.Box):
        raise ValueError(f"action_space must be a gymnasium Box, got {action_space!r}")
    if action_space.shape != (1,):
        raise ValueError(f"action_space must be 1-D with shape (1,), got shape {action_space.shape}")
    low = float(action_space.low[0])
    high = float(action_space.high[0])
    if not (math.isfinite(low) and math.isfinite(high)):
        raise ValueError(f"action_space must be bounded, got low={low}, high={high}")
    if not high > low:
        raise ValueError(f"action_space needs high > low, got low={low}, high={high}")
    return low, high
