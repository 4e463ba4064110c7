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

from conftest import ASSETS, DATA, ROOT, needs_shared, shared_file, shared_param

# the ground truth: gait events (heel strike, toe strike, heel off, ball off, toe off) read by
# eye on contact sheets by labellers who had not seen the detector (tests/data/labels/gait/
# README.md, the definition the detector implements); the older labels (viewer/: a point down
# while within 5 mm of its level, "toe" = the ball; and tests/data/labels/*.json) were written
# under the old contact rule and are kept for comparison (a step-level check below)
GAIT = DATA / "labels" / "gait"
VIEWER = DATA / "labels" / "viewer"
KIND = {"07_01": "walk", "35_01": "walk", "16_11": "walk", "09_01": "run", "35_17": "run", "49_04": "run",
        "137_16": "stylized", "137_33": "stylized", "07_12": "walk", "135_06": "stylized"}  # (135_06: a kata)
TARGET = {"walk": 1.5, "run": 3.0, "stylized": 3.0}  # issue 16: mean bound error (frames)


def _path(rel):
    if rel.startswith("shared:"):
        return shared_file(rel[len("shared:"):])
    p = (ROOT / rel).resolve()
    if not p.exists() and "shared" in rel:
        pytest.skip(f"{rel} is not present")
    return p


def gait_label(name):
    return json.loads((GAIT / f"{name}.json").read_text())


def load_labelled(name, asf=None, folder=GAIT):
    L = json.loads((folder / f"{name}.json").read_text())
    return mocapviewer.load(_path(L["asf"]) if asf is None else asf, _path(L["file"])), L


def gait_takes():
    return sorted(p.stem for p in GAIT.glob("*.json"))


def uses_shared(name, folder=GAIT) -> bool:
    L = json.loads((folder / f"{name}.json").read_text())
    return any(str(L[k]).startswith(("shared:", "../shared")) for k in ("file", "asf"))


def labelled(*names, folder=GAIT):
    """Label names as parametrize values, marked ``shared`` when their motion is in ../shared."""
    return [shared_param(n, uses_shared(n, folder)) for n in names]


def check_shape(d, n):
    assert set(d) == set(fp.PLANT_PARTS) | {"method", "frames", "steps", "contact"}
    assert d["frames"] == n
    for p in fp.PLANT_PARTS:
        ivs = d[p]
        for s, e in ivs:
            assert isinstance(s, int) and isinstance(e, int)
            assert 0 <= s <= e < n
        for (s0, e0), (s1, e1) in zip(ivs, ivs[1:]):
            assert e0 + 1 < s1  # sorted, disjoint, not touching
    for side in ("left", "right"):  # a drag is part of a toe interval, after its toe strike; a
        toe = fp.intervals_to_mask(d[f"{side}_toe"], n)  # skid part of a heel interval, from its strike
        heel = fp.intervals_to_mask(d[f"{side}_heel"], n)
        for s, e in d[f"{side}_drag"]:
            assert toe[s:e + 1].all() and s > 0 and toe[s - 1], (side, s, e)
        strikes = {a for a, _ in d[f"{side}_heel"]}
        for s, e in d[f"{side}_skid"]:
            assert heel[s:e + 1].all() and s in strikes, (side, s, e)


def scored(m, L, method):
    from mocapviewer.analysis import gait
    d = fp.detect_footplants(m, method)
    return d, fp.compare(d, L), gait.compare_events(d["steps"], L["events"], m.n_frames, segment=L.get("segment"))


# ------------------------------------------------------------------ accuracy vs the gait labels
# takes on which the detector misses a target (on the intervals as a whole or per event kind):
# measured, kept visible (docs/footplants.md); strict: a fix must flip them
MISSED_TARGETS = {
    "35_01": "per event kind: toe strike 2.00 frames (walk target 1.5; intervals 0.96)",
    "16_11": "per event kind: toe strike 2.71 frames (walk target 1.5; intervals 1.38)",
    "07_01_on_12": "3.86 frames (walk target 1.5): on 12's bones the stance foot floats up 1.4 cm after "
                   "landing, the ball offs come 30 frames early; the right heel offs lie 22-27 frames after b's "
                   "(b reads them at the toe strike) and within 4 of f's (second labels: 0.95); a third labeller, n, "
                   "reads them at the rise's later speed-up: the median of the three is 1.60 from the detector",
    "07_01_on_137": "1.64 frames (target 1.5): ball off 7.2, heel off 3.4, toe off 1.8 frames; an extra toe "
                    "strike at a swing scuff.  The right heel creeps up ~1 mm a frame for 20-40 frames: its three "
                    "labellers' heel offs spread over 36-46 frames (k at the creep's start, o at its speed-up, c "
                    "between, the detector within 9 of c)",
    "137_16": "2.76 frames (target 3) but 1 extra interval: the right heel hovering 1.3-1.7 cm over the floor "
              "at 677-684, in the stagger both labellers see with no foot down; toe strike 3.64, ball off 14.5",
    "135_06": "2.78 frames over the intervals (stylized target 3; 4.50 before a heel landing high over its "
              "ball waited to come down: the hover at 546-562 is no longer a strike, 571 for m's 572), but per "
              "event kind toe strike 6.25 and heel off 3.60 over labeller m's frames 430-780 of a kata, and "
              "one extra step and toe off: the right toe's last drag ends at 742, m keeps the toe on the floor "
              "past 780",
    "07_12": "1.45 frames (walk target 1.5), but per event kind heel off 5.0 frames early and the last right toe off (242, "
             "2 frames before the clip's last, 244) missed: the detector keeps that toe down to the end",
}


def _gait_param(name):
    marks = [pytest.mark.xfail(strict=True, raises=AssertionError, reason=MISSED_TARGETS[name])] \
        if name in MISSED_TARGETS else []
    return pytest.param(name, marks=marks + ([pytest.mark.shared] if uses_shared(name) else []))


@pytest.mark.parametrize("method", ["threshold", "knee", "auto"])
@pytest.mark.parametrize("name", [_gait_param(n) for n in gait_takes()])
def test_gait_labels(name, method):
    """Issue 16's targets against the independent gait labels: mean bound error <= 1.5 frames
    on walks and <= 3 on runs and stylized walks, no missed or extra interval (takes played on
    another subject's skeleton, ``*_on_*``, count as the take's kind) -- over the four interval
    lists' bounds and per event kind (heel strike, toe strike, heel off, toe off: the issue
    reports the mean per kind)."""
    m, L = load_labelled(name)
    kind = KIND[name.split("_on_")[0]]
    try:
        d, r, ev = scored(m, L, method)
    except fp.KneeNotApplicable as exc:
        assert kind == "stylized", name
        pytest.skip(f"the knee method does not apply to {name}: {exc}")
    check_shape(d, m.n_frames)
    assert r["missed"] == 0 and r["extra"] == 0, r
    assert r["mean"] <= TARGET[kind], r
    assert ev["steps"] == {"missed": 0, "extra": 0}, ev["steps"]
    for k in ("heel_strike", "toe_strike", "heel_off", "toe_off"):
        assert ev[k]["missed"] == 0 and ev[k]["extra"] == 0, (k, ev[k])
        assert ev[k]["mean"] <= TARGET[kind], (k, ev[k])


AGAIN = [GAIT / "second", GAIT / "third"]  # takes labelled again, each folder by other labellers


def _again_params():
    return [pytest.param(d, n, id=f"{d.name}-{n}", marks=[pytest.mark.shared] if uses_shared(n, d) else [])
            for d in AGAIN for n in sorted(q.stem for q in d.glob("*.json"))]


@pytest.mark.parametrize("folder,name", _again_params())
def test_second_labels_are_another_labellers_and_well_formed(folder, name):
    """The takes labelled again (``second/``, ``third/``: for the labellers' agreement): another
    labeller than the first file's (and than the second's), the same take and frames, every
    event a bound of an interval of its lane inside the segment, and the agreement table
    computed on them (evaluate.py).  How far they agree is measured, not required: a labeller
    runs this test on their own file."""
    import importlib.util
    m, L2 = load_labelled(name, folder=folder)
    L1 = gait_label(name)
    others = {L1["labeller"]} | {json.loads(q.read_text())["labeller"] for d in AGAIN if d != folder
                                 for q in [d / f"{name}.json"] if q.exists()}
    assert L2["labeller"] not in others and L2["motion"] == L1["motion"] and L2["frames"] == m.n_frames
    lo, hi = L2["segment"]
    lanes = {"heel_strike": ("heel", 0), "heel_off": ("heel", 1), "toe_strike": ("toe", 0), "toe_off": ("toe", 1)}
    for side in ("left", "right"):
        for st in L2["events"][side]:
            for k, (lane, end) in lanes.items():
                if st[k] is not None:
                    assert lo <= st[k] <= hi and any(iv[end] == st[k] for iv in L2[f"{side}_{lane}"]), (side, k, st)
    spec = importlib.util.spec_from_file_location("gait_evaluate", GAIT / "evaluate.py")
    ev = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ev)
    r = ev.agreement(L1, L2, m)
    assert {"labels", "first", "second"} <= set(r) and r["labels"]["intervals"]["bounds"] > 0


def test_toe_plants_include_the_pivot_on_the_toe_tip():
    """``*_toe`` runs from toe strike to toe off: after the ball lifts (ball off) the plant goes
    on while the foot pivots on the toe tip, and the contact says "tip" there."""
    m, L = load_labelled("07_01")
    d = fp.detect_footplants(m)
    pivots = 0
    for side in ("left", "right"):
        for st in d["steps"][side]:
            if st["ball_off"] is None or st["toe_off"] is None:
                continue
            assert st["toe_off"] > st["ball_off"] + 5  # walks pivot on the toes for 0.1-0.2 s
            assert any(s <= st["ball_off"] < st["toe_off"] <= e for s, e in d[f"{side}_toe"])
            runs = [r for r in d["contact"][side] if r[2] == "tip"]
            assert [st["ball_off"] + 1, st["toe_off"], "tip"] in runs
            pivots += 1
    assert pivots >= 4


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


@pytest.mark.parametrize("asf", [DATA / "35.asf", DATA / "16.asf", ASSETS / "137.asf"])
def test_same_motion_on_other_subjects_skeleton(asf):
    """07_01 (subject 7) played on other subjects' skeletons, no retuning, against its own
    labels (judged on subject 7): every step found, none extra.  (The bounds move with the
    skeleton -- the feet move differently with the same angles -- so they are scored against
    labels judged on that skeleton where those exist: test_gait_labels, 07_01_on_*.)"""
    m, L = load_labelled("07_01", asf=asf)
    from mocapviewer.analysis import gait
    ev = gait.compare_events(fp.detect_footplants(m)["steps"], L["events"], m.n_frames)
    assert ev["steps"] == {"missed": 0, "extra": 0}, ev


OLD = ["07_01", "09_01", "16_11", "35_01", "35_17", "137_16", "137_33", "retarget/07_01_on_12",
       "retarget/07_01_on_137"]


@pytest.mark.parametrize("name", [shared_param(n, uses_shared(n, VIEWER)) for n in OLD])
def test_same_steps_as_the_older_labels(name):
    """Against the older labels (viewer/, written under the old 5 mm rule with the ball as the
    toe point, so their bounds differ by definition): the same stances, one to one -- each
    labelled stance of a foot overlaps one detected stance and no detected stance is left
    over -- except the brief drags the drunk walk's labellers did or did not count."""
    m, L = load_labelled(name, folder=VIEWER)
    d = fp.detect_footplants(m)
    st_l, st_d = fp.stances(L), fp.stances(d)
    a, b = L.get("segment", [0, m.n_frames - 1])
    lab = {f"{s}_heel": st_l[s] for s in ("left", "right")}
    det = {f"{s}_heel": [iv for iv in st_d[s] if iv[1] >= a and iv[0] <= b] for s in ("left", "right")}
    r = fp.compare(det, dict(lab, frames=L["frames"], segment=L.get("segment", [0, L["frames"] - 1])))
    assert r["missed"] + r["extra"] <= (4 if name == "137_16" else 0), r


def test_run_on_a_smaller_skeleton():
    m, L = load_labelled("09_01", asf=shared_file("cmu/12/12.asf"))
    assert m.skeleton.size() * m.skeleton.metres_per_unit < 1.62  # subject 12 is small
    from mocapviewer.analysis import gait
    ev = gait.compare_events(fp.detect_footplants(m)["steps"], L["events"], m.n_frames)
    # the same steps; their bounds judged on subject 9's feet
    assert ev["steps"] == {"missed": 0, "extra": 0}, ev


def test_02_01_on_12_asf_agrees_with_its_own_skeleton():
    amc = shared_file("cmu/02/02_01.amc")
    a = fp.detect_footplants(mocapviewer.load(shared_file("cmu/02/02.asf"), amc))
    b = fp.detect_footplants(mocapviewer.load(shared_file("cmu/12/12.asf"), amc))
    r = fp.compare(b, a)
    # the same plants; their bounds follow each skeleton's feet (7.0 frames apart on average)
    assert r["missed"] == 0 and r["extra"] == 0 and r["mean"] <= 15.0, r


def test_knee_method_keeps_the_stance_cut_by_the_clip_start():
    """02_01 starts in a left stance whose loading-response flexion (37 degrees, against swing
    peaks near 60) the knee method once took for a swing: it dropped the left heel plant.
    A swing must reach 3/4 of the median swing peak."""
    amc = shared_file("cmu/02/02_01.amc")
    m = mocapviewer.load(shared_file("cmu/02/02.asf"), amc)
    th = fp.detect_footplants(m, "threshold")
    kn = fp.detect_footplants(m, "knee")
    assert kn["left_heel"][0] == th["left_heel"][0] and kn["left_heel"][0][0] <= 10 and kn["left_toe"][0][0] <= 20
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
    m = mocapviewer.load(DATA / "35.asf", DATA / "35_01.amc")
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
    st = L["events"]["right"][1]  # the heel from its strike to its off, the ball to its ball off
    for p, (s, e) in (("right_heel", (st["heel_strike"], st["heel_off"])), ("right_toe", (st["toe_strike"], st["ball_off"]))):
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


def test_toe_tips_from_the_foot_geometry():
    """The toe tip: the ball plus the foot bone's rotation applied to the toes bone's rest
    offset (the toes channel, which jitters, is ignored); rigid on the foot; at the toes
    bone's end whenever the toes channel is zero.  Skeletons without a toes bone get a tip
    ahead of the foot's end, TOE_LENGTH_H of the body height."""
    m = mocapviewer.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    sk = m.skeleton
    pts = fp.foot_points(m, tips=True)
    tip, ball = pts["left_tip"], pts["left_toe"]
    d = np.linalg.norm(tip - ball, axis=1)
    assert np.ptp(d) < 1e-9 and d[0] == pytest.approx(sk.joints[sk.index("ltoes")].length)
    # rigid on the foot: its distance from the ankle does not change either
    ank = m.global_positions()[:, sk.index("ltibia")]
    assert np.ptp(np.linalg.norm(tip - ank, axis=1)) < 1e-9
    ch = m.channels.copy()
    ch[:, sk.channel_index("ltoes", "rx")] = 0.0
    flat = m.with_channels(ch)
    np.testing.assert_allclose(fp.toe_tips(flat)["left"], flat.global_positions()[:, sk.index("ltoes")], atol=1e-9)
    np.testing.assert_allclose(fp.toe_tips(m)["left"], tip)
    # the endorphin skeleton has a toes joint; a foot of one bone gets a tip ahead of it
    e = mocapviewer.load(DATA / "endorphin" / "skeleton.asf", DATA / "endorphin" / "walking.amc")
    legs = fp.leg_joints(e.skeleton)
    j, off = fp.toe_offsets(e.skeleton)["left"]
    assert j == legs["left"]["foot"][-2] and np.linalg.norm(off) == pytest.approx(e.skeleton.joints[legs["left"]["foot"][-1]].length)
    one = {"left": {"shin": legs["left"]["shin"], "foot": legs["left"]["foot"][:1]},
           "right": {"shin": legs["right"]["shin"], "foot": legs["right"]["foot"][:1]}}
    j, off = fp.toe_offsets(e.skeleton, one)["left"]
    assert j == legs["left"]["foot"][0] and off[1] == 0.0
    assert np.linalg.norm(off) == pytest.approx(fp.TOE_LENGTH_H * e.skeleton.size())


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
    m, L = load_labelled("07_01")
    seeds = {"left_heel": L["left_heel"], "right_toe": [[100, 120]]}
    d = fp.detect_footplants(m, seeds=seeds)
    assert d["left_heel"] == L["left_heel"] and d["right_toe"] == [[100, 120]]
    # with correct seeds, the other parts are still detected, and not worse than without
    d = fp.detect_footplants(m, seeds={"left_heel": L["left_heel"], "right_toe": L["right_toe"]})
    blank = {"left_heel": [], "right_toe": []}
    r0 = fp.compare({**fp.detect_footplants(m), **blank}, {**L, **blank})
    r1 = fp.compare({**d, **blank}, {**L, **blank})
    assert r1["missed"] + r1["extra"] <= r0["missed"] + r0["extra"] and r1["mean"] <= r0["mean"] + 0.5, (r0, r1)


def test_seed_calibration_recovers_from_bad_thresholds():
    """With thresholds far too strict (speeds a third of a planted foot's: plants missed), a
    single seeded part brings the others back."""
    m, L = load_labelled("07_01")
    strict = fp.Params(height=0.012, heel_height=0.005, speed=0.05, heel_speed=0.05)
    r_bad = fp.compare(fp.detect_footplants(m, params=strict), L)
    d = fp.detect_footplants(m, params=strict, seeds={"left_heel": L["left_heel"]})
    r = fp.compare(d, L)
    assert r_bad["missed"] >= 2  # (the thresholds do break the detection)
    assert r["mean"] < r_bad["mean"] and r["missed"] + r["extra"] < r_bad["missed"] + r_bad["extra"]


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


def test_a_frame_carried_through_a_retiming():
    from mocapviewer.core.intervals import map_forward, map_frame
    u = np.array([0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0])  # slowed down, then sped up
    assert [map_frame(f, u) for f in range(9)] == [0, 2, 4, 5, 6, 6, 7, 7, 8]
    for f in (0, 1, 2, 3, 4, 6, 8):  # a frame some output frame shows: the last of those
        [(a, b)] = map_forward([[f, f]], u)
        assert map_frame(f, u) == b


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
    assert r["ok"] and r["result"]["method"] == "threshold" and r["result"]["source"] == "detected (auto: threshold)"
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
    assert e.effective_footplants() == {p: [] for p in fp.PLANT_PARTS}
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
    assert eff == {p: fp.detect_footplants(m)[p] for p in fp.PLANT_PARTS}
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
        assert all(ref[p] == vec[p] for p in fp.PLANT_PARTS)


def test_a_tap_starts_where_the_point_is_down_and_no_longer_slides():
    """_next_core: after a contact ending at frame 9, a ball that slides on (``moving``) at its
    level has left, and comes back where it is at its level and has stopped sliding."""
    from types import SimpleNamespace
    n, level = 20, 0.0
    rd = SimpleNamespace(up={"toe": 0.0125}, lift=0.005)
    mask = np.ones(n, bool)

    def core(moving, h=np.zeros(n)):
        tr = SimpleNamespace(h=h, moving=moving, level=lambda c0, c1, rd: (level, c0))
        return fp._next_core(mask, tr, rd, "toe", 9, (0, n - 1))
    slid = np.zeros(n, bool)
    slid[10:13] = True
    assert core(slid) == (13, n - 1)  # not at 10: it still slides there
    slid[10:] = True
    assert core(slid) is None  # it never stops
    lifted = np.zeros(n)
    lifted[10:14] = 0.03
    assert core(np.zeros(n, bool), lifted) == (14, n - 1)  # a tap: up 3 cm and down again
    assert core(np.zeros(n, bool)) is None  # it never left


def test_a_drag_is_contact_but_no_hold():
    """137_16 (the drunk walk): the left forefoot slides on and under the floor at 735-752
    while the right foot swings; both labellers read toe contact there (c to 748, g to 751).
    The toe interval carries on over the drag (its toe off at the drag's end), its frames are
    ``left_drag``, the contact point there is "drag", and every drag frame is one by the
    definition -- the ball within ``lift`` of its level (or under it), sliding slower than the
    root -- while the frame after a drag is not, or starts the next contact."""
    m = mocapviewer.load(ASSETS / "137.asf", ASSETS / "137_16.amc")
    d = fp.detect_footplants(m)
    n = m.n_frames
    assert any(s <= 735 and 752 <= e for s, e in d["left_drag"]), d["left_drag"]
    step = next(st for st in d["steps"]["left"] if st["toe_strike"] is not None and st["toe_strike"] <= 740
                and (st["toe_off"] or n) >= 740 and st["toe_strike"] >= 700)
    assert step["toe_off"] >= 748
    sig = fp.signals(m)
    lift = fp._Reading.of(sig, fp.DEFAULT_PARAMS).lift
    held = fp.holds(d)
    for side in ("left", "right"):
        h, v, body = sig.height[f"{side}_toe"], fp._horizontal_speed(sig, f"{side}_toe"), sig.body_speed
        drag = fp.intervals_to_mask(d[f"{side}_drag"], n)
        heel = fp.intervals_to_mask(d[f"{side}_heel"], n)
        assert not (drag & fp.intervals_to_mask(held[f"{side}_toe"], n)).any()  # no drag frame is held
        shown = np.zeros(n, bool)
        for s, e, pt in d["contact"][side]:
            if pt == "drag":
                shown[s:e + 1] = True
        assert (shown == (drag & ~heel)).all()  # "drag" where the heel does not hold the foot
        for s, e in d[f"{side}_drag"]:
            assert (h[s:e + 1] <= lift).all() and (v[s:e + 1] < body[s:e + 1]).all(), (side, s, e)
            f = e + 1
            assert f == n or h[f] > lift or v[f] >= body[f] or any(a == f for a, _ in held[f"{side}_toe"]), (side, s, e)
    assert sum(len(v) for k, v in d.items() if k.endswith("_drag")) >= 5


def test_a_drag_cut_by_the_clip_has_no_toe_off_and_slides_are_measured_on_holds():
    """137_16 cut at frame 745, inside its dragging left forefoot: the drag runs to the clip's
    last frame, so the step's toe off is unknown (None), not 745.  The slide table measures
    holds only: the same as on ``holds``, and unlike the toe intervals with their drags (the
    735-752 drag alone slides 84 mm)."""
    from mocapviewer.editing.footskate import foot_slides
    m = mocapviewer.load(ASSETS / "137.asf", ASSETS / "137_16.amc")
    cut = fp.detect_footplants(m.with_channels(np.ascontiguousarray(m.channels[:746])))
    assert cut["left_toe"][-1][1] == 745 and cut["left_drag"][-1] == [735, 745]
    assert cut["steps"]["left"][-1]["toe_strike"] == 729 and cut["steps"]["left"][-1]["toe_off"] is None
    d = fp.detect_footplants(m)
    held, lanes = foot_slides(m, d), foot_slides(m, {p: d[p] for p in fp.FOOT_PARTS})
    assert held == foot_slides(m, fp.holds(d))
    assert max(lanes["left_toe"]) > 0.08 > max(held["left_toe"])


def test_the_users_toe_lane_keeps_the_drags_it_still_covers():
    """In the store: the detector's drags come with its toe lanes (print_footplants shows
    them and their "drag" contact); a foot whose toe lane the user sets keeps the drags its new
    lane still covers (a nudged edge does not turn every drag of the clip into a hold), those
    it no longer covers go (both read again by the detection the user's lane calibrates); undo
    brings them back."""
    c = Context(MotionStore())
    assert run_line(c, f"load {ASSETS / '137.asf'} {ASSETS / '137_16.amc'}")["ok"]
    r0 = run_line(c, "print_footplants 137_16.amc")["result"]
    assert r0["left_drag"] and r0["right_drag"]
    assert any(pt == "drag" for _, _, pt in r0["contact"]["left"])
    assert "left_drag" in run_line(c, "print_footplants 137_16.amc")["text"]
    # the same lane with one edge nudged: every drag stays
    lane = [list(iv) for iv in r0["left_toe"]]
    lane[1][0] += 2
    assert run_line(c, "set_footplants 137_16.amc left_toe " + " ".join(str(f) for iv in lane for f in iv))["ok"]
    assert run_line(c, "print_footplants 137_16.amc")["result"]["left_drag"] == r0["left_drag"]
    c.store.undo()
    # a lane that covers only 700-740: the drags inside it stay, the rest go
    assert run_line(c, "set_footplants 137_16.amc left_toe 700 740")["ok"]
    r1 = run_line(c, "print_footplants 137_16.amc")["result"]
    assert r1["left_toe"] == [[700, 740]] and r1["right_drag"]
    # (the detection the lane calibrates reads the drags again; those inside the lane stay)
    inside = fp.intervals_to_mask(r1["left_drag"], 1532)
    assert inside[735:741].all() and not inside[:700].any() and not inside[741:].any(), r1["left_drag"]
    c.store.undo()
    assert run_line(c, "print_footplants 137_16.amc")["result"]["left_drag"] == r0["left_drag"]


def test_the_users_heel_lane_keeps_the_skids_it_still_covers():
    """A heel's skid at its strike stays a drag under the user's heel lane where the lane
    still covers it (an edge moved elsewhere turns no skid into a hold); a lane that starts
    after the skid leaves it out; undo brings it back."""
    c = Context(MotionStore())
    assert run_line(c, f"load {ASSETS / '137.asf'} {ASSETS / '07_01.amc'}")["ok"]
    r0 = run_line(c, "print_footplants 07_01.amc")["result"]
    assert r0["left_skid"] == [[61, 62], [192, 193]] and "left_skid" in run_line(c, "print_footplants 07_01.amc")["text"]
    assert run_line(c, "set_footplants 07_01.amc left_heel 61 108 192 240")["ok"]
    r1 = run_line(c, "print_footplants 07_01.amc")["result"]
    assert r1["left_skid"] == [[61, 62], [192, 193]]
    assert run_line(c, "set_footplants 07_01.amc left_heel 61 110 194 240")["ok"]
    r2 = run_line(c, "print_footplants 07_01.amc")["result"]
    assert r2["left_skid"] == [[61, 62]]
    # a toe lane the user widens over a skid: the ball holds there, the skidding heel does not
    assert run_line(c, "set_footplants 07_01.amc left_toe 0 12 58 138 201 263")["ok"]
    r3 = run_line(c, "print_footplants 07_01.amc")["result"]
    assert [pt for a, b, pt in r3["contact"]["left"] if a <= 61 <= b] == ["ball"], r3["contact"]["left"]
    held = fp.holds(r3)
    assert any(a <= 61 <= b for a, b in held["left_toe"]) and not any(a <= 61 <= b for a, b in held["left_heel"])
    for _ in range(3):
        c.store.undo()
    assert run_line(c, "print_footplants 07_01.amc")["result"]["left_skid"] == r0["left_skid"]


def test_every_skid_is_marked_and_survives_edits_and_the_users_corrections():
    """07_01 on its own skeleton: both heels skid at their strikes while faster than a planted
    heel (the right too, whose strike is where it comes within ``arrive`` of its level); the
    holds start where the heel is down and slow.  A speed-mode path edit re-times the landing:
    its skid of a frame or three stays a skid.  A heel lane the user starts earlier is held
    from its new start (the skid left inside it goes); a skid set outside its lane is refused
    in one line; the table marks the user's skid part."""
    m = mocapviewer.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    d = fp.detect_footplants(m)
    sig = fp.signals(m)
    for side in ("left", "right"):
        slides = fp._horizontal_speed(sig, f"{side}_heel") > fp.part_thresholds(sig.scaled, f"{side}_heel")[1]
        for (s, e), hold in zip(d[f"{side}_heel"], fp.holds(d)[f"{side}_heel"]):
            if s > 0:  # (the clip's first frame cuts a strike)
                assert not slides[hold[0]] and (hold[0] == s or [s, hold[0] - 1] in d[f"{side}_skid"]), (side, s, hold)
    assert d["right_skid"] and d["left_skid"]
    c = Context(MotionStore())
    assert run_line(c, f"load {ASSETS / '07.asf'} {ASSETS / '07_01.amc'}")["ok"]
    assert run_line(c, "root_path 07_01.amc 1.5 speed")["ok"]
    assert run_line(c, "move_control_point 07_01.amc 4 0.831 2.867")["ok"]
    r = run_line(c, "print_footplants 07_01.amc")["result"]
    assert len(r["left_skid"]) == len(d["left_skid"]) and all(s in {a for a, _ in r["left_heel"]} for s, _ in r["left_skid"])
    c.store.undo()
    c.store.undo()
    assert run_line(c, "left_heel_strikes 07_01.amc 55 110 191 240")["ok"]
    r = run_line(c, "print_footplants 07_01.amc")["result"]
    assert r["left_skid"] == [iv for iv in d["left_skid"] if iv[0] == 191] and fp.holds(r)["left_heel"][0] == [55, 110]
    bad = run_line(c, "set_footplants 07_01.amc left_skid 150 155")
    assert not bad["ok"] and "heel lane" in bad["error"].splitlines()[0]
    assert run_line(c, "set_footplants 07_01.amc right_skid")["ok"]
    assert "right_skid  -  (the heel skids as it lands: not held)  (user)" in run_line(c, "print_footplants 07_01.amc")["text"]


def test_a_clean_up_pins_no_drag():
    """The clean-up given the detector's answer pins its holds (``holds``: the toe intervals
    without their drags), exactly as given the holds themselves; given the toe intervals alone
    it would pin the drags too."""
    from mocapviewer.editing.footskate import footskate_cleanup
    m = mocapviewer.load(ASSETS / "137.asf", ASSETS / "137_16.amc")
    m = m.with_channels(np.ascontiguousarray(m.channels[600:800]))
    d = fp.detect_footplants(m)
    assert d["left_drag"], d["left_drag"]
    a = footskate_cleanup(m, d).motion.channels
    b = footskate_cleanup(m, fp.holds(d)).motion.channels
    c = footskate_cleanup(m, {p: d[p] for p in fp.FOOT_PARTS}).motion.channels
    assert np.array_equal(a, b)
    assert np.abs(a - c).max() > 1.0


def test_a_heel_that_skids_as_it_lands_has_struck_but_holds_from_its_stop():
    """07_01 on 137's skeleton: the left heel's fall ends at 60-61 (all three labellers: 60,
    61, 60 and 191, 191, 191), then it skids forward 1-2 cm over two frames, faster than a
    planted heel but slower than half the body.  The heel interval starts at the strike; the
    skid is a drag (contact, nothing held: no marker, no pin) and the hold starts where the
    heel's own speed (from its positions, not the detector's signals) falls under a planted
    heel's.  A clean-up given the detector's answer pins its holds, exactly as given the holds
    themselves; given the heel intervals alone it would pin the skids too."""
    from mocapviewer.app import panel_footplants as pf
    from mocapviewer.editing.footskate import footskate_cleanup
    m = mocapviewer.load(ASSETS / "137.asf", ASSETS / "07_01.amc")
    d = fp.detect_footplants(m)
    strikes = [st["heel_strike"] for st in d["steps"]["left"] if st["heel_strike"] is not None]
    assert strikes == [61, 192] and [iv[0] for iv in d["left_heel"]] == strikes
    held = [iv[0] for iv in fp.holds(d)["left_heel"]]
    assert all(h - s in (1, 2, 3) for s, h in zip(strikes, held)), held
    assert d["left_skid"] == [[s, h - 1] for s, h in zip(strikes, held)]
    for s, h in zip(strikes, held):
        assert "left_heel" not in pf.planted_at(d, s) and (s, h - 1) in pf.lane_runs(d, "left_heel", "drag")
    heel = fp.foot_points(m)["left_heel"] * m.skeleton.metres_per_unit
    v = np.linalg.norm(np.gradient(heel[:, [0, 2]], axis=0), axis=1) * m.fps
    planted = fp.part_thresholds(fp.signals(m).scaled, "left_heel")[1]
    for s, h in zip(strikes, held):
        assert v[s] > planted and v[h] < planted, (v[s - 1:h + 2], planted)
    a = footskate_cleanup(m, d).motion.channels
    assert np.abs(a - footskate_cleanup(m, fp.holds(d)).motion.channels).max() < 1e-9  # (the IK's last bits vary)
    assert np.abs(a - footskate_cleanup(m, {p: d[p] for p in fp.FOOT_PARTS}).motion.channels).max() > 0.5


@needs_shared
def test_a_ball_still_sliding_after_its_toe_off_has_not_planted_again():
    """49_04's right foot after the leap's landing: its toes leave at 239 by the toe-off
    readings and the ball slides on at 0.4 m/s, low; a frame at the ball's level while it
    still slides is no new contact (a tap needs the point to come back down and hold): no
    one-frame toe plant at 240, no extra step.  It is a drag (on the floor, slower than the
    body, 240 on), carried by the same contact; it is still down at 244, the last frame
    that moves (the ball 5 mm up there only: one frame over ``lift`` at the clip's last is no
    end seen), so the plant goes on over the copies of that pose and the step has no toe off,
    as labeller l reads it.  The naive per-frame reference agrees."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("bench_footplants", ROOT / "benchmarks" / "bench_footplants.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    m = mocapviewer.load(shared_file("cmu/49/49.asf"), shared_file("cmu/49/49_04.amc"))
    d = fp.detect_footplants(m, "threshold")
    assert d["right_toe"][-1] == [228, 250] and d["right_drag"] == [[240, 250]], (d["right_toe"], d["right_drag"])
    assert [st["toe_strike"] for st in d["steps"]["right"]] == [18, 101, 228]
    assert d["steps"]["right"][-1]["toe_off"] is None
    moving = m.with_channels(m.channels[:245])  # without its copies of frame 244 (the reference reads every frame)
    assert bench.naive_threshold(moving)["right_toe"] == fp.detect_footplants(moving, "threshold")["right_toe"]


@needs_shared
def test_a_knee_swing_the_clip_cuts_at_its_start_marks_no_air():
    """49_04 starts from standing: the right knee is bent 76-81 degrees over frames 0-15 (a swing
    peak the clip's start cuts) and still bent as the toes land at 18-19 (labeller l: 19 +- 3). The
    knee's "in the air" of that swing ran on to frame 38 and the knee method lost the step; the
    height and speed marks decide there now, as in the threshold method."""
    m = mocapviewer.load(shared_file("cmu/49/49.asf"), shared_file("cmu/49/49_04.amc"))
    k, t = fp.detect_footplants(m, "knee"), fp.detect_footplants(m, "threshold")
    assert k["method"] == "knee" and k["right_toe"][0] == t["right_toe"][0] == [18, 49], k["right_toe"]
    moving = m.with_channels(np.ascontiguousarray(m.channels[:245]))
    ang = fp.knee_angles(moving)
    f0, _ = fp.gait_frequency(ang["left"], ang["right"], m.fps)
    swings, _ = fp.knee_swings(ang["right"], m.fps, f0)
    air, n = fp.knee_air(ang["right"], m.fps, f0)
    assert swings[0][0] == 0 and n == len(swings) and not air[:swings[0][2]].any()  # counted, no air
    assert all(air[pk] for a, pk, b in swings[1:])  # the whole swings keep theirs


@needs_shared
def test_a_heel_that_lands_high_above_its_ball_strikes_where_it_comes_down():
    """A heel strike is where the heel is down (the gait definition).  A heel that lands more
    than HOVER_LIFTS ``lift`` above its step's level and higher than the ball is off the floor
    until it comes down: 135_06's kata heel hovers 1.5 cm up at 546-562, the foot nearly flat,
    and drops at 567-570 (labeller m's strike 572); 01_01's heels stand on the forefoot after a
    jump, 1-2 cm up over the ball, until 531.  A heel that lands first, lower than the ball (the
    toes up), rolls down its rounded back as the foot comes flat and has struck at its landing:
    the HDM05 sneak's, 2.3 cm over 75 frames.  The naive per-frame reference agrees."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("bench_footplants", ROOT / "benchmarks" / "bench_footplants.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    kata = mocapviewer.load(shared_file("cmu/135/135.asf"), shared_file("cmu/135/135_06.amc"))
    jump = mocapviewer.load(shared_file("cmu/01/01.asf"), shared_file("cmu/01/01_01.amc"))
    sneak = mocapviewer.load(shared_file("hdm05/HDM_mm.asf"), shared_file("hdm05/HDM_mm_sneak2StepsLStart_011_120.amc"))
    starts = {name: [s for s, e in fp.detect_footplants(m)["left_heel"] if a <= s <= b]
              for name, m, a, b in (("kata", kata, 530, 580), ("jump", jump, 470, 540), ("sneak", sneak, 40, 80))}
    assert len(starts["kata"]) == 1 and 569 <= starts["kata"][0] <= 573, starts
    assert len(starts["jump"]) == 1 and 530 <= starts["jump"][0] <= 535, starts
    assert starts["sneak"] == [61], starts
    for m, a, b, hover in ((kata, 430, 780, starts["kata"][0]), (jump, 380, 700, starts["jump"][0])):
        part = m.with_channels(m.channels[a:b])  # (the hover read on these frames too)
        ref, vec = bench.naive_threshold(part), fp.detect_footplants(part, "threshold")
        assert any(abs(s + a - hover) <= 1 for s, _ in vec["left_heel"]), (vec["left_heel"], hover)
        assert all(ref[p] == vec[p] for p in fp.PLANT_PARTS)


@needs_shared
def test_a_heel_that_lifts_off_before_its_level_is_two_contacts():
    """131_04's left heel is down at 460-500, 4 cm up at 505-570 and down again from 575,
    lowest (the level its plant's later part keeps) at 592: two heel plants, not one from 460
    to 653 (held through the lift, the clean-up saw the foot spin on it).  A ball coming back
    up from a deep undershoot (the same take's left ball at 914-926, 6 cm below the level it
    then keeps for 150 frames) has not lifted.  The naive per-frame reference agrees."""
    import importlib.util
    m = mocapviewer.load(str(shared_file("cmu/131/131.asf")), str(shared_file("cmu/131/131_04.amc")))
    d = fp.detect_footplants(m)
    heels = [iv for iv in d["left_heel"] if iv[1] >= 460 and iv[0] <= 653]
    assert len(heels) == 2 and heels[0][0] == 460 and 495 <= heels[0][1] <= 505 and 570 <= heels[1][0] <= 580
    assert [918, 1085] in d["left_toe"]
    spec = importlib.util.spec_from_file_location("bench_footplants", ROOT / "benchmarks" / "bench_footplants.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    ref = bench.naive_threshold(m)
    assert all(ref[p] == d[p] for p in fp.PLANT_PARTS)


def test_rocking_is_bridged_but_a_tap_is_not():
    """A ball that rises a few mm in place for a few frames stays down (rocking); one that
    rises 3 cm (a tap) or slides is up: the plant splits."""
    m = mocapviewer.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    pts = fp.foot_points(m, tips=True)
    st = fp.detect_footplants(m)["steps"]["right"][1]
    s, e = st["toe_strike"], st["ball_off"]  # the ball's own part of the toe plant
    mid = (s + e) // 2
    mpu = m.skeleton.metres_per_unit

    def with_bump(height_m, slide_m=0.0):  # the forefoot (ball and toe tip) rises, the heel stays
        p = {k: v.copy() for k, v in pts.items()}
        bump = np.sin(np.linspace(0, np.pi, 9)) * height_m / mpu
        for q in ("right_toe", "right_tip"):
            p[q][mid - 4:mid + 5, 1] += bump
            p[q][mid - 4:mid + 5, 0] += np.linspace(0, slide_m, 9) / mpu
        sig = fp.signals(m, points=p)
        return fp.mask_to_intervals(fp.detect_threshold(m, sig=sig)["right_toe"])

    def plants_over(ivs):
        return [iv for iv in ivs if iv[1] >= s - 10 and iv[0] <= e + 10]

    assert len(plants_over(with_bump(0.008))) == 1  # 8 mm in place: rocked
    assert len(plants_over(with_bump(0.03))) == 2   # 3 cm: a tap, the plant splits
    assert len(plants_over(with_bump(0.008, 0.05))) == 2  # 8 mm while sliding 5 cm: off
    # the rules themselves: a rise's onset, and a ball off is its last frame at its level
    x = np.array([0.0, 0.1, 0.0, 0.2, 1.0, 2.0, 3.5, 5.0])
    assert fp._rise_onset(x, 0, 7, 0.5) == 3  # rising by more than 0.5 a frame from frame 3
    assert fp._rise_onset(x, 0, 7, 0.0) == 2
    h = np.array([0, 0, 0.004, 0.008, 0.004, 0, 0, 0.002, 0.006, 0.012, 0.02, 0.04, 0.06])
    k = fp._off_anchor(h, 0.0, 0, h.size - 1, 0.035, 0.005, clear=False)
    assert k == 8  # the 8 mm rock at 2-4 is left behind; the last frame within 5 mm is 7


def test_a_strike_waits_for_the_point_to_come_down_to_its_level():
    """A point whose fast descent stops 9 mm above the level it keeps has not struck yet: its
    strike is where it has come down to within lift of its level (the gait definition: "it
    sits within a few mm of the level it keeps"), whether it pauses there skimming forward at
    swing speed (16_11's second right heel: 2.3 m/s at frame 174) or slowly (a ball settling
    on its pad: 16_11's slow forefoot landings, labelled where the ball reaches its level).  A
    point that stops within lift of its level has landed where it stops."""
    fps, lift, rest = 120.0, 0.005, 0.07 / 120.0
    tol = (0.002, lift, rest, 0.20, 0.07)
    h = np.concatenate([np.linspace(0.08, 0.009, 15), np.full(6, 0.009), np.linspace(0.009, 0.0, 8), np.zeros(20)])
    vy = np.gradient(h) * fps
    kl = h.size - 8
    s = fp._strike(h, vy, 0.0, 0, kl, tol, 5)
    assert 21 + 3 <= s <= 21 + 8 and h[s] <= lift  # down to within lift of its level, not at the pause (15)
    low = np.concatenate([np.linspace(0.08, 0.004, 15), np.full(6, 0.004), np.linspace(0.004, 0.0, 8), np.zeros(20)])
    assert fp._strike(low, np.gradient(low) * fps, 0.0, 0, kl, tol, 5) == 15  # within lift at the pause


def test_a_heel_strike_does_not_wait_for_the_heel_pad_to_stop_sinking():
    """After its fast descent a heel sits 4 mm above the level it keeps and sinks on ~1 mm a
    frame (the heel pad loading): its strike is the first frame of that slow sink (the gait
    definition: the first frame the fast descent has ended, within a few mm of its level),
    not where the sinking stops; the ball keeps waiting for it (its pad settles onto the
    floor).  A heel that slides faster than a planted heel there (07_01's left heel slips 8-9
    mm a frame at 191-193) strikes once it stops sliding."""
    fps, lift, rest = 120.0, 0.005, 0.07 / 120.0
    tol = (0.002, lift, rest, 0.20, 0.07)
    h = np.concatenate([np.linspace(0.08, 0.0052, 15), 0.0044 - 0.0008 * np.arange(6), np.zeros(20)])
    vy = np.gradient(h) * fps
    kl = h.size - 8
    still = np.zeros(h.size, bool)
    assert fp._strike(h, vy, 0.0, 0, kl, tol, 5) == 18  # the ball: at its level (within arrive)
    assert fp._strike(h, vy, 0.0, 0, kl, tol, 5, still) == 15  # the heel: where the fast descent ends
    slips = still.copy()
    slips[12:17] = True
    assert fp._strike(h, vy, 0.0, 0, kl, tol, 5, slips) == 17


def test_a_heel_pressed_under_the_floor_at_the_landing_rises_from_the_floor():
    """07_01's second right step: the heel lands at 127, creeps up, stalls at 155-160 and rises
    into the swing from 160 (heel off 160).  With its landing pressed 7 mm deeper for 9 frames
    (a heel pad under the floor, as 35_01's last left heel at 283-290) the heel off stays at
    160: the clear rise counts from the floor, not from the dip, which would put it 7 mm
    earlier, in the creep before the stall (155)."""
    m = mocapviewer.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    p = fp.foot_points(m, tips=True)

    def heel_plant(pts):
        sig = fp.signals(m, points=pts)
        ivs = fp.mask_to_intervals(fp.detect_threshold(m, sig=sig)["right_heel"])
        return next(iv for iv in ivs if iv[0] <= 140 <= iv[1]), sig.height["right_heel"]

    assert heel_plant(p)[0][1] == 160
    q = {k: v.copy() for k, v in p.items()}
    q["right_heel"][127:136, 1] -= np.array([2, 5, 7, 7, 7, 7, 6, 4, 2]) * 1e-3 / m.skeleton.metres_per_unit
    iv, h = heel_plant(q)
    assert h[128:135].min() < -0.008  # the landing lies 8 mm under the floor
    assert iv[1] == 160


def test_a_heel_that_never_rises_clearly_is_down_while_it_rocks_in_place():
    """A heel that rises 7.7 mm after its landing and comes back down (137_29's last step, as
    the walker stops) never clears 1.5 cm: it is down to the clip's end (None) while it stays
    within lift of the floor or comes back there without sliding; where it slides faster than
    a planted heel while up (131_04's raw heel) it has left at the slide.  Its landing pressed
    8 mm under the floor is no level to measure the rock from (from there the rock would be
    15 mm: off)."""
    lift, up = 0.005, 0.015
    h = np.concatenate([np.full(20, -0.008), np.linspace(-0.008, 0.0077, 30), np.linspace(0.0077, 0.0, 30),
                        np.zeros(40)])
    still = np.zeros(h.size, bool)
    assert fp._off_anchor(h, -0.008, 0, h.size - 1, up, lift, clear=True, rise_from=0.0, slides=still) is None
    away = still.copy()
    away[40:] = True
    k = fp._off_anchor(h, -0.008, 0, h.size - 1, up, lift, clear=True, rise_from=0.0, slides=away)
    assert k == 40
    assert fp._off_anchor(h, -0.008, 0, h.size - 1, up, lift, clear=True) < 50  # from the pressed-in landing


def test_the_rigid_tip_of_toes_bent_at_the_lifted_ball_does_not_slide():
    """07_12's brisk push-off: after ball off the rigid toe tip sinks 2 cm under its level (the
    toes bend up at the lifted ball) while it moves forward faster than a planted toe; that is
    no slide of the contact point, so toe off is where the tip stops sinking and rises, not
    where its speed first crosses the slide speed."""
    m = mocapviewer.load(str(shared_file("cmu/07/07.asf")), str(shared_file("cmu/07/07_12.amc")))
    d = fp.detect_footplants(m)
    sig = fp.signals(m, fp.DEFAULT_PARAMS)
    ht = sig.height["left_tip"]
    speed = fp._horizontal_speed(sig, "left_tip")
    step = [s for s in d["steps"]["left"] if s.get("ball_off") and 60 <= s["ball_off"] <= 70][0]
    bo, to = step["ball_off"], step["toe_off"]
    fast = bo + int(np.argmax(speed[bo:bo + 30] > sig.scaled.speed))  # the tip first moves faster
    low = bo + int(np.argmin(ht[bo:bo + 30]))  # ... and is lowest later
    assert fast + 3 <= low and ht[low] < ht[bo] - 0.01 and sig.height["left_toe"][low] > ht[bo]
    assert abs(to - low) <= 1, (bo, fast, low, to)


def test_toe_pivots_read_which_forefoot_point_may_hold():
    """footplants.toe_pivots, from the heights alone (07's skeleton, 1.66 m: lift 4.9 mm, clearly
    up 12.2 mm): the ball rests at its level and rises 3.5 mm a frame from frame 40, the toe tip
    rests and rises 3.5 mm a frame from frame 55 -- ball off 39 (the onset of its rise), its last
    frame not clearly up 42, the tip's last frame down 55, not clearly up 57; a ball that never
    rises off holds to the interval's end."""
    m, _ = load_labelled("07_01")
    sk, u = m.skeleton, 1.0 / m.skeleton.metres_per_unit
    ball, tip = np.zeros(80), np.zeros(80)
    ball[40:] = 0.0035 * np.arange(1, 41)
    tip[55:] = 0.0035 * np.arange(1, 26)
    p = fp.toe_pivots(ball * u, tip * u, [(10, 70)], sk, 120.0)[0]
    assert tuple(p) == (39, 42, 55, 57) and p.ball_off == 39
    flat = fp.toe_pivots(np.zeros(80), np.zeros(80), [(10, 70)], sk, 120.0)[0]
    assert tuple(flat) == (70, 70, 70, 70)
    # the tip rising 4 mm while the toes bend and coming back down still holds
    tip2 = tip.copy()
    tip2[44:50] = 0.004
    assert fp.toe_pivots(ball * u, tip2 * u, [(10, 70)], sk, 120.0)[0].tip_down == 55


def test_detection_is_invariant_to_heading_and_position():
    """Rotating the whole capture about the vertical and moving it gives the same plants
    (the ground plane, heights and speeds do not depend on where the volume was)."""
    m, L = load_labelled("07_01")  # a tilted floor: the fitted slope must rotate along
    pts = fp.foot_points(m, tips=True)  # the toe tips turn along, and the toes bone's ends
    pts.update({f"{s}_toes": e for s, e in fp.toe_ends(m).items() if e is not None})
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


@pytest.mark.parametrize("name", [n for n in gait_takes() if KIND.get(n) == "walk"])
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


def test_knee_flexion_rises_as_the_knee_bends_on_every_skeleton():
    """The endorphin skeleton's left knee rx runs -78..-5 (its axes mirrored), the right +5..+77:
    read as it stood, the left curve was upside down and the knee method's events with it."""
    m = mocapviewer.load(DATA / "endorphin" / "skeleton.asf", DATA / "endorphin" / "walking.amc")
    k = fp.knee_angles(m)
    for side in ("left", "right"):
        assert k[side].max() > 60 and k[side].min() > -10, (side, k[side].min(), k[side].max())
    cmu = mocapviewer.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    np.testing.assert_array_equal(fp.knee_angles(cmu)["left"], cmu.channels[:, cmu.skeleton.channel_index("ltibia", "rx")])


def _pivot_travel_mm(m) -> np.ndarray:
    """Per step, how far the rigid toe tip travels over the floor from ball off to toe off (mm)."""
    d, pts = fp.detect_footplants(m, "threshold"), fp.foot_points(m, tips=True)
    out = []
    for side in ("left", "right"):
        tip = pts[f"{side}_tip"][:, [0, 2]] * m.skeleton.metres_per_unit
        for st in d["steps"][side]:
            if st["ball_off"] is not None and st["toe_off"] is not None:
                seg = tip[st["ball_off"]:st["toe_off"] + 1]
                out.append(1000 * np.linalg.norm(seg.max(0) - seg.min(0)))
    return np.array(out)


def test_a_shuffles_toe_plant_ends_where_the_tip_slides_on_ahead():
    """137_33's old man shuffles: his toes skim the floor into the swing (the toes bone's end
    never rises 5 cm before the next landing) and the toe tip slides on ahead along the floor
    at 0.3-0.8 m/s while the ball is still within the toes' length of where the tip lay.  That
    slide is no pivot: over ball off to toe off the tip travels no further than in a walk's
    pivot (07_01: median 21 mm; the shuffle's was 57 mm while reading 1 ran on)."""
    walk = _pivot_travel_mm(mocapviewer.load(ASSETS / "07.asf", ASSETS / "07_01.amc"))
    shuffle = _pivot_travel_mm(mocapviewer.load(ASSETS / "137.asf", DATA / "137_33.amc"))
    assert shuffle.size > 40 and np.median(shuffle) <= np.median(walk), (np.median(shuffle), np.median(walk))


@needs_shared
def test_a_foot_swivelling_on_its_heel_keeps_one_step():
    """135_06's kata: the right foot turns on its planted heel (514-590) with the ball off the
    floor and the tip already sliding at ball off (529).  That slide is no shuffle's: the toe
    plant is not cut there, and the foot has one step over the heel plant, not two."""
    m = mocapviewer.load(shared_file("cmu/135/135.asf"), shared_file("cmu/135/135_06.amc"))
    d = fp.detect_footplants(m)
    over = [st for st in d["steps"]["right"]
            if any(st[k] is not None and 514 <= st[k] <= 590 for k in ("heel_strike", "toe_strike"))]
    assert len(over) == 1 and over[0]["toe_off"] > over[0]["ball_off"] + 20, over


@needs_shared
def test_a_first_step_the_clip_cuts_reads_the_toes_end_where_the_foot_was_flat():
    """A toe plant the clip's first frame cuts: where the heel is down at that frame too (the
    foot flat: 07_12's right foot) toe off reads the toes' end as any step's does; where the
    heel is already up (the push-off under way as the clip begins, its tip's level read on
    push-off frames: 07_01 on 12.asf's left foot) it does not.  Both land within every
    labeller's stated uncertainty (at least a frame) of their first toe off (07_12: 31 by all
    three, 32 read without the toes' end, also within; 07_01 on 12.asf: 11 and 9, read with
    it 4).  The flat side's gain shows on 137_33, whose target test_gait_labels holds."""
    for name, side in (("07_12", "right"), ("07_01_on_12", "left")):
        m, L = load_labelled(name)
        labels = [json.loads((f / f"{name}.json").read_text())["events"][side][0]
                  for f in [GAIT] + AGAIN if (f / f"{name}.json").exists()]
        first = fp.detect_footplants(m)["steps"][side][0]
        assert first["heel_strike"] is None and len(labels) >= 2, (name, first)
        for ev in labels:
            tol = max(1, ev.get("uncertainty", {}).get("toe_off") or 1)
            assert abs(first["toe_off"] - ev["toe_off"]) <= tol, (name, first["toe_off"], ev)


def test_toe_off_reads_the_toes_end_between_the_readings(monkeypatch):
    """The toes bone's end leaves at the onset of its final rise into the swing, 5 cm above
    its lowest since ball off: 2 cm of the toes channel's jitter before it is no rise.  On
    07_01 that reading moves toe offs earlier than the latest geometric reading (a skeleton
    without a toes bone), never later (it is kept between the middle and the latest one);
    test_gait_labels scores them."""
    rest = 0.07 / 120.0
    h = np.concatenate([np.zeros(10), 0.02 * np.abs(np.sin(np.arange(20))), 0.004 * np.arange(1, 21)])
    assert fp._toes_rise(h, 0, h.size - 1, rest, 1.0) == 29  # the last frame before the steady rise
    assert fp._toes_rise(h[:30], 0, 29, rest, 1.0) is None  # the jitter alone never reaches 5 cm
    m = mocapviewer.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    with_toes = fp.detect_threshold(m)
    with monkeypatch.context() as mp:  # the same detection on a skeleton without a toes bone: the latest
        mp.setattr(fp, "toe_ends", lambda motion: {"left": None, "right": None})
        latest = fp.detect_threshold(m)
    for part in ("left_toe", "right_toe"):
        a, b = fp.mask_to_intervals(with_toes[part]), fp.mask_to_intervals(latest[part])
        assert len(a) == len(b) and all(x[0] == y[0] and x[1] <= y[1] for x, y in zip(a, b)), (a, b)
    assert any(x[1] < y[1] for p in ("left_toe", "right_toe")
               for x, y in zip(fp.mask_to_intervals(with_toes[p]), fp.mask_to_intervals(latest[p])))
    # toes that never rise into the swing: on a walk the tip slides only after the ball has
    # swung past T (reading 1), so nothing is cut short -- the latest reading
    monkeypatch.setattr(fp, "TOES_SWING_M", 10.0)
    assert {p: fp.mask_to_intervals(v) for p, v in fp.detect_threshold(m).items()} == \
        {p: fp.mask_to_intervals(v) for p, v in latest.items()}
    # kept between the middle reading (of two, the earlier) and the latest
    assert fp._between_readings(3, [10, 20, 30]) == 20 and fp._between_readings(25, [10, 20, 30]) == 25
    assert fp._between_readings(40, [30, 10, 20]) == 30 and fp._between_readings(3, [20, 10]) == 10


def test_the_detectors_thresholds_are_set_from_the_console_the_cli_and_kept_in_a_project(tmp_path):
    """The thesis tunes the height, speed and window thresholds per take (section 4.1.1):
    ``detect_footplants MOTION METHOD THRESHOLD VALUE ...`` detects with them (a lower and
    slower toe threshold drops 07_01's clip-start toe plant), says them, keeps them in a project
    and as one undo step; a detection without them is the defaults again; a wrong name or value
    is one line; ``footplants --height M`` is the same from the shell."""
    c = Context(MotionStore())
    assert run_line(c, f"load {ASSETS / '07.asf'} {ASSETS / '07_01.amc'}")["ok"]
    default = run_line(c, "print_footplants 07_01.amc")["result"]
    r = run_line(c, "detect_footplants 07_01.amc threshold height 0.012 speed 0.2")
    assert r["ok"] and r["text"].splitlines()[0].endswith("method threshold (height 0.012, speed 0.2)"), r
    tuned = r["result"]
    assert tuned["thresholds"] == {"height": 0.012, "speed": 0.2} and "height 0.012" in tuned["source"]
    want = fp.detect_footplants(c.store.get("07_01.amc").source, "threshold", params=fp.params_of(
        [("height", 0.012), ("speed", 0.2)]))
    assert tuned["left_toe"] == want["left_toe"] != default["left_toe"], (tuned["left_toe"], default["left_toe"])
    assert run_line(c, f"save_project {tmp_path / 'p.mvproj'}")["ok"]
    d = json.loads((tmp_path / "p.mvproj").read_text())  # schema 2: a reader of 1 would take other plants
    assert d["schema"] == 2 and d["motions"][0]["footplants"]["thresholds"] == {"height": 0.012, "speed": 0.2}
    c2 = Context(MotionStore())
    assert run_line(c2, f"open_project {tmp_path / 'p.mvproj'}")["ok"]
    assert run_line(c2, "print_footplants 07_01.amc")["result"]["left_toe"] == tuned["left_toe"]
    assert run_line(c, "undo")["ok"] and run_line(c, "print_footplants 07_01.amc")["result"]["left_toe"] == default["left_toe"]
    assert run_line(c, "redo")["ok"] and run_line(c, "detect_footplants 07_01.amc threshold")["ok"]
    assert run_line(c, "print_footplants 07_01.amc")["result"]["left_toe"] == default["left_toe"]
    for bad, said in (("heigth 0.01", "unknown detection threshold 'heigth'"), ("height 9", "height: expected a number in"),
                      ("window 30.5", "whole number of frames"), ("height", "THRESHOLD VALUE pairs"),
                      ("height x", "expected a number for height")):
        r = run_line(c, f"detect_footplants 07_01.amc threshold {bad}")
        assert not r["ok"] and said in r["error"] and r["error"].count("\n") == 1, (bad, r["error"])
    out = subprocess.run([sys.executable, "-m", "mocapviewer", "footplants", str(ASSETS / "07.asf"),
                          str(ASSETS / "07_01.amc"), "--height", "0.012", "--speed", "0.2", "--json"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and json.loads(out.stdout)["left_toe"] == tuned["left_toe"], out.stderr
