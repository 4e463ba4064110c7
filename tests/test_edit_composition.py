"""Edits of different features compose: no feature's edit is lost when another edits after it."""
from __future__ import annotations

import numpy as np
import pytest

from mocapviewer.console import Context, run_line
from mocapviewer.store import MotionStore

from conftest import ASSETS


@pytest.fixture
def ctx():
    c = Context(MotionStore())
    assert run_line(c, f"load {ASSETS / '07.asf'} {ASSETS / '07_01.amc'}")["ok"]
    return c


def run(ctx, line):
    r = run_line(ctx, line)
    assert r["ok"], r
    return r["result"]


def _ch(ctx, joint, dof):
    e = ctx.store.get("07_01.amc")
    return e.motion.channel(joint, dof), e.original.channel(joint, dof)


def _root_mid(ctx):
    e = ctx.store.get("07_01.amc")
    p = e.motion.global_positions(metres=True)
    return p[e.motion.n_frames // 2, 0, [0, 2]]


def test_signal_edit_after_path_edit_keeps_the_path(ctx):
    run(ctx, "root_path 07_01.amc")
    run(ctx, "move_control_point 07_01.amc 2 0.0 0.0")
    moved = _root_mid(ctx)
    run(ctx, "band_gain 07_01.amc lowerback.ry 6-8 3")
    np.testing.assert_allclose(_root_mid(ctx), moved, atol=0.02)  # the path edit is still there
    cur, orig = _ch(ctx, "lowerback", "ry")
    assert np.abs(cur - orig).max() > 0.5  # and so is the signal edit


def test_path_edit_after_signal_edit_keeps_the_signal(ctx):
    run(ctx, "root_path 07_01.amc")
    run(ctx, "move_control_point 07_01.amc 2 0.0 0.0")
    run(ctx, "band_gain 07_01.amc lowerback.ry 6-8 3")
    with_gain, _ = _ch(ctx, "lowerback", "ry")
    run(ctx, "move_control_point 07_01.amc 2 0.1 0.0")
    cur, orig = _ch(ctx, "lowerback", "ry")
    np.testing.assert_allclose(cur, with_gain, atol=1e-6)  # lowerback is not touched by path or clean-up
    assert abs(_root_mid(ctx)[0] - 0.1) < 0.3


def test_undo_steps_back_through_mixed_edits(ctx):
    snaps = [ctx.store.get("07_01.amc").motion.channels.copy()]
    for line in ("band_gain 07_01.amc lfemur.rx 3 1.5", "root_path 07_01.amc",
                 "move_control_point 07_01.amc 2 0.0 0.0", "fft_filter 07_01.amc ALL 0.05"):
        run(ctx, line)
        snaps.append(ctx.store.get("07_01.amc").motion.channels.copy())
    for k in range(len(snaps) - 1, 0, -1):
        run(ctx, "undo")
        np.testing.assert_array_equal(ctx.store.get("07_01.amc").motion.channels, snaps[k - 1])


def test_speed_mode_path_edit_carries_the_foot_plants_to_the_new_frames(ctx):
    from mocapviewer.analysis.footplants import detect_footplants
    run(ctx, "left_toe_strikes 07_01.amc 70 130")  # a user correction is carried along too
    cps = run(ctx, "root_path 07_01.amc speed")["control_points"]
    x, z = cps[2]
    run(ctx, f"move_control_point 07_01.amc 2 {x + 1.0} {z}")
    e = ctx.store.get("07_01.amc")
    n = e.motion.n_frames
    assert n > 316  # a longer path takes longer
    fp = run(ctx, "print_footplants 07_01.amc")
    assert fp["frames"] == n
    fresh = detect_footplants(e.motion)
    before = detect_footplants(e.original)
    # the carried intervals agree with a fresh detection on the re-timed motion (to a few frames:
    # the clean-up holds the feet still a little longer), unlike the stale ones
    for part in ("left_heel", "right_heel"):
        assert len(fp[part]) == len(fresh[part])
        carried = np.abs(np.array(fp[part]) - np.array(fresh[part])).max()
        stale = np.abs(np.array(before[part]) - np.array(fresh[part])).max()
        assert carried <= 10, (part, fp[part], fresh[part])
        assert stale >= carried + 5, (part, stale, carried)
    assert e.footplant_overrides["left_toe"] == [[70, 130]]  # kept in the source's frames
    (s, t), = e.effective_footplants()["left_toe"]  # shown on the re-timed frames
    assert 70 < s and 130 < t < n
    run(ctx, "reset_path 07_01.amc")
    assert ctx.store.get("07_01.amc").effective_footplants()["left_toe"] == [[70, 130]]


def test_path_edit_uses_plant_corrections_made_after_root_path(ctx):
    from mocapviewer.editing.footskate import foot_slides
    cps = run(ctx, "root_path 07_01.amc")["control_points"]
    run(ctx, "set_footplants 07_01.amc left_heel 55 125 194 245")
    x, z = cps[2]
    run(ctx, f"move_control_point 07_01.amc 2 {x + 0.5} {z}")
    e = ctx.store.get("07_01.amc")
    slides = foot_slides(e.motion, {"left_heel": [[55, 125], [194, 245]]})
    assert max(slides["left_heel"]) <= 0.002, slides


def test_transition_window_must_fit_and_not_be_too_short(ctx):
    assert run_line(ctx, f"load {ASSETS / '07.asf'} {ASSETS / '07_02.amc'}")["ok"]
    for line, words in (("transition 07_01.amc 07_02.amc 100 1000", "only 215 frames"),
                        ("transition 07_01.amc 07_02.amc 100 10", "too short"),
                        ("transition 07_01.amc 07_02.amc 300 40", "only 15 frames")):
        r = run_line(ctx, line)
        assert not r["ok"] and words in r["error"], r
    assert run_line(ctx, "transition 07_01.amc 07_02.amc 100 40")["ok"]


def test_signal_layer_stays_live_under_a_later_path_edit(ctx):
    """A band gain, then a path edit: the gain is still its own layer (signal_info shows it,
    bands print it), never baked into a base."""
    run(ctx, "band_gain 07_01.amc lowerback.ry 6-8 7.58")
    run(ctx, "root_path 07_01.amc")
    run(ctx, "move_control_point 07_01.amc 2 0.0 0.1")
    info = run(ctx, "signal_info 07_01.amc")
    assert info["layer"] == 0 and info["enabled"] and info["bands"]["lowerback.ry"][6:9] == [7.58] * 3
    rows = run(ctx, "bands 07_01.amc lowerback ry")["bands"]
    assert [r["gain"] for r in rows][6:9] == [7.58] * 3
    r = run_line(ctx, "move_control_point 07_01.amc 2 1e5 0")
    assert not r["ok"] and "1000 m" in r["error"]


def test_path_turn_weight_is_that_of_the_layers_input(ctx, monkeypatch):
    """The share of the path's turns the root follows is read from the motion the path layer
    reads: a walk follows its path; with a root-yaw wobble moved BELOW the path layer the
    motion faces every way along its path and is carried instead; read once per input."""
    from mocapviewer.editing import path as pathm
    from mocapviewer.store import evaluate as ev
    run(ctx, "root_path 07_01.amc")
    e = ctx.store.get("07_01.amc")
    view = ev.layer_view(e, "path")
    fitted, _ = ev.path_curves(view.input, view.edit.params)
    assert view.step.info["turn_weight"] == pytest.approx(pathm.turn_weight(e.original, fitted, "auto"))
    assert view.step.info["turn_weight"] == 1.0  # a walk follows its path
    run(ctx, "band_gain 07_01.amc root.ry 2-5 20")
    assert ev.layer_view(ctx.store.get("07_01.amc"), "path").step.info["turn_weight"] == 1.0  # above: no effect
    run(ctx, "edit_move 07_01.amc 1 0")  # the wobble below the path
    e = ctx.store.get("07_01.amc")
    view = ev.layer_view(e, "path")
    fitted, _ = ev.path_curves(view.input, view.edit.params)
    want = pathm.turn_weight(view.input, fitted, "auto")
    assert want < 0.5 and view.step.info["turn_weight"] == pytest.approx(want)
    calls = []
    real = pathm.turn_weight
    monkeypatch.setattr(pathm, "turn_weight", lambda *a: calls.append(a) or real(*a))
    for _ in range(3):  # the panel asks every frame
        assert ev.layer_view(ctx.store.get("07_01.amc"), "path").step.info["turn_weight"] == pytest.approx(want)
    assert not calls  # read once, then cached


def test_speed_mode_path_edit_then_signal_edit_then_path_edit(ctx):
    """A speed-mode path edit re-times the motion (316 -> more frames); a signal layer goes on
    top of it; the next path edit moves the point further, keeps the other control points
    where the user put them, and the signal layer re-evaluates on the new frames."""
    run(ctx, "root_path 07_01.amc speed")
    r = run(ctx, "move_control_point 07_01.amc 2 1.5 -0.5")
    assert r["frames"] != 316
    placed = np.array(r["control_points"])
    run(ctx, "band_gain 07_01.amc lowerback.ry 6-8 3")
    e = ctx.store.get("07_01.amc")
    with_gain = e.motion.channel("lowerback", "ry").copy()
    np.testing.assert_allclose(run(ctx, "path_control_points 07_01.amc"), placed, atol=1e-12)
    r = run(ctx, "move_control_point 07_01.amc 2 1.6 -0.5")
    e = ctx.store.get("07_01.amc")
    assert e.motion.n_frames == r["frames"]
    now = np.array(r["control_points"])
    np.testing.assert_allclose(np.delete(now, 2, axis=0), np.delete(placed, 2, axis=0), atol=1e-12)
    # lowerback is not touched by the path edit (the re-timing resamples it: compare ranges)
    cur = e.motion.channel("lowerback", "ry")
    assert abs(np.ptp(cur) - np.ptp(with_gain)) < 0.05 * np.ptp(with_gain)
    assert np.ptp(cur) > 1.25 * np.ptp(e.original.channel("lowerback", "ry"))  # the gain is there (1.4x)
