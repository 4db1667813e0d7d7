"""The CPU kernels pinned by ``import dropsim`` (dropsim/_numerics.py): OpenBLAS's core type
and numpy's AVX-512 dispatch, set before numpy is loaded so that a machine with AVX-512 or
another OpenBLAS core type flies the same drops, and recorded in every impacts table."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from dropsim import _numerics
from dropsim.io.results import read_impacts

ROOT = Path(__file__).resolve().parents[1]
X86_LINUX = sys.platform.startswith("linux") and os.uname().machine == "x86_64"


def _child(code: str, **env: str) -> str:
    clean = {k: v for k, v in os.environ.items()}
    for key in ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES", "DROPSIM_NO_NUMERICS_PIN"):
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
def test_import_dropsim_pins_the_kernels_before_numpy_loads() -> None:
    state, blas, npy = (s.strip() for s in _child("import dropsim\n" + SHOW).split("|"))
    assert npy == _numerics.NPY_DISABLED
    if {"avx2", "fma"} <= _numerics._cpu_flags():
        assert blas == "Haswell"
        assert state == f"OPENBLAS_CORETYPE=Haswell NPY_DISABLE_CPU_FEATURES={npy}"
    else:  # pragma: no cover - a CPU without AVX2 keeps OpenBLAS's own choice
        assert blas == "None"


@pytest.mark.skipif(not X86_LINUX, reason="the pin is for x86-64 Linux")
def test_a_users_own_setting_wins_and_too_late_or_off_is_said() -> None:
    state, blas, _ = (s.strip() for s in _child(SHOW, OPENBLAS_CORETYPE="Prescott").split("|"))
    assert blas == "Prescott" and state.startswith("OPENBLAS_CORETYPE=Prescott")
    late = _child(
        "import numpy\nimport dropsim\nfrom dropsim import _numerics\nprint(_numerics.pin_state())"
    )
    assert late == "none (numpy was imported before dropsim)"
    off = _child(SHOW, DROPSIM_NO_NUMERICS_PIN="1")
    assert off.startswith("off (DROPSIM_NO_NUMERICS_PIN)") and "| None |" in off


def test_the_committed_campaign_says_which_kernels_made_it() -> None:
    _, meta = read_impacts(ROOT / "results" / "slegers2011_montecarlo" / "impacts.parquet")
    assert meta.numerics_pin.startswith("OPENBLAS_CORETYPE=Haswell NPY_DISABLE_CPU_FEATURES=")
