"""Gait events and gait sanity (issue 16): the events of each step from the plant intervals,
the contact point, the knee method's second opinion, and the physics of walks and runs on every
walk and run in ../shared/data.

The takes are classified from ../shared/data/MANIFEST.md's descriptions ("walk", "slow walk",
"run", "run/jog", "Drunk Walk", ...), never from the detector.  Over the middle 90 % of a take
and its moving frames (the root's horizontal speed, averaged over half a second, above
0.15 m/s for walks and 1 m/s for runs: standing still and stops are left out):

* walks never have both feet up for more than one frame (a single frame of rounding between
  steps) and have both feet down in 10-35 % of the frames (double support);
* runs have both feet up (flight) in at least 5 % and never both feet down;
* stylized walks (drunk, old man, cat walk, sneak) keep a foot down like walks.
"""
from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest
from scipy import ndimage

import mocapviewer
from mocapviewer.analysis import footplants as fp
from mocapviewer.analysis import gait

from conftest import ASSETS, DATA, ROOT, shared_file
from test_footplants import AGAIN, GAIT, KIND, load_labelled  # the gait labels: one home

# (kind, ASF, AMC, MANIFEST description)
TAKES = [
    ("walk", "cmu/02/02.asf", "cmu/02/02_01.amc", "walk"),
    ("walk", "cmu/07/07.asf", "cmu/07/07_01.amc", "walk"),
    ("walk", "cmu/07/07.asf", "cmu/07/07_02.amc", "walk"),
    ("walk", "cmu/07/07.asf", "cmu/07/07_04.amc", "slow walk"),
    ("walk", "cmu/07/07.asf", "cmu/07/07_07.amc", "walk"),
    ("walk", "cmu/07/07.asf", "cmu/07/07_12.amc", "brisk walk"),
    ("walk", "cmu/08/08.asf", "cmu/08/08_04.amc", "slow walk"),
    ("walk", "cmu/16/16.asf", "cmu/16/16_11.amc", "walk, veer left"),
    ("walk", "cmu/35/35.asf", "cmu/35/35_01.amc", "walk"),
    ("walk", "cmu/74/74.asf", "cmu/74/74_01.amc", "stiff walk"),
    ("walk", "cmu/137/137.asf", "cmu/137/137_29.amc", "Normal Walk"),
    ("walk", "cmu/07/07.asf", "odd/dart-deepmimic/07_02.amc", "walk (subject 07 skeleton)"),
    ("walk", "naturalmotion-endorphin/skeleton.asf", "naturalmotion-endorphin/walking.amc", "walking (non-CMU)"),
    ("walk", None, "cmu-bvh-cgspeed/02/02_01.bvh", "walk"),  # the cgspeed BVH twin of 02_01
    ("stylized", "cmu/137/137.asf", "cmu/137/137_04.amc", "Cat Walk"),
    ("stylized", "cmu/137/137.asf", "cmu/137/137_16.amc", "Drunk Walk"),
    ("stylized", "cmu/137/137.asf", "cmu/137/137_33.amc", "Old Man Walk"),
    ("stylized", "hdm05/HDM_mm.asf", "hdm05/HDM_mm_sneak2StepsLStart_011_120.amc", "sneak, 2 steps"),
    ("run", "cmu/09/09.asf", "cmu/09/09_01.amc", "run"),
    ("run", "cmu/09/09.asf", "cmu/09/09_06.amc", "run"),
    ("run", "cmu/35/35.asf", "cmu/35/35_17.amc", "run/jog"),
    ("run", "hdm05/HDM_mm.asf", "hdm05/HDM_mm_jogLeftCircle4StepsRstart_011_120.amc", "jog in a left circle"),
    ("run", "cmu/49/49.asf", "cmu/49/49_04.amc", "run, leap"),
]
# measured failures, kept visible (docs/footplants.md, "Gait sanity"); strict: a fix must flip them
KNOWN = {
    "07_12.amc": "brisk walk (1.9 m/s): 6.3 % double support, under the 10 % bound; its independent "
                 "labellers read 7.7 % (d, tests/data/labels/gait/07_12.json, 2-6 frames a change of "
                 "support), 7.2 % (e, second/07_12.json) and 8.6 % (i, third/07_12.json): the labels "
                 "break the bound too",
    "137_16.amc": "drunk walk: both feet up at 674-676 and 685-701 (its labellers saw the same stagger, "
                  "675-701 and 668-702; test_the_drunks_only_flight_is_its_stagger)",
    "49_04.amc": "run, leap: both feet down at frame 18 (0.4 %): the left toe off and the right toe "
                 "strike on the same frame, in the run's first steps from 0.8 m/s; its labeller reads the "
                 "same at frame 19 (l, tests/data/labels/gait/49_04.json: the right toes land at 11 while the "
                 "left tip still pivots until 19): the labels break the rule too",
}


def root_speed(m) -> np.ndarray:
    """(F,) horizontal speed of the root (m/s), averaged over half a second."""
    r = m.fk().positions[:, 0, [0, 2]] * m.skeleton.metres_per_unit
    r = ndimage.uniform_filter1d(r, max(1, int(0.5 * m.fps)), axis=0, mode="nearest")
    return np.linalg.norm(np.gradient(r, axis=0), axis=1) * m.fps


def load_take(asf, amc):
    """An ASF/AMC take, or a BVH file (``asf`` None)."""
    if asf is None:
        from mocapviewer.io.bvh import load_bvh
        return load_bvh(shared_file(amc))
    return mocapviewer.load(shared_file(asf), shared_file(amc))


def judged(m, kind, first=0, last=None) -> np.ndarray:
    """(F,) the frames the rules judge: the middle 90 % of [first, last] (default the take)
    where the root moves (0.15 m/s for walks, 1 m/s for runs)."""
    last = m.n_frames - 1 if last is None else last
    k = int(0.05 * (last - first + 1))
    sel = np.zeros(m.n_frames, bool)
    sel[first + k:last + 1 - k] = True
    return sel & (root_speed(m) >= (1.0 if kind == "run" else 0.15))


def supported(plants, n, sel):
    r = gait.support(plants, n, sel)
    r["down"] = {s: fp.intervals_to_mask(st, n) for s, st in fp.stances(plants).items()}
    return r


def sanity(kind, asf, amc):
    m = load_take(asf, amc)
    return supported(fp.detect_footplants(m), m.n_frames, judged(m, kind))


def broken(kind, r) -> list:
    """The rules a take's support phases ``r`` break (module doc)."""
    if kind == "run":
        return ([] if r["flight"] >= 0.05 else ["flight under 5 %"]) + \
               ([] if r["double"] == 0.0 else [f"both feet down at {r['double_runs']}"])
    out = [f"both feet up at {iv}" for iv in r["flight_runs"] if iv[1] > iv[0]]  # one frame of rounding ...
    out += [f"a foot up and down again at {iv}" for iv in r["flight_runs"]  # ... between steps only
            if iv[1] == iv[0] and not changes_support(r["down"], iv[0])]
    if kind == "walk" and not 0.10 <= r["double"] <= 0.35:
        out.append(f"double support {100 * r['double']:.1f} %")
    return out


def changes_support(down: dict, f: int) -> bool:
    """Whether a one-frame gap at ``f`` lies between two steps: one foot down just before it,
    the other just after (not a foot lifting and coming down again)."""
    L, R = down["left"], down["right"]
    if f == 0 or f + 1 >= L.size:
        return True  # the clip's edge: nothing to tell
    return (L[f - 1] and R[f + 1] and not L[f + 1]) or (R[f - 1] and L[f + 1] and not R[f + 1])


def _param(t):
    name = t[2].split("/")[-1]
    marks = [pytest.mark.xfail(strict=True, raises=AssertionError, reason=KNOWN[name])] if name in KNOWN else []
    return pytest.param(*t[:3], id=t[2].split("/")[-1], marks=marks)


@pytest.mark.parametrize("kind,asf,amc", [_param(t) for t in TAKES])
def test_gait_sanity(kind, asf, amc):
    r = sanity(kind, asf, amc)
    assert not broken(kind, r), (broken(kind, r), r["flight"], r["double"])


def test_the_drunks_only_flight_is_its_stagger():
    """137_16 (assets): the gait-sanity failure left is the stagger its labellers read too;
    its feet dragging on and under the floor (723-728, 735-746, 931-933) are contact."""
    m = mocapviewer.load(ASSETS / "137.asf", ASSETS / "137_16.amc")
    r = supported(fp.detect_footplants(m), m.n_frames, judged(m, "stylized"))
    assert broken("stylized", r) == ["both feet up at [674, 676]", "both feet up at [685, 701]"]


def _label_files():
    return [f for d in [GAIT] + AGAIN for f in sorted(d.glob("*.json"))]


@pytest.mark.shared
def test_the_gait_labels_under_the_same_rules():
    """The independent gait labels, first and second labellers, judged by the same rules over
    the middle 90 % of their labelled segment: every labelled walk, run and stylized walk
    passes except where both labellers of a take break a rule -- 07_12's brisk walk, double
    support 7.7 % (d), 7.2 % (e) and 8.6 % (i) under the 10 % bound, and 137_16's drunk stagger, both feet
    up at 675-701 (c) and 668-702 (g) -- and 49_04's run (one labeller, l), both feet down at frame 19
    in its first steps, from 0.8 m/s.  So those three of the detector's gait-sanity failures are
    the rules' against the labels too, not the detector's alone."""
    failing = {}
    for f in _label_files():
        L = json.loads(f.read_text())
        m, _ = load_labelled(f.stem)  # the motion the first labeller's file names
        kind = KIND[f.stem.split("_on_")[0]]
        first, last = L.get("segment") or (0, m.n_frames - 1)
        r = supported({p: L[p] for p in fp.FOOT_PARTS}, m.n_frames, judged(m, kind, first, last))
        if broken(kind, r):
            failing[(f.stem, L["labeller"])] = r
    assert set(failing) == {("07_12", "d"), ("07_12", "e"), ("07_12", "i"), ("137_16", "c"), ("137_16", "g"),
                            ("49_04", "l")}, \
        {k: broken(KIND[k[0]], r) for k, r in failing.items()}
    for (take, _), r in failing.items():
        kind = KIND[take]
        if take == "07_12":  # only the double-support bound, and under it
            assert len(broken(kind, r)) == 1 and 0.07 <= r["double"] < 0.10, r["double"]
        elif take == "49_04":  # only a frame of both feet down, in the run's first steps; flight otherwise
            assert len(broken(kind, r)) == 1 and r["double_runs"] == [[19, 19]] and r["flight"] >= 0.05, r
        else:  # only the stagger: one run of both feet up, inside 660-705
            runs = [iv for iv in r["flight_runs"] if iv[1] > iv[0]]
            assert len(broken(kind, r)) == 1 and len(runs) == 1 and 660 <= runs[0][0] and runs[0][1] <= 705, runs


def test_a_one_frame_gap_counts_only_between_steps():
    mask = lambda *ivs: fp.intervals_to_mask([list(iv) for iv in ivs], 30)
    assert changes_support({"left": mask((0, 9)), "right": mask((11, 20))}, 10)
    assert changes_support({"left": mask((11, 20)), "right": mask((0, 9))}, 10)
    assert not changes_support({"left": mask((0, 9), (11, 20)), "right": mask()}, 10)  # a foot's hop
    assert not changes_support({"left": mask((0, 9), (11, 20)), "right": mask((25, 29))}, 10)


def test_a_bvh_twin_has_the_plants_of_its_amc():
    """02_01 as the cgspeed BVH (renamed joints, ZYX channels, a T-pose added as frame 0) and
    as ASF/AMC: the same plants, one frame later, each bound within a frame."""
    bvh = load_take(None, "cmu-bvh-cgspeed/02/02_01.bvh")
    amc = load_take("cmu/02/02.asf", "cmu/02/02_01.amc")
    assert bvh.n_frames == amc.n_frames + 1
    a, b = fp.detect_footplants(amc), fp.detect_footplants(bvh)
    for p in fp.FOOT_PARTS:
        assert len(a[p]) == len(b[p]) >= 2, (p, a[p], b[p])
        for (s0, e0), (s1, e1) in zip(a[p], b[p]):
            assert abs(s1 - 1 - s0) <= 1 and abs(e1 - 1 - e0) <= 1, (p, a[p], b[p])


def test_a_pose_before_or_after_the_motion_is_left_out(monkeypatch):
    """A clip's end frame that is another pose (the T-pose the cgspeed BVH conversions put
    first; here also the rest pose put after 07_01) is no part of the motion: the detector
    leaves it unplanted and reads the motion's own first and last steps."""
    m = mocapviewer.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    assert fp.motion_frames(m) == (0, m.n_frames - 1)
    rest = np.zeros((1, m.channels.shape[1]))
    rest[0, :3] = m.channels[0, :3]  # the root where the motion starts, every joint at rest
    padded = m.with_channels(np.vstack([rest, m.channels, rest]))
    assert fp.motion_frames(padded) == (1, m.n_frames)
    a, b = fp.detect_footplants(m), fp.detect_footplants(padded)
    for p in fp.FOOT_PARTS:
        assert b[p] == [[s + 1, e + 1] for s, e in a[p]], p
    assert b["steps"]["left"][1]["heel_strike"] == a["steps"]["left"][1]["heel_strike"] + 1
    assert b["frames"] == m.n_frames + 2 and b["contact"]["left"][0][0] == a["contact"]["left"][0][0] + 1
    # the user's intervals are kept as given (sorted), frame 0 included, and reach the
    # detection of the rest in its own frames (frame 0 cut): its steps are the plain motion's
    got = []
    real = fp._threshold
    monkeypatch.setattr(fp, "_threshold", lambda mo, pa, si, seeds: got.append(seeds) or real(mo, pa, si, seeds))
    seeded = fp.detect_footplants(padded, seeds={"left_heel": [[150, 230], [0, 40]]})
    assert got == [{"left_heel": [[149, 229], [0, 39]]}]
    assert seeded["left_heel"] == [[0, 40], [150, 230]]
    plain = fp.detect_footplants(m, seeds={"left_heel": [[149, 229], [0, 39]]})
    shift = lambda st: {k: None if v is None else v + 1 for k, v in st.items()}
    assert seeded["steps"]["left"] == [shift(st) for st in plain["steps"]["left"]]
    # the cgspeed BVH of a dance: its first plants are the AMC's one frame later (they began 21
    # frames late while its T-pose frame blurred into the first ones)
    bvh = load_take(None, "cmu-bvh-cgspeed/05/05_13.bvh")
    amc = load_take("cmu/05/05.asf", "cmu/05/05_13.amc")
    assert fp.motion_frames(bvh) == (1, bvh.n_frames - 1)
    da, db = fp.detect_footplants(amc), fp.detect_footplants(bvh)
    for p in fp.FOOT_PARTS:
        (s0, e0), (s1, e1) = da[p][0], db[p][0]
        assert abs(s1 - 1 - s0) <= 1 and abs(e1 - 1 - e0) <= 3, (p, da[p][:2], db[p][:2])


def test_copies_of_a_pose_at_an_end_hold_the_plants_there():
    """Frames that repeat their neighbour bit for bit at a clip's end are padding (49_04's
    last six frames; no capture repeats every channel): the detector reads the frames that
    move, and a plant at that edge holds on over the copies (the pose does not change)."""
    m = mocapviewer.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    assert fp.frozen_ends(m.channels) == (0, 0)
    assert fp.frozen_ends(np.zeros((7, 4))) == (0, 0)  # one pose throughout: nothing to tell
    padded = m.with_channels(np.vstack([np.repeat(m.channels[:1], 4, axis=0), m.channels,
                                        np.repeat(m.channels[-1:], 5, axis=0)]))
    assert fp.frozen_ends(padded.channels) == (4, 5)
    a, b = fp.detect_footplants(m), fp.detect_footplants(padded)
    n = m.n_frames
    for p in fp.FOOT_PARTS:
        want = [[0 if s == 0 else s + 4, n + 8 if e == n - 1 else e + 4] for s, e in a[p]]
        assert b[p] == want, (p, a[p], b[p])
    assert any(e == n - 1 for _, e in a["left_toe"] + a["right_toe"])  # a plant at the edge, held on
    shift = lambda st: {k: None if v is None else v + 4 for k, v in st.items()}
    assert b["steps"] == {side: [shift(st) for st in a["steps"][side]] for side in ("left", "right")}
    want = {p: b[p] for p in fp.PLANT_PARTS}
    assert b["contact"] == fp.contact_runs(want, b["steps"], n + 9)  # the contact over the copies too
    assert b["contact"]["left"][-1][1] == n + 8 or b["contact"]["right"][-1][1] == n + 8
    # a clip in which hardly anything moves is read whole: its held pose keeps its plants
    k = next(f for f in range(n) if all(any(s <= f <= e for s, e in a[p]) for p in ("left_heel", "left_toe")))
    still = m.with_channels(np.vstack([np.repeat(m.channels[k:k + 1], 100, axis=0), m.channels[k + 1:k + 2]]))
    assert fp.frozen_ends(still.channels) == (99, 0)
    assert [0, 99] in [[s, min(e, 99)] for s, e in fp.detect_footplants(still)["left_heel"]]


def test_49_04_ends_in_copies_of_its_last_pose():
    """MANIFEST's 49_04: its last six frames repeat frame 244 (labeller l saw it too)."""
    assert fp.frozen_ends(load_take("cmu/49/49.asf", "cmu/49/49_04.amc").channels) == (0, 6)


def test_takes_are_classified_from_the_manifest():
    """The kinds above come from MANIFEST.md's own words for each take."""
    text = shared_file("MANIFEST.md").read_text()
    for kind, _, amc, words in TAKES:
        row = next(line for line in text.splitlines() if line.startswith(f"| `{amc}`"))
        assert words.split(" (")[0].lower() in row.lower(), (amc, words)
        is_run = re.search(r"\b(run|jog)\b", words.lower()) is not None
        assert (kind == "run") == is_run, (amc, kind)


# ------------------------------------------------------------------ events from intervals
def test_gait_events_from_intervals():
    plants = {"left_heel": [[0, 10], [60, 110]], "left_toe": [[5, 30], [69, 139]],
              "right_heel": [[126, 159]], "right_toe": [[135, 199], [250, 299]]}
    ev = gait.gait_events(plants, 300)
    # a stance cut by the first frame has no strike; one cut by the last no off
    assert ev["left"] == [{"heel_strike": None, "toe_strike": 5, "heel_off": 10, "toe_off": 30},
                          {"heel_strike": 60, "toe_strike": 69, "heel_off": 110, "toe_off": 139}]
    assert ev["right"] == [{"heel_strike": 126, "toe_strike": 135, "heel_off": 159, "toe_off": 199},
                           {"heel_strike": None, "toe_strike": 250, "heel_off": None, "toe_off": None}]


def test_compare_events_counts_errors_missed_and_extra():
    lab = {"left": [{"heel_strike": 60, "toe_strike": 69, "heel_off": 110, "toe_off": 139}], "right": []}
    det = {"left": [{"heel_strike": 62, "toe_strike": None, "heel_off": 110, "toe_off": 136},
                    {"heel_strike": 200, "toe_strike": 205, "heel_off": None, "toe_off": None}],
           "right": [{"heel_strike": 10, "toe_strike": None, "heel_off": 20, "toe_off": None}]}
    r = gait.compare_events(det, lab, 300, kinds=gait.EVENTS)
    assert r["heel_strike"]["errors"] == [2] and r["heel_strike"]["extra"] == 2
    assert r["toe_strike"]["missed"] == 1 and r["toe_strike"]["extra"] == 1
    assert r["toe_off"]["mean"] == 3.0 and r["steps"] == {"missed": 0, "extra": 2}


def test_compare_events_leaves_out_what_lies_beyond_the_segment():
    """A step the labelled segment [0, 929] cuts has its later events labelled null (137_33's
    last steps): the detected heel off and toe off beyond frame 929 are not extra; inside the
    segment they are."""
    lab = {"left": [{"heel_strike": 867, "toe_strike": 871, "heel_off": 927, "toe_off": None}], "right": []}
    det = {"left": [{"heel_strike": 867, "toe_strike": 872, "heel_off": 925, "toe_off": 948},
                    {"heel_strike": 960, "toe_strike": 962, "heel_off": 1019, "toe_off": 1042}], "right": []}
    r = gait.compare_events(det, lab, 1100, kinds=gait.EVENTS, segment=[0, 929])
    assert r["toe_off"]["extra"] == 0 and r["heel_off"]["errors"] == [2] and r["steps"] == {"missed": 0, "extra": 0}
    r = gait.compare_events(det, lab, 1100, kinds=gait.EVENTS, segment=[0, 1099])
    assert r["toe_off"]["extra"] == 2 and r["steps"]["extra"] == 1


def test_detected_steps_agree_with_their_intervals():
    """The detector's steps are its intervals read as events: each heel interval runs from a
    step's heel strike to its heel off, each toe interval from its toe strike to its toe off
    (the clip's ends where those are None), and ball off lies inside the toe interval."""
    m = mocapviewer.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    d = fp.detect_footplants(m)
    n = m.n_frames
    for side in ("left", "right"):
        heel = [[0 if s["heel_strike"] is None else s["heel_strike"], n - 1 if s["heel_off"] is None else s["heel_off"]]
                for s in d["steps"][side] if s["heel_strike"] is not None or s["heel_off"] is not None]
        toe = [[0 if s["toe_strike"] is None else s["toe_strike"], n - 1 if s["toe_off"] is None else s["toe_off"]]
               for s in d["steps"][side] if s["ball_off"] is not None or s["toe_strike"] is not None]
        assert heel == d[f"{side}_heel"] and toe == d[f"{side}_toe"]
        for s in d["steps"][side]:
            if s["ball_off"] is not None and s["toe_off"] is not None:
                assert s["ball_off"] <= s["toe_off"]


def test_contact_point_at_each_frame():
    """(the heel's skid at its strike ->) heel -> heel and ball ("flat") -> ball -> toe tip: the
    order of a heel-first step, and the runs cover exactly the planted frames."""
    m = mocapviewer.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    d = fp.detect_footplants(m)
    n = m.n_frames
    for side in ("left", "right"):
        runs = d["contact"][side]
        covered = fp.intervals_to_mask([r[:2] for r in runs], n)
        planted = fp.intervals_to_mask(d[f"{side}_heel"] + d[f"{side}_toe"], n)
        assert np.array_equal(covered, planted)
        st = d["steps"][side][1]
        kinds = [r[2] for r in runs if st["heel_strike"] <= r[0] <= st["toe_off"]]
        assert kinds in (["heel", "flat", "ball", "tip"], ["skid", "heel", "flat", "ball", "tip"]), runs
    assert any(r[2] == "skid" and r[0] in {s for s, _ in d[f"{side}_heel"]} for side in ("left", "right")
               for r in d["contact"][side])  # (07_01's heels skid at some strikes: 1-3 frames, no hold)
    # the user's lanes win in the contact too: a toe lane without a ball off is the ball
    c = fp.contact_runs({"left_heel": [[0, 9]], "left_toe": [[5, 20]], "right_heel": [], "right_toe": []},
                        {"left": [], "right": []}, 30)
    assert c["left"] == [[0, 4, "heel"], [5, 9, "flat"], [10, 20, "ball"]] and c["right"] == []
    # a ball off before the heel off (a slow walk's forefoot rising first): heel and forefoot
    # hold the foot up to the heel off (the clean-up keeps the ball's place with the heel), then
    # the tip -- never "tip" over a planted heel
    c = fp.contact_runs({"left_heel": [[0, 30]], "left_toe": [[5, 40]], "right_heel": [], "right_toe": []},
                        {"left": [{"ball_off": 25}], "right": []}, 50)
    assert c["left"] == [[0, 4, "heel"], [5, 30, "flat"], [31, 40, "tip"]]
    # a heel skidding as it lands holds nothing, the ball wherever it is down; a forefoot
    # sliding with the heel down leaves the heel holding -- and ``holds`` pins exactly those
    plants = {"left_heel": [[0, 30]], "left_toe": [[3, 40]], "left_skid": [[0, 5]], "left_drag": [[28, 40]],
              "right_heel": [], "right_toe": []}
    c = fp.contact_runs(plants, {"left": [], "right": []}, 50)
    assert c["left"] == [[0, 2, "skid"], [3, 5, "ball"], [6, 27, "flat"], [28, 30, "heel"], [31, 40, "drag"]]
    assert fp.holds(plants)["left_heel"] == [[6, 30]] and fp.holds(plants)["left_toe"] == [[3, 27]]


def test_no_tip_contact_over_a_planted_heel_on_real_walks():
    """07_04 (a slow walk) and 74_01 (a stiff walk) lift the ball before the heel in some
    steps: the heel holds there, the pivot on the tip starts once the heel is up."""
    for asf, amc in (("cmu/07/07.asf", "cmu/07/07_04.amc"), ("cmu/74/74.asf", "cmu/74/74_01.amc")):
        m = load_take(asf, amc)
        d = fp.detect_footplants(m)
        early = 0
        for side in ("left", "right"):
            heel = fp.intervals_to_mask(d[f"{side}_heel"], m.n_frames)
            tip = fp.intervals_to_mask([r[:2] for r in d["contact"][side] if r[2] == "tip"], m.n_frames)
            assert not (heel & tip).any(), (amc, side)
            early += sum(st["ball_off"] is not None and st["heel_off"] is not None
                         and st["ball_off"] < st["heel_off"] for st in d["steps"][side])
        assert early, amc  # the case is there


def test_printed_footplants_say_which_point_holds():
    """``print_footplants`` (and ``footplants --json``) carry the contact point of each planted
    frame: the detector's own on a loaded motion; a toe interval the user sets reads its ball
    off on the motion (the pivot on the tip after it, as a clean-up pins it); a speed-mode path
    carries the pivots to the new frames, inside the carried toe intervals."""
    from mocapviewer.console import Context, run_argv, run_line
    from mocapviewer.store import MotionStore
    c = Context(MotionStore())
    assert run_line(c, f"load {ASSETS / '07.asf'} {ASSETS / '07_01.amc'}")["ok"]
    name = "07_01.amc"
    m = c.store.get(name).motion
    r = run_line(c, f"print_footplants {name}")["result"]
    assert r["contact"] == fp.detect_footplants(m)["contact"]
    # ... also where a toe plant runs to the clip's end with its ball down (137_33's last:
    # the detector reads no ball off there, so the foot stays flat to the end)
    c2 = Context(MotionStore())
    assert run_line(c2, f"load {shared_file('cmu/137/137.asf')} {shared_file('cmu/137/137_33.amc')}")["ok"]
    last = run_line(c2, "print_footplants 137_33.amc")["result"]["contact"]
    assert last == fp.detect_footplants(c2.store.get("137_33.amc").motion)["contact"]
    assert last["left"][-1][2] == "flat", last["left"][-3:]
    # the user's toe interval around the second left step: its own ball off, then the tip
    st = fp.detect_footplants(m)["steps"]["left"][1]
    s, e = st["toe_strike"] - 2, st["toe_off"] + 1
    assert run_line(c, f"left_toe_strikes {name} {s} {e}")["ok"]
    r = run_line(c, f"print_footplants {name}")["result"]
    runs = [x for x in r["contact"]["left"] if s <= x[0] <= e]
    tip = [x for x in runs if x[2] == "tip"]
    assert len(tip) == 1 and tip[0][1] == e and abs(tip[0][0] - (st["ball_off"] + 1)) <= 3, runs
    # plants inherited (a derived motion's): no detector here, each toe interval reads its own
    assert run_line(c, f"clear_strikes {name}")["ok"]
    from dataclasses import replace
    from mocapviewer.store import evaluate as ev
    e0 = c.store.get(name)
    inh = c.store.replace(name, plants=replace(e0.plants, method="inherited", inherited=ev.final_plants(e0),
                                                overrides=(), inherited_from="x"))
    sig = fp.signals(m)
    for side in ("left", "right"):
        toe, heel = (inh.effective_footplants()[f"{side}_{w}"] for w in ("toe", "heel"))
        tips = [x[:2] for x in ev.contact(inh)[side] if x[2] == "tip"]
        # a pivot at the end of each full toe plant (not cut by the clip's end), after the heel
        # is up, the ball lifted by then (more than lift above the floor at its end)
        full = [(a, b) for a, b in toe if b < m.n_frames - 1]
        assert len(tips) == len(full) >= 2 and all(t1 == b for (t0, t1), (a, b) in zip(tips, full)), (tips, toe)
        down = fp.intervals_to_mask(heel, m.n_frames)
        assert all(not down[t0:t1 + 1].any() and sig.height[f"{side}_toe"][t1] > 0.005 for t0, t1 in tips)
    # re-timed: every pivot lies inside a carried toe interval and each full step keeps one
    c.store.replace(name, plants=e0.plants)
    cps = run_line(c, f"root_path {name} speed")["result"]["control_points"]
    x, z = cps[2]
    assert run_argv(c, ["move_control_point", name, "2", repr(x + 1.0), repr(z)])["ok"]
    e2 = c.store.get(name)
    assert e2.motion.n_frames > m.n_frames
    r = run_line(c, f"print_footplants {name}")["result"]
    u = next(st.source_u for st in ev.evaluate(e2).steps if st.source_u is not None)
    for side in ("left", "right"):
        toe = r[f"{side}_toe"]
        tips = [x for x in r["contact"][side] if x[2] == "tip"]
        assert all(any(a <= t0 and t1 <= b for a, b in toe) for t0, t1, _ in tips), (tips, toe)
        assert len(tips) >= 2, r["contact"][side]
        # each pivot starts after the frame that shows the source's ball off
        offs = [st["ball_off"] for st in fp.detect_footplants(m)["steps"][side] if st["ball_off"] is not None]
        assert all(min(abs(u[t0 - 1] - b) for b in offs) <= 1 for t0, _, _ in tips), (tips, offs)
    covered = fp.intervals_to_mask([x[:2] for x in r["contact"]["left"]], e2.motion.n_frames)
    assert np.array_equal(covered, fp.intervals_to_mask(r["left_heel"] + r["left_toe"], e2.motion.n_frames))


# ------------------------------------------------------------------ the knee method's opinion
def test_knee_events_agree_on_plain_walks_and_say_so_elsewhere():
    """On walks the knee curves give the same heel strikes within 5 frames and the toe offs
    within 6 (35_01: none disagree; 07_01: one toe off, where the knee's comes 6 frames after
    the detector's and 5 after the three labellers'); on a run the walking rules of the knees
    do not hold and the disagreements say so; a hop is no cyclic gait."""
    for asf, amc, most in ((ASSETS / "07.asf", ASSETS / "07_01.amc", 1), (DATA / "35.asf", DATA / "35_01.amc", 0)):
        m = mocapviewer.load(asf, amc)
        d = fp.detect_footplants(m)
        kn = gait.knee_events(m)
        assert all(len(kn[s]["heel_strike"]) >= 2 and len(kn[s]["toe_off"]) >= 2 for s in gait.SIDES)
        dis = gait.disagreements(gait.gait_events(d, m.n_frames), kn, m.fps, m.n_frames)
        assert len(dis) <= most and all(x["event"] == "toe_off" and -6 <= x["difference"] < 0 for x in dis), dis
    run = mocapviewer.load(ASSETS / "09.asf", ASSETS / "09_01.amc")
    d = fp.detect_footplants(run)
    dis = gait.disagreements(gait.gait_events(d, run.n_frames), gait.knee_events(run), run.fps, run.n_frames)
    # the walking rule puts a run's heel strike where the other leg stretches most: in flight,
    # 14-15 frames before the foot lands
    down = {s: fp.intervals_to_mask(d[f"{s}_heel"] + d[f"{s}_toe"], run.n_frames) for s in gait.SIDES}
    hs = [x for x in dis if x["event"] == "heel_strike"]
    assert len(hs) >= 3 and all(x["difference"] >= 10 for x in hs), dis
    assert all(not down["left"][x["knee"]] and not down["right"][x["knee"]] for x in hs), dis
    hop = mocapviewer.load(DATA / "HDM_mm.asf", DATA / "HDM_mm_hopBothLegs1hops_031_120.amc")
    with pytest.raises(fp.KneeNotApplicable):
        gait.knee_events(hop)


@pytest.mark.parametrize("asf,amc", [("cmu/126/126.asf", "cmu/126/126_10.amc"), ("cmu/49/49.asf", "cmu/49/49_08.amc")],
                         ids=["swim", "cartwheel"])
def test_no_knee_opinion_where_the_feet_stay_off_the_floor(asf, amc):
    """A swim kicks its knees in a clear rhythm, a cartwheel swings its legs overhead: their
    knees' "steps" happen with the feet far from the floor, so the knee method gives no
    opinion and ``footplants`` lists no disagreement (there were 74 and 15)."""
    m = load_take(asf, amc)
    with pytest.raises(fp.KneeNotApplicable, match="off the floor"):
        gait.knee_events(m)
    out = subprocess.run([sys.executable, "-m", "mocapviewer.cli", "footplants", str(shared_file(asf)),
                          str(shared_file(amc)), "--json"], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0 and json.loads(out.stdout)["disagreements"] == []


def test_disagreements_rule():
    ev = {"left": [{"heel_strike": 100, "toe_off": 150}, {"heel_strike": 230, "toe_off": 290}], "right": []}
    kn = {"left": {"heel_strike": [104, 238], "toe_off": [150, 420]}, "right": {"heel_strike": [], "toe_off": []}}
    dis = gait.disagreements(ev, kn, 120.0, 400)
    # 104 is 4 frames from 100: agreed; 238 is 8 from 230; 290 has no knee toe off within half a
    # second (150, 420), and 420 no event near it
    assert dis == [{"side": "left", "event": "heel_strike", "frame": 230, "knee": 238, "difference": -8},
                   {"side": "left", "event": "toe_off", "frame": 290, "knee": None, "difference": None},
                   {"side": "left", "event": "toe_off", "frame": None, "knee": 420, "difference": None}]


def test_a_knee_rule_that_does_not_fit_is_said_once():
    """knee_fit: a line when the knee method disagrees on more than half of its own events (its
    rule is read from walks), none otherwise; on the run 09_01 the CLI's text and JSON carry it,
    on the walk 07_01 not."""
    kn = {"left": {"heel_strike": [100, 200], "toe_off": [150]}, "right": {"heel_strike": [], "toe_off": []}}
    far = [{"side": "left", "event": "heel_strike", "frame": 90, "knee": k, "difference": -10} for k in (100, 200)]
    assert gait.knee_fit(far[:1], kn) is None  # 1 of 3
    assert "2 of its 3 events" in gait.knee_fit(far, kn)
    none_near = [{"side": "left", "event": "toe_off", "frame": 290, "knee": None, "difference": None}] * 3
    assert gait.knee_fit(none_near, kn) is None  # (events the knee has none for are not its own)
    for asf, amc, fits in ((ASSETS / "09.asf", ASSETS / "09_01.amc", False), (ASSETS / "07.asf", ASSETS / "07_01.amc", True)):
        out = subprocess.run([sys.executable, "-m", "mocapviewer.cli", "footplants", str(asf), str(amc), "--json"],
                             capture_output=True, text=True, cwd=ROOT)
        r = json.loads(out.stdout)
        assert (r["knee_note"] is None) == fits, r["knee_note"]
        text = subprocess.run([sys.executable, "-m", "mocapviewer.cli", "footplants", str(asf), str(amc)],
                              capture_output=True, text=True, cwd=ROOT).stdout
        assert ("does not fit this take" in text) == (not fits)


def test_footplants_json_has_events_and_disagreements():
    out = subprocess.run([sys.executable, "-m", "mocapviewer.cli", "footplants", str(DATA / "16.asf"),
                          str(DATA / "16_11.amc"), "--json"], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    r = json.loads(out.stdout)
    assert r["events"] == gait.gait_events(r, r["frames"])
    assert all(set(e) == set(gait.EVENTS) for s in gait.SIDES for e in r["events"][s])
    # the events are the intervals' bounds: strikes start an interval of their lane, offs end one
    for side in gait.SIDES:
        heel, toe = r[f"{side}_heel"], r[f"{side}_toe"]
        for e in r["events"][side]:
            assert e["heel_strike"] is None or any(e["heel_strike"] == a for a, _ in heel)
            assert e["heel_off"] is None or any(e["heel_off"] == b for _, b in heel)
            assert e["toe_strike"] is None or any(e["toe_strike"] == a for a, _ in toe)
            assert e["toe_off"] is None or any(e["toe_off"] == b for _, b in toe)
        assert sum(e["heel_strike"] is not None for e in r["events"][side]) >= 3  # 16_11: 3-4 steps a foot
        runs = r["contact"][side]
        covered = fp.intervals_to_mask([x[:2] for x in runs], r["frames"])
        assert np.array_equal(covered, fp.intervals_to_mask(heel + toe, r["frames"]))
    assert set(r["contact"]) == set(gait.SIDES)
    assert {x[2] for s in gait.SIDES for x in r["contact"][s]} <= set(fp.CONTACT_POINTS)
    assert isinstance(r["disagreements"], list)
    for x in r["disagreements"]:
        assert set(x) == {"side", "event", "frame", "knee", "difference"}
    text = subprocess.run([sys.executable, "-m", "mocapviewer.cli", "footplants", str(DATA / "16.asf"),
                           str(DATA / "16_11.amc")], capture_output=True, text=True, cwd=ROOT).stdout
    assert ("the knee curves disagree with these events" in text) == bool(r["disagreements"])


def test_the_knee_opinion_is_read_on_the_source_as_the_plants_are():
    """A path edit with its clean-up bends the stance knees; the plants, read on the source,
    stay, and so does the knee method's opinion (read on the edited motion, 07_01's one
    disagreement became four, and the panel said the rule did not fit the take).  A layer
    that re-times (``speed``) carries the knee's frames as it carries the plants."""
    from mocapviewer.console import Context, run_line
    from mocapviewer.store import MotionStore
    ctx = Context(MotionStore(), cwd=str(ROOT))

    def result(line):
        r = run_line(ctx, line)
        assert r["ok"], r
        return r["result"]
    result("load assets/07.asf assets/07_01.amc")
    before = result("print_footplants 07_01.amc")["disagreements"]
    cps = result("root_path 07_01.amc")["control_points"]
    result(f"move_control_point 07_01.amc 3 {cps[3][0] + 1.0!r} {cps[3][1]!r}")
    assert result("print_footplants 07_01.amc")["disagreements"] == before
    result("load assets/07.asf assets/07_01.amc as fast")
    cps = result("root_path fast 1.5 speed")["control_points"]
    result(f"move_control_point fast 3 {cps[3][0] + 1.0!r} {cps[3][1]!r}")
    e = ctx.store.get("fast")
    from mocapviewer.store import evaluate as ev
    src = gait.knee_events(ev.source_at_fps(e))
    now = ev.knee_opinion(e)
    u = ev.source_frames(e)
    assert u is not None and len(u) != e.source.n_frames
    for side in gait.SIDES:
        for k, frames in src[side].items():
            assert len(now[side][k]) == len(frames)
            for f, g in zip(frames, now[side][k]):
                assert abs(np.interp(g, np.arange(len(u)), u) - f) <= 1.0  # the output frame showing f


def test_panel_ticks_and_marks():
    """The Foot plants panel's ticks: a heel lane shows heel strikes and heel offs, a toe lane
    toe strikes and toe offs; a disagreement is a bar from the event to the knee's frame."""
    from mocapviewer.app import panel_footplants as pf
    r = {"events": {"left": [{"heel_strike": 60, "toe_strike": 69, "heel_off": 110, "toe_off": 139},
                             {"heel_strike": None, "toe_strike": 190, "heel_off": None, "toe_off": None}],
                    "right": []},
         "disagreements": [{"side": "left", "event": "heel_strike", "frame": 60, "knee": 52, "difference": 8},
                           {"side": "left", "event": "toe_off", "frame": None, "knee": 250, "difference": None}]}
    assert pf.lane_ticks(r, "left_heel") == [(60, "heel_strike"), (110, "heel_off")]
    assert pf.lane_ticks(r, "left_toe") == [(69, "toe_strike"), (139, "toe_off"), (190, "toe_strike")]
    assert pf.lane_ticks(r, "right_toe") == []
    assert pf.lane_marks(r, "left_heel") == [(52, 60)] and pf.lane_marks(r, "left_toe") == [(250, 250)]
    # the pivot on the toe tip: the toe lane's "tip" runs, none on a heel lane
    r["contact"] = {"left": [[60, 68, "heel"], [69, 110, "flat"], [111, 120, "ball"], [121, 139, "tip"]], "right": []}
    assert pf.lane_runs(r, "left_toe") == [(121, 139)] and pf.lane_runs(r, "left_heel") == []
    assert pf.lane_runs(r, "right_toe") == []
