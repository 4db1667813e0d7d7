"""The compiled twin of CPython's ``math.hypot`` (dropsim.gnc.guidance.twins.pymath): the
same bits as ``math.hypot`` over random arguments of every magnitude, subnormals and the
special values, compiled and interpreted (``NUMBA_DISABLE_JIT=1``)."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np

from dropsim.gnc.guidance.twins.pymath import py_hypot

_SPECIAL = [
    (0.0, 0.0),
    (-0.0, 3.0),
    (3.0, 4.0),
    (math.inf, math.nan),
    (math.nan, -math.inf),
    (math.nan, 1.0),
    (5e-324, 5e-324),
    (1.7e308, 1.7e308),
    (2.2250738585072014e-308, 1e-310),
]


def _pairs(n: int, seed: int) -> list[tuple[float, float]]:
    rng = np.random.default_rng(seed)
    pairs: list[tuple[float, float]] = list(_SPECIAL)
    for scale in (1e-310, 1e-200, 1e-5, 1.0, 7.0, 1e3, 1e150, 1e300):
        xs = rng.standard_normal(n) * scale
        ys = xs * rng.choice([1e-20, 1e-3, 1.0, 10.0], n) * rng.standard_normal(n)
        pairs += list(zip(xs.tolist(), ys.tolist(), strict=True))
    return pairs


def _same(a: float, b: float) -> bool:
    return (a == b and math.copysign(1.0, a) == math.copysign(1.0, b)) or (
        math.isnan(a) and math.isnan(b)
    )


def test_py_hypot_is_cpythons_hypot_to_the_last_bit() -> None:
    """The C library's hypot, which numba calls for math.hypot, differs from CPython's in the
    last bit for about 0.6 % of random pairs (measured); the twin differs for none."""
    pairs = _pairs(25_000, 1)
    assert all(_same(py_hypot(x, y), math.hypot(x, y)) for x, y in pairs)


_INTERPRETED = """
import math
from dropsim.gnc.guidance.twins.pymath import py_hypot
from tests_pairs import pairs
bad = [p for p in pairs if not (py_hypot(*p) == math.hypot(*p) or math.isnan(math.hypot(*p)))]
print(len(pairs), len(bad))
"""


def test_py_hypot_interpreted_is_the_same(tmp_path) -> None:
    """Run by the interpreter (NUMBA_DISABLE_JIT=1), the twin's source (with an exactly
    rounded fma from fractions) gives math.hypot's bits too."""
    (tmp_path / "tests_pairs.py").write_text(
        f"pairs = {_pairs(2_000, 2)!r}\n".replace("nan", "float('nan')").replace(
            "inf", "float('inf')"
        )
    )
    (tmp_path / "run.py").write_text(_INTERPRETED)
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), *sys.path])
    done = subprocess.run(
        [sys.executable, str(tmp_path / "run.py")], env=env, capture_output=True, text=True,
        check=True,
    )  # fmt: skip
    n, bad = map(int, done.stdout.split())
    assert n == len(_pairs(2_000, 2))
    assert bad == 0


def test_py_remainder_is_cpythons_remainder() -> None:
    """The compiled ``math.remainder`` (the sensors' heading wrap in the compiled drop):
    equal to CPython's for random finite angles by 2 pi, the half-way ties included."""
    from dropsim.gnc.guidance.twins.pymath import py_remainder

    rng = np.random.default_rng(3)
    two_pi = 2.0 * math.pi
    xs = [*(rng.standard_normal(50_000) * 40.0).tolist(), *(k * math.pi for k in range(-9, 10))]
    xs += [-0.0, 0.0, 1e300, -1e-300]
    assert all(_same(py_remainder(x, two_pi), math.remainder(x, two_pi)) for x in xs)
