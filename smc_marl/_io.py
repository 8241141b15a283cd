"""The one atomic file writer of the library (checkpoints and the results store)."""

from __future__ import annotations

import functools
import hashlib
import os
import re
import socket
import tempfile

__all__ = ["atomic_write", "TMP_PREFIX", "writer_is_gone"]

#: Prefix of the temporary files :func:`atomic_write` renames into place. After it comes the
#: writer's tag, ``<pid>.<host>-`` (``host`` 8 hex digits of a hash of the host's name), then
#: ``mkstemp``'s random part and the target's name.
TMP_PREFIX = ".tmp-"
_TAG = re.compile(re.escape(TMP_PREFIX) + r"(\d+)\.([0-9a-f]{8})-")


@functools.lru_cache(maxsize=1)
def _host():
    return hashlib.sha256(socket.gethostname().encode()).hexdigest()[:8]


def writer_is_gone(name) -> bool:
    """Whether the temporary file ``name`` (a base name) was left by a process that no longer runs.

    True only when its tag names a process of this host that does not exist (a writer killed
    mid-write); False for a live or unknown writer: another host's (a shared folder), a name
    without a tag, a process id in use (possibly reused by another process: the file is then
    kept, the safe side), and every file on Windows, where the check is not made.
    """
    m = _TAG.match(name)
    if m is None or m.group(2) != _host() or os.name == "nt":  # on Windows signal 0 is CTRL_C_EVENT: no probe
        return False
    try:
        os.kill(int(m.group(1)), 0)
    except ProcessLookupError:
        return True
    except (PermissionError, OverflowError, ValueError):  # another user's process; not a valid id
        return False
    return False


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path, data: bytes):
    """Write ``data`` to ``path`` through a temporary file in the same folder, ``fsync`` and ``os.replace``.

    A reader sees the old file or the whole new one, never a part; a crash leaves at most a
    ``.tmp-*`` file beside it, named by the writing process (:func:`writer_is_gone`). The file gets
    the permissions the umask gives a new file (``0o666 & ~umask``), not ``mkstemp``'s private
    ``0o600``.
    """
    folder = os.path.dirname(os.path.abspath(path))
    tag = f"{TMP_PREFIX}{os.getpid()}.{_host()}-"
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=tag, suffix="-" + os.path.basename(path))
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
