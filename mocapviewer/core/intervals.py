"""Frame intervals and masks: the one home for converting between them.

An interval is an inclusive 0-based ``[start, end]`` pair of frames (as the thesis' tables
print them); a mask is a 1-D bool array over the frames.  Interval lists are sorted and
non-overlapping when they come from a mask.
"""
from __future__ import annotations

import numpy as np


def runs(mask) -> tuple[np.ndarray, np.ndarray]:
    """Start and end (inclusive) indices of the runs of True in a 1-D bool array."""
    m = np.asarray(mask, dtype=bool)
    d = np.diff(np.concatenate(([0], m.view(np.int8), [0])))
    return np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1


def mask_to_intervals(mask) -> list[list[int]]:
    """Inclusive ``[s, e]`` runs of True in a 1-D mask."""
    m = np.asarray(mask, dtype=bool)
    if m.size == 0:
        return []
    s, e = runs(m)
    return [[int(a), int(b)] for a, b in zip(s, e)]


def clip_intervals(intervals, n: int) -> list[tuple[int, int]]:
    """Intervals cut to frames ``0..n-1``; empty ones dropped (order kept)."""
    out = []
    for iv in intervals or []:
        s, e = max(0, int(iv[0])), min(n - 1, int(iv[1]))
        if e >= s:
            out.append((s, e))
    return out


def intervals_to_mask(intervals, n: int) -> np.ndarray:
    """A length-``n`` mask true on every frame of the (possibly overlapping) intervals."""
    d = np.zeros(n + 1, dtype=np.int64)
    for s, e in clip_intervals(intervals, n):
        d[s] += 1
        d[e + 1] -= 1
    return np.cumsum(d[:-1]) > 0


def _span(*lists) -> int:
    """Frames enough for the masks of every interval list given (its last end + 1)."""
    return max((int(iv[1]) + 1 for ivs in lists for iv in ivs or []), default=0)


def intersect_intervals(a, b) -> list[list[int]]:
    """The frames in both ``a`` and ``b``, as intervals."""
    n = _span(a, b)
    return mask_to_intervals(intervals_to_mask(a, n) & intervals_to_mask(b, n))


def subtract_intervals(a, b) -> list[list[int]]:
    """The frames of ``a`` not in ``b``, as intervals."""
    n = _span(a, b)
    return mask_to_intervals(intervals_to_mask(a, n) & ~intervals_to_mask(b, n))


def map_forward(intervals, source_u, keep_short: bool = False) -> list[list[int]]:
    """Intervals of an input -> intervals of a re-timed output whose frame ``f`` shows input
    frame ``source_u[f]`` (fractional, increasing): the output frames inside each interval;
    ``keep_short``: one no output frame lies inside (a frame or two, slowed down) becomes the
    first output frame after it, rather than nothing."""
    u = np.asarray(source_u, dtype=np.float64)
    out = []
    for s, e in intervals:
        a = int(np.searchsorted(u, s - 1e-9, side="left"))
        b = int(np.searchsorted(u, e + 1e-9, side="right")) - 1
        a, b = max(0, a), min(len(u) - 1, b)
        if b < a and keep_short and a < len(u) and u[a] <= e + 1:
            b = a
        if b >= a:
            out.append([a, b])
    return out


def map_frame(f: int, source_u) -> int:
    """An input frame -> the last frame of the re-timed output (``map_forward``) that shows it
    or one before it (0 when none does)."""
    u = np.asarray(source_u, dtype=np.float64)
    return max(0, int(np.searchsorted(u, f + 1e-9, side="right")) - 1)


def map_back(intervals, source_u, n_input: int) -> list[list[int]]:
    """The inverse of ``map_forward``: output-frame intervals -> the input frames they show
    (rounded outwards, cut to ``0..n_input-1``)."""
    u = np.asarray(source_u, dtype=np.float64)
    out = []
    for s, e in intervals:
        s, e = max(0, int(s)), min(len(u) - 1, int(e))
        if e < s:
            continue
        a = max(0, int(np.floor(u[s] + 1e-9)))
        b = min(n_input - 1, int(np.ceil(u[e] - 1e-9)))
        if b >= a:
            out.append([a, b])
    return out
