# dropsim's kernels load from numba's cache without numba's full start-up (dropsim._numba_cache)
from dropsim import _numba_cache

_numba_cache.install()
