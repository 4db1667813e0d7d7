"""Angle wrapping: the scalar fast path and the array path agree bit for bit."""

from __future__ import annotations

import math

import numpy as np

from dropsim.frames import wrap_angle


def test_scalar_and_array_wrapping_agree_bit_for_bit() -> None:
    """The guidance wraps Python floats through ``%``, arrays through ``np.mod``; both are the
    floored modulo, so every result (signed zeros and NaN included) must be identical, and
    in [-pi, pi]. (Not quite the documented (-pi, pi]: an angle one ulp above pi rounds to
    exactly -pi, on both paths alike.)"""
    rng = np.random.default_rng(5)
    edges = [
        0.0,
        -0.0,
        math.pi,
        -math.pi,
        2 * math.pi,
        -2 * math.pi,
        3 * math.pi,
        1e-300,
        -1e-300,
        1e6,
        -1e6,
        math.nextafter(math.pi, 4.0),
        math.nextafter(-math.pi, -4.0),
    ]
    angles = np.concatenate([edges, rng.uniform(-50.0, 50.0, 100_000)])
    as_array = wrap_angle(angles)
    assert isinstance(as_array, np.ndarray)
    as_scalars = np.array([wrap_angle(float(a)) for a in angles])
    assert np.array_equal(as_scalars.view(np.int64), as_array.view(np.int64))
    assert np.all((as_array >= -math.pi) & (as_array <= math.pi))
    assert wrap_angle(math.nextafter(math.pi, 4.0)) == -math.pi  # the rounding edge above
    assert math.isnan(wrap_angle(math.nan))
    assert isinstance(wrap_angle(1.0), float)
