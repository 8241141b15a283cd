"""Test-session set-up: compile ahead on the second core.

The suite runs its tests in one process, so on a fresh clone one core waits for numba while the
other is mostly idle. At the start of a session on a machine with two or more cores, this starts
``smc-marl compile`` (:mod:`smc_marl.compile_ahead`: every agent class on every env of the
sweeps, on both paths, into numba's cache) in a background process, envs in the reverse order of
the tests' first use, so that the tests more often load compiled code than compile it. It changes
no test: a test that gets there first compiles for itself, as without it. The process is stopped
at the end of the session. Set ``SMC_MARL_TESTS_NO_COMPILE_AHEAD=1`` to run without it.
"""

from __future__ import annotations

import os
import subprocess
import sys

_background = []


def pytest_sessionstart(session):
    if os.environ.get("SMC_MARL_TESTS_NO_COMPILE_AHEAD") or (os.cpu_count() or 1) < 2:
        return
    if hasattr(session.config, "workerinput"):  # a pytest-xdist worker: the controller started it
        return
    command = [
        sys.executable, "-m", "smc_marl.cli", "compile", "--jobs", "1", "--quiet",
        "--envs", "swing_up_pendulum_v0,minigolf_v0,boat_v0",
    ]  # fmt: skip
    _background.append(
        subprocess.Popen(
            command, cwd=str(session.config.rootpath), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
    )


def pytest_sessionfinish(session, exitstatus):
    while _background:
        p = _background.pop()
        if p.poll() is None:
            p.terminate()
        try:
            p.wait(timeout=30)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
