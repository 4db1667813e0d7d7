"""dropsim/_fixed_order.py: the fixed-order replacements of BLAS, LAPACK and numpy's
dispatched functions that a drop and its set-up use.

The references are numpy's and scipy's own routines (they compute the same mathematical
quantities in another order); the tolerances are a few units of round-off of the quantity,
scaled by its size. Where the replacement promises numpy's order (the pairwise sum), it is
compared bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from dropsim import _fixed_order as fo

RNG = np.random.default_rng(20260101)
EPS = np.finfo(float).eps


@pytest.mark.parametrize("n", [*range(0, 300), 511, 1024, 4097, 10_000])
def test_pairwise_sum_is_numpys_sum_bit_for_bit(n: int) -> None:
    x = RNG.standard_normal(n) * 10.0 ** RNG.uniform(-6, 6, n)
    assert fo.pairwise_sum(x) == float(np.sum(x))
    if n:
        assert fo.mean(x) == float(np.mean(x))


def test_products_solve_and_inverse_agree_with_blas_and_lapack_to_round_off() -> None:
    for n in (1, 2, 3, 6, 12, 40):
        a = RNG.standard_normal((n, n)) + n * np.eye(n)  # well conditioned
        b = RNG.standard_normal((n, 3))
        x = RNG.standard_normal(n)
        scale = np.abs(a).sum() * np.abs(b).sum()
        assert np.max(np.abs(fo.matmul(a, b) - a @ b)) <= 4 * n * EPS * scale
        assert np.max(np.abs(fo.matvec(a, x) - a @ x)) <= 4 * n * EPS * np.abs(a).sum() * 10
        assert fo.dot(x.tolist(), x.tolist()) == pytest.approx(float(x @ x), rel=4 * n * EPS)
        cond = np.linalg.cond(a)
        ref = np.linalg.solve(a, b)
        assert np.max(np.abs(fo.solve(a, b) - ref)) <= 10 * n * cond * EPS * np.abs(ref).max()
        assert fo.solve(a, b[:, 0]).shape == (n,)
        inv = fo.inv(a)
        assert np.max(np.abs(fo.matmul(inv, a) - np.eye(n))) <= 10 * n * cond * EPS


def test_solve_refuses_a_singular_matrix() -> None:
    with pytest.raises(ValueError, match="singular"):
        fo.solve(np.array([[1.0, 2.0], [2.0, 4.0]]), np.ones(2))


@pytest.mark.parametrize("scale", [0.3, 1.0, 4.0, 20.0])
def test_expm_of_a_symmetric_matrix_is_its_eigen_exponential(scale: float) -> None:
    """exp(A) = V exp(L) V^T for A = V L V^T symmetric, where the exponential is well
    conditioned; relative to the largest entry, within 100 round-offs times the norm (an
    eigenvalue's own round-off is amplified by itself in exp; scipy's Pade is off by up to
    300 round-offs on such draws at scale 1)."""
    for _ in range(20):
        b = RNG.standard_normal((5, 5)) * scale
        a = 0.5 * (b + b.T)
        w, v = np.linalg.eigh(a)
        exact = (v * np.exp(w)) @ v.T
        tol = 100 * EPS * max(1.0, float(np.abs(w).max())) * np.abs(exact).max()
        assert np.max(np.abs(fo.expm(a) - exact)) <= tol


@pytest.mark.parametrize("scale", [0.0, 1e-3, 0.3])
def test_expm_agrees_with_scipys_pade_on_small_matrices(scale: float) -> None:
    for _ in range(20):
        a = RNG.standard_normal((5, 5)) * scale
        ref = scipy.linalg.expm(a)
        assert np.max(np.abs(fo.expm(a) - ref)) <= 20 * EPS * np.abs(ref).max()


def test_expm_of_a_rotation_generator_is_the_rotation() -> None:
    """exp([[0, -t], [t, 0]]) = [[cos t, -sin t], [sin t, cos t]] (a known closed form)."""
    t = 2.5
    got = fo.expm(np.array([[0.0, -t], [t, 0.0]]))
    want = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    assert np.max(np.abs(got - want)) <= 16 * EPS


def test_stability_and_spectral_abscissa_agree_with_eigenvalues() -> None:
    for n in (1, 2, 3, 4, 5):
        for _ in range(30):
            a = RNG.standard_normal((n, n)) * RNG.uniform(0.1, 10.0)
            worst = float(np.max(np.linalg.eigvals(a).real))
            sigma = float(RNG.uniform(-5.0, 5.0))
            if abs(worst - sigma) > 1e-8 * max(1.0, abs(worst)):
                assert fo.eigenvalues_left_of(a, sigma) == (worst < sigma)
            assert fo.spectral_abscissa(a) == pytest.approx(worst, abs=1e-9 * max(1.0, abs(worst)))


def test_elementwise_is_the_c_librarys_function_per_element() -> None:
    x = RNG.uniform(-10.0, 10.0, (3, 4))
    got = fo.elementwise(math.sin, x)
    assert got.shape == (3, 4)
    assert got.tolist() == [[math.sin(v) for v in row] for row in x.tolist()]
    assert fo.elementwise(math.atan2, x, x + 1.0)[1, 2] == math.atan2(x[1, 2], x[1, 2] + 1.0)
