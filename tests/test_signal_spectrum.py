"""Spectra, fundamentals and FFT filters/gains with honest end handling."""
from __future__ import annotations

import numpy as np
import pytest

import mocapviewer as mv
from mocapviewer.analysis import spectrum as S

from conftest import ASSETS


@pytest.fixture(scope="module")
def walk():
    return mv.load(ASSETS / "07.asf", ASSETS / "07_01.amc")


def _end_mid(err, E=10):
    end = np.sqrt(np.mean(np.concatenate([err[:E], err[-E:]]) ** 2))
    mid = np.sqrt(np.mean(err[E:-E] ** 2))
    return end, mid


def _clean(x):
    """A clean version of a real curve: the capture has a few glitches (07_01's lfemur rx
    jumps by 3.5 degrees at frame 4) that any filter rightly removes."""
    from scipy.ndimage import gaussian_filter1d
    return gaussian_filter1d(np.asarray(x, float), 3, axis=0, mode="nearest")


@pytest.mark.parametrize("joint,dof", [("lfemur", "rx"), ("ltibia", "rx"), ("root", "tz"), ("root", "ry"),
                                       ("lowerback", "ry"), ("rfoot", "rx"), ("lhumerus", "ry")])
@pytest.mark.parametrize("ratio", [0.02, 0.1])
def test_filter_clean_curve_no_end_wiggles(walk, joint, dof, ratio):
    """Filtering a clean real curve changes its ends about as much as its middle."""
    x = _clean(walk.channel(joint, dof))
    end, mid = _end_mid(S.fft_edit(x, ratio=ratio) - x)
    assert end <= 2.0 * mid + 0.01 * np.std(x), (end, mid)


@pytest.mark.parametrize("ratio", [0.02, 0.1])
def test_filter_ends_over_all_channels(walk, ratio):
    """Over every moving channel: ours keeps end and middle changes alike, zero-padding not."""
    x = _clean(walk.channels)
    x = x[:, x.std(0) > 1]

    def ratios(y):
        e = y - x
        end = np.sqrt(np.mean(np.concatenate([e[:10], e[-10:]]) ** 2, axis=0))
        return end / np.sqrt(np.mean(e[10:-10] ** 2, axis=0))

    ours, naive = ratios(S.fft_edit(x, ratio=ratio)), ratios(S.naive_fft_filter(x, ratio))
    assert np.median(ours) < 1.3
    assert np.median(naive) > 2 * np.median(ours)


def test_zero_padding_makes_end_wiggles(walk):
    """The thesis' zero-padding does wiggle at the ends of a drifting curve: the check above
    can fail."""
    x = walk.channel("root", "tz")  # forward travel: -31.7 .. 31.7
    end, mid = _end_mid(S.naive_fft_filter(x, 0.1) - x)
    assert end > 3 * mid
    end2, mid2 = _end_mid(S.fft_edit(x, ratio=0.1) - x)
    assert end2 < end / 20


def test_identity_and_gain(walk):
    x = walk.channels
    assert np.abs(S.fft_edit(x) - x).max() < 1e-9
    tr = S.linear_trend(x)
    y = S.fft_edit(x, gain=2.0)
    assert np.abs((y - tr) - 2 * (x - tr)).max() < 1e-9  # a gain scales all but mean and drift
    g = np.linspace(0.5, 1.5, x.shape[1])
    assert np.abs(S.fft_edit(x, gain=g) - (tr + g * (x - tr))).max() < 1e-9


def test_filter_removes_noise():
    rng = np.random.default_rng(3)
    t = np.arange(400)
    clean = 30 * np.sin(2 * np.pi * t / 130 + 0.4) + 8 * np.sin(2 * np.pi * t / 65) + 0.05 * t
    noisy = clean + rng.normal(0, 1.5, len(t))
    rms = lambda y: np.sqrt(np.mean((y - clean) ** 2))  # noqa: E731
    assert rms(S.fft_edit(noisy, ratio=0.02)) < 0.5 * rms(noisy)
    assert rms(S.naive_fft_filter(noisy, 0.02)) > rms(noisy)  # zero-padding's end ringing costs more


def test_filter_vectorized_equals_per_column(walk):
    x = walk.channels[:, :12]
    allc = S.fft_edit(x, ratio=0.1)
    one = np.stack([S.fft_edit(x[:, k], ratio=0.1) for k in range(12)], axis=1)
    assert np.abs(allc - one).max() < 1e-9


def test_fundamental_of_a_sine():
    F, fps = 316, 120.0
    t = np.arange(F)
    for P in (40.0, 97.3, 130.0):
        x = 10 * np.sin(2 * np.pi * t / P + 1.0) + 0.02 * t
        f = S.fundamental(x, fps)
        assert abs(f["period_frames"] - P) / P < 0.01
        assert abs(f["cycles"] - F / P) < 0.03
        assert abs(f["freq_hz"] - fps / P) / (fps / P) < 0.01


def test_spectrum_axes():
    F, fps = 300, 120.0
    x = np.sin(2 * np.pi * np.arange(F) * 6 / F)  # 6 cycles per motion
    sp = S.spectrum(x, fps)
    assert np.allclose(sp.cycles, sp.freqs_hz * F / fps)
    k = np.argmax(sp.magnitude)
    assert abs(sp.cycles[k] - 6) < 0.2 and abs(sp.freqs_hz[k] - 6 * fps / F) < 0.1
    assert abs(sp.magnitude[k] - 1.0) < 0.1  # amplitude-normalised


def test_unwrap_before_spectrum():
    t = np.arange(400)
    smooth = 200 * np.sin(2 * np.pi * t / 150) + 2.5 * t  # runs past +-1000 degrees
    wrapped = (smooth + 180) % 360 - 180
    assert np.abs(S.unwrap_degrees(wrapped) - (smooth - (smooth[0] - wrapped[0]))).max() < 1e-9
    a = S.fft_edit(wrapped, ratio=0.1, unwrap_mask=np.array([True]))
    b = S.fft_edit(smooth, ratio=0.1)
    assert np.abs((a - S.unwrap_degrees(wrapped)) - (b - smooth)).max() < 1e-9
