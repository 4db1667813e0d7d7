"""dropsim/_numerics.py: the numerics pin of ``import dropsim`` (numpy's AVX-512 dispatch off,
OpenBLAS's core type, set before numpy loads) and the records every impacts table carries of
what its arithmetic depended on (``numerics_pin``, ``libm``, ``numba_target``).

The pin is a second line of defence only: a drop's arithmetic goes through neither numpy's
dispatched functions nor OpenBLAS (tests/test_determinism.py flies the same drops with the pin
off and other dispatch), so no test here or elsewhere depends on it being in effect. These
tests leave ``OPENBLAS_CORETYPE`` and ``OPENBLAS_L2_SIZE`` as the machine has them: some
machines need them preset for their OpenBLAS to load.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from dropsim import _numerics
from dropsim.io.impacts_table import read_impacts

ROOT = Path(__file__).resolve().parents[1]
X86_LINUX = sys.platform.startswith("linux") and os.uname().machine == "x86_64"


def _child(code: str, **env: str) -> str:
    clean = {k: v for k, v in os.environ.items()}
    for key in ("NPY_DISABLE_CPU_FEATURES", "DROPSIM_NO_NUMERICS_PIN", "GLIBC_TUNABLES"):
        clean.pop(key, None)
    clean.update(env)
    done = subprocess.run(
        [sys.executable, "-c", code], env=clean, capture_output=True, text=True, check=True
    )
    return done.stdout.strip()


SHOW = (
    "import os\nfrom dropsim import _numerics\nimport numpy\n"
    "print(_numerics.pin_state(), '|', os.environ.get('OPENBLAS_CORETYPE'), '|', "
    "os.environ.get('NPY_DISABLE_CPU_FEATURES'))"
)


@pytest.mark.skipif(not X86_LINUX, reason="the pin is for x86-64 Linux")
def test_import_dropsim_sets_the_pin_before_numpy_loads_and_keeps_a_preset_core_type() -> None:
    state, blas, npy = (s.strip() for s in _child("import dropsim\n" + SHOW).split("|"))
    assert npy == _numerics.NPY_DISABLED
    preset = os.environ.get("OPENBLAS_CORETYPE")
    if preset is not None:  # the machine's own setting is kept
        assert blas == preset
    elif {"avx2", "fma"} <= _numerics._cpu_flags():
        assert blas == _numerics.OPENBLAS_CORETYPE
    else:  # pragma: no cover - a CPU without AVX2 keeps OpenBLAS's own choice
        assert blas == "None"
    assert state == f"OPENBLAS_CORETYPE={blas if blas != 'None' else 'auto'} " + (
        f"NPY_DISABLE_CPU_FEATURES={npy}"
    )


@pytest.mark.skipif(not X86_LINUX, reason="the pin is for x86-64 Linux")
def test_a_users_own_setting_wins_and_too_late_or_off_is_said() -> None:
    mine = "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"
    state, _, npy = (s.strip() for s in _child(SHOW, NPY_DISABLE_CPU_FEATURES=mine).split("|"))
    assert npy == mine and state.endswith(f"NPY_DISABLE_CPU_FEATURES={mine}")
    late = _child(
        "import numpy\nimport dropsim\nfrom dropsim import _numerics\nprint(_numerics.pin_state())"
    )
    assert late == "none (numpy was imported before dropsim)"
    off = _child(SHOW, DROPSIM_NO_NUMERICS_PIN="1")
    assert off.startswith("off (DROPSIM_NO_NUMERICS_PIN)") and off.endswith("| None")


def test_the_committed_campaign_says_what_its_arithmetic_depended_on() -> None:
    _, meta = read_impacts(ROOT / "results" / "slegers2011_montecarlo" / "impacts.parquet")
    assert meta.numerics_pin  # what the pin did, or why it did nothing
    assert "fingerprint " in meta.libm
    assert "fastmath off" in meta.numba_target


@pytest.mark.skipif(
    not (X86_LINUX and {"avx2", "fma"} <= _numerics._cpu_flags()),
    reason="glibc's FMA variants need an x86-64 CPU with FMA",
)
def test_the_libm_fingerprint_tells_glibcs_fma_and_non_fma_variants_apart() -> None:
    """glibc picks its math functions' variant by CPU; GLIBC_TUNABLES masks FMA and AVX2 as a
    CPU without them would, and the fingerprint recorded in a table must change with it
    (docs/reference/reproducible-environment.md#the-same-arithmetic-in-every-process)."""
    code = "from dropsim import _numerics\nprint(_numerics.libm())"
    here = _child(code)
    without_fma = _child(code, GLIBC_TUNABLES="glibc.cpu.hwcaps=-AVX2,-FMA")
    if not here.startswith("glibc"):
        pytest.skip(f"not glibc: {here}")
    assert here == _numerics.libm()
    assert without_fma != here
