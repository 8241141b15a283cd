"""Joint decisions per second of self-play, through the compiled engine and through the PettingZoo path.

Two problems: two boats (``multi_boat_v0``, two ``SMCLearner`` with the defaults, 200 states each)
and a repeated game (``continuous_games_v0`` matcher/mismatcher, two ``SMCLearner.for_games``).
A *joint decision* is one ``env.step`` (every live agent acts and learns). Each figure is the median
over ``--repeats`` runs from the same seeds, after one compiling warm-up; the two paths alternate
run by run on the same machine, and the ratio is taken per repeat. Rates per wall and per CPU
second of the process::

    python benchmarks/bench_multi.py               # about a minute
    python benchmarks/bench_multi.py --repeats 7
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.abspath(os.path.join(os.path.dirname(__file__), "..")))


def problem(name):
    from envs import continuous_games_v0, multi_boat_v0
    from smc_marl import SMCLearner

    if name == "2 boats":
        pe, ee = multi_boat_v0.parallel_env(n_boats=2), multi_boat_v0.engine_env(n_boats=2)

        def make(n, k):
            return SMCLearner(pe.observation_space(n), pe.action_space(n), n_intervals=(10, 10, 2), seed=k)
    else:
        pe, ee = continuous_games_v0.parallel_env("matcher_mismatcher"), continuous_games_v0.engine_env()

        def make(n, k):
            return SMCLearner.for_games(pe.observation_space(n), pe.action_space(n), seed=k)

    return pe, ee, lambda: {n: make(n, k) for k, n in enumerate(pe.possible_agents)}


def one_run(path, pe, ee, agents, episodes):
    from smc_marl import train
    from smc_marl.engine import run_multi

    t, c = time.perf_counter(), time.process_time()
    h = train(pe, agents, episodes, seed=1) if path == "python" else run_multi(agents, ee, episodes, seed=1)
    wall, cpu = time.perf_counter() - t, time.process_time() - c
    return h.lengths.sum() / wall, h.lengths.sum() / cpu


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--episodes", type=int, default=300, help="episodes per run of the Python path")
    p.add_argument("--engine-factor", type=int, default=20, help="the engine runs this many times more episodes")
    a = p.parse_args(argv)
    print(f"{'problem':10s} {'path':8s} {'decisions/s wall':>18s} {'decisions/s CPU':>16s}")
    for name in ("2 boats", "game"):
        pe, ee, make = problem(name)
        one_run("engine", pe, ee, make(), 5)  # compile
        rates = {"python": [], "engine": []}
        for _ in range(a.repeats):
            rates["python"].append(one_run("python", pe, ee, make(), a.episodes))
            rates["engine"].append(one_run("engine", pe, ee, make(), a.episodes * a.engine_factor))
        for path in ("python", "engine"):
            w = statistics.median(r[0] for r in rates[path])
            c = statistics.median(r[1] for r in rates[path])
            print(f"{name:10s} {path:8s} {w:18,.0f} {c:16,.0f}")
        ratio = statistics.median(e[0] / q[0] for e, q in zip(rates["engine"], rates["python"]))
        print(f"{name:10s} engine / python (median of per-repeat wall ratios): {ratio:.0f}x")


if __name__ == "__main__":
    main()
