"""The compiled engine: whole learning runs of one agent on one env, in a numba loop.

The engine runs the *same* agent object and the *same* functions as the PettingZoo/Gymnasium path
(:func:`smc_marl.train`): the agent's ``select``, ``update``, ``greedy`` and ``action_of`` and the
env's own step functions, by default compiled once more from their source with flags that change
no result and make them faster (see "The compiled loop" below). Only the episode loop is written
twice (here and in :mod:`smc_marl.training`); ``tests/test_engine.py`` checks that both give the
same returns and the same final tables for the same seeds.

An env offers itself to the engine as an :class:`EngineEnv`: three compiled functions
(``numba.njit``) over a float64 state array and its parameters.
"""

from __future__ import annotations

import types
import warnings
from dataclasses import dataclass
from typing import Callable

import numpy as np
from gymnasium.utils import seeding
import numba
from numba import njit

from .discretization import grid_index

__all__ = ["EngineEnv", "run"]


@dataclass(frozen=True)
class EngineEnv:
    """An env as the engine sees it.

    Attributes
    ----------
    reset : compiled function ``reset(state, params, aux, u) -> None``
        Start an episode in ``state`` from one uniform ``u`` (drawn from the env's generator, as
        the env's own ``reset`` draws it).
    step : compiled function ``step(state, action, params) -> (reward, terminated, truncated)``
        One ``env.step`` of the single agent, ``action`` a float already inside the action box.
    observe : compiled function ``observe(state, obs) -> None``
        Write the observation into ``obs`` (float64, shape ``(obs_dim,)``).
    params : ndarray of float64
        The env's parameters.
    aux : ndarray of float64
        Any further data ``reset`` needs (the boat's start points).
    state_size : int
        Length of the state array.
    obs_dim : int
        Observation size.
    name : str
        For messages.
    """

    reset: Callable
    step: Callable
    observe: Callable
    params: np.ndarray
    aux: np.ndarray
    state_size: int
    obs_dim: int
    name: str = "env"


# --------------------------------------------------------------------------------------------------
# The compiled loop
# --------------------------------------------------------------------------------------------------
#
# The loop is built once per (agent functions, env functions) and process, as a closure over them
# (it compiles in about a second; numba cannot cache a closure on disk). By default each function is
# a copy compiled from its own Python source (``py_func``, see ``_fast_copy``; cached on disk): the
# same code as the PettingZoo/Gymnasium path runs, compiled with two flags that change no result:
#
# * ``_nrt=False``: no reference counting. In the shared versions every array a function receives
#   or slices costs two atomic operations (numba's runtime counts references to each array's
#   memory); the engine's loop only reads and writes arrays that its caller keeps alive, so it needs
#   none. That was a quarter of the time of an SMC step (``benchmarks/bench_steps.py`` prints the
#   gain, "fast build ... x the shared build").
# * ``error_model="numpy"``: a division by zero gives inf or NaN instead of raising. The agents and
#   envs never divide by zero (temperatures and weight sums are positive, checked at construction),
#   so this removes only the exception paths, which also hinder optimisation.
#
# If numba rejects the flags (a function that allocates arrays needs its runtime; a future numba may
# rename ``_nrt``), the loop is built from the shared compiled functions instead: the same numbers,
# more slowly. ``tests/test_engine.py`` checks both builds against the PettingZoo path.

_FAST_FLAGS = dict(_nrt=False, error_model="numpy")
_LOOPS = {}


def _fill(rng, u):
    for k in range(u.shape[0]):
        u[k] = rng.random()


def _episodes(
    select, update, greedy, action_of, grid_index_, fill,
    tables, hp, counters, u_sel, u_upd,
    obs_low, obs_high, n_intervals,
    env_reset, env_step, env_observe, env_params, env_aux, state, obs,
    n_episodes, agent_rng, env_rng, learn, returns, lengths,
):  # fmt: skip
    """The episode loop (Algorithm 1's order, as :class:`~smc_marl.agents._tabular.TabularAgent`)."""
    for ep in range(n_episodes):
        env_reset(state, env_params, env_aux, env_rng.random())
        env_observe(state, obs)
        s = grid_index_(obs, obs_low, obs_high, n_intervals)
        if learn:
            fill(agent_rng, u_sel)
            i = select(tables, hp, counters[0], s, u_sel)
        else:
            i = greedy(tables, s)
        total = 0.0
        steps = 0
        while True:
            a = action_of(tables, hp, s, i)
            r, terminated, truncated = env_step(state, a, env_params)
            total += r
            steps += 1
            env_observe(state, obs)
            if learn:
                if terminated:
                    s2 = s
                    i2 = i
                else:
                    s2 = grid_index_(obs, obs_low, obs_high, n_intervals)
                    fill(agent_rng, u_sel)
                    i2 = select(tables, hp, counters[0], s2, u_sel)
                fill(agent_rng, u_upd)
                i2 = update(tables, hp, counters[0], s, i, r, s2, i2, terminated, u_upd)
            if terminated or truncated:
                if learn:
                    counters[0] += 1
                break
            if learn:
                s = s2
                i = i2
            else:
                s = grid_index_(obs, obs_low, obs_high, n_intervals)
                i = greedy(tables, s)
        returns[ep] = total
        lengths[ep] = steps


_FAST_COPIES = {}


def _fast_copy(f):
    """``f`` (a ``numba.njit`` function) compiled again from its source with ``_FAST_FLAGS``.

    The copy is a new Python function with the same code under another name, so that numba caches
    its compiled code on disk (next to ``f``'s module) apart from ``f``'s own.
    """
    copy = _FAST_COPIES.get(f)
    if copy is None:
        py = f.py_func
        clone = types.FunctionType(py.__code__, py.__globals__, py.__name__ + "__fast", py.__defaults__, py.__closure__)
        clone.__qualname__ = py.__qualname__ + "__fast"
        clone.__module__ = py.__module__
        clone.__doc__ = py.__doc__
        try:  # cached on disk where numba can (a module-level function defined in a file)
            copy = njit(cache=py.__closure__ is None, **_FAST_FLAGS)(clone)
        except RuntimeError:  # e.g. defined at an interactive prompt: no file to cache beside
            copy = njit(**_FAST_FLAGS)(clone)
        _FAST_COPIES[f] = copy
    return copy


def _build_loop(functions, fast):
    flags = _FAST_FLAGS if fast else {}
    select, update, greedy, action_of, env_reset, env_step, env_observe = (
        map(_fast_copy, functions) if fast else functions
    )
    grid_index_ = njit(inline="always", **flags)(grid_index.py_func)
    fill = njit(inline="always", **flags)(_fill)
    episodes = njit(inline="always", **flags)(_episodes)

    @njit(**flags)
    def loop(
        tables, hp, counters, u_sel, u_upd, obs_low, obs_high, n_intervals,
        env_params, env_aux, state, obs, n_episodes, agent_rng, env_rng, learn, returns, lengths,
    ):  # fmt: skip
        episodes(
            select, update, greedy, action_of, grid_index_, fill,
            tables, hp, counters, u_sel, u_upd, obs_low, obs_high, n_intervals,
            env_reset, env_step, env_observe, env_params, env_aux, state, obs,
            n_episodes, agent_rng, env_rng, learn, returns, lengths,
        )  # fmt: skip

    return loop


def _loop_for(functions, args, fast=True):
    """The compiled loop for these functions, built (and compiled on ``args``) on first use."""
    key = (functions, fast)
    loop = _LOOPS.get(key)
    if loop is None:
        if not fast:
            loop = _build_loop(functions, fast)
        else:
            try:
                loop = _build_loop(functions, fast)
                loop.compile(tuple(numba.typeof(a) for a in args))
            except (numba.core.errors.NumbaError, KeyError) as exc:
                warnings.warn(
                    f"the engine runs its slower build for these functions (the fast one failed: "
                    f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''})",
                    RuntimeWarning,
                    stacklevel=3,
                )
                loop = _loop_for(functions, args, fast=False)  # and remembered for these functions
        _LOOPS[key] = loop
    return loop


def make_env_rng(seed):
    """The env's generator for ``seed``, made exactly as ``env.reset(seed=seed)`` makes it."""
    rng, _ = seeding.np_random(seed)
    return rng


def run(
    agent, env: EngineEnv, episodes, seed=None, *, learn=True, env_rng=None, progress=False, chunk=None, fast=True
):
    """Run ``episodes`` whole episodes of ``agent`` on ``env`` in compiled code.

    Parameters
    ----------
    agent : TabularAgent
        Any of the library's agents; its tables, trial counter and generator advance in place, so
        the agent afterwards is exactly as :func:`smc_marl.train` would have left it.
    env : EngineEnv
        The env's compiled functions and parameters.
    episodes : int
        Number of episodes.
    seed : int or None
        Seeds the env's generator as ``env.reset(seed=seed)`` does (ignored if ``env_rng`` is given).
    learn : bool, default True
        False runs the greedy policy without learning (as :func:`smc_marl.evaluate`).
    env_rng : numpy.random.Generator, optional
        Continue an env generator from an earlier call instead of seeding a new one.
    progress : bool, default False
        Show a progress bar.
    chunk : int, optional
        Episodes per compiled call (the bar advances between calls); default 1000 with a bar and
        all episodes in one call without.
    fast : bool, default True
        Compile the loop without reference counting (see the module's notes); False builds it from
        the shared compiled functions. Both give the same numbers.

    Returns
    -------
    returns : ndarray of float64, shape (episodes,)
        Total reward per episode.
    lengths : ndarray of int64, shape (episodes,)
        Env steps per episode.
    """
    from tqdm.auto import tqdm

    if isinstance(episodes, bool) or not isinstance(episodes, (int, np.integer)) or episodes < 0:
        raise ValueError(f"episodes must be an integer >= 0, got {episodes!r}")
    disc = agent.discretizer
    if disc.discrete:
        raise ValueError("the engine needs a Box observation space (the agent's is Discrete)")
    if disc.low.shape[0] != env.obs_dim:
        raise ValueError(f"agent observes {disc.low.shape[0]} variables but {env.name} has {env.obs_dim}")
    if env_rng is None:
        env_rng = make_env_rng(seed)
    returns = np.zeros(episodes)
    lengths = np.zeros(episodes, dtype=np.int64)
    state = np.zeros(env.state_size)
    obs = np.zeros(env.obs_dim)
    if chunk is None:  # without a bar, one compiled call: no return to Python between chunks
        chunk = 1000 if progress else max(episodes, 1)
    elif isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise ValueError(f"chunk must be an integer >= 1, got {chunk!r}")
    bar = tqdm(total=episodes, desc=f"{type(agent).__name__} on {env.name}", disable=not progress, leave=False)
    u_sel = np.empty(agent.n_select_uniforms)
    u_upd = np.empty(agent.n_update_uniforms)
    functions = (
        agent._select_fn, agent._update_fn, agent._greedy_fn, agent._action_fn, env.reset, env.step, env.observe
    )
    done = 0
    while done < episodes:
        n = min(chunk, episodes - done)
        args = (
            agent._tables, agent._hp, agent.counters, u_sel, u_upd, disc.low, disc.high, disc.n_intervals,
            env.params, env.aux, state, obs, n, agent.rng, env_rng, bool(learn),
            returns[done:done + n], lengths[done:done + n],
        )  # fmt: skip
        _loop_for(functions, args, fast=fast)(*args)
        done += n
        bar.update(n)
    bar.close()
    agent._current = None
    agent._pending = None
    return returns, lengths
