"""The one atomic file writer of the library (checkpoints and the results store)."""

from __future__ import annotations

import os
import tempfile

__all__ = ["atomic_write", "TMP_PREFIX"]

#: Prefix of the temporary files :func:`atomic_write` renames into place.
TMP_PREFIX = ".tmp-"


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path, data: bytes):
    """Write ``data`` to ``path`` through a temporary file in the same folder, ``fsync`` and ``os.replace``.

    A reader sees the old file or the whole new one, never a part; a crash leaves at most a
    ``.tmp-*`` file beside it. The file gets the permissions the umask gives a new file
    (``0o666 & ~umask``), not ``mkstemp``'s private ``0o600``.
    """
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=TMP_PREFIX, suffix="-" + os.path.basename(path))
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
