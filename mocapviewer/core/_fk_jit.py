"""The FK kernel (numba): all joints of a range of frames in one pass.

Why hand-written: batched 3x3 products in numpy cost ~1 ms per joint for 3,000 frames; this
loop does a frame's joints with no temporaries.  Frames are independent, so ``fk`` splits a
long motion over the cores (the kernel releases the GIL).  Loaded only when it pays off
(``core/_jit.py``); the numpy version in ``kinematics.py`` gives the same results.
"""
from __future__ import annotations

import numpy as np

from . import _jit
from ._jit import njit

# sin and cos of a whole degree, k = 0..359: the table of ``_sincos_deg``
_SIN_DEG = np.sin(np.deg2rad(np.arange(360.0)))
_COS_DEG = np.cos(np.deg2rad(np.arange(360.0)))
_SIN_DEG[[0, 180]], _COS_DEG[[90, 270]] = 0.0, 0.0  # exact zeros where the rounded pi leaves 1e-16
_DEG = np.pi / 180.0


@njit
def _sincos_deg(a):
    """(cos, sin) of ``a`` degrees.  Why not libm: its sin and cos took over half the
    kernel's time (135_06's 192k angles: 2.98 ms, 1.87 ms this way; the whole kernel ~15 %
    faster); a degree angle reduces exactly to a whole degree k (a - k is exact) and a remainder
    of at most half a degree, whose sine and cosine are short series (the first omitted terms
    are below 1e-22), combined with the table by the sum formulas: within a few units in the
    last place of libm's result, with multiplications only."""
    if not abs(a) < 1e15:  # huge or not a number: libm (reduces any size, keeps NaN)
        return np.cos(a * _DEG), np.sin(a * _DEG)
    k = np.floor(a + 0.5)
    r = (a - k) * _DEG
    i = int(k - 360.0 * np.floor(k * (1.0 / 360.0)))  # k mod 360, corrected below where k / 360 rounds
    if i >= 360:
        i -= 360
    elif i < 0:
        i += 360
    r2 = r * r
    s = r + r * r2 * (-1.0 / 6.0 + r2 * (1.0 / 120.0 + r2 * (-1.0 / 5040.0 + r2 * (1.0 / 362880.0))))
    c = 1.0 + r2 * (-0.5 + r2 * (1.0 / 24.0 + r2 * (-1.0 / 720.0 + r2 * (1.0 / 40320.0))))
    sk, ck = _SIN_DEG[i], _COS_DEG[i]
    return ck * c - sk * s, sk * c + ck * s


@njit
def _rotate_cols(H, ax, c, s):
    """H <- H E for the elementary rotation E about axis ``ax`` (only two columns change)."""
    i, k = (1, 2) if ax == 0 else ((2, 0) if ax == 1 else (0, 1))
    for a in range(3):
        hi, hk = H[a, i], H[a, k]
        H[a, i] = c * hi + s * hk
        H[a, k] = c * hk - s * hi


@njit
def fk_kernel(ch, parents, rot_axis, rot_col, C, Cinv, trans_col, len_col, lengths, dirs, G, P, S, f0, f1):
    """Forward kinematics of frames f0..f1-1 into G (F, J, 3, 3), end points P (F, J, 3) and
    start points S (F, J, 3): rot_axis[j, m] in {0,1,2,-1} is the m-th rotation applied
    (first dof first), rot_col[j, m] its channel; trans_col[j, k] the channel of t_k (-1:
    none); len_col[j] the ``l`` channel (-1: none); dirs[j] the unit rest direction."""
    J = parents.shape[0]
    GpC = np.empty((3, 3))
    H = np.empty((3, 3))
    da = np.empty((J, 3))  # the rest direction in each bone's axis frame, C^-1 d
    n_rot = np.zeros(J, dtype=np.int64)
    for j in range(J):
        for a in range(3):
            da[j, a] = Cinv[j, a, 0] * dirs[j, 0] + Cinv[j, a, 1] * dirs[j, 1] + Cinv[j, a, 2] * dirs[j, 2]
        while n_rot[j] < 3 and rot_axis[j, n_rot[j]] >= 0:
            n_rot[j] += 1
    for f in range(f0, f1):
        for j in range(J):
            p = parents[j]
            # GpC = G_p C_j (G_p = I for the root); H = GpC M with M = E_last ... E_first (the
            # first dof applied first), by columns; G = H C_j^-1
            for a in range(3):
                for b in range(3):
                    if p < 0:
                        GpC[a, b] = C[j, a, b]
                    else:
                        GpC[a, b] = G[f, p, a, 0] * C[j, 0, b] + G[f, p, a, 1] * C[j, 1, b] + G[f, p, a, 2] * C[j, 2, b]
                    H[a, b] = GpC[a, b]
            for m in range(n_rot[j] - 1, -1, -1):
                c, s = _sincos_deg(ch[f, rot_col[j, m]])
                _rotate_cols(H, rot_axis[j, m], c, s)
            for a in range(3):
                for b in range(3):
                    G[f, j, a, b] = H[a, 0] * Cinv[j, 0, b] + H[a, 1] * Cinv[j, 1, b] + H[a, 2] * Cinv[j, 2, b]
            if p < 0:  # the root: its position is its translation channels
                for a in range(3):
                    S[f, j, a] = ch[f, trans_col[j, a]] if trans_col[j, a] >= 0 else 0.0
                    P[f, j, a] = S[f, j, a]
                continue
            t0 = ch[f, trans_col[j, 0]] if trans_col[j, 0] >= 0 else 0.0
            t1 = ch[f, trans_col[j, 1]] if trans_col[j, 1] >= 0 else 0.0
            t2 = ch[f, trans_col[j, 2]] if trans_col[j, 2] >= 0 else 0.0
            ln = lengths[j] + (ch[f, len_col[j]] if len_col[j] >= 0 else 0.0)
            # start = parent's end + G_p C t; end = start + length H (C^-1 d)
            for a in range(3):
                S[f, j, a] = P[f, p, a] + GpC[a, 0] * t0 + GpC[a, 1] * t1 + GpC[a, 2] * t2
                P[f, j, a] = S[f, j, a] + ln * (H[a, 0] * da[j, 0] + H[a, 1] * da[j, 1] + H[a, 2] * da[j, 2])


def ensure_loaded() -> None:
    """Compile or load the kernel now (on an empty range), once per process."""
    if "fk" in _jit._loaded:
        return
    _jit.announce_compile(fk_kernel)
    z = np.zeros((1, 1))
    z.flags.writeable = False  # as the channels of a Motion (one compiled signature)
    i1, i3 = np.full(1, -1, dtype=np.int64), np.full((1, 3), -1, dtype=np.int64)
    e = np.eye(3)[None]
    fk_kernel(z, i1, i3, i3 + 1, e, e, i3, i1, np.zeros(1), np.zeros((1, 3)),
              np.empty((1, 1, 3, 3)), np.empty((1, 1, 3)), np.empty((1, 1, 3)), 0, 0)
    _jit.loaded("fk")


def fk(ch, plan):
    """(G, P, S) of every frame of ``ch`` (contiguous float64) for a skeleton's FK plan."""
    ensure_loaded()
    ch = ch.view()
    ch.flags.writeable = False  # one compiled signature, whether the caller's array is writable or not
    F, J = ch.shape[0], plan[0].shape[0]
    G, P, S = np.empty((F, J, 3, 3)), np.empty((F, J, 3)), np.empty((F, J, 3))
    _jit.run_split(lambda a, b: fk_kernel(ch, *plan, G, P, S, a, b), _jit.split(F))
    return G, P, S
