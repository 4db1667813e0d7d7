"""Writing a file atomically: the one helper every layer that writes files shares.

:func:`atomic_write` writes to a temporary file in the same directory (named
``.<name>.<random>.tmp``), flushes and fsyncs it, moves it into place with :func:`os.replace`
and fsyncs the directory. It lives outside the package's layers (standard library only) so
that the numerical core's caches use it as well as :mod:`dropsim.io.atomic`, which re-exports it.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Callable
from pathlib import Path
from typing import IO


def fsync_dir(directory: Path) -> None:
    """Make a rename in ``directory`` durable (no-op where directories cannot be opened)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_write(path: Path, write: Callable[[IO[bytes]], object]) -> None:
    """Write a file so that ``path`` is either absent, the old file, or complete.

    Parameters
    ----------
    path : Path
        Destination.
    write : callable
        Writes the content to the binary file object it is given.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")
    # O_EXCL: never share a temporary file; mode 0o666 lets the umask decide, as for open().
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    fsync_dir(path.parent)
