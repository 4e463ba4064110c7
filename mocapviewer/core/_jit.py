"""Compiled kernels (numba) for the two hot loops of loading: AMC number parsing and FK.

Why hand-written: numpy has no parser for this line format (``np.fromstring`` alone costs
20 ms on a 2.6 MB file and needs several structure-checking passes around it), and batched
3x3 products in numpy cost ~1 ms per joint for 3,000 frames.  These kernels do each job in
one pass.  They are optional: if numba cannot be imported or compiled, ``AVAILABLE`` is False
and the callers use their numpy versions (same results; the tests check both).

Number parsing is exact: a decimal with at most 19 significant digits and |exponent| <= 22
whose mantissa fits in 2^53 is converted with one correctly rounded multiplication or
division of two exactly representable doubles (Clinger's fast path), which is what strtod
returns; anything else makes the kernel give up, and the caller falls back to Python's float().
"""
from __future__ import annotations

import numpy as np

try:  # pragma: no cover - exercised implicitly
    import numba as _nb
    AVAILABLE = True
except Exception:  # numba missing or broken: callers use numpy
    _nb = None
    AVAILABLE = False

_P10 = np.array([10.0 ** k for k in range(23)])


def _njit(fn):
    if _nb is None:
        return fn
    return _nb.njit(cache=True, nogil=True)(fn)


@_njit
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


@_njit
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


@_njit
def fk_kernel(ch, parents, rot_axis, rot_col, C, Cinv, trans_col, len_col, lengths, dirs):
    """Forward kinematics for all frames: rot_axis[j, m] in {0,1,2,-1} is the m-th rotation
    applied (first dof first), rot_col[j, m] its channel; trans_col[j, k] the channel of t_k
    (-1: none); len_col[j] the ``l`` channel (-1: none); dirs[j] the unit rest direction.
    Returns G (F, J, 3, 3), end points (F, J, 3), start points (F, J, 3)."""
    F = ch.shape[0]
    J = parents.shape[0]
    G = np.empty((F, J, 3, 3))
    P = np.empty((F, J, 3))
    S = np.empty((F, J, 3))
    M = np.empty((3, 3))
    T = np.empty((3, 3))
    E = np.empty((3, 3))
    GpC = np.empty((3, 3))
    H = np.empty((3, 3))
    da = np.empty(3)
    deg = np.pi / 180.0
    for f in range(F):
        for j in range(J):
            # M = product of elementary rotations, first listed applied first
            for a in range(3):
                for b in range(3):
                    M[a, b] = 1.0 if a == b else 0.0
            for m in range(3):
                ax = rot_axis[j, m]
                if ax < 0:
                    break
                ang = ch[f, rot_col[j, m]] * deg
                c = np.cos(ang)
                s = np.sin(ang)
                for a in range(3):
                    for b in range(3):
                        E[a, b] = 1.0 if a == b else 0.0
                if ax == 0:
                    E[1, 1] = c; E[1, 2] = -s; E[2, 1] = s; E[2, 2] = c
                elif ax == 1:
                    E[0, 0] = c; E[0, 2] = s; E[2, 0] = -s; E[2, 2] = c
                else:
                    E[0, 0] = c; E[0, 1] = -s; E[1, 0] = s; E[1, 1] = c
                for a in range(3):
                    for b in range(3):
                        T[a, b] = E[a, 0] * M[0, b] + E[a, 1] * M[1, b] + E[a, 2] * M[2, b]
                for a in range(3):
                    for b in range(3):
                        M[a, b] = T[a, b]
            p = parents[j]
            # GpC = G_p C_j (G_p = I for the root)
            for a in range(3):
                for b in range(3):
                    if p < 0:
                        GpC[a, b] = C[j, a, b]
                    else:
                        GpC[a, b] = G[f, p, a, 0] * C[j, 0, b] + G[f, p, a, 1] * C[j, 1, b] + G[f, p, a, 2] * C[j, 2, b]
            for a in range(3):
                for b in range(3):
                    H[a, b] = GpC[a, 0] * M[0, b] + GpC[a, 1] * M[1, b] + GpC[a, 2] * M[2, b]
            for a in range(3):
                for b in range(3):
                    G[f, j, a, b] = H[a, 0] * Cinv[j, 0, b] + H[a, 1] * Cinv[j, 1, b] + H[a, 2] * Cinv[j, 2, b]
            # start point
            if p < 0:
                for a in range(3):
                    S[f, j, a] = ch[f, trans_col[j, a]] if trans_col[j, a] >= 0 else 0.0
                    P[f, j, a] = S[f, j, a]
                continue
            t0 = ch[f, trans_col[j, 0]] if trans_col[j, 0] >= 0 else 0.0
            t1 = ch[f, trans_col[j, 1]] if trans_col[j, 1] >= 0 else 0.0
            t2 = ch[f, trans_col[j, 2]] if trans_col[j, 2] >= 0 else 0.0
            for a in range(3):
                S[f, j, a] = P[f, p, a] + GpC[a, 0] * t0 + GpC[a, 1] * t1 + GpC[a, 2] * t2
            ln = lengths[j] + (ch[f, len_col[j]] if len_col[j] >= 0 else 0.0)
            # end = start + H (C^-1 d) * length
            for a in range(3):
                da[a] = Cinv[j, a, 0] * dirs[j, 0] + Cinv[j, a, 1] * dirs[j, 1] + Cinv[j, a, 2] * dirs[j, 2]
            for a in range(3):
                P[f, j, a] = S[f, j, a] + ln * (H[a, 0] * da[0] + H[a, 1] * da[1] + H[a, 2] * da[2])
    return G, P, S


P10 = _P10
