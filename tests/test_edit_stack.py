"""The edit stack: every feature's edit is a layer over the source; a reset removes exactly
that layer and the layers above re-evaluate on the motion below (nothing is baked in);
layers can be listed, switched off, removed and reordered; derived motions know when their
inputs changed and are rebuilt from their recipe; undo keeps records, not copies."""
from __future__ import annotations

import gc
import itertools
import tracemalloc

import numpy as np
import pytest

from mocapviewer.console import Context, run_line
from mocapviewer.store import MotionStore
from mocapviewer.store import evaluate as ev

from conftest import ASSETS, ok

NAME = "07_01.amc"


def new_ctx():
    c = Context(MotionStore())
    ok(c, f"load {ASSETS / '07.asf'} {ASSETS / '07_01.amc'}")
    return c


def _signal(ctx):
    ok(ctx, f"band_gain {NAME} lowerback.ry 6-8 4")
    ok(ctx, f"fft_gain {NAME} lfemur.rx 1.3")


def _path(ctx):
    """Move control point 2 by +0.5 m in x from where the path layer's fit puts it."""
    cps = ok(ctx, f"root_path {NAME}")["control_points"]
    x, z = cps[2]
    ok(ctx, f"move_control_point {NAME} 2 {x + 0.5!r} {z!r}")


def _footskate(ctx):
    ok(ctx, f"footskate_cleanup {NAME}")


def _fps(ctx):
    ok(ctx, f"set_fps {NAME} 60")


def _reset(kind):
    def fn(ctx):
        e = ctx.store.get(NAME)
        if kind == "signal":
            ok(ctx, f"reset_signal {NAME}")
        elif kind == "path":
            ok(ctx, f"reset_path {NAME}")
        elif kind == "fps":
            ok(ctx, f"set_fps {NAME} {e.source.fps}")
        else:
            ok(ctx, f"edit_remove {NAME} {e.layer_index(kind)}")
    return fn


APPLY = {"signal": _signal, "path": _path, "footskate": _footskate, "fps": _fps}
PAIRS = list(itertools.permutations(APPLY, 2))


def _same(a, b, tol=1e-9):
    assert a.n_frames == b.n_frames and a.fps == b.fps
    d = np.abs(a.channels - b.channels).max()
    assert d <= tol, d


@pytest.mark.parametrize("first,second", PAIRS)
@pytest.mark.parametrize("which", ["first", "second"])
def test_reset_of_either_layer_leaves_the_other_as_if_alone(first, second, which):
    """Every ordered pair of features, reset of either one: the motion is what the other
    alone gives on the source (1e-9).  For a kept layer that was made on top of the frame-rate
    layer (its control-point count depends on the rate) "alone" is that same layer record on
    the source; otherwise it is the same user actions on a fresh load."""
    ctx = new_ctx()
    APPLY[first](ctx)
    APPLY[second](ctx)
    both = ctx.store.get(NAME)
    assert [e.kind for e in both.edits if e.kind != "fps"] == [k for k in (first, second) if k != "fps"]
    gone, kept = (first, second) if which == "first" else (second, first)
    _reset(gone)(ctx)
    e = ctx.store.get(NAME)
    assert [x.kind for x in e.edits] == [kept]
    if gone == "fps" and first == "fps":  # the kept layer was made at 60 fps: the same record, alone
        alone = new_ctx()
        alone.store.replace(NAME, edits=e.edits)
    else:
        alone = new_ctx()
        APPLY[kept](alone)
    _same(e.motion, alone.store.get(NAME).motion)
    assert e.motion is not e.original or kept == "fps"


def test_a_path_edit_made_after_a_band_gain_applies_to_the_ungained_motion():
    """The new user's case: band gain, path edit, reset_signal: the gain is gone (the path edit
    stays); reset_path then gives the original back exactly."""
    ctx = new_ctx()
    ok(ctx, f"band_gain {NAME} lowerback.ry 6-8 4")
    _path(ctx)
    r = ok(ctx, f"reset_signal {NAME}")
    e = ctx.store.get(NAME)
    c = e.source.skeleton.channel_index("lowerback", "ry")
    assert np.abs(e.motion.channels[:, c] - e.original.channels[:, c]).max() < 1e-9
    assert [x.kind for x in e.edits] == ["path"]
    ok(ctx, f"reset_path {NAME}")
    e = ctx.store.get(NAME)
    assert e.motion is e.original and not e.edits
    assert r["channels"] == ["lowerback.ry"]  # the reset names the channels it took out


def test_sliders_show_the_gains_in_effect_after_another_layer_changes():
    from mocapviewer.console.cmd_signal import signal_layer
    ctx = new_ctx()
    ok(ctx, f"band_gain {NAME} lowerback.ry 6 3")
    _path(ctx)
    _, p = signal_layer(ctx.store, NAME)
    assert p.gains_of("lowerback.ry", 9)[6] == 3.0
    ok(ctx, f"band_gain {NAME} lowerback.ry 6 2")  # re-tuned, not stacked on a baked gain
    e = ctx.store.get(NAME)
    assert [x.kind for x in e.edits] == ["signal", "path"]
    assert e.edits[0].params.gains_of("lowerback.ry", 9)[6] == 2.0


def test_edits_commands_list_switch_remove_reorder_and_undo():
    ctx = new_ctx()
    _signal(ctx)
    _path(ctx)
    _footskate(ctx)
    rows = ok(ctx, f"edits {NAME}")["layers"]
    assert [r["kind"] for r in rows] == ["signal", "path", "footskate"] and all(r["enabled"] for r in rows)
    full = ctx.store.get(NAME).motion
    ok(ctx, f"edit_enable {NAME} 0 off")
    e = ctx.store.get(NAME)
    assert not e.edits[0].enabled
    alone = new_ctx()
    _path(alone)
    _footskate(alone)
    _same(e.motion, alone.store.get(NAME).motion)  # off = as if the layer were not there
    ok(ctx, f"edit_enable {NAME} 0 on")
    _same(ctx.store.get(NAME).motion, full, 0.0)  # the cached result comes back
    ok(ctx, f"edit_move {NAME} 0 2")  # the signal layer on top
    assert [x.kind for x in ctx.store.get(NAME).edits] == ["path", "footskate", "signal"]
    ok(ctx, f"edit_remove {NAME} 1")
    assert [x.kind for x in ctx.store.get(NAME).edits] == ["path", "signal"]
    for line in ("undo", "undo", "undo", "undo"):
        ok(ctx, line)
    _same(ctx.store.get(NAME).motion, full, 0.0)
    for bad, words in ((f"edit_remove {NAME} 7", "no layer 7"), (f"edit_enable {NAME} 0 maybe", "usage"),
                       (f"edit_move {NAME} 0 9", "no position 9"), ("edits nosuch", "unknown motion")):
        r = run_line(ctx, bad)
        assert not r["ok"] and words in r["error"], r


def test_a_failing_layer_is_reported_and_passes_its_input_on():
    """A clean-up layer on a motion whose plants the user emptied: an error in the stack
    listing, the motion is the one below it; the command that adds it refuses instead."""
    ctx = new_ctx()
    for part in ("left_heel", "left_toe", "right_heel", "right_toe"):
        ok(ctx, f"set_footplants {NAME} {part}")
    r = run_line(ctx, f"footskate_cleanup {NAME}")
    assert not r["ok"] and "no foot plants" in r["error"]
    assert not ctx.store.get(NAME).edits  # refused: nothing added
    ok(ctx, f"clear_strikes {NAME}")
    _footskate(ctx)
    for part in ("left_heel", "left_toe", "right_heel", "right_toe"):  # the plants go after it was added
        ok(ctx, f"set_footplants {NAME} {part}")
    rows = ok(ctx, f"edits {NAME}")["layers"]
    assert rows[0]["error"] and "no foot plants" in rows[0]["error"]
    e = ctx.store.get(NAME)
    assert e.motion is e.original


def test_speed_mode_path_carries_plants_and_user_intervals_map_back():
    """A speed-mode path re-times the motion: the plants the layers above read are carried to
    the new frames, and intervals the user sets on the new frames are kept in the source's."""
    ctx = new_ctx()
    cps = ok(ctx, f"root_path {NAME} speed")["control_points"]
    x, z = cps[2]
    ok(ctx, f"move_control_point {NAME} 2 {x + 1.0} {z}")
    e = ctx.store.get(NAME)
    n = e.motion.n_frames
    assert n > 316
    s, t = e.effective_footplants()["left_heel"][0]
    ok(ctx, f"left_heel_strikes {NAME} {s} {t}")
    e = ctx.store.get(NAME)
    (a, b), = e.footplant_overrides["left_heel"]
    assert b < 316 and (a, b) != (s, t)  # stored on the source's frames
    (s2, t2), = e.effective_footplants()["left_heel"]
    assert abs(s2 - s) <= 1 and abs(t2 - t) <= 1  # shown where the user put it


def _drunk_blend():
    """07_01 blended (LOWER, 0.5) with the cycles averaged from 137_16, as ``b``: up to date."""
    ctx = new_ctx()
    ok(ctx, f"load {ASSETS / '137.asf'} {ASSETS / '137_16.amc'}")
    ok(ctx, "average_motion 137_16.amc as drunk")
    ok(ctx, f"blend_motion {NAME} drunk LOWER 0.5 as b")
    assert ok(ctx, "edits b")["stale"] == []
    return ctx


def test_a_root_path_as_fitted_leaves_derived_motions_up_to_date():
    """``root_path M`` alone adds a layer that leaves M as it is: a motion made from M is not
    stale for it (it was flagged "M has changed" through a save and an open); moving a point is
    a change."""
    ctx = _drunk_blend()
    before = ctx.store.get(NAME).motion.channels.copy()
    cps = ok(ctx, f"root_path {NAME}")["control_points"]
    assert np.array_equal(ctx.store.get(NAME).motion.channels, before)
    assert ok(ctx, "edits b")["stale"] == []
    ok(ctx, f"move_control_point {NAME} 2 {cps[2][0] + 0.3!r} {cps[2][1]!r}")
    assert ok(ctx, "edits b")["stale"] == [f"{NAME} has changed"]


def test_derived_motion_is_stale_when_an_input_changes_and_rebuilds():
    ctx = _drunk_blend()
    assert [x.kind for x in ctx.store.get("b").edits] == ["footskate"]  # auto_footskate: a layer
    before = ctx.store.get("b").motion
    ok(ctx, f"band_gain {NAME} lfemur.rx 6 3")  # the target changes
    stale = ok(ctx, "edits b")["stale"]
    assert stale == [f"{NAME} has changed"]
    assert [r["stale"] for r in ok(ctx, "list") if r["name"] == "b"] == [stale]
    assert ctx.store.get("b").motion is before  # stale, not silently changed
    ok(ctx, "rebuild b")
    e = ctx.store.get("b")
    assert ok(ctx, "edits b")["stale"] == [] and [x.kind for x in e.edits] == ["footskate"]
    assert not np.array_equal(e.motion.channels, before.channels)
    c = e.source.skeleton.channel_index("lfemur", "rx")
    fresh = new_ctx()
    ok(fresh, f"load {ASSETS / '137.asf'} {ASSETS / '137_16.amc'}")
    ok(fresh, "average_motion 137_16.amc as drunk")
    ok(fresh, f"band_gain {NAME} lfemur.rx 6 3")
    ok(fresh, f"blend_motion {NAME} drunk LOWER 0.5 as b")
    _same(e.motion, fresh.store.get("b").motion)  # the rebuild is the blend of the changed target
    assert abs(e.motion.channels[:, c]).max() > 0
    ok(ctx, "undo")
    assert ok(ctx, "edits b")["stale"]  # undo brings the stale version back
    ok(ctx, "undo")
    assert ok(ctx, "edits b")["stale"] == []  # ... and the target's edit undone: up to date again
    # an averaged motion knows too
    ok(ctx, "left_stances 137_16.amc 376 512 621")
    rows = ok(ctx, "print_averaged_motions")
    assert rows[0]["stale"] == []  # rebuilt in place by left_stances
    ok(ctx, "set_fps 137_16.amc 60")
    assert ok(ctx, "print_averaged_motions")[0]["stale"] == ["137_16.amc has changed"]
    ok(ctx, "rebuild drunk")
    assert ok(ctx, "print_averaged_motions")[0]["stale"] == []
    r = run_line(ctx, f"rebuild {NAME}")
    assert not r["ok"] and "loaded from a file" in r["error"]


def test_rebuild_brings_the_averaged_motion_it_reads_up_to_date_first():
    """A blend whose averaged motion is stale through that one's own source: ``rebuild`` of the
    blend rebuilds the averaged motion first (it said "rebuilt" and stayed stale through it);
    the whole rebuild is one undo step."""
    ctx = _drunk_blend()
    ok(ctx, "band_gain 137_16.amc lfemur.rx 6 3")  # the averaged motion's source changes
    assert ok(ctx, "edits b")["stale"] == ["averaged motion 1: 137_16.amc has changed"]
    n0 = len(ctx.store.history())
    r = ok(ctx, "rebuild b")
    assert r["rebuilt_first"] == ["averaged motion 1"]
    assert ok(ctx, "edits b")["stale"] == [] and ok(ctx, "print_averaged_motions")[0]["stale"] == []
    assert len(ctx.store.history()) == n0 + 1
    fresh = new_ctx()
    ok(fresh, f"load {ASSETS / '137.asf'} {ASSETS / '137_16.amc'}")
    ok(fresh, "band_gain 137_16.amc lfemur.rx 6 3")
    ok(fresh, "average_motion 137_16.amc as drunk")
    ok(fresh, f"blend_motion {NAME} drunk LOWER 0.5 as b")
    _same(ctx.store.get("b").motion, fresh.store.get("b").motion)  # as if made from the edited source
    ok(ctx, "undo")
    assert ok(ctx, "print_averaged_motions")[0]["stale"] == ["137_16.amc has changed"]  # both undone
    # an input that cannot be rebuilt (its own source closed) is used as it is, and said
    ok(ctx, "close 137_16.amc")
    r = ok(ctx, "rebuild b")
    assert r["frames"] > 0 and len(r["rebuilt_first"]) == 1 and "used as it is" in r["rebuilt_first"][0], r
    ok(ctx, "undo")
    ok(ctx, "undo")
    assert ok(ctx, "rebuild drunk")["rebuilt_first"] == []


def test_slider_ticks_merge_into_one_undo_step():
    from mocapviewer.console import run_argv
    ctx = new_ctx()
    n0 = len(ctx.store.history())
    for g in (1.5, 2.0, 2.5):
        assert run_argv(ctx, ["band_gain", NAME, "lowerback.ry", "6", str(g)], merge="drag-1")["ok"]
    assert len(ctx.store.history()) == n0 + 1
    ok(ctx, "undo")
    e = ctx.store.get(NAME)
    assert e.motion is e.original
    assert run_argv(ctx, ["band_gain", NAME, "lowerback.ry", "6", "2"], merge="drag-2")["ok"]
    assert run_argv(ctx, ["band_gain", NAME, "lowerback.ry", "6", "3"], merge="drag-3")["ok"]
    assert len(ctx.store.history()) == n0 + 2  # two drags, two steps


def test_a_drag_lets_go_of_its_replaced_steps():
    """A 40-step drag (a path handle, then a band slider) keeps the caches' results of its last
    step and of its start, not of every step: a 100-step path drag on a 3261-frame take grew
    the viewer by 2 GB.  Undo and redo still give the start and the end."""
    import weakref
    from mocapviewer.console import run_argv
    from mocapviewer.store import evaluate as ev
    ctx = new_ctx()
    cps = ok(ctx, f"root_path {NAME}")["control_points"]
    start = ctx.store.get(NAME).motion.channels.copy()
    n0, kept = len(ev.STEPS), []
    for k in range(40):
        assert run_argv(ctx, ["move_control_point", NAME, "2", f"{cps[2][0] + 0.01 * k:.4f}", f"{cps[2][1]:.4f}"],
                        merge="drag-path")["ok"]
        kept.append(weakref.ref(ctx.store.get(NAME)))
        ev.evaluate(ctx.store.get(NAME))  # (as the next frame draws it)
    gc.collect()
    assert len(ev.STEPS) <= n0 + 3, (n0, len(ev.STEPS))
    assert sum(r() is not None for r in kept) <= 2  # the drag's documents went, with their evaluations
    end = ctx.store.get(NAME).motion.channels.copy()
    for k in range(40):
        assert run_argv(ctx, ["band_gain", NAME, "ALL", "6", f"{1.5 + 0.01 * k:.4f}"], merge="drag-band")["ok"]
    assert len(ev.STEPS) <= n0 + 4, (n0, len(ev.STEPS))
    ok(ctx, "undo")
    assert np.array_equal(ctx.store.get(NAME).motion.channels, end)
    ok(ctx, "undo")
    assert np.array_equal(ctx.store.get(NAME).motion.channels, start)
    ok(ctx, "redo")
    assert np.array_equal(ctx.store.get(NAME).motion.channels, end)


def test_undo_keeps_records_not_copies():
    """1,000 slider ticks (each an undo step) hold their records only: well under 50 MB once
    the evaluation caches (bounded, separate) are dropped; one step shares every unchanged
    record with the one before."""
    ctx = new_ctx()
    for k in range(19):
        ok(ctx, f"load {ASSETS / '07.asf'} {ASSETS / '07_01.amc'} as m{k}")
        ok(ctx, f"band_gain m{k} lowerback.ry 6 2")
    gc.collect()
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    for k in range(1000):
        ok(ctx, f"band_gain {NAME} lowerback.ry 6 {1 + k / 1000}")
    for cache in (ev.STEPS, ev.REPAIRED, ev.EVALUATIONS, ev.PLANTS):
        cache.clear()
    gc.collect()
    grown = tracemalloc.get_traced_memory()[0] - base
    tracemalloc.stop()
    assert len(ctx.store.history()) >= 1000
    assert grown < 50e6, grown
    before, after = ctx.store._undo[-1].doc, ctx.store.doc
    assert all(before.motions[n] is after.motions[n] for n in after.motions if n != NAME)


def test_a_cleanup_below_other_layers_says_so():
    """Its slides are those of its own output: a path edit above it moves the feet again."""
    c = Context(MotionStore())
    for line in (f"load {ASSETS / '07.asf'} {ASSETS / '07_01.amc'}", "root_path 07_01.amc",
                 "path_cleanup 07_01.amc off", "move_control_point 07_01.amc 2 2.0 0.0"):
        assert run_line(c, line)["ok"], line
    top = run_line(c, "footskate_cleanup 07_01.amc")
    assert top["ok"] and top["result"]["layers_above"] == [] and "above" not in top["text"]
    assert run_line(c, "edit_move 07_01.amc 1 0")["ok"]
    below = run_line(c, "footskate_cleanup 07_01.amc")
    assert below["ok"] and below["result"]["layers_above"] == ["path"]
    assert "edit_move 07_01.amc 0 1" in below["text"]


def test_a_blend_of_an_averaged_motion_is_stale_when_the_average_s_source_changes():
    """Stale marks pass through averaged motions: the blend's style came from 137_16."""
    ctx = _drunk_blend()
    ok(ctx, "band_gain 137_16.amc lfemur.rx 6 3")
    stale = ok(ctx, "edits b")["stale"]
    assert len(stale) == 1 and stale[0].startswith("averaged motion") and "137_16.amc has changed" in stale[0]
    ok(ctx, "undo")
    assert ok(ctx, "edits b")["stale"] == []


def test_a_path_drag_below_a_clean_up_layer_does_not_measure_its_slides(monkeypatch):
    """The footskate layer's slide table is measured when asked (``footskate_cleanup``'s answer,
    ``ev.footskate_slides``), not each time a drag below it re-runs the clean-up."""
    ctx = Context(MotionStore())
    ok(ctx, f"load {ASSETS / '07.asf'} {ASSETS / '07_01.amc'} as w")
    cps = ok(ctx, "root_path w")["control_points"]
    ok(ctx, "path_cleanup w off")
    r = ok(ctx, "footskate_cleanup w")
    assert r["slides"]["left_heel"]["after_mm"] <= 2.0 and r["layers_above"] == []
    calls, cleanups = [], []
    real, real_cleanup = ev.foot_slides, ev.footskate_cleanup
    monkeypatch.setattr(ev, "foot_slides", lambda *a, **k: calls.append(1) or real(*a, **k))
    monkeypatch.setattr(ev, "footskate_cleanup", lambda *a, **k: cleanups.append(1) or real_cleanup(*a, **k))
    for k in range(3):
        ok(ctx, f"move_control_point w 2 {cps[2][0] + 0.1 * (k + 1)} {cps[2][1]}")
        e = ctx.store.get("w")
        assert ev.evaluate(e).steps[e.layer_index("footskate")].info["root_offset_max_m"] >= 0
    assert len(cleanups) == 3  # the layer ran again after each drag step
    assert calls == []  # three clean-ups, no measurement
    t = ev.footskate_slides(e)
    assert len(calls) == 2 and t["left_heel"]["after_mm"] <= 2.0  # before and after, once
    assert ev.footskate_slides(e) is t and len(calls) == 2  # kept with the result
