"""The same drops, bit for bit, whatever numpy's and OpenBLAS's dispatch and the process.

A drop, and the set-up its campaign computes (trims, MPC gains, gust filters, the IDVD's
basis), runs in fixed-order code (dropsim/_fixed_order.py, the compiled kernels), never
through BLAS, LAPACK or numpy's SIMD-dispatched array functions; so the numerics pin of
``import dropsim`` (dropsim/_numerics.py) is not what keeps two runs equal
(docs/reference/reproducible-environment.md). Here the same drops of the gusty, the
adaptive and the site scenarios are flown in separate processes that differ in everything
that chooses kernels and ordering, and their tables must be equal with ``check_exact``:

* dropsim imported first, in the machine's own environment (the pin as it applies there),
  as ``dropsim run`` flies them: the reference;
* numpy imported before dropsim, with the pin off (``DROPSIM_NO_NUMERICS_PIN=1``, as in
  every variant below);
* numpy's AVX-512 dispatch off, and its AVX2 dispatch off too
  (``NPY_DISABLE_CPU_FEATURES``);
* 1 and 4 OpenBLAS threads;
* a process in which any call into BLAS or LAPACK kills the process (tests/blas_trap.py):
  the proof that loading the scenario, its set-up and its drops use neither;
* two loky workers, and a local dask cluster.

``OPENBLAS_CORETYPE`` and ``OPENBLAS_L2_SIZE`` are left as the machine has them (some
machines need them set for their OpenBLAS to load at all). The test prints the CPU
features it ran under: on a CPU without AVX-512 the first ``NPY_DISABLE_CPU_FEATURES``
variant changes nothing, and a machine with AVX-512 covers that case.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from dropsim.io.impacts_table import read_impacts

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
CHILD = HERE / "determinism_child.py"
SCENARIOS = ("slegers2011_montecarlo_gusts", "slegers2011_montecarlo_adaptive", "example_site")
N_DROPS = 3
X86_LINUX = sys.platform.startswith("linux") and os.uname().machine == "x86_64"

pytestmark = [pytest.mark.determinism, pytest.mark.slow]

#: name -> (environment added, ORDER, JOBS, BACKEND, trap)
VARIANTS: dict[str, tuple[dict[str, str], str, int, str, bool]] = {
    "numpy imported first": ({}, "numpy", 1, "loky", False),
    "numpy's AVX-512 off": (
        {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR"},
        "numpy",
        1,
        "loky",
        False,
    ),
    "numpy's AVX2 and AVX-512 off": (
        {"NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"},
        "numpy",
        1,
        "loky",
        False,
    ),
    "1 BLAS thread": ({"OPENBLAS_NUM_THREADS": "1"}, "dropsim", 1, "loky", False),
    "4 BLAS threads": ({"OPENBLAS_NUM_THREADS": "4"}, "dropsim", 1, "loky", False),
    "BLAS and LAPACK trapped": ({}, "numpy", 1, "loky", True),
    "--jobs 2": ({}, "dropsim", 2, "loky", False),
    "dask": ({}, "dropsim", 2, "dask", False),
}


def _environment(extra: dict[str, str]) -> dict[str, str]:
    """This process's environment without dropsim's pin and numpy's dispatch settings (the
    machine's own OpenBLAS settings kept), plus ``extra``."""
    env = {k: v for k, v in os.environ.items() if k != "NPY_DISABLE_CPU_FEATURES"}
    env["DROPSIM_NO_NUMERICS_PIN"] = "1"
    env.update(extra)
    return env


def _run(cmd: list[str], env: dict[str, str], what: str) -> None:
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=ROOT, timeout=600)
    if done.returncode != 0:
        tail = (done.stdout + done.stderr)[-3000:]
        pytest.fail(f"{what}: exit {done.returncode}\n{tail}")


def _cpu_line() -> str:
    flags: set[str] = set()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("flags"):
                flags = set(line.partition(":")[2].split())
                break
    except OSError:
        pass
    wanted = ("sse4_2", "avx", "avx2", "fma", "avx512f", "avx512dq", "avx512vl")
    present = " ".join(f for f in wanted if f in flags) or "unknown"
    avx512 = "with" if "avx512f" in flags else "without"
    return (
        f"determinism: CPU {os.uname().machine} {avx512} AVX-512, features: {present}; "
        f"OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', '(unset)')}"
    )


@pytest.mark.skipif(not X86_LINUX, reason="the BLAS trap and the dispatch names are x86-64 Linux")
def test_the_same_drops_in_every_process_and_dispatch(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with capsys.disabled():
        print(f"\n{_cpu_line()}")
    reference = tmp_path / "reference"  # dropsim imported first, the machine's environment
    env = {k: v for k, v in os.environ.items() if k != "NPY_DISABLE_CPU_FEATURES"}
    _run([sys.executable, str(CHILD), str(reference), str(N_DROPS), "dropsim", "1", "loky"],
         env, "dropsim imported first")  # fmt: skip
    expected = {name: read_impacts(reference / name / "impacts.parquet")[0] for name in SCENARIOS}
    for name, df in expected.items():
        assert len(df) == N_DROPS and (df["status"] == "landed").all(), name
    for label, (extra, order, jobs, backend, trap) in VARIANTS.items():
        out = tmp_path / label.replace(" ", "_").replace("'", "")
        cmd = [sys.executable, str(CHILD), str(out), str(N_DROPS), order, str(jobs), backend]
        _run(cmd + (["--trap"] if trap else []), _environment(extra), label)
        for name in SCENARIOS:
            got, _ = read_impacts(out / name / "impacts.parquet")
            try:
                pd.testing.assert_frame_equal(got, expected[name], check_exact=True)
            except AssertionError as exc:
                raise AssertionError(
                    f"{label}, {name}: differs from the reference\n{exc}"
                ) from None


@pytest.mark.skipif(not X86_LINUX, reason="the BLAS trap is for x86-64 Linux")
def test_the_trap_stops_a_process_that_calls_blas() -> None:
    """The trap can fail: a matrix product after it kills the process (SIGILL)."""
    code = (
        f"import sys; sys.path.insert(0, {str(HERE)!r})\n"
        "import numpy as np, scipy.linalg, blas_trap\n"
        "a = np.ones((3, 3))\n"
        "assert blas_trap.install() > 1000\n"
        "print(np.sin(a).sum() + a.sum(), flush=True)\n"  # numpy without BLAS: allowed
        "a @ a\n"
        "print('not trapped')\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == -4, (done.returncode, done.stdout, done.stderr[-500:])
    assert done.stdout.strip() != "" and "not trapped" not in done.stdout
