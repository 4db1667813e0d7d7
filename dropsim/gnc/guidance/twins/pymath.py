"""CPython's own float functions, compiled: where Python's result is not libm's.

``math.hypot`` is CPython's algorithm (a scaled, compensated sum of squares with one
correction of the square root: ``vector_norm`` in CPython's ``mathmodule.c``), not the C
library's ``hypot``, which numba calls; the two differ in the last bit for some arguments.
:func:`py_hypot` is written step for step as CPython's, with ``fma`` from the C library
for its exact products, so a twin that calls it gets Python's bits
(tests/unit/test_twin_pymath.py compares it with ``math.hypot``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from fractions import Fraction
from typing import Any, cast

import numba
import numpy as np
from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic


def _fma_interpreted(x: float, y: float, z: float) -> float:
    """``x * y + z`` rounded once, for runs with ``NUMBA_DISABLE_JIT=1``: the exact rational
    result, rounded to the nearest float by ``float()``."""
    return float(Fraction(x) * Fraction(y) + Fraction(z))


@intrinsic
def _fma_compiled(typingctx: Any, x: Any, y: Any, z: Any) -> Any:  # pragma: no cover - compiled
    """``x * y + z`` rounded once (LLVM's ``llvm.fma``: the FMA instruction, or the C
    library's ``fma`` where the CPU has none; exact either way)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        f64 = ir.DoubleType()
        fnty = ir.FunctionType(f64, [f64, f64, f64])
        fn = cgutils.get_or_insert_function(  # type: ignore[no-untyped-call]
            builder.module, fnty, "llvm.fma.f64"
        )
        return builder.call(fn, args)

    return sig, codegen


_DISABLE_JIT = bool(getattr(numba.config, "DISABLE_JIT", 0))
_fma: Callable[[float, float, float], float] = (
    _fma_interpreted
    if _DISABLE_JIT
    else cast("Callable[[float, float, float], float]", _fma_compiled)
)


@numba.njit(cache=True, fastmath=False)
def _norm2(x0: float, x1: float, top: float) -> float:  # pragma: no cover - compiled
    """CPython's ``vector_norm`` of two non-negative finite values, ``top`` their larger."""
    if top == 0.0:
        return top
    _, top_e = math.frexp(top)
    if top_e < -1023:  # subnormal: ldexp(1, -e) would overflow; divide by the larger
        csum = 1.0
        frac = 0.0
        x = x0 / top
        x = x * x
        old = csum
        csum += x
        frac += (old - csum) + x
        x = x1 / top
        x = x * x
        old = csum
        csum += x
        frac += (old - csum) + x
        return top * math.sqrt(csum - 1.0 + frac)
    scale = math.ldexp(1.0, -top_e)
    csum = 1.0
    frac1 = 0.0
    frac2 = 0.0
    x = x0 * scale
    hi = x * x
    lo = _fma(x, x, -hi)
    s = csum + hi
    frac1 += lo
    frac2 += (csum - s) + hi
    csum = s
    x = x1 * scale
    hi = x * x
    lo = _fma(x, x, -hi)
    s = csum + hi
    frac1 += lo
    frac2 += (csum - s) + hi
    csum = s
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi = -h * h
    lo = _fma(-h, h, -hi)
    s = csum + hi
    frac1 += lo
    frac2 += (csum - s) + hi
    csum = s
    x = csum - 1.0 + (frac1 + frac2)
    h += x / (2.0 * h)
    return h / scale


@numba.njit(cache=True, fastmath=False)
def py_hypot(x: float, y: float) -> float:  # pragma: no cover - compiled
    """``math.hypot(x, y)`` as CPython computes it (same bits)."""
    a = abs(x)
    b = abs(y)
    top = 0.0
    if a > top:
        top = a
    if b > top:
        top = b
    if math.isinf(top):
        return top
    if math.isnan(a) or math.isnan(b):
        return math.nan
    return _norm2(a, b, top)


@numba.njit(cache=True, fastmath=False)
def py_remainder(x: float, y: float) -> float:  # pragma: no cover - compiled
    """``math.remainder(x, y)`` for finite ``x`` and ``y > 0``, as CPython computes it (the
    IEEE remainder through ``fmod``, exact)."""
    absx = abs(x)
    m = float(np.fmod(absx, y))
    c = y - m
    if m < c:
        r = m
    elif m > c:
        r = -c
    else:  # half way: the even multiple
        r = m - 2.0 * float(np.fmod(0.5 * (absx - m), y))
    return math.copysign(1.0, x) * r
