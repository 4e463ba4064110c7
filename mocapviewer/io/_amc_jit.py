"""Compiled AMC body parser (numba), used by ``io/amc.py`` for regular files.

Why hand-written: numpy has no parser for this line format (``np.fromstring`` alone costs
20 ms on a 2.6 MB file and needs several structure-checking passes around it); the kernel
checks the structure and converts the numbers in one pass over the bytes.

Number parsing is exact: a decimal with at most 19 significant digits and |exponent| <= 22
whose mantissa fits in 2^53 is converted with one correctly rounded multiplication or
division of two exactly representable doubles (Clinger's fast path), which is what strtod
returns; anything else makes the kernel give up, and the caller falls back to Python's float().
"""
from __future__ import annotations

import numpy as np

from ..core._jit import AVAILABLE, njit  # noqa: F401 (AVAILABLE: for the caller)

P10 = np.array([10.0 ** k for k in range(23)])


@njit
def _parse_number(buf, pos, end, p10):
    """Parse one decimal at buf[pos]; returns (value, new_pos, ok)."""
    n = end
    neg = False
    if pos < n and (buf[pos] == 45 or buf[pos] == 43):  # - +
        neg = buf[pos] == 45
        pos += 1
    m = 0
    nd = 0
    sig = 0
    scale = 0
    any_digit = False
    while pos < n and 48 <= buf[pos] <= 57:
        d = buf[pos] - 48
        if sig > 0 or d != 0:
            sig += 1
        if sig > 18:
            return 0.0, pos, False
        m = m * 10 + d
        any_digit = True
        pos += 1
        nd += 1
    if pos < n and buf[pos] == 46:  # .
        pos += 1
        while pos < n and 48 <= buf[pos] <= 57:
            d = buf[pos] - 48
            if sig > 0 or d != 0:
                sig += 1
            if sig > 18:
                return 0.0, pos, False
            m = m * 10 + d
            scale -= 1
            any_digit = True
            pos += 1
    if not any_digit:
        return 0.0, pos, False
    if pos < n and (buf[pos] == 101 or buf[pos] == 69):  # e E
        pos += 1
        eneg = False
        if pos < n and (buf[pos] == 45 or buf[pos] == 43):
            eneg = buf[pos] == 45
            pos += 1
        e = 0
        ed = 0
        while pos < n and 48 <= buf[pos] <= 57:
            e = e * 10 + (buf[pos] - 48)
            ed += 1
            pos += 1
            if ed > 4:
                return 0.0, pos, False
        if ed == 0:
            return 0.0, pos, False
        scale += -e if eneg else e
    if m >= 9007199254740992:  # 2^53
        return 0.0, pos, False
    v = float(m)
    if m == 0:
        v = 0.0
    elif scale >= 0:
        if scale > 22:
            return 0.0, pos, False
        v = v * p10[scale]
    else:
        if -scale > 22:
            return 0.0, pos, False
        v = v / p10[-scale]
    if neg:
        v = -v
    return v, pos, True


@njit
def parse_regular(buf, start, names, name_start, counts, col_of, n_channels, max_frames, p10):
    """Parse a regular AMC body: every frame is a frame-number line followed by the bone
    lines ``names[k]`` in the same order, each with ``counts[k]`` numbers.

    The m-th number of a frame (in file order) goes straight to channel ``col_of[m]`` of the
    output.  Returns (channels (max_frames, n_channels), n_frames, ok); ``ok`` is False at the
    first deviation (the caller then uses the exact line-by-line reader, which names the
    problem)."""
    n = buf.shape[0]
    k = counts.shape[0]
    out = np.zeros((max_frames, n_channels))
    pos = start
    f = 0
    while True:
        # skip blank trailing lines at the very end only
        q = pos
        while q < n and (buf[q] == 32 or buf[q] == 9 or buf[q] == 13 or buf[q] == 10):
            q += 1
        if q >= n:
            break
        if f >= max_frames:
            return out, f, False
        # frame number line
        num = 0
        nd = 0
        while pos < n and 48 <= buf[pos] <= 57:
            num = num * 10 + (buf[pos] - 48)
            nd += 1
            pos += 1
        if nd == 0 or nd > 9 or num != f + 1:
            return out, f, False
        while pos < n and (buf[pos] == 32 or buf[pos] == 9 or buf[pos] == 13):
            pos += 1
        if pos >= n or buf[pos] != 10:
            return out, f, False
        pos += 1
        col = 0
        for b in range(k):
            s = name_start[b]
            e = name_start[b + 1]
            L = e - s
            if pos + L >= n:
                return out, f, False
            for c in range(L):
                if buf[pos + c] != names[s + c]:
                    return out, f, False
            pos += L
            for c in range(counts[b]):
                # at least one blank before each number
                if pos >= n or not (buf[pos] == 32 or buf[pos] == 9):
                    return out, f, False
                while pos < n and (buf[pos] == 32 or buf[pos] == 9):
                    pos += 1
                v, pos, ok = _parse_number(buf, pos, n, p10)
                if not ok:
                    return out, f, False
                out[f, col_of[col]] = v
                col += 1
            while pos < n and (buf[pos] == 32 or buf[pos] == 9 or buf[pos] == 13):
                pos += 1
            if pos < n:
                if buf[pos] != 10:
                    return out, f, False
                pos += 1
            elif b != k - 1:
                return out, f, False
        f += 1
    return out, f, True
