"""The records through which an env offers itself to the compiled engine of :mod:`smc_marl.engine`.

An env module that can run in the engine has a function ``engine_env(**params)`` that returns one
of these records: :class:`EngineEnv` for one agent (:func:`smc_marl.engine.run`),
:class:`MultiEngineEnv` for several (:func:`smc_marl.engine.run_multi`). The records hold the
env's compiled step functions (``numba.njit``, allocation-free: the engine compiles them without
numba's runtime), its parameters as float64 arrays and its PettingZoo spaces, with named fields.
They live here, beside the envs, so that the envs depend on nothing of the agent library.

Randomness reaches an env's compiled functions only as uniform numbers in ``[0, 1)`` drawn from the
env's own generator (``self.np_random``), a fixed count per call: ``n_reset_uniforms`` per
``reset`` (one for an :class:`EngineEnv`) and ``n_step_uniforms`` per ``step``. The PettingZoo env
draws them in the same order (``reset``'s, then each step's at the start of the step) and calls the
same functions, so both paths give the same episodes for the same seed.

:class:`EngineEnv` is the one-agent case of :class:`MultiEngineEnv`, written without agent indices
and with a single float64 array as its state; the engine runs both through one loop.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

__all__ = ["EngineEnv", "MultiEngineEnv"]


@dataclass(frozen=True)
class EngineEnv:
    """An env as the engine sees it.

    Attributes
    ----------
    reset : compiled function ``reset(state, params, aux, u) -> None``
        Start an episode in ``state`` from one uniform ``u`` (drawn from the env's generator, as
        the env's own ``reset`` draws it).
    step : compiled function ``step(state, action, params, u) -> (reward, terminated, truncated)``
        One ``env.step`` of the single agent, ``action`` a float already inside the action box;
        ``u`` (float64, shape ``(n_step_uniforms,)``) holds the uniforms the step draws from the
        env's generator, in the order the env's own ``step`` draws them.
    observe : compiled function ``observe(state, obs) -> None``
        Write the observation into ``obs`` (float64, shape ``(obs_dim,)``).
    params : ndarray of float64
        The env's parameters.
    aux : ndarray of float64
        Any further data ``reset`` needs (the boat's start points).
    state_size : int
        Length of the state array (one array of float64, reused from episode to episode: ``reset``
        must write every entry that the episode reads).
    obs_dim : int
        Observation size.
    name : str
        For messages.
    observation_space, action_space : gymnasium.spaces.Box, optional
        The PettingZoo env's spaces: :func:`run` refuses an agent built for other spaces.
    n_step_uniforms : int, default 0
        Uniforms each ``step`` draws (mini-golf: one, for the putt's noise).
    """

    reset: Callable
    step: Callable
    observe: Callable
    params: np.ndarray
    aux: np.ndarray
    state_size: int
    obs_dim: int
    name: str = "env"
    observation_space: object = None
    action_space: object = None
    n_step_uniforms: int = 0

    def __post_init__(self):
        _check_count("n_step_uniforms", self.n_step_uniforms)


@dataclass(frozen=True)
class MultiEngineEnv:
    """A PettingZoo ``ParallelEnv`` of several agents as the engine for several agents sees it.

    The agents are numbered ``0 .. n_agents - 1`` in the order of the env's ``possible_agents``
    (``agent_names``). The env's state is a tuple of arrays made by ``make_state()``; the compiled
    functions receive it whole.

    Attributes
    ----------
    reset : compiled function ``reset(state, params, aux, u) -> None``
        Start an episode; ``u`` (float64, shape ``(n_reset_uniforms,)``) holds the uniforms the
        env's own ``reset`` draws from its generator, in the order it draws them.
    step : compiled function ``step(state, actions, live, params, aux, rewards, terminated, truncated, u) -> None``
        One ``env.step``: ``actions`` (float64, shape ``(n_agents,)``) holds each live agent's
        action, already inside its action box; ``live`` (bool) marks the agents in ``env.agents``
        at the start of the step; ``u`` (float64, shape ``(n_step_uniforms,)``) the uniforms the
        env's own ``step`` draws. Writes, for each live agent, its reward and whether it is
        terminated or truncated (the env's dictionaries as arrays); entries of agents not live
        are not read.
    observe : compiled function ``observe(state, params, k, obs) -> None``
        Write agent ``k``'s observation (what ``env.step`` / ``env.reset`` return for it) into
        ``obs`` (float64, shape ``(obs_dim,)``).
    make_state : callable
        ``make_state() -> tuple of ndarray``: a fresh state (made once per run and reused from
        episode to episode: ``reset`` must write every entry that the episode reads).
    params, aux : ndarray of float64
        The env's parameters and any further constant data.
    n_agents : int
    obs_dim : int
        Every agent's observation size.
    n_reset_uniforms : int
        Uniforms ``reset`` draws per episode.
    agent_names : tuple of str
        ``possible_agents``, in order.
    name : str
        For messages.
    observation_spaces, action_spaces : tuple of gymnasium.spaces.Box, optional
        Each agent's spaces in the PettingZoo env: :func:`run_multi` refuses agents built for other
        spaces.
    n_step_uniforms : int, default 0
        Uniforms each ``step`` draws.
    """

    reset: Callable
    step: Callable
    observe: Callable
    make_state: Callable
    params: np.ndarray
    aux: np.ndarray
    n_agents: int
    obs_dim: int
    n_reset_uniforms: int
    agent_names: tuple
    name: str = "env"
    observation_spaces: tuple = None
    action_spaces: tuple = None
    n_step_uniforms: int = 0

    def __post_init__(self):
        _check_count("n_reset_uniforms", self.n_reset_uniforms)
        _check_count("n_step_uniforms", self.n_step_uniforms)


#: The most uniforms one reset or step may draw.
MAX_UNIFORMS = 10**6


def _check_count(name, value):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= value <= MAX_UNIFORMS:
        raise ValueError(f"{name} must be an integer in [0, {MAX_UNIFORMS}], got {value!r}")
