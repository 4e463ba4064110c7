"""The period of a cyclic motion, per DOF and overall (thesis section 4.5).

Two estimators per DOF, both vectorized over all channels at once:

- **fft**: the fundamental (strongest non-DC component) of the detrended, Hann-windowed curve,
  zero-padded 8x and refined by parabolic interpolation of the log-magnitude peak; the period
  is ``fps / f`` frames (``frames / k`` for a peak at ``k`` cycles per motion).
- **autocorr**: the normalised autocorrelation ``n(tau) = 2 sum x_t x_{t+tau} /
  sum (x_t^2 + x_{t+tau}^2)`` of the detrended curve (McLeod's normalised square difference,
  in [-1, 1], not biased towards short lags like the plain 1/N estimate).  The thesis' rule
  "skip a small drop between two big drops" is applied with peak *prominence*: a local maximum
  that is separated from a higher one by only a small dip (the knee's second bump inside one
  gait cycle) is not a cycle; of the prominent peaks, the first whose height is at least
  ``KEY_FRACTION`` of the highest is the period, refined by parabolic interpolation.

A DOF that does not move (std of the detrended curve below ``MIN_STD``) reports ``None``
("no period"), as do curves with no clear peak.

The overall estimate uses the sagittal leg DOFs (femur, tibia and foot ``rx``, both sides):
for autocorr the median of those that have a period; for fft a harmonic consensus (a DOF's
strongest component may be the 2nd harmonic of the cycle: see ``_harmonic_consensus``).  The
confidence is the fraction of those six DOFs that agree within 5 % with the estimate (DOFs
without a period count against it): 1.0 = all agree; irregular motions (a drunk walk) score
near 0 and their estimate should not be trusted.
"""
from __future__ import annotations

import numpy as np

from .spectrum import fundamental, linear_trend, rotation_mask, unwrap_degrees

MIN_STD = 0.2  # degrees (or file units for translations): below this a DOF "does not move"
KEY_FRACTION = 0.8  # a peak counts if it is at least this fraction of the highest prominent one
MIN_PROMINENCE = 0.25  # a drop smaller than this (in correlation units) does not split cycles
MIN_PEAK = 0.3  # a period peak must correlate at least this much
AGREE = 0.05  # relative tolerance for the confidence
HARMONIC_WEIGHT = 0.75  # FFT consensus: weight of "this DOF's period is half the cycle"
WINDOW_SECONDS = 5.0  # autocorrelation window for long motions (longest period: 0.8 x this)

LEG_JOINTS = ("lfemur", "rfemur", "ltibia", "rtibia", "lfoot", "rfoot")
TABLE_JOINTS = ("lfemur", "rfemur", "ltibia", "rtibia", "lfoot", "rfoot",
                "lradius", "rradius", "lhumerus", "rhumerus")


def _prep(x):
    x = np.asarray(x, dtype=np.float64)
    one = x.ndim == 1
    x2 = x[:, None] if one else x
    return x2 - linear_trend(x2), one


def nsdf(x, max_lag: int | None = None) -> np.ndarray:
    """Normalised autocorrelation (F,)->(L,) or (F, C)->(L, C) of detrended curves, lag 0..L-1."""
    from scipy import fft as sfft  # scipy loads on first use
    r, one = _prep(x)
    F = len(r)
    L = F if max_lag is None else int(min(F, max_lag + 1))
    n = sfft.next_fast_len(2 * F, real=True)
    X = sfft.rfft(r, n=n, axis=0)
    acf = sfft.irfft(X * np.conj(X), n=n, axis=0)[:L]
    sq = r * r
    cs = np.concatenate([np.zeros((1, r.shape[1])), np.cumsum(sq, axis=0)])
    tau = np.arange(L)
    # m(tau) = sum_{t<F-tau} x_t^2 + sum_{t>=tau} x_t^2
    m = cs[F - tau] + (cs[F] - cs[tau])
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(m > 1e-300, 2.0 * acf / np.where(m > 1e-300, m, 1.0), 0.0)
    return out[:, 0] if one else out


def windowed_nsdf(x, window: int, max_lag_fraction: float = 0.8) -> np.ndarray:
    """The mean of ``nsdf`` over half-overlapping windows of ``window`` frames (the whole curve
    when it is shorter).  A long motion's cycle drifts (an old man's walk slows down and speeds
    up): correlating within a few seconds keeps the peak sharp where one global correlation
    washes it out.  Lags 0 .. ``max_lag_fraction * window``."""
    x = np.asarray(x, dtype=np.float64)
    one = x.ndim == 1
    x2 = x[:, None] if one else x
    F, C = x2.shape
    W = int(window)
    if F <= W:
        out = nsdf(x2, max_lag=int(max_lag_fraction * F))
    else:
        hop = max(1, W // 2)
        starts = list(range(0, F - W + 1, hop))
        if starts[-1] != F - W:
            starts.append(F - W)
        # all windows of all channels in one (W, n_windows * C) call
        X = np.concatenate([x2[s:s + W] for s in starts], axis=1)
        R = nsdf(X, max_lag=int(max_lag_fraction * W))
        out = R.reshape(len(R), len(starts), C).mean(axis=1)
    return out[:, 0] if one else out


def _parabolic(y, i):
    if 0 < i < len(y) - 1:
        a, b, c = y[i - 1], y[i], y[i + 1]
        den = a - 2 * b + c
        if den < 0:
            return i + float(np.clip(0.5 * (a - c) / den, -0.5, 0.5))
    return float(i)


def prominent_peaks(x: np.ndarray, min_prominence: float) -> np.ndarray:
    """The local maxima of ``x`` (a flat top: its middle sample) whose prominence -- the height
    above the higher of the lowest points between it and the nearest higher sample on either
    side (or the end) -- is at least ``min_prominence``: ``scipy.signal.find_peaks(x,
    prominence=...)``'s peaks, by hand because importing scipy.signal (and scipy.stats with it)
    took most of ``mocapviewer period``'s time from the shell."""
    x = np.asarray(x, float)
    n = len(x)
    if n < 3:
        return np.zeros(0, int)
    # runs of equal samples: a maximum is a run higher than the samples on both sides of it
    starts = np.flatnonzero(np.concatenate(([True], np.diff(x) != 0)))
    ends = np.concatenate((starts[1:] - 1, [n - 1]))
    inner = (starts > 0) & (ends < n - 1)
    s, e = starts[inner], ends[inner]
    top = (x[s - 1] < x[s]) & (x[e + 1] < x[e])
    out = []
    for a, b in zip(s[top], e[top]):
        h = x[a]
        left, right = np.flatnonzero(x[:a] > h), np.flatnonzero(x[b + 1:] > h)
        lo = x[left[-1] + 1 if left.size else 0:a].min()
        hi = x[b + 1:b + 1 + right[0] if right.size else n].min()
        if h - max(lo, hi) >= min_prominence:
            out.append((a + b) // 2)
    return np.asarray(out, int)


def autocorr_peak(r: np.ndarray, *, min_lag: int = 8, key_fraction: float = KEY_FRACTION,
                  min_prominence: float = MIN_PROMINENCE, min_peak: float = MIN_PEAK):
    """The period lag of one normalised autocorrelation curve, or None (see module doc)."""
    r = np.asarray(r, float)
    if len(r) < min_lag + 3:
        return None
    peaks = prominent_peaks(r, min_prominence)
    peaks = peaks[(peaks >= min_lag) & (r[peaks] >= min_peak)]
    if len(peaks) == 0:
        return None
    best = r[peaks].max()
    ok = peaks[r[peaks] >= key_fraction * best]
    return _parabolic(r, int(ok[0]))


def dof_periods(x, fps: float = 120.0, *, min_std: float = MIN_STD, unwrap_mask=None,
                max_lag_fraction: float = 0.8, window_seconds: float = WINDOW_SECONDS) -> dict:
    """Per column: ``fft_period``, ``autocorr_period`` (frames, or None), ``fundamental_cycles``
    (cycles per motion), ``fundamental_hz`` and ``moves``.  Lists of length C (or scalars)."""
    x = np.asarray(x, dtype=np.float64)
    one = x.ndim == 1
    x2 = x[:, None] if one else x
    if unwrap_mask is not None:
        x2 = unwrap_degrees(x2, unwrap_mask)
    F, C = x2.shape
    res = x2 - linear_trend(x2)
    moves = res.std(axis=0) >= min_std
    fft_p = [None] * C
    ac_p = [None] * C
    cyc = [None] * C
    hz = [None] * C
    if F >= 16 and moves.any():
        idx = np.flatnonzero(moves)
        fu = fundamental(x2[:, idx], fps)
        R = windowed_nsdf(x2[:, idx], int(round(window_seconds * fps)), max_lag_fraction)
        for n, c in enumerate(idx):
            p = float(fu["period_frames"][n])
            if np.isfinite(p) and p <= F:  # at least one whole cycle in the motion
                fft_p[c] = p
            cyc[c] = float(fu["cycles"][n])
            hz[c] = float(fu["freq_hz"][n])
            ac_p[c] = autocorr_peak(R[:, n])
    out = {"fft_period": fft_p, "autocorr_period": ac_p, "fundamental_cycles": cyc,
           "fundamental_hz": hz, "moves": moves.tolist()}
    if one:
        out = {k: v[0] for k, v in out.items()}
    return out


def _robust(values):
    """Median of the DOFs that have a period; confidence = the fraction of ALL the DOFs asked
    (those without a period count against it) within ``AGREE`` of the median."""
    v = np.array([p for p in values if p is not None], float)
    if len(v) == 0:
        return None, 0.0
    med = float(np.median(v))
    conf = float(np.sum(np.abs(v - med) <= AGREE * med) / len(values))
    return med, conf


def _harmonic_consensus(values):
    """For FFT periods: the strongest component of a knee or ankle curve is often the 2nd
    harmonic (two bumps per gait cycle), so a DOF's FFT period may be the cycle or half of it.
    Each DOF period p supports the cycle candidates p (weight 1) and 2p (weight
    ``HARMONIC_WEIGHT``, so that agreeing DOFs do not vote for twice their period); the
    best-supported candidate wins (ties: the shorter), and the estimate is the median of its supporters'
    values (each scaled by its k).  Confidence as in ``_robust``."""
    v = [p for p in values if p is not None]
    if not v:
        return None, 0.0
    best = None
    for c in sorted({p * k for p in v for k in (1, 2)}):
        sup, score = [], 0.0
        for p in v:
            for k, w in ((1, 1.0), (2, HARMONIC_WEIGHT)):
                if abs(p * k - c) <= AGREE * c:
                    sup.append(p * k)
                    score += w
                    break
        key = (score, -c)
        if best is None or key > best[0]:
            best = (key, sup)
    sup = best[1]
    med = float(np.median(sup))
    conf = float(sum(abs(p - med) <= AGREE * med for p in sup) / len(values))
    return med, conf


def period_table(motion, joints=None) -> list[dict]:
    """Per-DOF rows like the thesis' Tables 4.6-4.11 for the given joints (default: the leg
    and arm joints), every DOF of each joint."""
    sk = motion.skeleton
    if joints is None:
        from ..core.bodyparts import body_part_joints
        ids = []
        for part in ("LEFT_LEG", "RIGHT_LEG", "LEFT_ARM", "RIGHT_ARM"):
            ids += body_part_joints(sk, part)
        joints = [sk.joints[i].name for i in ids]
    cols, names = [], []
    for j in joints:
        jo = sk.joints[sk.index(j)]
        for d in jo.dofs:
            cols.append(sk.channel_index(j, d))
            names.append((j, d))
    if not cols:
        return []
    x = motion.channels[:, cols]
    per = dof_periods(x, motion.fps, unwrap_mask=rotation_mask(sk)[cols])
    rows = []
    for n, (j, d) in enumerate(names):
        rows.append({"joint": j, "dof": d, "fft_period": per["fft_period"][n],
                     "autocorr_period": per["autocorr_period"][n],
                     "fundamental_cycles": per["fundamental_cycles"][n],
                     "fundamental_hz": per["fundamental_hz"][n]})
    return rows


def estimate_period(motion, joint: str | None = None, dof: str | None = None,
                    method: str = "autocorr") -> dict:
    """The period of a motion (or of one DOF) with the per-DOF table.

    Returns ``{"period_frames", "period_seconds", "method", "confidence", "per_dof": [...]}``.
    ``period_frames`` is None when no period is found.  With ``joint``/``dof`` the estimate and
    the table are that DOF's only (confidence 1 when it has a period).
    """
    if method not in ("fft", "autocorr"):
        raise ValueError(f"unknown period method {method!r} (expected fft or autocorr)")
    sk = motion.skeleton
    key = "fft_period" if method == "fft" else "autocorr_period"
    if joint is not None:
        c = sk.channel_index(joint, dof)
        per = dof_periods(motion.channels[:, c], motion.fps, unwrap_mask=rotation_mask(sk)[[c]])
        rows = [{"joint": joint, "dof": dof.lower(), "fft_period": per["fft_period"],
                 "autocorr_period": per["autocorr_period"], "fundamental_cycles": per["fundamental_cycles"],
                 "fundamental_hz": per["fundamental_hz"]}]
        p = rows[0][key]
        conf = 1.0 if p is not None else 0.0
    else:
        rows = period_table(motion)
        legs = [r[key] for r in rows if r["joint"] in LEG_JOINTS and r["dof"] == "rx"]
        if not legs:
            # a skeleton without CMU leg names: every moving DOF of the legs found from the
            # hierarchy (which axis is sagittal is not known)
            from ..core.bodyparts import body_part_joints
            leg_names = {sk.joints[i].name for part in ("LEFT_LEG", "RIGHT_LEG") for i in body_part_joints(sk, part)}
            legs = [r[key] for r in rows if r["joint"] in leg_names and r["fundamental_cycles"] is not None]
        p, conf = _robust(legs) if method == "autocorr" else _harmonic_consensus(legs)
    return {"period_frames": p, "period_seconds": None if p is None else p / motion.fps, "method": method,
            "confidence": conf, "per_dof": rows}
