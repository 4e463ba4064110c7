"""Acceptance on the shared data (skipped without ../shared/data): a motion graph over walks,
runs and stylized walks (>= 10,000 frames), a 30 s random walk that is continuous, mixes
source motions, and whose planted feet do not slide after the footskate clean-up."""
from __future__ import annotations

import numpy as np
import pytest

from mocapviewer.analysis import graph as mg
from mocapviewer.editing import synthesis as syn
from mocapviewer.io.loader import load

from conftest import SHARED, needs_shared
from test_graph import check_continuity

SET = ["07/07_01", "07/07_02", "07/07_04", "07/07_07", "07/07_12", "08/08_04", "09/09_01", "09/09_06",
       "16/16_11", "35/35_01", "35/35_17", "74/74_01", "02/02_01",
       "137/137_04", "137/137_16", "137/137_29", "137/137_33"]


@pytest.fixture(scope="module")
def big():
    from mocapviewer.analysis.footplants import detect_footplants
    ms, names = [], []
    for rel in SET:
        subj, trial = rel.split("/")
        ms.append(load(SHARED / "cmu" / subj / f"{subj}.asf", SHARED / "cmu" / subj / f"{trial}.amc"))
        names.append(trial)
    plants = [detect_footplants(m) for m in ms]
    g = mg.build_graph(ms, names=names, threshold=0.06, footplants=plants)
    return g, ms


@needs_shared
def test_big_graph_and_30s_walk(big):
    g, ms = big
    assert sum(m.n_frames for m in ms) >= 10000
    assert g.stance_used
    s = g.summary()
    assert s["transitions_between_motions"] > 100
    assert sum(1 for m in s["motions"] if m["in_component"] > 0) >= 8
    w = syn.random_walk(g, 30.0, seed=11)
    r = syn.render_walk(g, w, frames=3600)
    assert r.motion.n_frames == 3600
    cross = [t for t in r.transitions if g.src_motion[t] != g.dst_motion[t]]
    assert len(cross) >= 5
    assert len({g.names[m] for m in set(r.source[:, 0].tolist())}) >= 4
    check_continuity(g, r)


@needs_shared
def test_big_walk_feet_do_not_slide_after_cleanup(big):
    g, _ = big
    from mocapviewer.editing.footskate import foot_slides
    r = syn.render_walk(g, syn.random_walk(g, 30.0, seed=12), frames=3600)
    before = foot_slides(r.motion, r.footplants)
    assert max(max(v) for v in before.values() if v) > 0.01  # the transitions do make feet slide
    m2, applied, msg = syn.cleanup_footskate(r.motion, r.footplants)
    assert applied, msg
    after = foot_slides(m2, r.footplants)
    n_plants = sum(len(v) for v in after.values())
    assert n_plants > 50
    assert max(max(v) for v in after.values() if v) <= 0.002  # 2 mm in every plant
    # the clean-up keeps the walk continuous
    check_continuity(g, r, m2)


@needs_shared
def test_big_console_walk():
    from mocapviewer.console import Context, run_line
    from mocapviewer.store import MotionStore
    ctx = Context(MotionStore())
    names = []
    for rel in SET[:6] + SET[13:16]:
        subj, trial = rel.split("/")
        r = run_line(ctx, f"load {SHARED / 'cmu' / subj / (trial + '.amc')}")
        assert r["ok"], r
        names.append(r["result"]["name"])
    r = run_line(ctx, "build_graph " + " ".join(names) + " 0.06")
    assert r["ok"], r
    w = run_line(ctx, "graph_walk 30 as walk30")
    assert w["ok"], w
    res = w["result"]
    assert res["frames"] == 3600 and res["transitions_between_motions"] >= 3
    e = ctx.store.get("walk30")
    assert e.plants.inherited is not None and e.plants.inherited_from == "the motion graph"
    assert res["footskate_cleanup"], res  # the clean-up layer ran on the walk: planted feet hold
    from mocapviewer.editing.footskate import foot_slides
    sl = foot_slides(e.motion, e.effective_footplants())
    assert max(max(v) for v in sl.values() if v) <= 0.002


@needs_shared
@pytest.mark.parametrize("seed", [2, 4])
def test_big_walk_cleanup_holds_and_is_a_fixed_point(big, seed):
    """Two walks of the big graph whose plants once defeated the clean-up: a one-frame heel
    plant under a toe plant (seed 4: the toe slid 5.7 mm; since the toes bone's end reads toe
    off, a toe plant carried across a transition under a held heel, its ball let go at a ball
    off the blend made and swung round the heel) and two heel plants pinned 7 mm
    apart that a second clean-up merged and placed anew (seed 2: 3.9 degrees).  Every plant
    holds to 2 mm, and cleaning the cleaned walk changes nothing."""
    g, _ = big
    from mocapviewer.editing.footskate import foot_slides, footskate_cleanup
    r = syn.render_walk(g, syn.random_walk(g, 30.0, seed=seed), frames=3600)
    plants = {k: [list(map(int, iv)) for iv in r.footplants[k]] for k in ("left_heel", "left_toe", "right_heel", "right_toe")}
    c = footskate_cleanup(r.motion, plants)
    sl = foot_slides(c.motion, plants)
    assert max(max(v) for v in sl.values() if v) <= 0.002
    again = footskate_cleanup(c.motion, plants, repair=False)
    assert np.abs(again.motion.channels - c.motion.channels).max() < 1e-6
