"""Reproduce Figure 2 of Lazaric, Restelli and Bonarini (NIPS 2007): the boat problem.

Runs the eight configurations (SARSA with 5/10/20/40 actions, SMC-learning with 5/10 samples, SARSA
with tile coding, continuous Q-learning with 40 actions) over seeds on the compiled engine and
writes ``figure2.png`` (both panels: mean total reward per trial with a 95% bootstrap band over seeds,
smoothed over 1% of the trials), ``returns.npz`` (raw per-trial returns), ``table.md`` (final
performance and convergence time with CIs) and ``meta.json`` into ``--out``.

    python examples/reproduce_boat.py                    # a few minutes
    python examples/reproduce_boat.py --seeds 20 --trials 200000 --out docs/boat   # full scale
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import tyro


@dataclass
class Args:
    seeds: int = 10
    """independent runs per configuration"""
    trials: int = 20_000
    """trials (episodes) per run"""
    seed: int = 0
    """base seed: run k of every configuration uses seeds derived from (seed, k)"""
    workers: int = 0
    """worker processes (0: all cores)"""
    out: str = "results/boat"
    """output folder"""
    quiet: bool = False
    """no progress bar"""


def parse_args(argv=None) -> Args:
    """The ``Args`` of a command line (``argv``: a list of strings; None: ``sys.argv[1:]``)."""
    return tyro.cli(Args, args=argv, description=__doc__)


def main(argv=None):
    from smc_marl.reproduction import run_boat, write_outputs

    args = parse_args(argv)
    res, seconds = run_boat(args.seeds, args.trials, args.seed, workers=args.workers or None, progress=not args.quiet)
    meta = dict(seeds=args.seeds, trials=args.trials, base_seed=args.seed, seconds=round(seconds, 1),
                command="python examples/reproduce_boat.py " + " ".join(argv if argv is not None else sys.argv[1:]))
    md, _ = write_outputs(res, args.out, meta)
    print(md)
    print(f"{seconds:.0f} s; wrote {args.out}/figure2.png, table.md, returns.npz, meta.json")


if __name__ == "__main__":
    main()
