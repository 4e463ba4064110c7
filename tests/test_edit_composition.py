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
