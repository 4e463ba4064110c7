"""Signal edits of joint curves: Bruderlin-Williams multiresolution bands, FFT filters and
gains, joint-limit clamping, and the scopes they apply to.

Everything here is a pure function of arrays (or of a Motion and a small state dict), and is
vectorized over frames and channels: a motion's curves are one ``(F, C)`` array.

Multiresolution bands (Bruderlin & Williams 1995, thesis 4.4)
-------------------------------------------------------------
``G_0`` is the curve; ``G_{k+1} = w_{k+1} * G_k`` with the kernel ``[1/16, 1/4, 3/8, 1/4,
1/16]`` expanded by inserting ``2^k - 1`` zeros between its taps (same length, no
subsampling) and the curve reflected at its ends (``d c b a | a b c d | d c b a``).  ``n`` is
the largest with ``2^n <= F``.  Bands ``0..n-1`` are the band-passes ``L_k = G_k - G_{k+1}``
(band 0 the finest), band ``n`` is the low-pass ``G_n`` (mean pose and slowest motion), so
``G_0 = G_n + sum_k L_k`` exactly; gains scale the bands before summing.  Because the kernel
only has five non-zero taps at every level, a level is five shifted adds (``np.take`` with
precomputed reflected indices) instead of a convolution with a mostly-zero kernel of up to
``2^(n+1) + 1`` taps; ``bands_reference`` is the plain ``ndimage.convolve1d`` version.

The editing pipeline (``apply_signal``) unwraps rotation channels and takes the
least-squares *drift* (the slope of the line, not the mean) out before the decomposition and
adds it back after, so a walk's forward travel or a slow turn is not reflected into a V at the
ends and is not scaled by a gain; for rotations the mean stays in ``G_n`` as in the paper (a
gain on the lowest band exaggerates the mean posture).  For translation channels the whole
line, mean included, is taken out: their mean is a place in the room, which depends on where
the capture put the origin, so a gain must never scale it (the root would fly off).

The state of a motion's signal edits is a small dict (``entry.state["signal"]``)::

    {"fft": {"lfemur.rx": {"ratio": 0.1, "gain": 1.25}, ...},
     "bands": {"lowerback.ry": [1, 1, 1, 1, 1, 1, 7.58, 7.58, 7.58], ...},
     "clamped": {"ltibia.rx": [[s, e], ...]}}          # filled by apply_signal

The edited motion is always derived from the original and this state (FFT stage, then the
band stage, then clamping), so edits compose, and unit gains give the original back exactly.
"""
from __future__ import annotations

import functools

import numpy as np

from ..analysis.spectrum import as2d, fft_edit, linear_trend, rotation_mask, unwrap_degrees
from ..core.bodyparts import BODY_PARTS, body_part_joints
from ..core.cache import memo
from ..core.intervals import mask_to_intervals

KERNEL = np.array([1 / 16, 1 / 4, 3 / 8, 1 / 4, 1 / 16])


# ---------------------------------------------------------------- multiresolution
def n_levels(n_frames: int) -> int:
    """The number of low-pass levels n: the largest with 2^n <= frames (0 for 1 frame)."""
    if n_frames < 1:
        raise ValueError("a curve needs at least one frame")
    return int(np.floor(np.log2(n_frames)))


def n_bands(n_frames: int) -> int:
    """Bands 0..n: n band-passes and the final low-pass."""
    return n_levels(n_frames) + 1


@functools.lru_cache(maxsize=64)  # (drawn each frame by the Signal panel)
def band_frequencies(n: int, fps: float) -> tuple[tuple[float, float], ...]:
    """Per band 0..n, the frequencies (Hz) where its gain is at least half its peak: the
    pyramid's response on an endless curve, level k's kernel at 2^k times the frequency
    (H(w) = 3/8 + cos(w)/2 + cos(2w)/8); the low-pass band n starts at 0 Hz.  What a band
    slider moves, said in Hz (no library gives this pyramid's responses)."""
    w = np.linspace(0.0, np.pi, 4097)
    low = np.ones_like(w)  # G_k's response so far
    out = []
    for k in range(n + 1):
        h = 3 / 8 + np.cos(w * (1 << k)) / 2 + np.cos(w * (2 << k)) / 8
        r = low * (1 - h) if k < n else low
        on = w[r >= 0.5 * r.max()] * fps / (2 * np.pi)
        out.append((0.0 if k == n else float(on.min()), float(on.max())))
        low = low * h
    return tuple(out)


def reflect_index(i: np.ndarray, n: int) -> np.ndarray:
    """Indices into a length-n signal under half-sample reflection (any offset, any size)."""
    i = np.mod(i, 2 * n)
    return np.where(i >= n, 2 * n - 1 - i, i)


def bands(x, n: int | None = None) -> np.ndarray:
    """Band decomposition ``(n+1, F)`` or ``(n+1, F, C)``: L_0..L_{n-1}, then G_n."""
    x2, one = as2d(x)
    F = len(x2)
    n = n_levels(F) if n is None else int(n)
    out = np.empty((n + 1,) + x2.shape)
    a, b, c = KERNEL[2], KERNEL[1], KERNEL[0]
    g = np.ascontiguousarray(x2)
    nxt = np.empty_like(g)
    for k in range(n):
        d = 1 << k
        # reflect-pad by 2d once (a gather of 4d rows), then five shifted slices
        left = reflect_index(np.arange(-2 * d, 0), F)
        right = reflect_index(np.arange(F, F + 2 * d), F)
        p = np.concatenate([g[left], g, g[right]], axis=0)
        o = 2 * d
        np.multiply(p[o:o + F], a, out=nxt)
        nxt += b * (p[o - d:o - d + F] + p[o + d:o + d + F])
        nxt += c * (p[:F] + p[o + o:o + o + F])
        np.subtract(g, nxt, out=out[k])
        g, nxt = nxt, (g if k > 0 else np.empty_like(g))
    out[n] = g
    return out[:, :, 0] if one else out


def dilated_kernel(level: int) -> np.ndarray:
    """w_{level}: the 5-tap kernel with 2^(level-1) - 1 zeros between taps (level >= 1)."""
    d = 1 << (level - 1)
    w = np.zeros(4 * d + 1)
    w[::d] = KERNEL
    return w


def bands_reference(x, n: int | None = None) -> np.ndarray:
    """The same decomposition with ``ndimage.convolve1d`` and explicit dilated kernels (slow
    for long curves: the top kernel has 2^(n+1)+1 taps).  Kept to check ``bands``."""
    from scipy import ndimage
    x2, one = as2d(x)
    F = len(x2)
    n = n_levels(F) if n is None else int(n)
    out = np.empty((n + 1,) + x2.shape)
    g = x2
    for k in range(n):
        nxt = ndimage.convolve1d(g, dilated_kernel(k + 1), axis=0, mode="reflect")
        out[k] = g - nxt
        g = nxt
    out[n] = g
    return out[:, :, 0] if one else out


def reconstruct(b: np.ndarray, gains=None) -> np.ndarray:
    """Sum of the bands, each times its gain: gains (n+1,) or (n+1, C); None = all 1."""
    if gains is None:
        return b.sum(axis=0)
    g = np.asarray(gains, dtype=np.float64)
    if b.ndim == 2:
        return np.tensordot(g, b, axes=(0, 0))
    if g.ndim == 1:
        g = g[:, None]
    return np.einsum("kfc,kc->fc", b, np.broadcast_to(g, (b.shape[0], b.shape[2])))


def band_energies(b: np.ndarray) -> np.ndarray:
    """Mean square of each band of one curve ``(n+1, F)`` -> ``(n+1,)``."""
    return np.mean(np.asarray(b) ** 2, axis=1)


# ---------------------------------------------------------------- scopes
class ScopeError(ValueError):
    pass


def channel_label(skel, c: int) -> str:
    j, d = skel.channel_names[c]
    return f"{j}.{d}"


def parse_scope(skel, scope: str) -> list[int]:
    """Channel indices of ``JOINT.DOF`` (``lowerback.ry``), ``JOINT``, a body part
    (``LEFT_LEG``, ...) or ``ALL``.  A joint name wins over a body part of the same spelling
    (the joint ``head`` vs. the part ``HEAD``; parts are matched case-insensitively)."""
    s = scope.strip()
    if not s:
        raise ScopeError("empty scope")
    if "." in s:
        j, d = s.rsplit(".", 1)
        if not skel.has_joint(j):
            raise ScopeError(f"unknown joint {j!r} in scope {scope!r}")
        try:
            return [skel.channel_index(j, d)]
        except KeyError as exc:
            raise ScopeError(str(exc).strip("'\"")) from None
    if skel.has_joint(s):
        i = skel.index(s)
        o, n = int(skel.channel_offset[i]), int(skel.channel_count[i])
        if n == 0:
            raise ScopeError(f"joint {s!r} has no dofs")
        return list(range(o, o + n))
    if s.upper() in BODY_PARTS:
        cols = []
        for i in body_part_joints(skel, s.upper()):
            o, n = int(skel.channel_offset[i]), int(skel.channel_count[i])
            cols.extend(range(o, o + n))
        if not cols:
            raise ScopeError(f"body part {s.upper()} has no dofs in this skeleton")
        return cols
    raise ScopeError(f"unknown scope {scope!r}: expected JOINT.DOF (e.g. lowerback.ry), a joint name, "
                     f"a body part ({', '.join(BODY_PARTS)})")


# ---------------------------------------------------------------- the editing pipeline
def _prepared(motion, cols=None):
    """Unwrapped channels (all, or ``cols``) and their drift (slope part of the LS line)."""
    rot = rotation_mask(motion.skeleton)
    X = motion.channels if cols is None else motion.channels[:, cols]
    rot = rot if cols is None else rot[cols]
    U = unwrap_degrees(X, rot)
    return U, _drift(linear_trend(U), rot)


def _drift(tr: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """The part of each channel's LS line kept out of the bands: its slope for rotations,
    the whole line for translations (their mean depends on the origin)."""
    if not len(tr):
        return tr
    return np.where(np.asarray(rot, bool)[None, :], tr - tr.mean(axis=0, keepdims=True), tr)


def channel_bands(motion, c: int) -> np.ndarray:
    """(n+1, F) bands of one channel of a motion (unwrapped, drift removed), cached beside
    the motion: a slider on one channel of a new motion decomposes that channel only."""
    def compute():
        U, drift = _prepared(motion, [c])
        b = bands(U - drift)[:, :, 0]
        b.setflags(write=False)
        return b
    return memo(motion, ("channel_bands", int(c)), compute)


def original_bands(motion) -> np.ndarray:
    """(n+1, F, C) bands of every channel of a motion (unwrapped, drift removed); cached."""
    def compute():
        U, drift = _prepared(motion)
        b = bands(U - drift)
        b.setflags(write=False)
        return b
    return memo(motion, "all_bands", compute)


def empty_state() -> dict:
    return {"fft": {}, "bands": {}, "clamped": {}}


def is_identity_fft(p: dict) -> bool:
    return not p.get("ratio") and float(p.get("gain", 1.0)) == 1.0


def clamp_to_limits(original: np.ndarray, edited: np.ndarray, limits: np.ndarray, tol: float = 1e-6):
    """Clamp edited curves (F, E) to joint limits (E, 2).

    Where the capture itself already leaves a limit (CMU 07_01's lowerneck rx lies wholly
    below its -20 degree limit, lhumerus rz reaches 96.5 > 90), that channel's bound widens to
    the captured range, so clamping never moves a curve past what was recorded and an
    unedited curve is never changed.  Returns (clamped, mask of samples moved by more than
    ``tol``: the "where clamping happened" record)."""
    lo = np.minimum(limits[:, 0], original.min(axis=0))
    hi = np.maximum(limits[:, 1], original.max(axis=0))
    out = np.clip(edited, lo[None], hi[None])
    return out, np.abs(out - edited) > tol


def apply_signal(original, state: dict, *, clamp: bool = True):
    """Derive the edited motion from ``original`` and a signal ``state``.

    Returns ``(motion, clamped)`` where ``clamped`` maps "joint.dof" to inclusive frame runs
    where a limit was applied.  With no effective edit the original object itself is returned.
    Only the edited channels are computed; a channel with band gains only reuses the cached
    decomposition of the original (a slider change costs one weighted sum).
    """
    sk = original.skeleton
    X = original.channels
    F, C = X.shape
    fft = {k: v for k, v in (state.get("fft") or {}).items() if not is_identity_fft(v)}
    nb = n_bands(F)
    bnd = {}
    for k, g in (state.get("bands") or {}).items():
        g = np.asarray(g, dtype=np.float64)
        if len(g) != nb:
            raise ValueError(f"{k}: {len(g)} band gains for a motion with {nb} bands")
        if np.any(g != 1.0):
            bnd[k] = g
    labels = {channel_label(sk, c): c for c in range(C)}
    unknown = [k for k in list(fft) + list(bnd) if k not in labels]
    if unknown:
        raise ValueError(f"signal state names unknown channels: {', '.join(unknown)}")
    edited = sorted({labels[k] for k in fft} | {labels[k] for k in bnd})
    if not edited:
        return original, {}
    pos = {c: n for n, c in enumerate(edited)}
    rot = rotation_mask(sk)
    U = unwrap_degrees(X[:, edited], rot[edited])
    cur = U.copy()
    # FFT stage, grouped by ratio so each group is one vectorized call
    groups: dict = {}
    for k, p in fft.items():
        groups.setdefault(p.get("ratio") or None, []).append((pos[labels[k]], float(p.get("gain", 1.0))))
    for ratio, members in groups.items():
        cols = [m[0] for m in members]
        cur[:, cols] = fft_edit(U[:, cols], ratio=ratio, gain=np.array([m[1] for m in members]))
    # band stage: drift out, bands, gains, drift back in
    if bnd:
        names = list(bnd)
        gains = np.stack([bnd[k] for k in names], axis=1)  # (n+1, channels)
        cols = [pos[labels[k]] for k in names]
        z = cur[:, cols]
        tr = linear_trend(z)
        drift = _drift(tr, rotation_mask(sk)[[labels[k] for k in names]])
        plain = [n for n, k in enumerate(names) if k not in fft]
        both = [n for n, k in enumerate(names) if k in fft]
        res = np.empty_like(z)
        if plain:  # the input's cached bands, per channel
            ob = np.stack([channel_bands(original, labels[names[n]]) for n in plain], axis=2)
            res[:, plain] = reconstruct(ob, gains[:, plain])
        if both:  # FFT-edited first: decompose the edited curve
            zb = z[:, both] - drift[:, both]
            res[:, both] = reconstruct(bands(zb), gains[:, both])
        cur[:, cols] = res + drift
    out_e = X[:, edited] + (cur - U)
    clamped = {}
    if clamp:
        lim = sk.limits_array()[edited]
        out_e, mask = clamp_to_limits(X[:, edited], out_e, lim)
        for n in np.flatnonzero(mask.any(axis=0)):
            clamped[channel_label(sk, edited[n])] = mask_to_intervals(mask[:, n])
    out = np.array(X, copy=True)
    out[:, edited] = out_e
    return original.with_channels(out), clamped
