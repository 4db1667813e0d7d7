"""numba's on-disk cache, invalidated by every source a compiled function runs.

numba keys a cached function on its own file's modification time and size only: a callee
edited in another file leaves the caller's cached machine code as it was, silently. The
compiled drop calls twins in a dozen files, so its cache is also keyed on their contents
(:func:`key_on_sources`).
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from pathlib import Path
from typing import Any


def sources_digest(paths: Iterable[Path]) -> str:
    """SHA-256 of the files' contents, in the order given."""
    digest = hashlib.sha256()
    for path in paths:
        digest.update(path.read_bytes())
    return digest.hexdigest()


def key_on_sources(dispatcher: Any, paths: Iterable[Path]) -> None:
    """Key ``dispatcher``'s cache (a ``numba.njit(cache=True)`` function) on the contents of
    ``paths`` too: a cache written for other contents is stale and is compiled again.

    Uses numba's cache index (``_cache._cache_file._source_stamp``, not a public API): where
    it is not there (``NUMBA_DISABLE_JIT``, another numba), nothing is done.
    """
    cache_file: Any = getattr(getattr(dispatcher, "_cache", None), "_cache_file", None)
    stamp = getattr(cache_file, "_source_stamp", None)
    if cache_file is None or stamp is None:
        return
    cache_file._source_stamp = (stamp, sources_digest(paths))
