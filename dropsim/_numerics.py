"""What a drop's arithmetic depends on beyond the versions, and a pin of numpy's and
OpenBLAS's kernels kept as a second line of defence.

A drop, and the set-up its campaign computes for it, runs only in fixed-order code (the
compiled kernels and dropsim/_fixed_order.py): never through BLAS, LAPACK or numpy's
SIMD-dispatched array functions, whose results vary with the CPU, with ``OPENBLAS_CORETYPE``
and with ``NPY_DISABLE_CPU_FEATURES``. What remains machine-dependent is the C library's math
functions (glibc picks other variants on CPUs without FMA) and the CPU numba compiles for:
:func:`libm` and :func:`numba_target` say which, and every impacts table records them.

The pin: on x86-64 Linux, before numpy is first imported, :func:`pin` sets (unless already
set) ``OPENBLAS_CORETYPE=Haswell`` where the CPU has AVX2 and FMA, and
``NPY_DISABLE_CPU_FEATURES`` to numpy's AVX-512 dispatch targets (``X86_V4 AVX512_ICL
AVX512_SPR``, numpy 2.4's names); child processes inherit them. The drops no longer need it;
it keeps what dropsim computes around them with numpy and scipy (statistics, a plan's
smoothing) on the same kernels where it can. :func:`pin_state` says what it did and the
impacts table records it (``numerics_pin``); ``DROPSIM_NO_NUMERICS_PIN=1`` turns it off.
Intel's SVML is kept out of numba's compiled code (``NUMBA_DISABLE_INTEL_SVML=1`` unless set,
before numba loads), so that its math functions are the C library's even where SVML is
installed. docs/reference/reproducible-environment.md says what reproduces bit for bit where.
"""

from __future__ import annotations

import os
import platform
import sys
from typing import Any

#: The OpenBLAS kernels pinned (needs AVX2 and FMA).
OPENBLAS_CORETYPE = "Haswell"
#: numpy's AVX-512 dispatch targets, switched off.
NPY_DISABLED = "X86_V4 AVX512_ICL AVX512_SPR"

_state = "not attempted"


def _cpu_flags() -> set[str]:
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            for line in f:
                if line.startswith("flags"):
                    return set(line.partition(":")[2].split())
    except OSError:
        pass
    return set()


def pin() -> str:
    """Set the pins if numpy is not loaded yet; returns (and remembers) what was done."""
    global _state
    if "numba" not in sys.modules:  # its math functions the C library's, as in every kernel
        os.environ.setdefault("NUMBA_DISABLE_INTEL_SVML", "1")
    if os.environ.get("DROPSIM_NO_NUMERICS_PIN"):
        _state = "off (DROPSIM_NO_NUMERICS_PIN)"
    elif platform.machine() not in ("x86_64", "AMD64") or not sys.platform.startswith("linux"):
        _state = f"none ({platform.machine()} {sys.platform})"
    elif "numpy" in sys.modules:
        _state = "none (numpy was imported before dropsim)"
    else:
        os.environ.setdefault("NPY_DISABLE_CPU_FEATURES", NPY_DISABLED)
        if {"avx2", "fma"} <= _cpu_flags():
            os.environ.setdefault("OPENBLAS_CORETYPE", OPENBLAS_CORETYPE)
        _state = "set"
    return _state


def pin_state() -> str:
    """What is in effect in this process: ``OPENBLAS_CORETYPE=... NPY_DISABLE_CPU_FEATURES=...``
    as numpy found them, or why nothing is pinned."""
    if _state != "set":
        return _state
    blas = os.environ.get("OPENBLAS_CORETYPE", "auto")
    npy = os.environ.get("NPY_DISABLE_CPU_FEATURES", "")
    return f"OPENBLAS_CORETYPE={blas} NPY_DISABLE_CPU_FEATURES={npy}"


# -- what the drops' arithmetic depends on that versions do not say ----------------------------

#: Arguments on which glibc 2.36's x86-64 FMA and non-FMA variants of each function differ
#: in the last bit (found among 100,000 uniform draws, the variants chosen with
#: GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA): the libm functions a drop calls.
_LIBM_PROBES: tuple[tuple[str, tuple[str, ...]], ...] = (  # float.hex
    ("sin", ("-0x1.b8ee61dbb07f6p2", "-0x1.209bc38cac096p1", "-0x1.a3e1520f7eeb8p2")),
    ("cos", ("0x1.bc4113e8cfd18p2", "-0x1.4385ebec0a7f0p0", "0x1.38f41d4add350p2")),
    ("exp", ("-0x1.c77cf8dac9ebep2", "-0x1.36b6d8a14d9f0p1", "-0x1.17630fa5b6244p2")),
    ("log", ("-0x1.9a7def6791136p2", "-0x1.ed7074a0e08ccp2", "-0x1.25f468d60bd10p1")),
    ("pow", ("0x1.7878c2beef688p2", "-0x1.ff6f6920115f0p0", "-0x1.6dc99e10490b0p-1")),
    ("atan2", ("-0x1.824db1c039200p0", "0x1.71990f05f5cc4p2", "-0x1.20c444e4ab280p-2")),
    ("expm1", ("0x1.8ef92239f9940p-2", "0x1.d58643b014ae4p2", "0x1.c09a28909f020p0")),
    ("asin", ("-0x1.b5516266a59f8p0", "0x1.7ccff60292158p0", "-0x1.bcc4dfdeaa9ddp2")),
)


def _probe(name: str, x: float) -> float:
    import math

    if name == "log":
        return math.log(abs(x) + 1e-3)
    if name == "pow":
        return math.pow(abs(x) + 0.1, 1.7)
    if name == "atan2":
        return math.atan2(x, 1.3)
    if name == "asin":
        return math.asin(x / 10.0)
    f: Any = getattr(math, name)
    return float(f(x))


def libm() -> str:
    """The C library and a fingerprint of its math functions in this process, e.g.
    ``glibc 2.36, fingerprint 0123456789ab``.

    The fingerprint is a digest of sin, cos, exp, log, pow, atan2, expm1 and asin (through
    :mod:`math`, which calls the C library as the compiled kernels do) on arguments where
    glibc's variants for CPUs with and without FMA differ: two tables with the same
    fingerprint were computed by libm code that agrees there
    (docs/reference/reproducible-environment.md).
    """
    import hashlib

    values = " ".join(_probe(name, float.fromhex(x)).hex() for name, xs in _LIBM_PROBES for x in xs)
    digest = hashlib.sha256(values.encode()).hexdigest()[:12]
    lib, version = platform.libc_ver()
    return f"{lib or 'unknown C library'} {version}".strip() + f", fingerprint {digest}"


def numba_target() -> str:
    """The CPU numba compiles the kernels for and how, e.g. ``znver3, fastmath off, SVML
    off`` (the kernels never ask for fast-math; SVML would be used in vectorised loops of
    math functions if Intel's library were installed)."""
    import llvmlite.binding
    import numba

    config: Any = numba.config  # its settings are set at import, not declared
    cpu = config.CPU_NAME or llvmlite.binding.get_host_cpu_name()
    svml = "on" if config.USING_SVML else "off"
    return f"{cpu}, fastmath off, SVML {svml}"
