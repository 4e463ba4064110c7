"""Spectra of joint curves, their fundamental, and FFT filters and gains with honest ends.

Every function works on one curve ``(F,)`` or on many at once ``(F, C)`` (frames first), so
a whole motion's channels are processed in one call.  Angles are in degrees.

End handling (why and what)
---------------------------
The FFT treats a curve as one period of a periodic signal.  A captured curve is not periodic
over its length: its two ends differ in value and slope, and a root angle may drift by
hundreds of degrees.  Zero-padding to a power of two (the thesis' recipe) turns the ends into
jumps, and removing "small" components then leaves Gibbs wiggles at both ends.  We therefore:

1. **unwrap** rotation channels (``np.unwrap`` with period 360) so a 359 -> -359 flip in a file
   is not read as a jump;
2. **detrend**: remove the least-squares line ``a + b t`` (the mean and the drift: forward
   progress, a slow turn).  The line is added back unchanged after filtering; a gain scales
   everything *except* the line (the oscillation about the drift);
3. **odd-reflect-pad** the residual by ``pad`` frames at each end about the end values
   (``2 x[0] - x[k]``): the padded curve is continuous in value *and slope* at the ends;
4. **taper** the padding to zero with a half-Hann ramp, so the padded signal also wraps round
   smoothly, and zero-fill to a fast FFT length.

The padded, tapered signal is smooth everywhere, so dropping small components changes the
middle (the real frames) as little at the ends as in the interior
(``tests/test_signal_spectrum.py::test_filter_clean_curve_no_end_wiggles`` shows this on a
real curve and shows that the thesis' zero-padding does make end wiggles).

The display spectrum and the fundamental use the unwrapped, detrended curve with a Hann
window, zero-padded (default 8x, a power of two) so the peak can be interpolated.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def as2d(x):
    """Curves as a (F, C) float64 array, and whether the input was one curve (F,)."""
    x = np.asarray(x, dtype=np.float64)
    if x.ndim == 1:
        return x[:, None], True
    if x.ndim != 2:
        raise ValueError(f"expected a curve (F,) or curves (F, C), got shape {x.shape}")
    return x, False


def unwrap_degrees(x: np.ndarray, mask=None) -> np.ndarray:
    """Unwrap angle curves (degrees) along frames; ``mask`` (C,) bool selects which columns."""
    x2, one = as2d(x)
    out = x2.copy()
    if mask is None:
        mask = np.ones(x2.shape[1], bool)
    mask = np.asarray(mask, bool)
    if mask.any() and len(out) > 1:
        out[:, mask] = np.unwrap(x2[:, mask], period=360.0, axis=0)
    return out[:, 0] if one else out


def linear_trend(x: np.ndarray) -> np.ndarray:
    """The least-squares line ``a + b t`` of each column (same shape as ``x``)."""
    x2, one = as2d(x)
    F = len(x2)
    if F < 2:
        tr = x2.copy()
    else:
        t = np.arange(F, dtype=np.float64) - (F - 1) / 2.0
        a = x2.mean(0)
        b = (t @ (x2 - a)) / (t @ t)
        tr = a[None] + t[:, None] * b[None]
    return tr[:, 0] if one else tr


def rotation_mask(skeleton) -> np.ndarray:
    """(n_channels,) True for rotation channels (rx, ry, rz) of a skeleton."""
    return np.array([d in ("rx", "ry", "rz") for _, d in skeleton.channel_names], bool)


# ---------------------------------------------------------------- spectrum & fundamental
@dataclass
class Spectrum:
    freqs_hz: np.ndarray  # (K,)
    cycles: np.ndarray  # (K,) cycles per motion (= freqs_hz * n_frames / fps)
    magnitude: np.ndarray  # (K,) or (K, C): |X| / n_frames (window-compensated)
    n_frames: int
    fps: float
    n_fft: int


def _pow2(n: int) -> int:
    return 1 << max(0, int(np.ceil(np.log2(max(1, n)))))


def spectrum(x, fps: float = 120.0, *, oversample: int = 8, window: bool = True,
             unwrap: bool = False) -> Spectrum:
    """Magnitude spectrum of one or many curves after detrending (and a Hann window).

    The curve is zero-padded to a power of two of at least ``oversample * F`` samples, so
    bins are ``oversample`` times finer than one cycle per motion.  The DC bin is ~0 (the mean
    and drift are removed).
    """
    from scipy import fft as sfft  # scipy loads when a spectrum is first needed
    x2, one = as2d(x)
    F = len(x2)
    if F < 4:
        raise ValueError(f"a spectrum needs at least 4 frames, got {F}")
    if unwrap:
        x2 = unwrap_degrees(x2)
    r = x2 - linear_trend(x2)
    if window:
        w = np.hanning(F)
        r = r * w[:, None]
        norm = w.sum()
    else:
        norm = F
    n = _pow2(max(F, oversample * F))
    X = sfft.rfft(r, n=n, axis=0)
    mag = np.abs(X) * (2.0 / norm)
    freqs = sfft.rfftfreq(n, d=1.0 / fps)
    cycles = freqs * F / fps
    return Spectrum(freqs, cycles, mag[:, 0] if one else mag, F, float(fps), n)


def _peak_interp(mag: np.ndarray, k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Parabolic interpolation of log-magnitude peaks at integer bins ``k`` (one per column)."""
    C = mag.shape[1]
    cols = np.arange(C)
    K = mag.shape[0]
    km = np.clip(k - 1, 0, K - 1)
    kp = np.clip(k + 1, 0, K - 1)
    eps = 1e-300
    a = np.log(mag[km, cols] + eps)
    b = np.log(mag[k, cols] + eps)
    c = np.log(mag[kp, cols] + eps)
    den = a - 2 * b + c
    with np.errstate(invalid="ignore", divide="ignore"):
        d = np.where((den < 0) & (k > 0) & (k < K - 1), 0.5 * (a - c) / den, 0.0)
    d = np.clip(d, -0.5, 0.5)
    peak = np.exp(b - 0.25 * (a - c) * d)
    return k + d, peak


def fundamental(x, fps: float = 120.0, *, oversample: int = 8, min_cycles: float = 0.5,
                unwrap: bool = False) -> dict:
    """The strongest non-DC component of each curve.

    Returns arrays (or scalars for one curve): ``freq_hz``, ``cycles`` (per motion),
    ``period_frames`` (= frames per cycle, from the interpolated peak), ``magnitude`` and the
    integer ``bin`` of the thesis' table (cycles per motion rounded).  Peaks below
    ``min_cycles`` cycles per motion are ignored (they are what is left of the drift).
    """
    x2, one = as2d(x)
    sp = spectrum(x2, fps, oversample=oversample, unwrap=unwrap)
    mag = sp.magnitude
    lo = max(1, int(np.searchsorted(sp.cycles, min_cycles)))
    k = lo + np.argmax(mag[lo:], axis=0)
    kf, peak = _peak_interp(mag, k)
    df = sp.freqs_hz[1] - sp.freqs_hz[0]
    f = kf * df
    cyc = f * sp.n_frames / fps
    with np.errstate(divide="ignore"):
        period = np.where(f > 0, fps / np.where(f > 0, f, 1.0), np.inf)
    out = {"freq_hz": f, "cycles": cyc, "period_frames": period, "magnitude": peak,
           "bin": np.rint(cyc).astype(int)}
    if one:
        out = {key: (v[0].item() if hasattr(v[0], "item") else v[0]) for key, v in out.items()}
    return out


# ---------------------------------------------------------------- filtering
def _padded(r: np.ndarray, pad: int) -> np.ndarray:
    """Odd reflection about the end values, tapered to zero with half-Hann ramps."""
    F = len(r)
    pad = int(min(pad, F - 1))
    if pad <= 0:
        return r.copy()
    left = 2.0 * r[:1] - r[pad:0:-1]  # x[-k] = 2 x[0] - x[k], k = pad..1
    right = 2.0 * r[-1:] - r[-2:-pad - 2:-1]  # x[F-1+k] = 2 x[F-1] - x[F-1-k], k = 1..pad
    ramp = 0.5 - 0.5 * np.cos(np.pi * np.arange(1, pad + 1) / (pad + 1))  # ~0 .. ~1
    left = left * ramp[:, None]
    right = right * ramp[::-1, None]
    return np.concatenate([left, r, right], axis=0)


def fft_edit(x, *, ratio: float | None = None, gain=1.0, unwrap_mask=None, pad: int | None = None,
             return_mask: bool = False):
    """Filter and/or scale curves through the FFT with the end handling described above.

    ``ratio``: remove every component whose magnitude is below ``ratio`` x the fundamental's
    (the strongest non-DC bin of the padded residual); None or 0 keeps all.  ``gain``: scalar
    or (C,) multiplier of everything but the linear trend.  ``unwrap_mask`` (C,) bool: the
    rotation columns to unwrap first (the result is returned unwrapped for those: add
    ``x - unwrap(x)`` back if the file's branch matters).  ``pad`` frames of reflection at each
    end (default: the whole length, at most 1024).

    Returns the edited curves (same shape); with ``return_mask`` also the kept-bin mask
    (n_bins, C) and the FFT length.
    """
    from scipy import fft as sfft
    x2, one = as2d(x)
    F, C = x2.shape
    gain = np.broadcast_to(np.asarray(gain, dtype=np.float64), (C,))
    if unwrap_mask is not None:
        x2 = unwrap_degrees(x2, unwrap_mask)
    if F < 4:
        out = x2.copy()
        return (out[:, 0] if one else out) if not return_mask else (out[:, 0] if one else out, None, 0)
    trend = linear_trend(x2)
    r = x2 - trend
    P = int(np.clip(F // 4, 16, 512)) if pad is None else int(pad)
    P = max(0, min(P, F - 1))
    y = _padded(r, P)
    n = sfft.next_fast_len(len(y), real=True)
    mask = None
    if ratio:
        Y = sfft.rfft(y, n=n, axis=0)
        mag = np.abs(Y)
        fund = mag[1:].max(axis=0) if len(mag) > 1 else np.zeros(C)
        mask = mag >= ratio * fund[None]
        mask[0] = True  # the DC of the padded residual stays
        Y = Y * mask
        y = sfft.irfft(Y, n=n, axis=0)
    out = trend + gain[None] * y[P:P + F]
    if one:
        out = out[:, 0]
    return (out, mask, n) if return_mask else out


def naive_fft_filter(x, ratio: float):
    """The thesis' recipe, kept as a reference: zero-pad to a power of two, no detrending.

    Used by the tests and the docs to show the end wiggles it makes.
    """
    from scipy import fft as sfft
    x2, one = as2d(x)
    F = len(x2)
    n = _pow2(F)
    X = sfft.rfft(x2, n=n, axis=0)
    mag = np.abs(X)
    fund = mag[1:].max(axis=0)
    keep = mag >= ratio * fund[None]
    keep[0] = True
    y = sfft.irfft(X * keep, n=n, axis=0)[:F]
    return y[:, 0] if one else y
