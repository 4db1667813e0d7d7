"""The same drop on every x86-64 machine: pin the CPU kernels that numpy and OpenBLAS choose.

A drop is a pure function of (scenario, seed, drop index) on one machine. Across machines
two libraries choose their kernels by the CPU they find, and the kernels round differently:

* OpenBLAS (bundled with numpy and with scipy, built with ``DYNAMIC_ARCH``) picks its dot
  product, matrix-vector and LAPACK kernels by core type (Haswell, SkylakeX, Zen, ...), and
  those sum in different orders. The MPC's gain rows, its matrix exponential and the IDVD's
  basis products go through them; on one machine here, ``OPENBLAS_CORETYPE=Prescott``
  instead of the Haswell kernels it chose moved the impact of the paper campaign's drop 10
  by 5e-12 m, and a closed loop can carry such a difference further (a control step earlier
  or later).
* numpy dispatches some float64 functions (sin, cos, exp, ...) to AVX-512 implementations
  where the CPU has AVX-512, which differ from the C library's in the last bit.

So, on x86-64 Linux, before numpy is first imported, this module sets (unless already set):
``OPENBLAS_CORETYPE=Haswell`` where the CPU has AVX2 and FMA (every x86-64 server since
about 2013-2017), and ``NPY_DISABLE_CPU_FEATURES`` to numpy's AVX-512 dispatch targets
(``X86_V4 AVX512_ICL AVX512_SPR``, numpy 2.4's names; an older numpy warns once that it
does not know them and dispatches as usual). Child processes
(the campaign's workers) inherit them. With them, a machine with AVX-512 flies the same drops
as one without. Elsewhere (another architecture, or numpy already imported before dropsim, as
in a session that imported numpy first) nothing is pinned; :func:`pin_state` says which, and
the impacts table records it (``numerics_pin``). ``DROPSIM_NO_NUMERICS_PIN=1`` turns the pin
off. docs/reference/reproducible-environment.md says what reproduces bit for bit where.
"""

from __future__ import annotations

import os
import platform
import sys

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
