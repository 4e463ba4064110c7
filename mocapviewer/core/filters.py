"""Filters along the frames (axis 0) in numpy, equal to scipy.ndimage's 1-D filters in
"nearest" mode to the last bit: ``uniform_filter1d``, ``gaussian_filter1d``,
``maximum_filter1d``, ``minimum_filter1d``.

Why written out: importing scipy.ndimage costs about 0.4 s of CPU (scipy's array-API layer
loads every numpy submodule), twice ``import numpy`` and far more than a whole foot-plant
detection, which every ``mocapviewer footplants`` and every load in the viewer runs.  Each
function does ndimage's arithmetic in ndimage's order (a running sum; the symmetric
correlation, outer taps first), vectorised over the columns; tests/test_filters.py checks
them bit for bit against scipy.
"""
from __future__ import annotations

import numpy as np


def _nearest(x: np.ndarray, before: int, after: int) -> np.ndarray:
    """``x`` (float64) extended along axis 0 by repeating its first and last rows."""
    x = np.asarray(x, dtype=np.float64)
    return np.concatenate([np.repeat(x[:1], before, axis=0), x, np.repeat(x[-1:], after, axis=0)])


def uniform_filter1d(x, size: int) -> np.ndarray:
    """The mean over ``size`` frames centred on each frame (ndimage's running sum)."""
    x = np.asarray(x, dtype=np.float64)
    s1 = size // 2
    p = _nearest(x, s1, size - s1 - 1)
    steps = np.empty_like(x)
    first = np.zeros(x.shape[1:])
    for k in range(size):  # the first window, summed left to right
        first = first + p[k]
    steps[0] = first
    steps[1:] = p[size:size + len(x) - 1] - p[:len(x) - 1]
    return np.cumsum(steps, axis=0) / size


def gaussian_weights(sigma: float, truncate: float = 4.0) -> np.ndarray:
    """ndimage's normalised Gaussian taps, radius ``int(truncate * sigma + 0.5)``."""
    radius = int(truncate * float(sigma) + 0.5)
    t = np.arange(-radius, radius + 1)
    phi = np.exp(-0.5 / (sigma * sigma) * t ** 2)
    return phi / phi.sum()


def gaussian_filter1d(x, sigma: float, truncate: float = 4.0) -> np.ndarray:
    """Gaussian smoothing along the frames (ndimage's symmetric correlation)."""
    x = np.asarray(x, dtype=np.float64)
    w = gaussian_weights(sigma, truncate)
    r = len(w) // 2
    p = _nearest(x, r, r)
    n = len(x)
    out = x * w[r]
    for j in range(-r, 0):  # outer taps first, as ndimage adds them
        out += (p[r + j:r + j + n] + p[r - j:r - j + n]) * w[r + j]
    return out


def _extreme(x, size: int, reduce) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    if size <= 1:
        return x.copy()
    s1 = size // 2
    p = _nearest(x, s1, size - s1 - 1)
    return reduce(np.lib.stride_tricks.sliding_window_view(p, size, axis=0), axis=-1)


def maximum_filter1d(x, size: int) -> np.ndarray:
    """The largest value over ``size`` frames centred on each frame."""
    return _extreme(x, size, np.max)


def minimum_filter1d(x, size: int) -> np.ndarray:
    """The smallest value over ``size`` frames centred on each frame."""
    return _extreme(x, size, np.min)
