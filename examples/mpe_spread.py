"""Independent learners on mpe2's simple_spread (3 agents) through ``smc_marl.adapters.ParallelAdapter``.

Each of the three agents is its own learner (``smc``: ``SMCLearner`` defaults; ``smc_paper``:
``SMCLearner.paper``; ``cql``: ``ContinuousQLearning``; ``random``: uniform headings; ``toward``: a
fixed, hand-written reference that heads for the nearest landmark, which needs ``nearest_landmark``
as the first feature) and learns from its own reward only, through ``smc_marl.train``. The
library's agents act in 1-D, so each agent's action is a heading ``theta`` in ``[-pi, pi]``
(``HeadingAction``: full force towards ``theta``), and it observes ``--features`` of its 18
observation variables (``spread_features``; default the position of the nearest landmark relative
to it, bounds from the env's geometry: +-2 per axis), each cut into ``--n-intervals`` intervals. mpe2 1.2 ships ``simple_spread_v4`` (the v3 of PettingZoo's MPE with success on the last
cycle reported as termination; with ``terminate_on_success=False``, as here, episodes end by the
``max_cycles`` time limit as in v3). Writes into ``--out``:

- ``{prefix}_runs.csv``: per learner and seed, the team return (the mean of the agents' returns:
  their shared distance term plus their own collision terms) over the first and last ``--last``
  episodes, and the greedy policies' mean over ``--eval-episodes``;
- ``{prefix}_table.md``: per learner, those figures over seeds with 95% bootstrap CIs;
- ``{prefix}_returns.npz``: the team returns (seeds, episodes) per learner;
- ``{prefix}_learning_curves.png``: IQM learning curves with 95% bootstrap bands.

    python examples/mpe_spread.py --seeds 5 --episodes 300 --last 50 --out docs/real_envs
    python examples/mpe_spread.py --learners toward,random --seeds 5 --episodes 50 --last 50 --out docs/real_envs --prefix spread_reference
"""

from __future__ import annotations

import csv
import os
import sys
import time
from dataclasses import dataclass

import numpy as np
import tyro

sys.path.insert(0, os.path.abspath(os.path.join(os.path.dirname(__file__), "..")))


@dataclass
class Args:
    learners: str = "smc,cql,random"
    """comma-separated learners: smc, smc_paper, cql, random, toward (each used by all three agents)"""
    seeds: int = 5
    """independent runs per learner"""
    episodes: int = 2000
    """training episodes per run"""
    seed: int = 0
    """base seed (run i: agents seeded 10 (seed + i) + k, the env 1000 + seed + i)"""
    max_cycles: int = 25
    """steps per episode (simple_spread's max_cycles)"""
    features: str = "nearest_landmark"
    """comma-separated names of smc_marl.adapters.SPREAD_FEATURES each agent observes"""
    n_intervals: int = 8
    """intervals per observation variable"""
    last: int = 200
    """episodes of the final-performance window"""
    eval_episodes: int = 50
    """greedy episodes after learning, per seed"""
    out: str = "docs/real_envs"
    """output folder"""
    prefix: str = "spread"
    """output file prefix"""
    quiet: bool = False
    """no progress lines"""


def parse_args(argv=None) -> Args:
    """The ``Args`` of a command line (``argv``: a list of strings; None: ``sys.argv[1:]``)."""
    return tyro.cli(Args, args=argv, description=__doc__)


LEARNERS = ("smc", "smc_paper", "cql", "random", "toward")
LABELS = {"smc": "SMCLearner (defaults)", "smc_paper": "SMCLearner.paper", "cql": "ContinuousQLearning",
          "random": "random headings", "toward": "towards the nearest landmark (fixed)"}


class TowardNearest:
    """The fixed policy that heads for the nearest landmark (observation: its relative position first)."""

    def act(self, obs, greedy=False):
        return np.array([np.arctan2(obs[1], obs[0])])

    def learn(self, reward, next_obs, terminated, truncated=False):
        pass


def make_env(args):
    """simple_spread (N=3, continuous actions) behind the adapter: ``--features`` and a heading action."""
    from mpe2 import simple_spread_v4

    from smc_marl.adapters import HeadingAction, ParallelAdapter, spread_features

    raw = simple_spread_v4.parallel_env(N=3, continuous_actions=True, max_cycles=args.max_cycles)
    names = tuple(n.strip() for n in args.features.split(",") if n.strip())
    return ParallelAdapter(raw, features=spread_features(raw, names), action_map=HeadingAction())


def make_learner(name, env, agent, seed, n_intervals):
    import smc_marl

    sys.path.insert(0, os.path.abspath(os.path.dirname(__file__)))
    from gym_control import RandomAgent

    obs, act = env.observation_space(agent), env.action_space(agent)
    if name == "smc":
        return smc_marl.SMCLearner(obs, act, n_intervals=n_intervals, seed=seed)
    if name == "smc_paper":
        return smc_marl.SMCLearner.paper(obs, act, n_intervals=n_intervals, seed=seed)
    if name == "cql":
        return smc_marl.ContinuousQLearning(obs, act, n_intervals=n_intervals, seed=seed)
    if name == "random":
        return RandomAgent(act, seed=seed)
    if name == "toward":
        return TowardNearest()
    raise ValueError(f"unknown learner {name!r}; choose from {', '.join(LEARNERS)}")


def run_one(args, name, index):
    """One run: (team returns per episode, greedy team return, seconds, decisions)."""
    from smc_marl import evaluate, train

    env = make_env(args)
    agents = {a: make_learner(name, env, a, 10 * (args.seed + index) + k, args.n_intervals)
              for k, a in enumerate(env.possible_agents)}
    t0 = time.perf_counter()
    h = train(env, agents, args.episodes, seed=1000 + args.seed + index)
    seconds = time.perf_counter() - t0
    team = np.mean([h.returns[a] for a in env.possible_agents], axis=0)
    g = evaluate(make_env(args), agents, args.eval_episodes, seed=5000 + args.seed + index)
    g_team = float(np.mean([g.returns[a] for a in env.possible_agents]))
    return team, g_team, seconds, int(h.lengths.sum()) * len(env.possible_agents)


def ci_text(values):
    from smc_marl.analysis import bootstrap_ci

    m, lo, hi = bootstrap_ci(np.asarray(values, dtype=np.float64))
    return f"{float(m):.1f} [{float(lo):.1f}, {float(hi):.1f}]"


def main(argv=None):
    args = parse_args(argv)
    names = [n.strip() for n in args.learners.split(",") if n.strip()]
    for n in names:
        if n not in LEARNERS:
            raise SystemExit(f"unknown learner {n!r}; choose from {', '.join(LEARNERS)}")
    if args.last > args.episodes:
        raise SystemExit(f"--last ({args.last}) must not exceed --episodes ({args.episodes})")
    os.makedirs(args.out, exist_ok=True)
    rows, curves = [], {}
    for name in names:
        runs = []
        for i in range(args.seeds):
            team, g, sec, decisions = run_one(args, name, i)
            runs.append(team)
            rows.append(dict(learner=name, seed=args.seed + i, first=team[: args.last].mean(),
                             last=team[-args.last:].mean(), greedy=g, seconds=sec, decisions_per_s=decisions / sec))
            if not args.quiet:
                print(f"spread {name} seed {i}: last {args.last} {team[-args.last:].mean():.2f}, greedy {g:.2f}, "
                      f"{sec:.0f} s ({decisions / sec:.0f} decisions/s)", flush=True)
        curves[name] = np.array(runs)
    with open(os.path.join(args.out, f"{args.prefix}_runs.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    np.savez_compressed(os.path.join(args.out, f"{args.prefix}_returns.npz"), **{f"team_{k}": v for k, v in curves.items()})
    lines = [
        f"simple_spread_v4 (N=3, max_cycles={args.max_cycles}): {args.seeds} seeds x {args.episodes} episodes, "
        f"features {args.features}, {args.n_intervals} intervals per variable, heading action; team return "
        "(mean of the 3 agents' returns), mean over seeds [95% bootstrap CI]",
        "",
        f"| learner | first {args.last} episodes | last {args.last} episodes | greedy ({args.eval_episodes} episodes) |",
        "|---|---|---|---|",
    ]
    for name in names:
        sel = [r for r in rows if r["learner"] == name]
        lines.append(f"| {LABELS[name]} | {ci_text([r['first'] for r in sel])} | {ci_text([r['last'] for r in sel])} | "
                     f"{ci_text([r['greedy'] for r in sel])} |")
    table = "\n".join(lines) + "\n"
    with open(os.path.join(args.out, f"{args.prefix}_table.md"), "w") as f:
        f.write(table)
    print(table)
    from smc_marl.plotting import learning_curves

    learning_curves({LABELS[k]: v for k, v in curves.items()}, os.path.join(args.out, f"{args.prefix}_learning_curves.png"),
                    window=max(1, args.episodes // 50), title="simple_spread (3 independent learners, heading action)")


if __name__ == "__main__":
    main()
