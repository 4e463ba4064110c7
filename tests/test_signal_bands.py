"""Multiresolution bands (Bruderlin-Williams), scopes, clamping and the signal commands."""
from __future__ import annotations

import functools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import mocapviewer as mv
from mocapviewer.console import Context, execute
from mocapviewer.console.registry import CommandError
from mocapviewer.editing import signal as sig
from mocapviewer.store import MotionStore

from conftest import ASSETS


@pytest.fixture(scope="module")
def walk():
    return mv.load(ASSETS / "07.asf", ASSETS / "07_01.amc")


@pytest.fixture()
def ctx(walk):
    c = Context(MotionStore())
    c.store.add_motion(walk, "walk")
    return c


# ------------------------------------------------------------------ the decomposition
def test_levels_from_frames():
    assert sig.n_levels(316) == 8 and sig.n_levels(256) == 8 and sig.n_levels(255) == 7
    assert sig.n_levels(1) == 0 and sig.n_levels(3000) == 11
    assert sig.n_bands(316) == 9  # the thesis' bands 6, 7, 8 exist for 07_01


def test_dilated_kernels_match_the_thesis():
    a, b, c = 3 / 8, 1 / 4, 1 / 16
    assert np.allclose(sig.dilated_kernel(1), [c, b, a, b, c])
    assert np.allclose(sig.dilated_kernel(2), [c, 0, b, 0, a, 0, b, 0, c])
    assert np.allclose(sig.dilated_kernel(3), [c, 0, 0, 0, b, 0, 0, 0, a, 0, 0, 0, b, 0, 0, 0, c])


@pytest.mark.parametrize("amc,asf", [("07_01.amc", "07.asf"), ("09_01.amc", "09.asf"), ("137_16.amc", "137.asf")])
def test_exact_reconstruction_on_real_motions(amc, asf):
    m = mv.load(ASSETS / asf, ASSETS / amc)
    b = sig.bands(m.channels)
    assert b.shape == (sig.n_bands(m.n_frames), m.n_frames, m.skeleton.n_channels)
    assert np.abs(b.sum(axis=0) - m.channels).max() < 1e-12 * max(1.0, np.abs(m.channels).max())
    assert np.abs(sig.reconstruct(b, np.ones(len(b))) - m.channels).max() < 1e-12 * max(1.0, np.abs(m.channels).max())


def test_fast_bands_equal_the_ndimage_convolution(walk):
    x = walk.channels[:, :20]
    assert np.abs(sig.bands(x) - sig.bands_reference(x)).max() < 1e-10


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 140), st.integers(0, 2**31 - 1))
def test_bands_any_length(F, seed):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(F, 3)) * 50
    b = sig.bands(x)
    assert np.abs(b.sum(0) - x).max() < 1e-12 * 50 * 8
    assert np.abs(b - sig.bands_reference(x)).max() < 1e-9


def test_constant_curve_lives_in_the_lowpass():
    b = sig.bands(np.full(200, 7.5))
    assert np.abs(b[:-1]).max() < 1e-12 and np.allclose(b[-1], 7.5)


def test_bands_separate_frequencies():
    F = 1024
    t = np.arange(F)
    fast = np.sin(2 * np.pi * t / 6)  # 6-frame period: the finest bands
    slow = np.sin(2 * np.pi * t / 200)  # 200 frames: high bands
    ef, es = sig.band_energies(sig.bands(fast)), sig.band_energies(sig.bands(slow))
    assert np.argmax(ef) <= 1
    assert np.argmax(es) >= 5
    assert ef[6:].sum() < 1e-3 * ef.sum() and es[:3].sum() < 1e-3 * es.sum()


# ------------------------------------------------------------------ scopes
def test_scopes(walk):
    sk = walk.skeleton
    assert sig.parse_scope(sk, "lowerback.ry") == [sk.channel_index("lowerback", "ry")]
    assert len(sig.parse_scope(sk, "lowerback")) == 3
    assert len(sig.parse_scope(sk, "ALL")) == sk.n_channels
    leg = sig.parse_scope(sk, "LEFT_LEG")
    assert {sk.channel_names[c][0] for c in leg} == {"lfemur", "ltibia", "lfoot", "ltoes"}  # lhipjoint: no dofs
    assert sig.parse_scope(sk, "left_leg") == leg
    assert len(sig.parse_scope(sk, "head")) == 3  # the joint
    assert {sk.channel_names[c][0] for c in sig.parse_scope(sk, "HEAD")} == {"lowerneck", "upperneck", "head"}
    for bad in ("nosuch", "lowerback.tx", "nosuch.rx", ""):
        with pytest.raises(sig.ScopeError):
            sig.parse_scope(sk, bad)


# ------------------------------------------------------------------ commands
def test_thesis_example_band_gain(ctx, walk):
    """Gain 7.58 on bands 6-8 of lowerback ry changes exactly that curve, by 6.58 x those bands."""
    r = execute(ctx, "band_gain walk lowerback.ry 6-8 7.58")
    e = ctx.store.get("walk")
    c = walk.skeleton.channel_index("lowerback", "ry")
    new, old = e.motion.channels, walk.channels
    others = np.ones(walk.skeleton.n_channels, bool)
    others[c] = False
    assert np.array_equal(new[:, others], old[:, others])
    x = old[:, c]
    tr = np.polyval(np.polyfit(np.arange(len(x)), x, 1), np.arange(len(x)))
    b = sig.bands(x - (tr - tr.mean()))
    expect = x + 6.58 * b[6:].sum(0)
    assert np.abs(new[:, c] - np.clip(expect, -30, 30)).max() < 1e-9
    assert np.ptp(new[:, c]) > 1.5 * np.ptp(x)
    assert e.edits[e.layer_index("signal")].params.gains_of("lowerback.ry", 9)[6:] == [7.58] * 3
    assert r.data["channels"] == ["lowerback.ry"]


def test_edits_compose_undo_and_reset(ctx, walk):
    execute(ctx, "band_gain walk lowerback.ry 6-8 7.58")
    m1 = ctx.store.get("walk").motion.channels.copy()
    execute(ctx, "fft_filter walk LEFT_LEG 0.1")
    m2 = ctx.store.get("walk").motion.channels.copy()
    c_back = walk.skeleton.channel_index("lowerback", "ry")
    c_fem = walk.skeleton.channel_index("lfemur", "rx")
    assert np.array_equal(m2[:, c_back], m1[:, c_back])  # the band edit survives the FFT edit
    assert not np.allclose(m2[:, c_fem], walk.channels[:, c_fem])
    execute(ctx, "fft_gain walk lfemur.rx 1.25")
    execute(ctx, "undo")
    assert np.array_equal(ctx.store.get("walk").motion.channels, m2)
    execute(ctx, "undo")
    assert np.array_equal(ctx.store.get("walk").motion.channels, m1)
    execute(ctx, "redo")
    execute(ctx, "reset_signal walk lowerback")
    m3 = ctx.store.get("walk").motion.channels
    assert np.array_equal(m3[:, c_back], walk.channels[:, c_back])
    assert np.array_equal(m3[:, c_fem], m2[:, c_fem])
    execute(ctx, "reset_signal walk")
    e = ctx.store.get("walk")
    assert e.motion is e.original and e.layer_index("signal") is None and not e.edits


def test_unit_gains_are_the_original(ctx):
    execute(ctx, "band_gain walk ALL all 1")
    execute(ctx, "fft_gain walk ALL 1")
    e = ctx.store.get("walk")
    assert e.motion is e.original and not e.edits  # identity values leave no layer
    execute(ctx, "band_gain walk ALL 3 1.0000001")  # nearly identity: tiny but real change
    e = ctx.store.get("walk")
    assert 0 < np.abs(e.motion.channels - e.original.channels).max() < 1e-5


def test_clamping_and_switch(ctx, walk):
    c = walk.skeleton.channel_index("ltibia", "rx")
    r = execute(ctx, "band_gain walk ltibia 0-8 3")
    knee = ctx.store.get("walk").motion.channels[:, c]
    assert knee.min() >= -10 - 1e-9 and knee.max() <= 170 + 1e-9
    assert "ltibia.rx" in r.data["clamped"] and r.data["clamped"]["ltibia.rx"]
    ivs = execute(ctx, "signal_info walk").data["clamped"]["ltibia.rx"]
    at = np.concatenate([np.arange(s, e + 1) for s, e in ivs])
    assert np.all((np.isclose(knee[at], -10)) | np.isclose(knee[at], 170))
    execute(ctx, "clamp_limits off")
    knee_free = ctx.store.get("walk").motion.channels[:, c]
    assert knee_free.max() > 170 or knee_free.min() < -10
    assert execute(ctx, "signal_info walk").data["clamped"] == {}
    execute(ctx, "undo")  # clamping back on: the layer's own switch comes back with it
    assert ctx.store.settings["clamp_limits"] is True
    assert np.array_equal(ctx.store.get("walk").motion.channels[:, c], knee)


def test_clamping_keeps_captured_range(walk):
    """07_01's lowerneck rx lies wholly below its -20 limit: an edit within the captured
    range must not be clamped."""
    c = walk.skeleton.channel_index("lowerneck", "rx")
    assert walk.channels[:, c].max() < -20
    st_ = sig.empty_state()
    st_["fft"]["lowerneck.rx"] = {"ratio": 0.05, "gain": 1.0}
    m, clamped = sig.apply_signal(walk, st_)
    assert "lowerneck.rx" not in clamped


def test_root_angle_wraps_are_unwrapped(walk):
    """A root angle that jumps by 360 degrees in the file edits like the continuous curve and
    keeps the file's branch."""
    ch = walk.channels.copy()
    c = walk.skeleton.channel_index("root", "ry")
    smooth = ch[:, c] + np.linspace(0, 700, len(ch))  # a turning walk, past +-180
    wrapped = (smooth + 180) % 360 - 180
    ch[:, c] = wrapped
    mw = walk.with_channels(ch)
    ch2 = ch.copy()
    ch2[:, c] = smooth
    ms = walk.with_channels(ch2)
    st_ = sig.empty_state()
    st_["bands"]["root.ry"] = [2.0] * sig.n_bands(len(ch))
    a, _ = sig.apply_signal(mw, st_)
    b, _ = sig.apply_signal(ms, st_)
    da = a.channels[:, c] - wrapped
    db = b.channels[:, c] - smooth
    assert np.abs(da - db).max() < 1e-9  # the same edit, no spike at the wraps
    assert np.abs(np.diff(db)).max() < 5


def test_bands_command(ctx):
    r = execute(ctx, "bands walk lowerback ry")
    rows = r.data["bands"]
    assert len(rows) == 9 and rows[-1]["kind"] == "G8"
    assert abs(sum(x["share"] for x in rows) - 1) < 1e-9
    assert max(rows, key=lambda x: x["energy"])["band"] == 5  # the gait cycle (~130 frames)
    execute(ctx, "band_gain walk lowerback.ry 6 2")
    assert execute(ctx, "bands walk lowerback ry").data["bands"][6]["gain"] == 2


@pytest.mark.parametrize("line", [
    "band_gain walk lowerback.ry 9 2", "band_gain walk lowerback.ry x 2", "band_gain walk nosuch 1 2",
    "fft_filter walk ALL 1.5", "fft_gain walk ALL nan", "bands walk lowerback tx", "reset_signal walk a b",
    "band_gain nosuch ALL 1 2", "clamp_limits maybe"])
def test_bad_input_is_one_clear_error(ctx, line):
    with pytest.raises(CommandError) as exc:
        execute(ctx, line)
    assert "usage:" in str(exc.value)
    e = ctx.store.get("walk")
    assert e.motion is e.original and not ctx.store.can_undo()


def test_signal_edits_build_on_an_earlier_edit(ctx, walk):
    """A motion already edited by another layer (a path edit) keeps that edit under signal
    edits, and a full reset returns to it, not to the file."""
    cps = execute(ctx, "root_path walk").data["control_points"]
    x, z = cps[2]
    execute(ctx, f"move_control_point walk 2 {x + 0.4} {z}")
    other = ctx.store.get("walk").motion
    c = walk.skeleton.channel_index("root", "tx")
    execute(ctx, "band_gain walk lowerback.ry 6-8 7.58")
    m = ctx.store.get("walk").motion
    assert np.array_equal(m.channels[:, c], other.channels[:, c])
    assert not np.array_equal(m.channels, other.channels)
    execute(ctx, "reset_signal walk")
    assert ctx.store.get("walk").motion is other
    for _ in range(4):
        execute(ctx, "undo")
    assert ctx.store.get("walk").motion is ctx.store.get("walk").source


def test_fps_change_survives_signal_edits(ctx):
    execute(ctx, "band_gain walk lowerback.ry 6 2")
    execute(ctx, "set_fps walk 60")
    execute(ctx, "band_gain walk lowerback.ry 7 2")
    assert ctx.store.get("walk").motion.fps == 60
    execute(ctx, "reset_signal walk")
    assert ctx.store.get("walk").motion.fps == 60


@functools.lru_cache(maxsize=1)
def _walk():
    return mv.load(ASSETS / "07.asf", ASSETS / "07_01.amc")


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 30), st.lists(st.floats(0, 5), min_size=9, max_size=9), st.booleans())
def test_random_band_edits_respect_limits_and_leave_others(joint_i, gains, clamp):
    m = _walk()
    sk = m.skeleton
    j = sk.joints[joint_i]
    if not j.dofs:
        return
    state = sig.empty_state()
    for d in j.dofs:
        state["bands"][f"{j.name}.{d}"] = list(gains)
    out, clamped = sig.apply_signal(m, state, clamp=clamp)
    cols = sig.parse_scope(sk, j.name)
    others = np.setdiff1d(np.arange(sk.n_channels), cols)
    assert np.array_equal(out.channels[:, others], m.channels[:, others])
    lim = sk.limits_array()[cols]
    lo = np.minimum(lim[:, 0], m.channels[:, cols].min(0))
    hi = np.maximum(lim[:, 1], m.channels[:, cols].max(0))
    if clamp:
        assert np.all(out.channels[:, cols] >= lo - 1e-9) and np.all(out.channels[:, cols] <= hi + 1e-9)
    else:
        assert clamped == {}


def test_band_gains_on_translations_do_not_depend_on_the_origin():
    """A gain scales how the root moves, never where the room's origin happens to be."""
    import mocapviewer as mv
    from mocapviewer.editing import signal as sg
    from conftest import ASSETS
    m = mv.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    ch = m.channels.copy()
    ch[:, 0] += 100.0  # the same walk, captured 100 units further along x
    ch[:, 1] += 40.0
    moved = m.with_channels(ch)
    nb = sg.n_bands(m.n_frames)
    state = {"fft": {}, "bands": {"root.tx": [2.0] * nb, "root.ty": [2.0] * nb}}
    a, _ = sg.apply_signal(m, state, clamp=False)
    b, _ = sg.apply_signal(moved, state, clamp=False)
    np.testing.assert_allclose(b.channels[:, 0] - a.channels[:, 0], 100.0, atol=1e-9)
    np.testing.assert_allclose(b.channels[:, 1] - a.channels[:, 1], 40.0, atol=1e-9)
    assert abs(a.channels[:, 1].mean() - m.channels[:, 1].mean()) < 1e-9  # the root stays at its height
    assert np.ptp(a.channels[:, 1]) > 1.5 * np.ptp(m.channels[:, 1] - np.polyval(np.polyfit(np.arange(m.n_frames), m.channels[:, 1], 1), np.arange(m.n_frames)))


@pytest.mark.parametrize("hz", [0.3, 0.7, 1.2, 2.5, 5.0, 11.0, 30.0])
def test_band_frequencies_say_where_a_sine_goes(hz):
    """The Hz the Signal panel gives each band (``band_frequencies``, from the pyramid's
    response) hold the frequency of a sine whose energy that band takes most of, measured by
    decomposing the sine itself (the middle of a long curve, away from the reflected ends)."""
    fps, F = 120.0, 4096
    t = np.arange(F) / fps
    b = sig.bands(np.sin(2 * np.pi * hz * t))
    n = b.shape[0] - 1
    mid = slice(F // 4, 3 * F // 4)
    energy = (b[:n, mid] ** 2).sum(axis=1)
    k = int(np.argmax(energy))
    lo, hi = sig.band_frequencies(n, fps)[k]
    assert lo <= hz <= hi, (hz, k, lo, hi)
    assert sig.band_frequencies(n, fps)[n][0] == 0.0
