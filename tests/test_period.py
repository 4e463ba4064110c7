"""Period of a cyclic motion: FFT and autocorrelation estimators, the per-DOF table, and the
check against the gait cycle seen in the feet (successive heel strikes of the same foot)."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import mocapviewer as mv
from mocapviewer.analysis import period as P
from mocapviewer.console import Context, execute
from mocapviewer.store import MotionStore

from conftest import ASSETS, SHARED, needs_shared


# ------------------------------------------------------------------ ground truth
def heel_strikes(motion, side: str, shin: str | None = None) -> np.ndarray:
    """Sub-frame heel-strike times of one foot from the ankle height (end of the tibia).

    Each swing has an apex (a prominent maximum of the ankle height); the strike is where the
    height, coming down from that apex, crosses half-way to the lowest point before the next
    apex (local levels, because the ground in 07_01 drifts by an inch).  Swings cut off by the
    start or the end of the motion are dropped."""
    from scipy.signal import find_peaks
    sk = motion.skeleton
    y = motion.global_positions()[:, sk.index(shin or side + "tibia"), 1]
    p2, p98 = np.percentile(y, [2, 98])
    rng = p98 - p2
    padded = np.concatenate([[-np.inf], y, [-np.inf]])
    apex, _ = find_peaks(padded, prominence=0.3 * rng, distance=int(0.25 * motion.fps))
    apex = apex - 1
    out = []
    for n, a in enumerate(apex):
        if a == 0 or a == len(y) - 1:
            continue
        b = apex[n + 1] if n + 1 < len(apex) else len(y)
        seg = y[a:b]
        lo = seg.min()
        if (b == len(y) and seg.argmin() == len(seg) - 1) or lo > p2 + 0.3 * rng:
            continue
        th = lo + 0.5 * (y[a] - lo)
        k = np.flatnonzero(seg < th)
        if len(k) == 0 or k[0] == 0:
            continue
        i = a + k[0]
        out.append(i - 1 + (y[i - 1] - th) / (y[i - 1] - y[i]))
    return np.array(out)


def gait_cycle(motion, shins=None):
    """(median same-foot strike interval, all intervals) or (None, [])."""
    shins = shins or {"l": None, "r": None}
    iv = np.concatenate([np.diff(heel_strikes(motion, s, shins[s])) for s in "lr"])
    return (float(np.median(iv)) if len(iv) else None), iv


def load(asf, amc):
    return mv.load(asf, amc)


# ------------------------------------------------------------------ estimators
def test_synthetic_periods_both_methods():
    F, fps = 500, 120.0
    t = np.arange(F)
    rng = np.random.default_rng(1)
    for per in (70.0, 113.3, 160.0):
        x = np.stack([20 * np.sin(2 * np.pi * t / per + ph) + 0.03 * t + rng.normal(0, 0.3, F)
                      for ph in (0.0, 1.0, 2.5)], axis=1)
        d = P.dof_periods(x, fps)
        for k in range(3):
            assert abs(d["fft_period"][k] - per) / per < 0.01
            assert abs(d["autocorr_period"][k] - per) / per < 0.01


def test_autocorr_skips_small_drops_between_big_ones():
    """A knee-like curve with two bumps per cycle: the autocorrelation has a secondary peak at
    the offset between the bumps; the rule must skip it and find the whole cycle."""
    F, per = 520, 130.0
    t = np.arange(F)
    x = 30 * np.exp(-((np.mod(t, per) - 90) / 12) ** 2) + 10 * np.exp(-((np.mod(t, per) - 30) / 10) ** 2)
    r = P.nsdf(x, max_lag=400)
    assert abs(P.autocorr_peak(r) - per) < 1.5
    # without the rule (any local maximum counts) the first peak is the wrong, short one
    naive = P.autocorr_peak(r, key_fraction=0.0, min_prominence=0.0, min_peak=-1.0)
    assert naive < 0.8 * per


def test_still_dofs_have_no_period():
    x = np.zeros((300, 2))
    x[:, 1] = 7.1
    d = P.dof_periods(x)
    assert d["fft_period"] == [None, None] and d["autocorr_period"] == [None, None]
    assert d["moves"] == [False, False]


def test_noise_has_no_autocorr_period():
    x = np.random.default_rng(0).normal(size=600)
    assert P.dof_periods(x)["autocorr_period"] is None


def test_table_0701_like_the_thesis():
    m = load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    rows = {(r["joint"], r["dof"]): r for r in P.period_table(m)}
    for j in P.TABLE_JOINTS:
        d = "ry" if "humerus" in j else "rx"
        assert (j, d) in rows
    assert rows[("lclavicle", "ry")]["fft_period"] is None  # does not move in 07_01
    assert rows[("lclavicle", "ry")]["autocorr_period"] is None
    for j in ("lfemur", "rfemur", "ltibia", "rtibia"):
        assert 120 < rows[(j, "rx")]["autocorr_period"] < 140
    # the strongest component of the left foot is the 2nd harmonic (thesis Table 4.6: 8 vs 4)
    assert rows[("lfoot", "rx")]["fft_period"] < 70


@pytest.mark.parametrize("asf,amc", [("07.asf", "07_01.amc"), ("07.asf", "07_02.amc"), ("09.asf", "09_01.amc")])
@pytest.mark.parametrize("method", ["autocorr", "fft"])
def test_assets_period_matches_the_gait_cycle(asf, amc, method):
    m = load(ASSETS / asf, ASSETS / amc)
    truth, iv = gait_cycle(m)
    assert truth is not None and len(iv) >= 1
    r = P.estimate_period(m, method=method)
    tol = 0.03 if (method == "autocorr" or m.n_frames > 2 * truth) else 0.10  # fft: < 2 cycles is coarse
    assert abs(r["period_frames"] / truth - 1) < tol, (r["period_frames"], truth)
    assert r["confidence"] >= 0.5


def test_footplant_detector_agrees():
    """Cross-check with the foot-plant detector: starts of heel plants (not cut by frame 0)."""
    from mocapviewer.analysis import footplants as fp
    m = load(ASSETS / "07.asf", ASSETS / "07_02.amc")
    plants = fp.detect_footplants(m, "threshold")
    iv = []
    for part in ("left_heel", "right_heel"):
        starts = [s for s, e in plants[part] if s > 0]
        iv += list(np.diff(starts))
    assert iv
    p = P.estimate_period(m)["period_frames"]
    assert abs(p / np.median(iv) - 1) < 0.03


def test_non_cmu_skeleton_walk():
    """NaturalMotion endorphin names (LeftKneeJoint, ...): the legs come from the hierarchy."""
    from conftest import DATA
    m = load(DATA / "endorphin" / "skeleton.asf", DATA / "endorphin" / "walking.amc")
    truth, iv = gait_cycle(m, {"l": "LeftKneeJoint", "r": "RightKneeJoint"})
    assert truth is not None and len(iv) > 10
    for method in ("autocorr", "fft"):
        r = P.estimate_period(m, method=method)
        tol = 0.03 if method == "autocorr" else 0.08  # fft over 14 s of a varying walk is biased
        assert abs(r["period_frames"] / truth - 1) < tol, (method, r["period_frames"], truth)


def test_irregular_walk_has_low_confidence():
    """137_16 is a drunk walk: its steps vary from 70 to 185 frames; the estimate must say so."""
    m = load(ASSETS / "137.asf", ASSETS / "137_16.amc")
    truth, iv = gait_cycle(m)
    assert np.std(iv) / np.mean(iv) > 0.2  # really irregular
    assert P.estimate_period(m, method="autocorr")["confidence"] < 0.5
    assert P.estimate_period(m, method="fft")["confidence"] <= 0.5  # 3 of the 6 leg DOFs agree by chance


# ------------------------------------------------------------------ shared walks and runs
SHARED_WALKS_RUNS = [
    "cmu/02/02_01", "cmu/07/07_01", "cmu/07/07_02", "cmu/07/07_04", "cmu/07/07_07", "cmu/07/07_12",
    "cmu/08/08_04", "cmu/09/09_01", "cmu/09/09_06", "cmu/16/16_11", "cmu/35/35_01", "cmu/35/35_17",
    "cmu/74/74_01", "cmu/137/137_04", "cmu/137/137_16", "cmu/137/137_29", "cmu/137/137_33",
]


@needs_shared
@pytest.mark.parametrize("rel", SHARED_WALKS_RUNS)
def test_shared_walks_and_runs(rel):
    subj = rel.split("/")[1]
    amc = SHARED / (rel + ".amc")
    if not amc.exists():
        pytest.skip(f"{rel} is not in the shared data")
    m = load(SHARED / "cmu" / subj / f"{subj}.asf", amc)
    truth, iv = gait_cycle(m)
    if truth is None:
        pytest.skip("the motion is too short to see two strikes of the same foot")
    r = P.estimate_period(m)
    spread = 1.4826 * np.median(np.abs(iv - truth)) / truth  # robust: a missed strike is one outlier
    if spread > 0.12:  # cat walk, drunk walk: no steady cycle to match
        assert r["confidence"] < 0.5
        return
    assert abs(r["period_frames"] / truth - 1) < 0.03, (r["period_frames"], truth)
    assert r["confidence"] >= 0.5


# ------------------------------------------------------------------ console and CLI
def test_period_command_and_cli_agree():
    ctx = Context(MotionStore())
    m = load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    ctx.store.add_motion(m, "07_01.amc")
    r = execute(ctx, "period 07_01.amc").data
    assert {"period_frames", "period_seconds", "method", "per_dof"} <= set(r)
    assert r["method"] == "autocorr"
    assert abs(r["period_seconds"] - r["period_frames"] / 120) < 1e-12
    for row in r["per_dof"]:
        assert {"joint", "dof", "fft_period", "autocorr_period"} <= set(row)
    one = execute(ctx, "period 07_01.amc ltibia rx fft").data
    assert one["method"] == "fft" and len(one["per_dof"]) == 1 and one["per_dof"][0]["joint"] == "ltibia"
    assert execute(ctx, "period 07_01.amc fft").data["method"] == "fft"
    out = subprocess.run([sys.executable, "-m", "mocapviewer.cli", "period", str(ASSETS / "07.asf"),
                          str(ASSETS / "07_01.amc"), "--json"], capture_output=True, text=True, timeout=120)
    if out.returncode != 0 and "No module named" in out.stderr:
        out = subprocess.run(["mocapviewer", "period", str(ASSETS / "07.asf"), str(ASSETS / "07_01.amc"), "--json"],
                             capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    cli = json.loads(out.stdout)
    assert cli["period_frames"] == pytest.approx(r["period_frames"], rel=1e-12)
    assert [(x["joint"], x["dof"]) for x in cli["per_dof"]] == [(x["joint"], x["dof"]) for x in r["per_dof"]]
    nope = [x for x in cli["per_dof"] if x["joint"] == "lclavicle"]
    assert nope and all(x["fft_period"] is None and x["autocorr_period"] is None for x in nope)


def test_period_after_edit_uses_the_edited_motion():
    ctx = Context(MotionStore())
    ctx.store.add_motion(load(ASSETS / "07.asf", ASSETS / "07_01.amc"), "w")
    before = execute(ctx, "period w lowerback ry").data["per_dof"][0]
    execute(ctx, "band_gain w lowerback.ry 0-4 0")  # remove every fast band
    after = execute(ctx, "period w lowerback ry").data["per_dof"][0]
    assert before["fft_period"] is not None and after["fft_period"] is not None
    assert after != before


@settings(max_examples=300, deadline=None)
@given(st.lists(st.floats(-3, 3, allow_nan=False).map(lambda v: round(v, 1)), min_size=0, max_size=120),
       st.floats(0, 2))
def test_prominent_peaks_are_scipy_s(values, prominence):
    """The period's peak finder (by hand: importing scipy.signal took most of ``mocapviewer
    period`` from the shell) finds the peaks ``scipy.signal.find_peaks(x, prominence=p)``
    finds, flat tops (the rounding makes many) included."""
    from scipy.signal import find_peaks
    from mocapviewer.analysis.period import prominent_peaks
    x = np.asarray(values, float)
    want = find_peaks(x, prominence=prominence)[0] if len(x) else np.zeros(0, int)
    assert np.array_equal(prominent_peaks(x, prominence), want)
