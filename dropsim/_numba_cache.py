"""Loading dropsim's compiled kernels from numba's cache without numba's full start-up.

The first cached kernel a process calls costs numba about 0.5 s of CPU before the kernel
runs: its cache loader first "refreshes" the CPU target, which imports and registers every
typing and lowering template numba has (``numba.np.arraymath`` importing ``scipy.linalg``
to see whether BLAS is there). None of that is needed to run code already compiled: a
cached kernel is machine code that needs numba's runtime (NRT) and the C helpers numba
installs when its target is created, nothing else. Compiling (a cache miss) refreshes the
target as before, in numba's compiler.

:func:`install` replaces numba's ``Cache.load_overload`` with one that, for functions
defined in dropsim's modules only, initialises the runtime and loads the cached code
without the refresh; every other function, and every cached kernel that refers to a symbol
that only the refresh provides (string hashing's secret, the parallel scheduler), is
loaded as numba does it. The same bytes are loaded either way, so results cannot differ;
``tests/unit/test_numba_cache.py`` runs the kernels loaded both ways. It relies on numba's
private cache API, so it installs itself only on the numba version it was checked with
(:data:`CHECKED_NUMBA`) and only where that API is as expected; ``DROPSIM_NUMBA_FULL_LOAD=1``
turns it off (docs/reference/reproducible-environment.md#caches-and-start-up).
"""

from __future__ import annotations

import os
from typing import Any

#: numba versions whose private cache API this module was checked against (major.minor).
CHECKED_NUMBA = ("0.68",)

#: Symbols that numba registers with LLVM only while refreshing its target (on importing
#: ``numba.cpython.hashing`` and ``numba.np.ufunc.parallel``): a cached kernel whose code
#: names one is loaded the full way.
REFRESH_ONLY_SYMBOLS = (
    b"_numba_hashsecret_",
    b"numba_parallel_for",
    b"do_scheduling_",
    b"allocate_sched",
    b"deallocate_sched",
    b"get_num_threads",
    b"set_num_threads",
    b"get_thread_id",
    b"parallel_chunksize",
    b"get_sched_size",
)

_state = "not installed"


def state() -> str:
    """Whether :func:`install` is in effect in this process, or why not."""
    return _state


def install() -> str:
    """Load dropsim's cached kernels the light way from now on (idempotent); returns
    :func:`state`."""
    global _state
    if _state == "installed":
        return _state
    if os.environ.get("DROPSIM_NUMBA_FULL_LOAD"):
        _state = "off (DROPSIM_NUMBA_FULL_LOAD)"
        return _state
    import numba
    from numba.core import caching
    from numba.core.runtime import nrt

    version = ".".join(numba.__version__.split(".")[:2])
    cache_class: Any = caching.Cache
    needed = ("load_overload", "_load_overload", "_guard_against_spurious_io_errors")
    if version not in CHECKED_NUMBA:
        _state = f"off (numba {numba.__version__} not checked)"
        return _state
    if not all(hasattr(cache_class, name) for name in needed):
        _state = "off (numba's cache API is not the one checked)"
        return _state
    full_load = cache_class.load_overload

    def load_overload(self: Any, sig: Any, target_context: Any) -> Any:
        module = getattr(getattr(self, "_py_func", None), "__module__", None) or ""
        if not module.startswith("dropsim.") or not self._enabled:
            return full_load(self, sig, target_context)
        nrt.rtsys.initialize(target_context)  # what the cached code needs of the refresh
        with self._guard_against_spurious_io_errors():
            key = self._index_key(sig, target_context.codegen())
            data = self._cache_file.load(key)
            if data is None:
                return None
            if _names_refresh_only_symbol(data):
                target_context.refresh()
            return self._impl.rebuild(target_context, data)
        return None  # the guard swallowed an I/O error: a cache miss, as in numba

    cache_class.load_overload = load_overload
    _state = "installed"
    return _state


def _names_refresh_only_symbol(payload: Any) -> bool:
    """Whether a cached overload's code (object code and bitcode) names a symbol of
    :data:`REFRESH_ONLY_SYMBOLS`; anything unexpected in the payload counts as yes."""
    try:
        _name, _kind, blobs = payload[0]
        code = b"".join(bytes(b) for b in blobs)
    except (TypeError, ValueError, IndexError):
        return True
    return any(symbol in code for symbol in REFRESH_ONLY_SYMBOLS)
