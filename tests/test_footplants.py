"""Foot-plant detection: against hand labels (tests/data/labels/), invariances, robustness on
jumps/hops/cartwheels, user seeds, and the console commands / CLI."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import mocapviewer
from mocapviewer.analysis import footplants as fp
from mocapviewer.console import Context, run_line
from mocapviewer.store import MotionStore

from conftest import ASSETS, DATA, ROOT, shared_file, shared_param

# the ground truth: heel and ball contacts judged by eye, frame by frame, on contact sheets
# drawn with the viewer's renderer (tests/data/labels/viewer/README*.md, /work rule in
# tests/data/labels/viewer/README.md); the older labels in tests/data/labels/ were read off the
# detector's own signals and are kept only for comparison
LABELS = DATA / "labels" / "viewer"


def label(name):
    return json.loads((LABELS / f"{name}.json").read_text())


def _path(rel):
    return shared_file(rel[len("shared:"):]) if rel.startswith("shared:") else ROOT / rel


def load_labelled(name, asf=None):
    L = label(name)
    amc = _path(L["file"])
    if asf is None:
        asf = _path(L["asf"])
    return mocapviewer.load(asf, amc), L


def labelled(*names, folder=LABELS):
    """Label names as parametrize values, marked ``shared`` when their motion is in ../shared."""
    def shared(n):
        L = json.loads((folder / f"{n}.json").read_text())
        return any(str(L[k]).startswith("shared:") for k in ("file", "asf"))
    return [shared_param(n, shared(n)) for n in names]


WALKS = labelled("07_01", "35_01", "16_11")
HARD = labelled("09_01", "35_17", "137_16", "137_33")  # two runs (35_17 only in ../shared) and two stylized walks


def check_shape(d, n):
    assert set(d) == set(fp.FOOT_PARTS) | {"method", "frames"}
    assert d["frames"] == n
    for p in fp.FOOT_PARTS:
        ivs = d[p]
        for s, e in ivs:
            assert isinstance(s, int) and isinstance(e, int)
            assert 0 <= s <= e < n
        for (s0, e0), (s1, e1) in zip(ivs, ivs[1:]):
            assert e0 + 1 < s1  # sorted, disjoint, not touching


# ------------------------------------------------------------------ accuracy vs hand labels
@pytest.mark.parametrize("method", ["threshold", "knee", "auto"])
@pytest.mark.parametrize("name", WALKS)
def test_walks_match_hand_labels(name, method):
    """Issue 5's walk target: a mean bound error of at most 2 frames with no missed or extra
    interval (1.68 on 07_01, 1.06 on 16_11, 0.71 on 35_01); docs/footplants.md has the tables."""
    m, L = load_labelled(name)
    d = fp.detect_footplants(m, method)
    check_shape(d, m.n_frames)
    r = fp.compare(d, L)
    assert r["missed"] == 0 and r["extra"] == 0, r
    assert r["mean"] <= 2.0, r
    assert r["max"] <= 18, r


@pytest.mark.parametrize("method", ["threshold", "knee", "auto"])
@pytest.mark.parametrize("name", HARD)
def test_run_and_stylized_walk_match_hand_labels(name, method):
    """Target: mean bound error at most 4 frames on the run and the stylized walks."""
    m, L = load_labelled(name)
    r = fp.compare(fp.detect_footplants(m, method), L)
    assert r["mean"] <= 4.0, r
    # of 10-60 labelled intervals; the drunk walk's brief drags and a heel point swung down
    # to the floor by a foot standing vertical on its ball are the misses and extras
    assert r["missed"] + r["extra"] <= (5 if name == "137_16" else 1), r


@pytest.mark.parametrize("name", labelled("09_01", "35_17"))
def test_no_plant_in_the_flight_phases_of_a_run(name):
    m, L = load_labelled(name)
    n = m.n_frames
    support = np.zeros(n, bool)
    for p in fp.FOOT_PARTS:
        support |= fp.intervals_to_mask(L[p], n)
    flights = [iv for iv in fp.mask_to_intervals(~support) if iv[1] - iv[0] >= 10]
    assert len(flights) >= 3  # the labels do have flight phases (a run, not a fast walk)
    for method in ("threshold", "knee", "auto"):
        d = fp.detect_footplants(m, method)
        det = np.zeros(n, bool)
        for p in fp.FOOT_PARTS:
            det |= fp.intervals_to_mask(d[p], n)
        for s, e in flights:  # allow two frames of bound error at each end
            assert not det[s + 2:e - 1].any(), (method, s, e, d)


@pytest.mark.parametrize("asf,limit", [(DATA / "35.asf", 2.0), (DATA / "16.asf", 2.0), (ASSETS / "137.asf", 4.5)])
def test_same_motion_on_other_subjects_skeleton(asf, limit):
    """07_01 (subject 7) played on other subjects' skeletons, no retuning, against its own
    labels (judged on subject 7): no missed or extra plant; 1.45 frames on 16.asf, 1.73 on
    35.asf; 4.18 on 137.asf, whose feet move differently with the same angles (against
    labels judged on that skeleton it is 0.95: the next test)."""
    m, L = load_labelled("07_01", asf=asf)
    r = fp.compare(fp.detect_footplants(m), L)
    assert r["missed"] == 0 and r["extra"] == 0 and r["mean"] <= limit, r


@pytest.mark.parametrize("name", labelled("07_01_on_137", "07_01_on_12", folder=LABELS / "retarget"))
def test_retargeted_walk_matches_labels_judged_on_that_skeleton(name):
    """"The same motion loaded from another subject's skeleton gives the same quality": 07_01
    on subjects 137 and 12, against labels judged by eye on THAT skeleton (retargeting
    changes how the feet move): the walks' target, at most 2 frames and no missed or extra
    plant.  137: 0.95 frames, 12: 1.05.  On both the balls sink after landing and come back
    up a few mm; both labellers read the lift against the lowest level held after the strike
    (on 137 the ball then comes back down and rocked, on 12 it does not and the plant ends):
    before the detector read it that way (a percentile of the stance) 12 was 4.05."""
    L = json.loads((LABELS / "retarget" / f"{name}.json").read_text())
    m = mocapviewer.load(_path(L["asf"]), _path(L["file"]))
    r = fp.compare(fp.detect_footplants(m), L)
    assert r["missed"] == 0 and r["extra"] == 0 and r["mean"] <= 2.0, r


def test_run_on_a_smaller_skeleton():
    m, L = load_labelled("09_01", asf=shared_file("cmu/12/12.asf"))
    assert m.skeleton.size() * m.skeleton.metres_per_unit < 1.62  # subject 12 is small
    r = fp.compare(fp.detect_footplants(m), L)
    # two brief heel touches of the run are lost on the smaller feet
    assert r["missed"] + r["extra"] <= 2 and r["mean"] <= 3.0, r


def test_02_01_on_12_asf_agrees_with_its_own_skeleton():
    amc = shared_file("cmu/02/02_01.amc")
    a = fp.detect_footplants(mocapviewer.load(shared_file("cmu/02/02.asf"), amc))
    b = fp.detect_footplants(mocapviewer.load(shared_file("cmu/12/12.asf"), amc))
    r = fp.compare(b, a)
    # the same plants; their heel and ball lift earlier on subject 12's feet (13.4 frames on
    # average: the bounds read at 5 mm above the lowest level each point holds follow the
    # foot's geometry, and on this skeleton the flat foot rises after settling: the labels
    # judged on it, retarget/README_h.md, read 07_01's lifts the same way)
    assert r["missed"] == 0 and r["extra"] == 0 and r["mean"] <= 15.0, r


def test_knee_method_keeps_the_stance_cut_by_the_clip_start():
    """02_01 starts in a left stance whose loading-response flexion (37 degrees, against swing
    peaks near 60) the knee method once took for a swing: it dropped the left heel plant
    [4, 66] down to [54, 66].  A swing must reach 3/4 of the median swing peak."""
    amc = shared_file("cmu/02/02_01.amc")
    m = mocapviewer.load(shared_file("cmu/02/02.asf"), amc)
    th = fp.detect_footplants(m, "threshold")
    kn = fp.detect_footplants(m, "knee")
    assert kn["left_heel"][0][0] <= 6 and kn["left_toe"][0][0] <= 13
    r = fp.compare(kn, th)
    assert r["missed"] == 0 and r["extra"] == 0 and r["mean"] <= 1.0, r


# ------------------------------------------------------------------ invariances
def _shift_root(m, dx=0.0, dy=0.0, dz=0.0):
    ch = m.channels.copy()
    sk = m.skeleton
    root = sk.joints[0].name
    for dof, v in (("tx", dx), ("ty", dy), ("tz", dz)):
        ch[:, sk.channel_index(root, dof)] += v
    return m.with_channels(ch)


def test_ground_is_found_not_assumed():
    m, L = load_labelled("35_01")
    base = fp.detect_footplants(m)
    up = fp.detect_footplants(_shift_root(m, dy=9.0, dx=-30.0, dz=55.0))  # ~0.5 m up, moved aside
    assert {p: up[p] for p in fp.FOOT_PARTS} == {p: base[p] for p in fp.FOOT_PARTS}
    sig = fp.signals(_shift_root(m, dy=9.0))
    assert sig.ground == pytest.approx(fp.signals(m).ground + 9.0, abs=1e-6)


def test_tilted_floor_is_followed():
    """07_01's floor rises ~2 degrees along the walk: the fitted plane has that slope, and the
    later stances' heights are near zero (not 3-4 cm as above a flat floor)."""
    m, L = load_labelled("07_01")
    sig = fp.signals(m)
    b, c = sig.slope
    assert 0.5 < np.degrees(np.arctan(np.hypot(b, c))) < 4.0
    for p in ("right_heel", "right_toe"):
        s, e = L[p][1]
        assert abs(np.median(sig.height[p][s:e + 1])) < 0.01


def test_foot_points_definition():
    m = mocapviewer.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    pts = fp.foot_points(m)
    P = m.global_positions()
    sk = m.skeleton
    assert set(pts) == set(fp.FOOT_PARTS)
    np.testing.assert_allclose(pts["left_toe"], P[:, sk.index("lfoot")])
    # the heel is rigid on the foot: fixed distance from the ankle, below it in the rest pose
    d = np.linalg.norm(pts["left_heel"] - P[:, sk.index("ltibia")], axis=1)
    assert np.ptp(d) < 1e-9 and d[0] > 0.2
    rest = sk.rest_positions()
    assert d[0] == pytest.approx(rest[sk.index("ltibia"), 1] - min(rest[sk.index("lfoot"), 1],
                                                                     rest[sk.index("ltoes"), 1]))


def test_generic_skeleton_legs():
    """A non-CMU skeleton (endorphin names): legs found from the hierarchy, plants detected."""
    m = mocapviewer.load(DATA / "endorphin" / "skeleton.asf", DATA / "endorphin" / "walking.amc")
    legs = fp.leg_joints(m.skeleton)
    names = m.skeleton.joint_names
    assert names[legs["left"]["shin"]] == "LeftKneeJoint" and names[legs["right"]["shin"]] == "RightKneeJoint"
    d = fp.detect_footplants(m)
    check_shape(d, m.n_frames)
    st = fp.stances(d)
    assert len(st["left"]) >= 5 and len(st["right"]) >= 5


# ------------------------------------------------------------------ jumps, hops, cartwheels
def test_hop_on_both_legs():
    m = mocapviewer.load(DATA / "HDM_mm.asf", DATA / "HDM_mm_hopBothLegs1hops_031_120.amc")
    d = fp.detect_footplants(m)
    check_shape(d, m.n_frames)
    n = m.n_frames
    sup = np.zeros(n, bool)
    for p in fp.FOOT_PARTS:
        sup |= fp.intervals_to_mask(d[p], n)
    # the flight: the frames where both feet's lowest point is highest
    pts = fp.foot_points(m)
    low = np.min([pts[p][:, 1] for p in fp.FOOT_PARTS], axis=0)
    apex = int(np.argmax(low))
    assert (low[apex] - low.min()) * m.skeleton.metres_per_unit > 0.05
    assert not sup[apex]
    assert sup[:apex].any() and sup[apex:].any()  # take-off and landing stances
    with pytest.raises(fp.KneeNotApplicable):
        fp.detect_footplants(m, "knee")


@pytest.mark.parametrize("rel", ["cmu/16/16_09.amc", "cmu/49/49_08.amc", "cmu/01/01_01.amc",
                                 "hdm05/HDM_mm_jogLeftCircle4StepsRstart_011_120.amc", "tests/data/sneak"])
def test_jumps_and_cartwheels_plausible(rel):
    if rel == "tests/data/sneak":
        amc, asf = DATA / "HDM_mm_sneak2StepsLStart_011_120.amc", DATA / "HDM_mm.asf"
    else:
        amc = shared_file(rel)
        asf = amc.with_name("HDM_mm.asf") if "hdm05" in rel else amc.with_name(amc.name.split("_")[0] + ".asf")
    m = mocapviewer.load(asf, amc)
    d = fp.detect_footplants(m, "auto")
    check_shape(d, m.n_frames)
    sig = fp.signals(m)
    for p in fp.FOOT_PARTS:  # a planted point is low and slow
        mask = fp.intervals_to_mask(d[p], m.n_frames)
        if mask.any():
            assert np.median(sig.height[p][mask]) < 0.02
            assert np.median(sig.speed[p][mask]) < 0.3
    try:
        fp.detect_footplants(m, "knee")
    except fp.KneeNotApplicable:
        pass


def test_tiny_and_empty_motions():
    m = mocapviewer.load(ASSETS / "07.asf", DATA / "odd" / "zeros.amc")
    check_shape(fp.detect_footplants(m), m.n_frames)
    empty = m.with_channels(np.zeros((0, m.channels.shape[1])))
    d = fp.detect_footplants(empty)
    assert d["frames"] == 0 and all(d[p] == [] for p in fp.FOOT_PARTS)
    with pytest.raises(ValueError):
        fp.detect_footplants(m, "nonsense")


# ------------------------------------------------------------------ seeds, stances, helpers
def test_seeds_win_and_calibrate():
    m, L = load_labelled("35_01")
    seeds = {"left_heel": L["left_heel"], "right_toe": [[100, 120]]}
    d = fp.detect_footplants(m, seeds=seeds)
    assert d["left_heel"] == L["left_heel"] and d["right_toe"] == [[100, 120]]
    # with correct seeds, the other parts are still detected, and not worse than without
    d = fp.detect_footplants(m, seeds={"left_heel": L["left_heel"], "right_toe": L["right_toe"]})
    blank = {"left_heel": [], "right_toe": []}
    r0 = fp.compare({**fp.detect_footplants(m), **blank}, {**L, **blank})
    r1 = fp.compare({**d, **blank}, {**L, **blank})
    # (calibrated on these seeds, the 7-frame right-heel touch at the clip's start is lost)
    assert r1["missed"] + r1["extra"] <= 1 and r1["mean"] <= r0["mean"] + 0.5, (r0, r1)


def test_seed_calibration_recovers_from_bad_thresholds():
    """With thresholds far too strict, a single seeded part brings the others back."""
    m, L = load_labelled("07_01")
    strict = fp.Params(height=0.012, heel_height=0.005, speed=0.15, heel_speed=0.15)
    r_bad = fp.compare(fp.detect_footplants(m, params=strict), L)
    d = fp.detect_footplants(m, params=strict, seeds={"left_heel": L["left_heel"]})
    r = fp.compare(d, L)
    assert r["mean"] < r_bad["mean"] and r["missed"] + r["extra"] <= r_bad["missed"] + r_bad["extra"]


def test_stances_merge_heel_and_toe():
    fpd = {"left_heel": [[0, 10], [40, 50]], "left_toe": [[5, 20], [51, 60]], "right_heel": [], "right_toe": [[3, 4]]}
    assert fp.stances(fpd) == {"left": [[0, 20], [40, 60]], "right": [[3, 4]]}


def test_window_cleanup_fills_gaps_and_drops_specks():
    sp = fp.DEFAULT_PARAMS.scaled(1.70, 120.0)
    m = np.zeros(300, bool)
    m[20:60] = True
    m[63:90] = True       # a 3-frame gap: filled
    m[150:152] = True     # a 2-frame speck, far from anything: dropped
    m[200:230] = True
    g = sp.max_gap + 1
    m[230 + g:280] = True  # a gap longer than max_gap: kept
    out = fp.window_cleanup(m, sp)
    iv = fp.mask_to_intervals(out)
    assert iv == [[20, 89], [200, 229], [230 + g, 279]]


def test_intervals_round_trip():
    rng = np.random.default_rng(1)
    for _ in range(50):
        mask = rng.random(137) < 0.4
        assert np.array_equal(fp.intervals_to_mask(fp.mask_to_intervals(mask), 137), mask)


def test_compare_counts_missed_and_extra():
    L = {"frames": 100, "left_heel": [[10, 20], [50, 60]], "left_toe": [], "right_heel": [], "right_toe": []}
    D = {"left_heel": [[12, 19], [80, 90]], "left_toe": [[1, 2]], "right_heel": [], "right_toe": []}
    r = fp.compare(D, L)
    assert r["missed"] == 1 and r["extra"] == 2 and r["mean"] == 1.5 and r["max"] == 2


# ------------------------------------------------------------------ console, store, CLI
@pytest.fixture
def ctx():
    c = Context(MotionStore())
    assert run_line(c, f"load {ASSETS / '07.asf'} {ASSETS / '07_01.amc'}")["ok"]
    return c


def test_print_runs_detection_and_matches_cli(ctx):
    r = run_line(ctx, "print_footplants 07_01.amc")
    assert r["ok"] and r["result"]["method"] == "threshold" and r["result"]["source"] == "detected (threshold)"
    out = subprocess.run([sys.executable, "-m", "mocapviewer.cli", "footplants", str(ASSETS / "07.asf"),
                          str(ASSETS / "07_01.amc"), "--json"], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == r["result"]
    assert "left_heel" in r["text"] and "method threshold" in r["text"]


def test_detect_command_methods_undo_and_overrides(ctx):
    before = run_line(ctx, "print_footplants 07_01.amc")["result"]
    r = run_line(ctx, "detect_footplants 07_01.amc knee")
    assert r["ok"] and r["result"]["method"] == "knee"
    assert ctx.store.get("07_01.amc").plants.method == "knee"
    ctx.store.undo()
    assert run_line(ctx, "print_footplants 07_01.amc")["result"] == before
    assert run_line(ctx, "left_heel_strikes 07_01.amc 60 110 190 240")["ok"]
    r = run_line(ctx, "print_footplants 07_01.amc")
    assert r["result"]["left_heel"] == [[60, 110], [190, 240]] and r["result"]["user"] == ["left_heel"]
    r = run_line(ctx, "detect_footplants 07_01.amc threshold")  # overrides still win
    assert r["result"]["left_heel"] == [[60, 110], [190, 240]]
    bad = run_line(ctx, "detect_footplants 07_01.amc sideways")
    assert not bad["ok"] and "method" in bad["error"]


def test_knee_not_applicable_is_a_clear_error():
    c = Context(MotionStore())
    assert run_line(c, f"load {DATA / 'HDM_mm.asf'} {DATA / 'HDM_mm_hopBothLegs1hops_031_120.amc'} as hop")["ok"]
    r = run_line(c, "detect_footplants hop knee")
    assert not r["ok"] and "knee method does not apply" in r["error"]
    assert run_line(c, "print_footplants hop")["result"]["method"] == "threshold"  # unchanged


def test_a_failing_detection_is_a_warning_never_a_crash(monkeypatch):
    def boom(*a, **k):
        raise RuntimeError("synthetic failure")
    monkeypatch.setattr(fp, "detect_footplants", boom)
    c = Context(MotionStore())
    assert run_line(c, f"load {ASSETS / '07.asf'} {ASSETS / '07_01.amc'}")["ok"]
    e = c.store.get("07_01.amc")
    assert e.effective_footplants() == {p: [] for p in fp.FOOT_PARTS}
    r = run_line(c, "print_footplants 07_01.amc")
    assert r["ok"] and "foot-plant detection failed: synthetic failure" in r["result"]["warning"]
    assert "warning: foot-plant detection failed" in r["text"]


def test_plants_are_found_on_demand_without_an_undo_step():
    from mocapviewer.store import evaluate as ev
    store = MotionStore()
    m = mocapviewer.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    e = store.add_motion(m, "w")
    eff = e.effective_footplants()
    assert eff["left_heel"] and not store.can_undo()
    assert eff == {p: fp.detect_footplants(m)[p] for p in fp.FOOT_PARTS}
    hits = ev.PLANTS.hits
    assert store.get("w").effective_footplants() == eff and ev.PLANTS.hits >= hits + 1  # cached, not re-detected


def test_vectorised_equals_naive_per_frame_reference():
    import importlib.util
    spec = importlib.util.spec_from_file_location("bench_footplants", ROOT / "benchmarks" / "bench_footplants.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    for asf, amc in ((ASSETS / "07.asf", ASSETS / "07_01.amc"), (ASSETS / "09.asf", ASSETS / "09_01.amc"),
                     (DATA / "16.asf", DATA / "16_11.amc"), (ASSETS / "137.asf", DATA / "137_33.amc"),
                     (ASSETS / "137.asf", ASSETS / "137_16.amc"), (ASSETS / "137.asf", ASSETS / "07_01.amc")):
        m = mocapviewer.load(asf, amc)
        ref = bench.naive_threshold(m)
        vec = fp.detect_footplants(m, "threshold")
        assert all(ref[p] == vec[p] for p in fp.FOOT_PARTS)


def test_rocking_is_bridged_but_a_tap_is_not():
    """A ball that rises a few mm in place for a few frames stays down (rocking); one that
    rises 3 cm (a tap) or slides is up: the plant splits."""
    m = mocapviewer.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    pts = fp.foot_points(m)
    s, e = fp.detect_footplants(m)["right_toe"][1]
    mid = (s + e) // 2
    mpu = m.skeleton.metres_per_unit

    def with_bump(height_m, slide_m=0.0):
        p = {k: v.copy() for k, v in pts.items()}
        bump = np.sin(np.linspace(0, np.pi, 9)) * height_m / mpu
        p["right_toe"][mid - 4:mid + 5, 1] += bump
        p["right_toe"][mid - 4:mid + 5, 0] += np.linspace(0, slide_m, 9) / mpu
        sig = fp.signals(m, points=p)
        return fp.mask_to_intervals(fp.detect_threshold(m, sig=sig)["right_toe"])

    def plants_over(ivs):
        return [iv for iv in ivs if iv[1] >= s - 10 and iv[0] <= e + 10]

    assert len(plants_over(with_bump(0.008))) == 1  # 8 mm in place: rocked
    assert len(plants_over(with_bump(0.03))) == 2   # 3 cm: a tap, the plant splits
    assert len(plants_over(with_bump(0.008, 0.05))) == 2  # 8 mm while sliding 5 cm: off
    # the rule itself
    d = np.array([1, 1, 0, 0, 1, 1, 0, 0, 0, 0, 1], bool)
    slow = np.ones(d.size, bool)
    assert fp._bridge_rocking(d, slow, 2).tolist() == [True] * 6 + [False] * 4 + [True]
    slow[3] = False  # the first break slides: kept; the second (4 frames) is bridged
    assert fp._bridge_rocking(d, slow, 4).tolist() == [True, True, False, False] + [True] * 7


def test_detection_is_invariant_to_heading_and_position():
    """Rotating the whole capture about the vertical and moving it gives the same plants
    (the ground plane, heights and speeds do not depend on where the volume was)."""
    m, L = load_labelled("07_01")  # a tilted floor: the fitted slope must rotate along
    pts = fp.foot_points(m)
    a = np.radians(37.0)
    R = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    moved = {p: x @ R.T + np.array([120.0, 7.0, -300.0]) for p, x in pts.items()}
    base = fp.detect_threshold(m)
    rot = fp.detect_threshold(m, sig=fp.signals(m, points=moved))
    for p in fp.FOOT_PARTS:
        assert fp.mask_to_intervals(rot[p]) == fp.mask_to_intervals(base[p])


def test_window_cleanup_properties():
    """For any mask: the clean-up only fills interior gaps (never moves an interval's outer
    bounds: each output interval starts and ends on an input-marked frame), and it keeps no
    run shorter than min_length (edge_min for a run cut by the first or last frame)."""
    from hypothesis import given, settings, strategies as st

    sp = fp.DEFAULT_PARAMS.scaled(1.70, 120.0)

    @settings(max_examples=200, deadline=None)
    @given(st.lists(st.booleans(), min_size=1, max_size=300))
    def check(bits):
        m = np.array(bits, bool)
        out = fp.window_cleanup(m, sp)
        for s, e in fp.mask_to_intervals(out):
            assert m[s] and m[e]
            edge = s == 0 or e == m.size - 1
            assert e - s + 1 >= (sp.edge_min if edge else sp.min_length)
        added = out & ~m
        if added.any():
            idx = np.flatnonzero(added)
            assert idx.min() > np.flatnonzero(m).min() and idx.max() < np.flatnonzero(m).max()

    check()


def test_gait_rule_fills_short_both_feet_up_gaps_of_walks_only():
    """gait_fill: a walk's short both-feet-up gap goes to the lower foot; a run is untouched.
    (On the masks before refine_bounds: the refined bounds leave the foot off while it pivots
    on the toe tip, so a refined walk does have both-feet-up frames.)"""
    import mocapviewer as mv
    from mocapviewer.analysis import footplants as fpm
    from conftest import ASSETS
    walk = mv.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    sig = fpm.signals(walk)
    raw = fpm.Params(refine=False)
    masks = fpm.detect_threshold(walk, raw, sig=sig)
    lt = masks["left_toe"]
    ends = np.flatnonzero(lt[:-1] & ~lt[1:])  # last frames of the left-toe intervals
    e = int(ends[0])
    cut = {p: m.copy() for p, m in masks.items()}
    # open an 8-frame gap with both feet up right after a left toe-off
    for p in cut:
        cut[p][e - 7:e + 1] = False
    filled = fpm.gait_fill(cut, sig)
    both_up = ~(filled["left_heel"] | filled["left_toe"] | filled["right_heel"] | filled["right_toe"])
    assert not both_up[e - 7:e + 1].any()
    assert fpm.gait_fill(masks, sig)["left_toe"].tolist() == lt.tolist()  # nothing to fill: unchanged
    run = mv.load(ASSETS / "09.asf", ASSETS / "09_01.amc")
    rs = fpm.signals(run)
    rm = fpm.detect_threshold(run, raw, sig=rs)
    assert all((fpm.gait_fill(rm, rs)[p] == rm[p]).all() for p in rm)  # runs keep their flight
    on = fpm.detect_footplants(walk, params=fpm.Params(walk_rule=True, refine=False))
    off = fpm.detect_footplants(walk, params=raw)
    assert on["left_heel"] == off["left_heel"]  # the clean walk has no gap to fill


def test_step_level_is_the_lowest_level_held_after_the_strike():
    """The level a step's lift is read against (the labels' "lowest steady level the point
    holds after its strike, ignoring a 1-3 frame dip"): the lowest height held for 4 frames
    at 120 Hz; a shorter dip, the slow rise through the stance and the push-off's sink in
    the plant's last quarter do not move it."""
    hold = int(round(fp.LEVEL_HOLD_S * 120))
    assert hold == 4
    h = np.full(80, 10.0)
    h[5:10] = [4.0, 3.0, 3.2, 3.1, 3.0]      # settles at 3.0-3.2 for 5 frames
    h[20:23] = 0.0                           # a 3-frame dip: ignored
    h[30:60] = np.linspace(10.0, 25.0, 30)   # the slow rise: does not raise it
    h[70:78] = -20.0                         # the push-off sink, in the last quarter
    assert fp._step_level(h, 0, 79, hold) == pytest.approx(3.2)
    h[40:44] = 1.0                           # held 4 frames: that is the level
    assert fp._step_level(h, 0, 79, hold) == pytest.approx(1.0)
    assert fp._step_level(h, 0, 79, hold, front=1.0) == pytest.approx(-20.0)


@pytest.mark.parametrize("name", ["07_01", "35_01"])
def test_same_walk_at_60_fps(name):
    """Every other frame of a labelled walk, played at 60 fps: the thresholds and windows are
    in seconds, so the same plants come out, the bounds within the walks' target counted in
    60 fps frames (the labels halved)."""
    from mocapviewer.core.motion import Motion
    m, L = load_labelled(name)
    m2 = Motion(m.skeleton, m.channels[::2], fps=m.fps / 2, name=name)
    half = {p: [[s // 2, e // 2] for s, e in L[p]] for p in fp.FOOT_PARTS}
    r = fp.compare(fp.detect_footplants(m2), dict(half, frames=m2.n_frames))
    assert r["missed"] == 0 and r["extra"] == 0 and r["mean"] <= 1.5, r
