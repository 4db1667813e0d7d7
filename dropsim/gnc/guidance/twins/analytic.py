"""Compiled twins of eq. (4), (7), (8) and (9) of :mod:`dropsim.gnc.analytic`.

Each returns ``(value, fail)``: ``fail`` is True exactly where the Python function raises
(its argument checks, and CPython's OverflowError of ``Vh ** 2``, see :func:`py_pow`); the
value is then meaningless. The fast path taken when :func:`~dropsim.gnc.analytic._in_range`
holds and the detailed checks otherwise are both reproduced, since a check that passes there
(a sum that overflows) computes on.
"""

from __future__ import annotations

import math
import platform
from collections.abc import Callable
from typing import Any

import numba
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic

_jit = numba.njit(cache=True, fastmath=False)

# The register class of a float64 in inline assembly, by architecture (None: unknown here).
_FLOAT_REGISTER = {"x86_64": "x", "amd64": "x", "aarch64": "w", "arm64": "w"}.get(
    platform.machine().lower()
)
#: Whether :func:`py_pow` gives CPython's bits on this machine (elsewhere the pattern's twins
#: refuse to fly: :func:`dropsim.gnc.guidance.twins.pattern.pack`).
EXACT_POW = _FLOAT_REGISTER is not None or bool(numba.config.DISABLE_JIT)  # type: ignore[attr-defined]


def _opaque_interpreted(x: float) -> float:
    return x


@intrinsic
def _opaque_compiled(typingctx: Any, x: Any) -> Any:  # pragma: no cover - compiled
    """``x``, through an empty inline-assembly statement the optimiser cannot see into: a
    constant passed through it is no longer a constant (see :func:`py_pow`)."""
    sig = types.float64(types.float64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        fnty = ir.FunctionType(ir.DoubleType(), [ir.DoubleType()])
        return builder.asm(fnty, "", f"={_FLOAT_REGISTER},0", args, side_effect=False)

    return sig, codegen


_opaque: Callable[[float], float] = _opaque_interpreted
if _FLOAT_REGISTER is not None and not numba.config.DISABLE_JIT:  # type: ignore[attr-defined]
    _opaque = _opaque_compiled  # type: ignore[assignment]


@_jit
def py_pow(x: float, y: float) -> tuple[float, bool]:  # pragma: no cover - compiled
    """``x ** y`` for an even integer ``y`` as CPython computes it (the C library's
    ``pow(|x|, y)``), and whether CPython raises (OverflowError: a finite ``x`` whose power
    is infinite).

    ``pow(x, 2.0)`` differs from ``x * x`` in the last bit for about 0.1 % of ``x`` (the C
    library's pow is not correctly rounded), and numba turns a literal exponent into
    multiplications (``x ** 2``; LLVM folds ``pow(x, 2.0)`` too, even from a global array):
    so ``y`` must reach here as a run-time value (through :func:`_opaque`).
    """
    if math.isnan(x) or math.isinf(x) or x == 0.0:
        return math.pow(x, y), False
    r = math.pow(abs(x), y)
    return r, math.isinf(r)


@_jit
def _positive(v: float) -> bool:  # pragma: no cover - compiled
    return math.isfinite(v) and v > 0.0


@_jit
def _in_range(
    Vh: float, Vv: float, W: float, R: float, a: float, b: float
) -> bool:  # pragma: no cover - compiled
    return (
        Vh > 0.0
        and Vv > 0.0
        and R > 0.0
        and Vh - W > 0.0
        and math.isfinite(Vh + Vv + W + R + a + b)
    )


@_jit
def final_turn_time_s(Vh: float, R: float) -> tuple[float, bool]:  # pragma: no cover - compiled
    """Eq. (4), ``pi R / Vh`` [s]."""
    if not (_positive(Vh) and _positive(R)):
        return math.nan, True
    return math.pi * R / Vh, False


@_jit
def _closing_and_turn_time(
    Vh: float, Vv: float, W: float, R: float, L: float, z: float
) -> tuple[float, float, bool]:  # pragma: no cover - compiled
    if _in_range(Vh, Vv, W, R, L, z):
        return Vh - W, math.pi * R / Vh, False
    if not (_positive(Vh) and math.isfinite(W) and Vh - W > 0.0 and _positive(Vv)):
        return math.nan, math.nan, True
    if not (math.isfinite(L) and math.isfinite(z)):
        return math.nan, math.nan, True
    t_turn, fail = final_turn_time_s(Vh, R)
    return Vh - W, t_turn, fail


@_jit
def dswitch_m(
    Vh: float, Vv: float, W: float, R: float, L: float, z: float
) -> tuple[float, bool]:  # pragma: no cover - compiled
    """Eq. (7) [m]."""
    closing, Tturn, fail = _closing_and_turn_time(Vh, Vv, W, R, L, z)
    if fail:
        return math.nan, True
    bracket = -z / Vv - Tturn - (L + W * Tturn) / closing
    vh2, over1 = py_pow(Vh, _opaque(2.0))
    w2, over2 = py_pow(W, _opaque(2.0))
    if over1 or over2:
        return math.nan, True
    return W * Tturn + (vh2 - w2) / (2.0 * Vh) * bracket, False


@_jit
def approach_time_s(
    Vh: float, Vv: float, W: float, R: float, L: float, z: float
) -> tuple[float, bool]:  # pragma: no cover - compiled
    """Eq. (8) [s]."""
    closing, Tturn, fail = _closing_and_turn_time(Vh, Vv, W, R, L, z)
    if fail:
        return math.nan, True
    return closing / (2.0 * Vh) * (-z / Vv - Tturn) - (L + W * Tturn) / (2.0 * Vh), False


@_jit
def zstart_m(
    Vh: float, Vv: float, W: float, R: float, L: float, Tapp: float
) -> tuple[float, bool]:  # pragma: no cover - compiled
    """Eq. (9) [m]."""
    if Tapp >= 0.0 and _in_range(Vh, Vv, W, R, L, Tapp):
        closing = Vh - W
        Tturn = math.pi * R / Vh
    else:
        if not (_positive(Vh) and math.isfinite(W) and Vh - W > 0.0 and _positive(Vv)):
            return math.nan, True
        if not (math.isfinite(L) and math.isfinite(Tapp) and Tapp >= 0.0):
            return math.nan, True
        closing = Vh - W
        Tturn, fail = final_turn_time_s(Vh, R)
        if fail:
            return math.nan, True
    return -Vv * (Tturn + (L + W * Tturn) / closing + 2.0 * Vh / closing * Tapp), False
