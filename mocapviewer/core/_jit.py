"""Compiled kernels (numba): the FK loop, and the ``njit`` decorator every kernel uses.

Why hand-written: batched 3x3 products in numpy cost ~1 ms per joint for 3,000 frames; the
kernel does FK in one pass.  Kernels are optional: if numba cannot be imported or compiled,
``AVAILABLE`` is False and the callers use their numpy versions (same results; the tests
check both).  The AMC number parser's kernel lives with its caller, ``io/_amc_jit.py``.
"""
from __future__ import annotations

import numpy as np

try:  # pragma: no cover - exercised implicitly
    import numba as _nb
    AVAILABLE = True
except Exception:  # numba missing or broken: callers use numpy
    _nb = None
    AVAILABLE = False


def njit(fn):
    if _nb is None:
        return fn
    return _nb.njit(cache=True, nogil=True)(fn)


@njit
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

