"""Gymnasium's Pendulum-v1 and MountainCarContinuous-v0 at larger budgets, on the compiled engine.

The same agents and settings as ``examples/gym_control.py`` (the library's defaults on an
``--n-intervals`` grid), run through the engine's ports of the two envs (``envs/gym_pendulum_v0.py``,
``envs/gym_mountain_car_v0.py``, bit-identical to Gymnasium's own through ``train_gym``,
``tests/test_gym_ports.py``), so that budgets of tens of thousands of episodes fit in minutes.
Per agent: the mean return over each run's last ``--last`` episodes, mean over seeds [95%
bootstrap CI], the fraction of seeds that reached MountainCar's flag in their last ``--last``
episodes, and a learning-curve figure. Writes ``{prefix}_table.md``, ``{prefix}_returns.npz`` and
``{prefix}_learning_curves.png`` into ``--out``::

    python examples/gym_engine.py --env Pendulum-v1 --episodes 20000 --seeds 10 --out docs/real_envs
    python examples/gym_engine.py --env MountainCarContinuous-v0 --episodes 2000 --seeds 10 --out docs/real_envs
"""

from __future__ import annotations

import dataclasses
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gym_control import AGENTS, LABELS, make_agent  # noqa: E402  (the same agents and settings)

PORTS = {"Pendulum-v1": "gym_pendulum_v0", "MountainCarContinuous-v0": "gym_mountain_car_v0"}


@dataclasses.dataclass
class Args:
    """Command-line arguments (tyro)."""

    env: str = "Pendulum-v1"
    """Pendulum-v1 or MountainCarContinuous-v0"""
    episodes: int = 20000
    """training episodes per run"""
    seeds: int = 10
    """runs per agent (agent seeds seed, seed + 1, ...; env seeds 1000 + those)"""
    seed: int = 0
    """first seed"""
    agents: str = "smc,smc_paper,sarsa,cql"
    """comma-separated names among smc, smc_paper, sarsa, cql"""
    n_intervals: int = 10
    """grid intervals per observation variable"""
    last: int = 100
    """episodes at the end over which the final return is averaged"""
    jobs: int = 2
    """worker processes"""
    out: str = "results/gym_engine"
    """output folder"""


def parse_args(argv=None) -> Args:
    import tyro

    return tyro.cli(Args, args=argv, description=__doc__)


def _run(job):
    import importlib

    import gymnasium

    from smc_marl.engine import run

    env_id, name, seed, episodes, n_intervals = job
    port = importlib.import_module(f"envs.{PORTS[env_id]}")
    spaces = gymnasium.make(env_id)
    env = port.engine_env()
    # one episode of a throw-away agent first: compiles (or loads) the loop outside the timed run
    run(make_agent(name, spaces.observation_space, spaces.action_space, seed, n_intervals), env, 1, seed=0)
    agent = make_agent(name, spaces.observation_space, spaces.action_space, seed, n_intervals)
    t = time.process_time()
    returns, lengths = run(agent, env, episodes, seed=1000 + seed)
    return name, seed, returns, lengths, time.process_time() - t


def main(argv=None):
    from smc_marl.analysis import bootstrap_ci

    args = parse_args(argv)
    if args.env not in PORTS:
        raise SystemExit(f"--env must be one of {sorted(PORTS)}, got {args.env!r}")
    names = [n for n in args.agents.split(",") if n]
    bad = [n for n in names if n not in AGENTS or n == "random"]
    if bad:
        raise SystemExit(f"--agents: unknown or not learning {bad}; choose among smc, smc_paper, sarsa, cql")
    jobs = [(args.env, n, args.seed + k, args.episodes, args.n_intervals) for n in names for k in range(args.seeds)]
    t0 = time.time()
    with ProcessPoolExecutor(args.jobs) as pool:
        results = list(pool.map(_run, jobs))
    wall = time.time() - t0
    os.makedirs(args.out, exist_ok=True)
    prefix = os.path.join(args.out, args.env.lower() + "_engine")
    rows = ["| agent | first 100 episodes | last %d episodes [95%% CI] | seeds at the flag (last %d) | decisions per CPU second |" % (args.last, args.last),
            "|---|---|---|---|---|"]
    arrays = {}
    for n in names:
        mine = [r for r in results if r[0] == n]
        R = np.stack([r[2] for r in mine])
        L = np.stack([r[3] for r in mine])
        arrays[n] = R
        last = R[:, -args.last:].mean(axis=1)
        m, lo, hi = bootstrap_ci(last)
        flag = sum(bool((R[k, -args.last:] > 50.0).any()) for k in range(len(mine)))  # +100 on reaching it
        rate = L.sum() / sum(r[4] for r in mine)
        flag_txt = f"{flag} / {len(mine)}" if args.env.startswith("Mountain") else "-"
        rows.append(f"| {LABELS[n]} | {R[:, :100].mean():.1f} | **{m:.1f} [{lo:.1f}, {hi:.1f}]** | {flag_txt} | {rate:,.0f} |")
    cmd = "python examples/gym_engine.py " + " ".join(argv if argv is not None else sys.argv[1:])
    text = (f"{args.env} on the engine, {args.seeds} seeds x {args.episodes} episodes, {args.n_intervals} intervals per "
            f"variable; {wall:.0f} s wall with {args.jobs} workers.\nCommand: {cmd}\n\n" + "\n".join(rows) + "\n")
    with open(prefix + "_table.md", "w") as fh:
        fh.write(text)
    np.savez_compressed(prefix + "_returns.npz", **arrays)
    _plot(arrays, args, prefix + "_learning_curves.png")
    print(text)
    print(f"wrote {prefix}_table.md, _returns.npz, _learning_curves.png")


def _plot(arrays, args, path):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 4))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    w = max(1, args.episodes // 100)
    for n, R in arrays.items():
        b = R[:, : (R.shape[1] // w) * w].reshape(R.shape[0], -1, w).mean(axis=2)
        x = (np.arange(b.shape[1]) + 1) * w
        ax.plot(x, b.mean(axis=0), label=LABELS[n])
        ax.fill_between(x, b.min(axis=0), b.max(axis=0), alpha=0.15)
    ax.set_xlabel("episode")
    ax.set_ylabel(f"return ({w}-episode means)")
    ax.set_title(f"{args.env} on the engine: mean of {args.seeds} seeds, band min-max", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


if __name__ == "__main__":
    main()
