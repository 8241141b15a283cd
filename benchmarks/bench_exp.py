"""The Boltzmann kernels: smc_marl.elementary.exp against the platform's exp, side by side.

Two measurements, each the median of ``--repeats`` timed runs after a warm-up, both variants in the
same process:

1. a compiled loop of exponentials over an array of ``N`` arguments in ``[-30, 0]`` (the range of
   the Boltzmann exponents ``(q_i - max q) / tau``): ``smc_marl.elementary.exp`` (vectorised by
   the compiler) against ``numpy.exp`` called on each element (the platform's scalar ``exp``);
2. one Boltzmann action selection over ``N`` values (what ``DiscreteSarsa`` does per step):
   the library's ``boltzmann_select`` (max, exponentials, running sums, a count) against the
   textbook version it replaced (``numpy.exp``, normalised weights, binary search). The second
   column counts how often the two choose the same index for the same uniform number.

    python benchmarks/bench_exp.py
    python benchmarks/bench_exp.py --repeats 9 --calls 2000000
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from numba import njit

from smc_marl.agents.discrete_sarsa import boltzmann_select
from smc_marl.elementary import exp


@njit
def _loop_elementary(x, out, reps):
    for _ in range(reps):
        for i in range(x.shape[0]):
            out[i] = exp(x[i])


@njit
def _loop_platform(x, out, reps):
    for _ in range(reps):
        for i in range(x.shape[0]):
            out[i] = np.exp(x[i])


@njit
def _select_textbook(q, tau, u, w):
    """Boltzmann selection as the library did it before: platform exp, normalise, binary search."""
    n = q.shape[0]
    m = q[0]
    for i in range(1, n):
        if q[i] > m:
            m = q[i]
    total = 0.0
    for i in range(n):
        w[i] = np.exp((q[i] - m) / tau)
        total += w[i]
    c = 0.0
    for i in range(n):
        c += w[i] / total
        w[i] = c
    target = u * w[n - 1]
    lo, hi = 0, n - 1
    while lo < hi:
        mid = (lo + hi) // 2
        if w[mid] > target:
            hi = mid
        else:
            lo = mid + 1
    return lo


@njit
def _select_library(q, tau, u, w):
    return boltzmann_select(q, tau, u, w)


@njit
def _selections(select, table, tau, us, w, out):
    rows = table.shape[0]
    for k in range(us.shape[0]):
        out[k] = select(table[(k * 7) % rows], tau, us[k], w)


def _median_time(fn, repeats):
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--repeats", type=int, default=7, help="timed runs per figure (default 7)")
    p.add_argument("--calls", type=int, default=1_000_000, help="selections per timed run (default 1e6)")
    args = p.parse_args(argv)
    rng = np.random.default_rng(0)

    print(f"exp in a compiled loop (median of {args.repeats} runs; ns per exponential)")
    print(f"{'N':>6} {'elementary.exp':>15} {'numpy.exp':>10} {'speed-up':>9}")
    for n in (10, 40, 4096):
        x = rng.uniform(-30.0, 0.0, n)
        out = np.empty(n)
        reps = max(1, 4_000_000 // n)
        t_e = _median_time(lambda: _loop_elementary(x, out, reps), args.repeats) / (reps * n) * 1e9
        t_p = _median_time(lambda: _loop_platform(x, out, reps), args.repeats) / (reps * n) * 1e9
        print(f"{n:>6} {t_e:>15.2f} {t_p:>10.2f} {t_p / t_e:>8.2f}x")

    print(f"\nBoltzmann selection over N values, tau = 3 (median of {args.repeats} runs; ns per selection)")
    print(f"{'N':>6} {'library':>9} {'textbook':>9} {'speed-up':>9} {'same index':>11}")
    us = rng.random(args.calls)
    for n in (5, 10, 20, 40):
        table = rng.normal(0.0, 3.0, (100, n))  # 100 states, as the boat's grid
        w = np.empty(n)
        got_l, got_t = np.empty(args.calls, dtype=np.int64), np.empty(args.calls, dtype=np.int64)
        t_l = _median_time(lambda: _selections(_select_library, table, 3.0, us, w, got_l), args.repeats)
        t_t = _median_time(lambda: _selections(_select_textbook, table, 3.0, us, w, got_t), args.repeats)
        same = np.mean(got_l == got_t)
        print(
            f"{n:>6} {t_l / args.calls * 1e9:>9.1f} {t_t / args.calls * 1e9:>9.1f} {t_t / t_l:>8.2f}x "
            f"{100 * same:>10.4f}%"
        )


if __name__ == "__main__":
    main()
