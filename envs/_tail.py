"""The tail every env module ends with, as two factories (in the manner of PettingZoo's ``aec_wrapper_fn``).

An env module ``envs/<name>_v0.py`` defines its documented ``parallel_env(...)`` and ends with::

    env = aec_env_fn(parallel_env)                                    # the AEC version
    BOAT_ENV_ID = "smc_marl/Boat-v0"                                  # modules with a Gymnasium env
    register = gymnasium_register_fn(BOAT_ENV_ID, "envs.boat_v0:BoatEnv")
    register()

(no dependency on ``smc_marl``).
"""

from __future__ import annotations

import inspect

import gymnasium
from pettingzoo.utils import parallel_to_aec

__all__ = ["aec_env_fn", "gymnasium_register_fn", "register_once"]


def aec_env_fn(parallel_env):
    """The module function ``env``: ``env(...) = pettingzoo.utils.parallel_to_aec(parallel_env(...))``.

    The function returned takes the arguments of ``parallel_env`` (same signature, shown by
    ``help``), lives in ``parallel_env``'s module under the name ``env``, and its docstring says
    what it is followed by ``parallel_env``'s own.
    """

    def env(*args, **kwargs):
        return parallel_to_aec(parallel_env(*args, **kwargs))

    head, _, rest = inspect.cleandoc(parallel_env.__doc__ or "").partition("\n")
    env.__module__ = parallel_env.__module__
    env.__name__ = env.__qualname__ = "env"
    env.__doc__ = (
        "The AEC version of :func:`parallel_env`: ``pettingzoo.utils.parallel_to_aec(parallel_env(...))``, "
        f"with the same arguments.\n\n``parallel_env``: {head}\n{rest}"
    ).rstrip() + "\n"
    sig = inspect.signature(parallel_env)
    env.__signature__ = sig.replace(return_annotation="AECEnv")
    env.__annotations__ = {**parallel_env.__annotations__, "return": "AECEnv"}
    return env


def register_once(env_id: str, entry_point: str) -> None:
    """``gymnasium.register(id=env_id, entry_point=entry_point)`` unless ``env_id`` is registered already."""
    if env_id not in gymnasium.registry:
        gymnasium.register(id=env_id, entry_point=entry_point)


def gymnasium_register_fn(env_id: str, entry_point: str):
    """The module function ``register()``: :func:`register_once` of ``env_id`` and ``entry_point``.

    ``entry_point`` is ``"module:Class"``; the function lives in that module and names the class.
    """
    module, _, cls = entry_point.partition(":")

    def register() -> None:
        register_once(env_id, entry_point)

    register.__module__ = module
    register.__qualname__ = "register"
    register.__doc__ = f"Register :class:`{cls}` with Gymnasium as ``\"{env_id}\"`` (once; later calls do nothing)."
    return register
