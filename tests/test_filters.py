"""core/filters.py against scipy.ndimage ("nearest" mode): the same values to the last bit."""
from __future__ import annotations

import numpy as np
import pytest

from mocapviewer.core import filters


@pytest.mark.parametrize("shape", [(1,), (2,), (7,), (316,), (316, 3), (40, 2), (5, 4)])
def test_uniform_gaussian_max_min_equal_ndimage_bit_for_bit(shape):
    from scipy import ndimage
    rng = np.random.default_rng(len(shape) * 100 + shape[0])
    x = rng.normal(size=shape) * 37.0 + rng.integers(0, 2, size=shape)  # values and plateaus
    for size in (1, 2, 3, 4, 9, 10, 31, 64, 400):
        np.testing.assert_array_equal(filters.uniform_filter1d(x, size),
                                      ndimage.uniform_filter1d(x, size, axis=0, mode="nearest"))
        np.testing.assert_array_equal(filters.maximum_filter1d(x, size),
                                      ndimage.maximum_filter1d(x, size, axis=0, mode="nearest"))
        np.testing.assert_array_equal(filters.minimum_filter1d(x, size),
                                      ndimage.minimum_filter1d(x, size, axis=0, mode="nearest"))
    for sigma in (0.3, 1.0, 1.5, 2.4, 3.6, 7.0, 25.0):
        np.testing.assert_array_equal(filters.gaussian_filter1d(x, sigma),
                                      ndimage.gaussian_filter1d(x, sigma, axis=0, mode="nearest"))


def test_a_mask_as_floats():
    from scipy import ndimage
    m = np.zeros(200)
    m[[3, 4, 5, 50, 51, 120, 121, 122, 123]] = 1.0
    for size in (5, 8, 13):
        np.testing.assert_array_equal(filters.uniform_filter1d(m, size),
                                      ndimage.uniform_filter1d(m, size, mode="nearest"))
