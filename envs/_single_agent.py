"""The wrapper code shared by the single-agent environments.

:mod:`envs.boat_v0`, :mod:`envs.minigolf_v0` and :mod:`envs.swing_up_pendulum_v0` each come as a
PettingZoo ``ParallelEnv`` with one agent and as a Gymnasium ``Env``. Both classes of an environment
drive one *simulator* object of that module (``_BoatSim``, ``_MiniGolfSim``, ``_PendulumSim``), which
holds the state and does the checking, the numerics (through the module's njit kernels) and the
rendering. This module holds what the wrappers share: :class:`SingleAgentParallelEnv`,
:class:`SingleAgentGymEnv` (the module tail, ``env`` and ``register``, is :mod:`envs._tail`'s).

A simulator has

* ``render_mode`` and ``state`` (the full state vector, float64);
* ``observation_space()`` and ``action_space()``, new space objects on every call;
* ``reset(np_random, options)``, returning ``(observation, info)``;
* ``check_action(action, who)``, returning the checked (clipped) action or raising ``ValueError``
  (``who`` names the actor in the message);
* ``step(action, np_random)`` with a checked action and the env's generator (from which a step
  draws its uniforms, as the engine protocol's ``n_step_uniforms``), returning ``(observation,
  reward, terminated, truncated, info)`` (``RuntimeError`` once the episode is over);
* ``render()``, the ``rgb_array`` frame or None.
"""

from __future__ import annotations

import functools

import gymnasium
import numpy as np
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from envs._checks import check_options
from envs._tail import register_once  # noqa: F401  (re-exported: it used to live here)


class SingleAgentParallelEnv(ParallelEnv):
    """A PettingZoo ``ParallelEnv`` with one agent, driven by a simulator (see the module docs).

    A subclass sets ``metadata`` (whose ``"name"`` starts the "no live agents" error) and ``_agent``
    (the name of the one agent), and its ``__init__`` makes the simulator and passes it to
    ``SingleAgentParallelEnv.__init__``.
    """

    _agent: str  #: the one agent's name: ``possible_agents == [_agent]``

    def __init__(self, sim):
        self._sim = sim
        self.render_mode = sim.render_mode
        self.possible_agents = [self._agent]
        self.agents: list[str] = []
        self.np_random: np.random.Generator | None = None
        self.np_random_seed: int | None = None
        # Per-instance caches (the same space object on every call, as PettingZoo requires), kept on
        # the instance rather than on the class so that they do not keep every env alive.
        self._observation_space = functools.lru_cache(maxsize=None)(self._make_observation_space)
        self._action_space = functools.lru_cache(maxsize=None)(self._make_action_space)

    @property
    def state_vector(self) -> np.ndarray:
        """The full state (see the ``S_*`` slots of the env's module; a copy)."""
        return self._sim.state.copy()

    def _check_agent(self, agent):
        if agent not in self.possible_agents:
            raise ValueError(f"unknown agent {agent!r}; possible agents are {self.possible_agents}")

    def _make_observation_space(self, agent):
        self._check_agent(agent)
        return self._sim.observation_space()

    def _make_action_space(self, agent):
        self._check_agent(agent)
        return self._sim.action_space()

    def observation_space(self, agent):
        """The observation space (see "Observation Space" in the class docs), the same object on every call.

        ``ValueError`` for an unknown agent name.
        """
        return self._observation_space(agent)

    def action_space(self, agent):
        """The action space (see "Action Space" in the class docs), the same object on every call.

        ``ValueError`` for an unknown agent name.
        """
        return self._action_space(agent)

    def reset(self, seed: int | None = None, options: dict | None = None):
        """Start an episode.

        Parameters
        ----------
        seed : int, optional
            Re-seeds ``self.np_random`` with ``gymnasium.utils.seeding.np_random(seed)``; without it
            the current generator goes on (one is made from entropy if none exists).
        options : dict, optional
            The start options of "Starting State" in the class docs; other keys are ignored.

        Returns
        -------
        observations : dict
            ``{agent: observation}``.
        infos : dict
            ``{agent: info}``, the start info of "Starting State" in the class docs.
        """
        check_options(options)
        if seed is not None or self.np_random is None:
            self.np_random, self.np_random_seed = seeding.np_random(seed)
        obs, info = self._sim.reset(self.np_random, options)
        self.agents = self.possible_agents[:]
        return {self._agent: obs}, {self._agent: info}

    def step(self, actions: dict):
        """One step of the one agent.

        Parameters
        ----------
        actions : dict
            ``{agent: action}`` with the action a finite scalar or shape-``(1,)`` array (clipped to
            the action space).

        Returns
        -------
        observations, rewards, terminations, truncations, infos : dict
            Keyed by the agent; ``infos`` as in the class docs. When the episode ends, ``agents``
            becomes empty.

        Raises
        ------
        RuntimeError
            If the episode is over or was never started.
        ValueError
            For an unknown agent name, a missing entry for the agent, or a bad action.
        """
        agent = self._agent
        if not self.agents:
            raise RuntimeError(
                f"{self.metadata['name']}: no live agents (episode over or not started): call reset() first"
            )
        if not isinstance(actions, dict):
            raise ValueError(f"actions must be a dict {{agent: action}}, got {type(actions).__name__}")
        for name in actions:
            self._check_agent(name)
        if agent not in actions:
            raise ValueError(f"actions has no entry for agent {agent!r}")
        action = self._sim.check_action(actions[agent], f"agent {agent!r}")
        obs, reward, terminated, truncated, info = self._sim.step(action, self.np_random)
        if terminated or truncated:
            self.agents = []
        return {agent: obs}, {agent: reward}, {agent: terminated}, {agent: truncated}, {agent: info}

    def render(self):
        """With ``render_mode="rgb_array"``: the simulator's (H, W, 3) uint8 picture; else None (with a warning)."""
        return self._sim.render()

    def close(self):
        """Nothing to release (rendering keeps no figure open)."""


class SingleAgentGymEnv(gymnasium.Env):
    """A single-agent Gymnasium ``Env`` driven by a simulator (see the module docs).

    A subclass sets ``metadata`` and ``_action_owner`` (who the bad-action errors name, e.g.
    ``"the boat"``), and its ``__init__`` makes the simulator and passes it to
    ``SingleAgentGymEnv.__init__``.
    """

    _action_owner: str  #: names the actor in the ``ValueError`` of a bad action

    def __init__(self, sim):
        self._sim = sim
        self.render_mode = sim.render_mode
        self.observation_space = sim.observation_space()
        self.action_space = sim.action_space()

    @property
    def state_vector(self) -> np.ndarray:
        """The full state (see the ``S_*`` slots of the env's module; a copy)."""
        return self._sim.state.copy()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode: ``super().reset(seed=seed)``, then the start of "Starting State" in the
        class docs (``options`` as in the ParallelEnv's ``reset``).

        Returns
        -------
        observation : ndarray of float64
        info : dict
        """
        check_options(options)
        super().reset(seed=seed)
        return self._sim.reset(self.np_random, options)

    def step(self, action):
        """One step: ``(observation, reward, terminated, truncated, info)``.

        ``action`` is a finite scalar or shape-``(1,)`` array, clipped to the action space; otherwise
        ``ValueError``. Stepping after the episode ended (or before ``reset``) raises ``RuntimeError``.
        """
        return self._sim.step(self._sim.check_action(action, self._action_owner), self.np_random)

    def render(self):
        """As the ParallelEnv's ``render``."""
        return self._sim.render()
