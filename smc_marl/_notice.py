"""A line on stderr when a call waits for numba to compile (the first use on a machine)."""

from __future__ import annotations

import sys
import threading

__all__ = ["CompileNotice"]


class CompileNotice:
    """Say ``compiling <what>`` on stderr if the watched work takes longer than ``after`` seconds.

    Only the first use of the library's compiled code on a machine compiles; numba caches the
    result on disk and later processes load it in well under a second, so a notice appears only
    when there is a wait to explain. Use as ``with CompileNotice(what): ...`` or ``start()`` /
    ``stop()``.
    """

    def __init__(self, what, after=2.0, cached=True):
        self.what = what
        self.cached = bool(cached)
        self.after = float(after)
        self._timer = None

    def _say(self):
        why = "first use on this machine; cached on disk for later runs" if self.cached else "once per process"
        print(
            f"smc-marl: compiling {self.what} (numba, {why})",
            file=sys.stderr,
            flush=True,
        )

    def start(self):
        if self._timer is None:
            self._timer = threading.Timer(self.after, self._say)
            self._timer.daemon = True
            self._timer.start()
        return self

    def stop(self):
        if self._timer is not None:
            self._timer.cancel()

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()
        return False
