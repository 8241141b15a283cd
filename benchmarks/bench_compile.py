"""What a first run waits for: compiling each agent's engine loop on the boat, against loading it.

For each agent class of Figure 2, a fresh process with an empty numba cache (``NUMBA_CACHE_DIR``
pointed at a new temporary folder) builds the agent and runs 5 boat trials on the engine; then a
second process does the same with that cache (warm). Printed: CPU seconds (user + sys of the child)
and wall seconds of the call, median of ``--repeats`` pairs, and the cold/warm ratio, side by side.

    python benchmarks/bench_compile.py              # about 3 minutes on a 2-core machine
    python benchmarks/bench_compile.py --repeats 3
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile

CHILD = """
import json, resource, sys, time
t = time.perf_counter()
from smc_marl.experiments import Config, seeds_for
from smc_marl.engine import run
agent, env = Config(sys.argv[1], {}, "boat_v0", {}, 5).make(seeds_for(0, 0)[0])
t1 = time.perf_counter()
run(agent, env, 5, seed=1)
t2 = time.perf_counter()
print(json.dumps({"import_s": t1 - t, "run_s": t2 - t1}))
"""

AGENTS = ("DiscreteSarsa", "SMCLearner", "TileCodingSarsa", "ContinuousQLearning")


def child(agent, cache_dir):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    p = subprocess.run([sys.executable, "-c", CHILD, agent], capture_output=True, text=True, env=env, check=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = json.loads(p.stdout.strip().splitlines()[-1])
    out["cpu_s"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=1, help="cold/warm pairs per agent (default 1)")
    args = p.parse_args(argv)
    print(f"{os.cpu_count()} cores; load average {os.getloadavg()[0]:.2f}; python {sys.version.split()[0]}")
    print(f"{'agent':22s} {'cold cpu s':>10s} {'warm cpu s':>10s} {'cold run s':>10s} {'warm run s':>10s}  cold/warm cpu")
    for agent in AGENTS:
        rows = []
        for _ in range(args.repeats):
            with tempfile.TemporaryDirectory() as cache:
                rows.append((child(agent, cache), child(agent, cache)))
        cold_cpu = statistics.median(c["cpu_s"] for c, _ in rows)
        warm_cpu = statistics.median(w["cpu_s"] for _, w in rows)
        cold_run = statistics.median(c["run_s"] for c, _ in rows)
        warm_run = statistics.median(w["run_s"] for _, w in rows)
        print(f"{agent:22s} {cold_cpu:10.1f} {warm_cpu:10.1f} {cold_run:10.1f} {warm_run:10.1f}  {cold_cpu / warm_cpu:5.1f}x")
    print("(cpu s: the whole child process, imports included; run s: wall time of the first engine call)")


if __name__ == "__main__":
    main()
