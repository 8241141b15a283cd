"""Decisions per second on real envs: Pendulum-v1, MountainCarContinuous-v0, simple_spread (Python path and engine).

For each env and agent (``SMCLearner`` defaults, ``SMCLearner.paper``, ``DiscreteSarsa``,
``ContinuousQLearning`` and uniform random actions, the last showing the env's own cost) a fresh
agent learns for a fixed budget of episodes through ``smc_marl.train_gym`` (the Gymnasium envs) or
``smc_marl.train`` (``simple_spread_v4``, three independent agents behind
``smc_marl.adapters.ParallelAdapter`` with the nearest-landmark features and a heading action). A
*decision* is one agent's action (one ``act`` and one ``learn``): one per ``env.step`` in the
Gymnasium envs, three per ``env.step`` in simple_spread. ``simple_spread (engine)`` runs the same agents, features
and action on the compiled engine (:func:`smc_marl.engine.run_multi` on ``envs/mpe_spread_v0.py``,
the port that gives ``smc_marl.train``'s runs bit for bit), with a larger budget.

Each figure is the median (min-max) over ``--repeats`` timed runs after one warm-up run that
compiles; wall-clock rates (``time.perf_counter``) beside CPU-time rates (``time.process_time``):
the CPU rate does not drop when the process waits for a core on a busy machine.

    python benchmarks/bench_real_envs.py              # about 2 minutes
    python benchmarks/bench_real_envs.py --quick      # a smoke run
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time

import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "examples"))

from gym_control import RandomAgent  # noqa: E402

AGENTS = ("SMCLearner", "SMCLearner.paper", "DiscreteSarsa", "ContinuousQLearning", "random")


def make(name, obs, act, seed, n_intervals):
    import smc_marl

    if name == "SMCLearner":
        return smc_marl.SMCLearner(obs, act, n_intervals=n_intervals, seed=seed)
    if name == "SMCLearner.paper":
        return smc_marl.SMCLearner.paper(obs, act, n_intervals=n_intervals, seed=seed)
    if name == "random":
        return RandomAgent(act, seed=seed)
    return getattr(smc_marl, name)(obs, act, n_intervals=n_intervals, seed=seed)


def gym_run(env_id, name, episodes):
    import gymnasium as gym

    from smc_marl import train_gym

    env = gym.make(env_id)
    agent = make(name, env.observation_space, env.action_space, 0, 10)
    w, c = time.perf_counter(), time.process_time()
    h = train_gym(env, agent, episodes, seed=0)
    return int(h.lengths.sum()), time.perf_counter() - w, time.process_time() - c


def spread_run(name, episodes):
    from mpe2 import simple_spread_v4

    from smc_marl import train
    from smc_marl.adapters import HeadingAction, ParallelAdapter, spread_features

    raw = simple_spread_v4.parallel_env(N=3, continuous_actions=True, max_cycles=25)
    env = ParallelAdapter(raw, features=spread_features(raw), action_map=HeadingAction())
    agents = {a: make(name, env.observation_space(a), env.action_space(a), k, 6) for k, a in enumerate(env.possible_agents)}
    w, c = time.perf_counter(), time.process_time()
    h = train(env, agents, episodes, seed=0)
    return 3 * int(h.lengths.sum()), time.perf_counter() - w, time.process_time() - c


def spread_engine_run(name, episodes):
    """The same agents, features and heading action on the engine's port (``envs/mpe_spread_v0.py``)."""
    from envs import mpe_spread_v0
    from smc_marl.engine import run_multi

    env = mpe_spread_v0.engine_env(N=3, max_cycles=25, features=("velocity", "nearest_landmark"))
    agents = {a: make(name, env.observation_spaces[k], env.action_spaces[k], k, 6) for k, a in enumerate(env.agent_names)}
    w, c = time.perf_counter(), time.process_time()
    h = run_multi(agents, env, episodes, seed=0)
    return 3 * int(h.lengths.sum()), time.perf_counter() - w, time.process_time() - c


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=3, help="timed runs per figure (median reported)")
    p.add_argument("--quick", action="store_true", help="small budgets, one repeat")
    a = p.parse_args(argv)
    repeats = 1 if a.quick else a.repeats
    budgets = {"Pendulum-v1": 5 if a.quick else 30, "MountainCarContinuous-v0": 2 if a.quick else 6,
               "simple_spread_v4": 4 if a.quick else 20, "simple_spread (engine)": 20 if a.quick else 2000}
    print(f"{os.cpu_count()} cores; load average {os.getloadavg()[0]:.2f}; python {platform.python_version()}; "
          f"median (min-max) of {repeats} runs after a warm-up")
    print(f"{'env':26s} {'agent':20s} {'decisions':>9s} {'dec/s wall':>22s} {'dec/cpu-s':>10s} {'cpu%':>5s}")
    for env_id, episodes in budgets.items():
        for name in AGENTS:
            if env_id == "simple_spread (engine)" and name == "random":
                continue  # the engine runs the library's agents only

            def once():
                if env_id == "simple_spread (engine)":
                    return spread_engine_run(name, episodes)
                if env_id == "simple_spread_v4":
                    return spread_run(name, episodes)
                return gym_run(env_id, name, episodes)

            once()  # warm-up (compiles)
            res = [once() for _ in range(repeats)]
            rates = [n / w for n, w, _ in res]
            cpu_rates = [n / c for n, _, c in res]
            cpu_pct = statistics.median([100 * c / w for _, w, c in res])
            print(f"{env_id:26s} {name:20s} {res[0][0]:9d} {statistics.median(rates):9.0f} "
                  f"({min(rates):5.0f}-{max(rates):5.0f}) {statistics.median(cpu_rates):10.0f} {cpu_pct:5.0f}", flush=True)
    print(f"load average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
