"""Writing a campaign's files safely, and the errors of results files.

Every file is written atomically (:func:`atomic_write`): to a temporary file in the same
directory (named ``.<name>.<random>.tmp``), flushed and fsynced, then moved into place with
:func:`os.replace`, and the directory fsynced. A campaign killed at any instant therefore leaves
only complete files and perhaps orphan temporary files (:func:`is_temp_file`), which are ignored
(and removed on resume).

Only one process writes a campaign folder at a time: :func:`lock_folder` takes an exclusive
``flock`` on ``.dropsim.lock`` for the whole campaign (the kernel releases it when the holder
dies, even by ``kill -9``). Readers take no lock.

The other modules of the results store build on this one: :mod:`dropsim.io.impacts_table`
(the final table), :mod:`dropsim.io.campaign_folder` (what identifies a campaign and what its
folder keeps beside the table) and :mod:`dropsim.io.parts` (the parts of a campaign in flight).
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import math
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from dropsim._atomic import atomic_write as atomic_write

LOCK_FILE = ".dropsim.lock"


class ResultsError(Exception):
    """A results file or directory that cannot be used; the message is one line."""


def cut_text(text: str, limit: int = 80) -> str:
    one = " ".join(text.split())
    return one if len(one) <= limit else one[: limit - 3] + "..."


class OutputError(ResultsError):
    """A file or folder of the output cannot be written (full disk, file-size limit,
    read-only folder, a folder in use by another campaign); the message names the path and
    the reason on one line."""


class FolderLockedError(OutputError):
    """Another process holds the output folder's lock."""


def cannot_write(path: Path, exc: OSError) -> OutputError:
    reason = exc.strerror or one_line_text(exc)
    return OutputError(f"{path}: cannot write ({reason})")


def one_line_text(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def json_safe(value: Any) -> Any:
    """``value`` as strict JSON takes it: numpy scalars as Python numbers, every non-finite
    float ``null`` (JSON has no NaN), through dicts, lists and tuples."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    return value


def file_sha256(path: Path) -> str:
    """SHA-256 of a file's bytes (hex)."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


@contextlib.contextmanager
def lock_folder(folder: Path) -> Iterator[Path]:
    """Hold the exclusive write lock of a campaign folder for the duration.

    The folder is created if absent. The lock is an ``flock`` on ``folder/.dropsim.lock``,
    which holds the holder's pid; the kernel releases it when the holder exits or is
    killed, so a campaign killed with ``kill -9`` can be resumed at once. Where ``fcntl`` is
    not available (Windows) no lock is taken.

    Parameters
    ----------
    folder : Path
        The campaign's output folder.

    Yields
    ------
    Path
        The folder.

    Raises
    ------
    FolderLockedError
        Another process holds the lock (the message names its pid).
    OutputError
        The folder or its lock file cannot be created.
    """
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise cannot_write(folder, exc) from None
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield folder
        return
    path = folder / LOCK_FILE
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError as exc:
        raise cannot_write(path, exc) from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise cannot_write(path, exc) from None
            holder = os.pread(fd, 64, 0).decode("ascii", "replace").strip()
            who = f"pid {holder}" if holder.isdigit() else "a process that is starting"
            raise FolderLockedError(
                f"{folder}: in use by another dropsim campaign ({who}); wait for it to end "
                "or choose another --out"
            ) from None
        with contextlib.suppress(OSError):  # the pid is for messages only
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
        yield folder
    finally:
        os.close(fd)  # releases the lock


def is_temp_file(path: Path) -> bool:
    """Whether ``path`` is one of :func:`atomic_write`'s temporary files."""
    return path.name.startswith(".") and path.name.endswith(".tmp")
