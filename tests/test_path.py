"""Path editing (issue 7): fit, identity, rebuild on the new path, modes, commands."""
from __future__ import annotations

import numpy as np
import pytest

import mocapviewer
from mocapviewer.console import cmd_core, cmd_footplants, cmd_path  # noqa: F401 (register commands)
from mocapviewer.console.registry import Context, run_argv, run_line
from mocapviewer.core.rotations import yaw_matrices
from mocapviewer.editing import path as P
from mocapviewer.store import MotionStore

from conftest import ASSETS, DATA

CASES = {
    "07_01": (ASSETS / "07.asf", ASSETS / "07_01.amc"),
    "35_01": (DATA / "35.asf", DATA / "35_01.amc"),
    "16_11": (DATA / "16.asf", DATA / "16_11.amc"),
}
_CACHE = {}


def load(name):
    if name not in _CACHE:
        _CACHE[name] = mocapviewer.load(*map(str, CASES[name]))
    return _CACHE[name]


def sideways(curve, index, metres, mpu):
    """The curve with control point ``index`` moved ``metres`` to the path's left."""
    d = curve(curve.control_frames()[index:index + 1], 1)[0]
    n = np.array([d[1], -d[0]]) / np.linalg.norm(d)
    return curve.moved(index, curve.ctrl[index] + n * metres / mpu)


def refit_gap(edit, new):
    """Largest distance between the edited path and the path refitted (same knots, same
    parameter: the new path's parameter of each frame) to the edited root."""
    from scipy.interpolate import make_lsq_spline
    sp = make_lsq_spline(edit.path_u, P.root_xz(edit.motion), new.knots, 3)
    u = np.linspace(0, new.u_max, 800)
    return float(np.linalg.norm(sp(u) - new(u), axis=1).max())


def path_gap(a, b, n=600):
    """Largest distance from a point of curve a to curve b (shapes, any parametrisation)."""
    pa = a(np.linspace(0, a.u_max, n))
    pb = b(np.linspace(0, b.u_max, 4 * n))
    return float(np.min(np.linalg.norm(pa[:, None] - pb[None], axis=-1), axis=1).max())


@pytest.mark.parametrize("name", list(CASES))
def test_fit_is_smooth_and_close(name):
    m = load(name)
    c = P.fit_path(m)
    assert c.n_ctrl == P.n_control_points(m.n_frames, m.fps)
    res = np.linalg.norm(c(np.arange(m.n_frames)) - P.root_xz(m), axis=1) * m.skeleton.metres_per_unit
    assert res.max() < 0.10  # the sway of the steps stays in the residual, a few cm
    denser = P.fit_path(m, per_second=4.0)
    assert denser.n_ctrl > c.n_ctrl
    res2 = np.linalg.norm(denser(np.arange(m.n_frames)) - P.root_xz(m), axis=1)
    assert res2.mean() < res.mean() / m.skeleton.metres_per_unit


@pytest.mark.parametrize("mode", P.MODES)
@pytest.mark.parametrize("name", list(CASES))
def test_unchanged_path_is_identity(name, mode):
    m = load(name)
    c = P.fit_path(m)
    e = P.edit_path(m, c, c, mode)
    assert e.motion.n_frames == m.n_frames
    assert np.abs(e.motion.channels - m.channels).max() < 1e-6


@pytest.mark.parametrize("metres", [0.5, 1.0])
@pytest.mark.parametrize("name", list(CASES))
def test_edit_follows_new_path(name, metres):
    m = load(name)
    mpu = m.skeleton.metres_per_unit
    c = P.fit_path(m)
    new = sideways(c, c.n_ctrl // 2, metres, mpu)
    e = P.edit_path(m, c, new)
    # residual offset and yaw in the path frame are what they were
    f0 = P.decompose(m, c)
    f1 = P.decompose(e.motion, new, e.path_u)
    assert np.abs(f1.offset - f0.offset).max() * mpu < 1e-3
    assert np.abs(f1.yaw - f0.yaw).max() < np.radians(1.0)  # eps regularisation of the heading
    # the path refitted to the edited root is the edited path (within 2 cm)
    assert refit_gap(e, new) * mpu < 0.02
    # the middle of the path really moved
    mid = m.n_frames // 2
    assert np.linalg.norm(P.root_xz(e.motion)[mid] - P.root_xz(m)[mid]) * mpu > 0.25 * metres


def test_root_turns_about_vertical_only():
    m = load("16_11")
    c = P.fit_path(m)
    e = P.edit_path(m, c, sideways(c, 3, 1.0, m.skeleton.metres_per_unit))
    G0 = m.global_rotations()[:, 0]
    G1 = e.motion.global_rotations()[:, 0]
    expect = np.matmul(yaw_matrices(e.dtheta), G0)
    assert np.abs(G1 - expect).max() < 1e-9
    # the tilt of the root (its local y against the world's) is unchanged
    assert np.abs(G1[:, 1, 1] - G0[:, 1, 1]).max() < 1e-9
    assert np.abs(e.dtheta).max() > np.radians(5)
    # joints below the root keep their angles
    assert np.array_equal(e.motion.channels[:, 6:], m.channels[:, 6:])


def test_speed_mode_keeps_speed():
    m = load("07_01")
    mpu = m.skeleton.metres_per_unit
    c = P.fit_path(m)
    new = sideways(c, 2, 1.0, mpu)
    dur = P.edit_path(m, c, new, "duration")
    spd = P.edit_path(m, c, new, "speed")
    assert dur.motion.n_frames == m.n_frames
    ratio = spd.length1 / spd.length0
    assert ratio > 1.02
    assert abs(spd.motion.n_frames - 1 - (m.n_frames - 1) * ratio) <= 1
    v0 = c(np.arange(m.n_frames), 1)
    speed0 = np.linalg.norm(v0, axis=1).mean()
    speed_spd = np.linalg.norm(np.diff(new(spd.path_u), axis=0), axis=1).mean()
    speed_dur = np.linalg.norm(np.diff(new(dur.path_u), axis=0), axis=1).mean()
    assert abs(speed_spd / speed0 - 1) < 0.01
    assert speed_dur / speed0 > ratio - 0.01
    # plants are mapped onto the resampled frames
    plants = {"left_heel": [[63, 117]]}
    mapped = spd.map_footplants(plants)["left_heel"][0]
    assert mapped[0] > 63 and mapped[1] > 117


def test_non_walking_motion_is_carried_along():
    m = mocapviewer.load(str(ASSETS / "137.asf"), str(ASSETS / "137_16.amc"))
    m = m.with_channels(m.channels[:600])
    mpu = m.skeleton.metres_per_unit
    c = P.fit_path(m)
    assert np.abs(P.edit_path(m, c, c).motion.channels - m.channels).max() < 1e-6
    shift = np.array([0.7, -0.4]) / mpu
    moved = c.with_ctrl(c.ctrl + shift)  # translate the whole path
    e = P.edit_path(m, c, moved)
    d = P.root_xz(e.motion) - P.root_xz(m)
    assert np.abs(d - shift).max() * mpu < 0.01
    assert np.all(np.isfinite(e.motion.channels))


def _with_root_yaw(m, yaw_deg):
    """``m`` with its root turned about the vertical by ``yaw_deg`` (per frame) in place."""
    from mocapviewer.core.kinematics import channels_from_local_rotations, local_rotations
    L = local_rotations(m.skeleton, m.channels)[:, :1]
    L = np.matmul(yaw_matrices(np.radians(yaw_deg))[:, None], L)
    return m.with_channels(channels_from_local_rotations(m.skeleton, L, np.array(m.channels), joints=[0]))


def test_turn_follows_walks_and_carries_a_motion_that_faces_elsewhere():
    """A bent path turns a walk with it (also walked backwards: the facing keeps a constant
    angle to the path), but a motion whose facing ignores its path (here the walk with its
    root swinging +-150 degrees, as a dancer turning about while wandering) is only carried:
    before, the heading change followed the path's tangent whatever the facing, and a bent
    dance (05_10) spun round by 460 degrees."""
    m = load("07_01")
    mpu = m.skeleton.metres_per_unit
    F = m.n_frames
    c = P.fit_path(m)
    new = sideways(c, 2, 1.0, mpu)
    assert P.heading_coherence(m, c) > 0.95
    e = P.edit_path(m, c, new)
    assert e.info["turn_weight"] == 1.0 and np.degrees(np.abs(e.dtheta).max()) > 15
    back = _with_root_yaw(m, np.full(F, 180.0))
    assert P.heading_coherence(back, c) > 0.95
    eb = P.edit_path(back, c, new)
    assert np.abs(eb.dtheta - e.dtheta).max() < 1e-9
    spin = _with_root_yaw(m, 150.0 * np.sin(np.linspace(0, 6 * np.pi, F)))
    assert P.heading_coherence(spin, c) < 0.5
    es = P.edit_path(spin, c, new)
    assert es.info["turn_weight"] == 0.0 and np.abs(es.dtheta).max() == 0.0
    # carried: the root moves with the path, its facing is untouched
    assert np.allclose(P.root_heading(es.motion), P.root_heading(spin), atol=1e-9)
    intent = new(es.path_u) + (P.root_xz(spin) - c(np.arange(F)))
    assert np.abs(P.root_xz(es.motion) - intent).max() * mpu < 1e-9
    # forced either way
    assert P.edit_path(spin, c, new, turn="follow").info["turn_weight"] == 1.0
    assert np.abs(P.edit_path(m, c, new, turn="carry").dtheta).max() == 0.0
    with pytest.raises(P.PathError):
        P.edit_path(m, c, new, turn="spin")


def test_bent_dance_is_carried_without_spinning():
    from conftest import shared_file
    asf, amc = shared_file("cmu/05/05.asf"), shared_file("cmu/05/05_10.amc")
    m = mocapviewer.load(str(asf), str(amc))
    c = P.fit_path(m)
    e = P.edit_path(m, c, sideways(c, c.n_ctrl // 2, 1.0, m.skeleton.metres_per_unit))
    turn = P.root_heading(e.motion) - P.root_heading(m)
    assert np.degrees(np.abs(turn).max()) < 1.0  # was up to 467 degrees
    assert np.degrees(np.abs(P.edit_path(m, c, sideways(c, c.n_ctrl // 2, 1.0, m.skeleton.metres_per_unit),
                                         turn="follow").dtheta).max()) > 90


def test_insert_and_remove_control_points():
    m = load("35_01")
    c = P.fit_path(m)
    u = np.linspace(0, m.n_frames - 1, 50)
    ins = c.inserted(100.5)
    assert ins.n_ctrl == c.n_ctrl + 1
    assert np.abs(ins(u) - c(u)).max() < 1e-9
    rem = ins.removed(2)
    assert rem.n_ctrl == c.n_ctrl
    with pytest.raises(P.PathError):
        c.moved(99, [0, 0])
    with pytest.raises(P.PathError):
        P.edit_path(m, c, ins)


def test_commands_undo_units_and_errors():
    ctx = Context(MotionStore())
    ok = lambda line: run_line(ctx, line)  # noqa: E731
    assert ok(f"load {ASSETS / '07.asf'} {ASSETS / '07_01.amc'}")["ok"]
    e = ctx.store.get("07_01.amc")
    original = e.motion
    assert not ok("path_control_points 07_01.amc")["ok"]  # no path yet
    r = ok("root_path 07_01.amc")
    assert r["ok"] and r["result"]["count"] == 5
    cps = ok("path_control_points 07_01.amc")["result"]
    root = P.root_xz(original) * original.skeleton.metres_per_unit
    assert np.linalg.norm(np.array(cps[0]) - root[0]) < 0.1  # metres, near the start
    x, z = cps[2]
    r = ok(f"move_control_point 07_01.amc 2 {x + 1.0} {z}")
    assert r["ok"], r
    assert ctx.store.get("07_01.amc").motion is not original
    assert ok("path_control_points 07_01.amc")["result"][2] == pytest.approx([x + 1.0, z])
    assert "slides" not in r["result"]["footskate"]  # a drag step does not measure them
    assert r["result"]["footskate"]["root_offset_max_m"] > 0.0
    sl = ok("path_slides 07_01.amc")
    assert sl["ok"] and sl["result"]["slides"]["left_heel"]["after_mm"] <= 2.0
    assert sl["result"]["slides"]["left_heel"]["before_mm"] > 10.0  # the bend slid the feet; the clean-up holds them
    assert sl["result"]["root_offset_max_m"] == r["result"]["footskate"]["root_offset_max_m"]
    assert ok("undo")["ok"]
    assert ctx.store.get("07_01.amc").motion is original or \
        np.array_equal(ctx.store.get("07_01.amc").motion.channels, original.channels)
    assert ok("path_control_points 07_01.amc")["result"][2] == pytest.approx([x, z])
    assert ok("auto_footskate")["result"] == {"auto_footskate": True}
    assert ok("auto_footskate off")["ok"] and ctx.store.settings["auto_footskate"] is False
    assert not ok("auto_footskate maybe")["ok"]
    assert "footskate" in ok(f"move_control_point 07_01.amc 2 {x + 0.5} {z}")["result"]  # the layer's own switch
    assert ok("path_cleanup 07_01.amc")["text"].endswith("clean-up after the path edit on")  # said, as its siblings
    assert ok("path_cleanup 07_01.amc off")["ok"]
    assert ok("path_cleanup 07_01.amc")["text"].endswith("clean-up after the path edit off")
    assert not ok("path_cleanup 07_01.amc maybe")["ok"]
    assert "footskate" not in ok(f"move_control_point 07_01.amc 2 {x + 0.6} {z}")["result"]
    assert ok("root_path 07_01.amc")["ok"]  # a new fit keeps the layer's switch
    assert "footskate" not in ok(f"move_control_point 07_01.amc 2 {x + 0.6} {z}")["result"]
    assert ok("reset_path 07_01.amc")["ok"] and not ctx.store.get("07_01.amc").edits
    assert ok("root_path 07_01.amc")["ok"]  # a new layer: auto_footskate (off) decides
    assert ctx.store.get("07_01.amc").edits[0].params.cleanup is False
    assert ok("reset_path 07_01.amc")["ok"]
    assert ctx.store.get("07_01.amc").motion is original
    d = ok("display_root_path 07_01.amc")
    assert d["ok"] and d["result"]["show_path"] is True
    assert ok("display_root_path 07_01.amc")["result"]["show_path"] is False
    for bad in ("move_control_point 07_01.amc 9 0 0", "move_control_point 07_01.amc x 0 0",
                "move_control_point nope.amc 1 0 0", "root_path 07_01.amc -3", "remove_control_point 07_01.amc 99",
                "footskate_cleanup 07_01.amc 0.9"):
        r = ok(bad)
        assert not r["ok"] and "usage" in r["error"], bad
    assert ok("add_control_point 07_01.amc 150")["result"]["count"] == 6
    assert ok("remove_control_point 07_01.amc 1")["result"]["count"] == 5
    r = ok("footskate_cleanup 07_01.amc")
    assert r["ok"] and "slides" in r["result"]


def test_adding_a_control_point_to_a_moved_path_changes_no_frame():
    """Knot insertion keeps the path's shape, the fitted one's too: after a point was moved, a
    point added leaves every channel as it was (the fit made again on the new knots turned the
    root by 3.9 degrees), survives a project's round trip, and removing it refits as before."""
    from mocapviewer.store import edits as E
    ctx = Context(MotionStore())
    asf, amc = map(str, CASES["07_01"])
    assert run_argv(ctx, ["load", asf, amc])["ok"]
    assert run_argv(ctx, ["root_path", "07_01.amc"])["ok"]
    assert run_argv(ctx, ["move_control_point", "07_01.amc", "3", "0.0", "1.2"])["ok"]
    before = ctx.store.get("07_01.amc").motion.channels
    assert run_argv(ctx, ["add_control_point", "07_01.amc", "150"])["result"]["count"] == 6
    e = ctx.store.get("07_01.amc")
    assert np.abs(e.motion.channels - before).max() < 1e-9
    layer = e.edits[e.layer_index("path")]
    assert len(layer.params.inserted) == 1
    again = E.from_json(E.to_json(layer))
    assert again == layer
    assert "inserted" not in E.to_json(E.Edit("path", E.PathParams(knots=layer.params.knots, delta=layer.params.delta)))["params"]
    near = int(np.argmin(np.abs(cmd_path.curves(e)[1].control_frames() - 150)))  # (the point added)
    assert run_argv(ctx, ["remove_control_point", "07_01.amc", str(near)])["result"]["count"] == 5
    assert ctx.store.get("07_01.amc").edits[0].params.inserted == ()  # (the knot removed was the one added)
    bad = dict(E.to_json(layer), params=dict(E.to_json(layer)["params"], inserted=[0.123]))
    with pytest.raises(E.EditError, match="inserted"):
        E.from_json(bad)


def test_what_is_kept_from_a_path_s_fit_is_kept_per_fit(monkeypatch):
    """Two path layers with the same knots, one of them added after the fit (``inserted``), fit
    different paths: the turn weight read from the fit is kept for each (it was kept by the
    knots alone, and a project reopened as another motion)."""
    from mocapviewer.store import evaluate as ev
    from mocapviewer.store.edits import PathParams
    monkeypatch.setattr(P, "turn_weight", lambda motion, curve, turn: float(np.asarray(curve.ctrl).sum()))
    m = load("07_01")
    fitted = P.fit_path(m)
    knots = tuple(float(k) / (m.n_frames - 1) for k in fitted.inserted(150.0).knots)
    plain = PathParams(knots=knots, delta=((0.0, 0.0),) * (len(knots) - 4))
    added = PathParams(knots=knots, delta=plain.delta, inserted=(150.0 / (m.n_frames - 1),))
    weights = []
    for p in (plain, added):
        curve0 = ev.path_curves(m, p)[0]
        weights.append((ev._turn_weight(m, p, curve0), float(np.asarray(curve0.ctrl).sum())))
    assert weights[0][0] == weights[0][1] and weights[1][0] == weights[1][1] and weights[0][1] != weights[1][1]


def test_a_drag_keeps_one_edited_curve_beside_its_input():
    """The edited curve kept for the overlays is one a fit: a 50-step drag leaves one beside
    the layer's input (every step's was kept for as long as the input lived)."""
    from mocapviewer.core import cache
    ctx = Context(MotionStore())
    asf, amc = map(str, CASES["07_01"])
    assert run_argv(ctx, ["load", asf, amc])["ok"]
    cps = run_argv(ctx, ["root_path", "07_01.amc"])["result"]["control_points"]
    for k in range(50):
        assert run_argv(ctx, ["move_control_point", "07_01.amc", "1", str(cps[1][0] + 0.01 * k), str(cps[1][1])])["ok"]
    e = ctx.store.get("07_01.amc")
    kept = [k for k in cache._MEMO.get(e.source, {}) if isinstance(k, tuple) and k[0] == "path_edited"]
    assert len(kept) == 1, kept


def test_the_path_curves_of_a_layer_are_the_same_objects_each_time():
    """The viewer's path overlays are cached by the curve object: the edited curve of an
    unchanged layer is the same object at every frame (it was made anew, and every frame
    rebuilt each shown path's lines and GPU buffers)."""
    from mocapviewer.store import evaluate as ev
    ctx = Context(MotionStore())
    asf, amc = map(str, CASES["07_01"])
    assert run_argv(ctx, ["load", asf, amc])["ok"]
    cps = run_argv(ctx, ["root_path", "07_01.amc"])["result"]["control_points"]
    assert run_argv(ctx, ["move_control_point", "07_01.amc", "1", str(cps[1][0] + 0.3), str(cps[1][1])])["ok"]
    e = ctx.store.get("07_01.amc")
    i = e.layer_index("path")
    a, b = (ev.path_curves(ev.input_of(e, i), e.edits[i].params) for _ in range(2))
    assert a[0] is b[0] and a[1] is b[1]


def test_resample_motion_interpolates_rotations():
    from mocapviewer.core.kinematics import local_rotations
    m = load("35_01")
    same = P.resample_motion(m, np.arange(m.n_frames, dtype=float))
    assert np.abs(same.channels - m.channels).max() < 1e-9
    half = P.resample_motion(m, np.arange(m.n_frames - 1) + 0.5)
    L = local_rotations(m.skeleton, m.channels)
    H = local_rotations(m.skeleton, half.channels)

    def ang(A, B):
        c = (np.trace(np.einsum("fjik,fjil->fjkl", A, B), axis1=2, axis2=3) - 1) / 2
        return np.degrees(np.arccos(np.clip(c, -1, 1)))
    # joints with 1 or 3 rotation dofs can hold the midpoint exactly (2-dof ones get projected)
    ok = [j for j, jt in enumerate(m.skeleton.joints)
          if sum(d in ("rx", "ry", "rz") for d in jt.dofs) in (1, 3)]
    a, b = ang(L[:-1], H)[:, ok], ang(H, L[1:])[:, ok]
    assert np.abs(a - b).max() < 1e-3  # the midpoint of the two neighbouring rotations
    assert np.abs(a + b - ang(L[:-1], L[1:])[:, ok]).max() < 1e-3
    # translations are interpolated linearly
    tx = m.skeleton.channel_index("root", "tx")
    assert np.allclose(half.channels[:, tx], 0.5 * (m.channels[:-1, tx] + m.channels[1:, tx]))


def test_root_path_turn_option_through_the_console():
    ctx = Context(MotionStore())
    asf, amc = map(str, CASES["07_01"])
    assert run_line(ctx, f'load "{asf}" "{amc}" as w')["ok"]
    r = run_line(ctx, "root_path w 1.5 duration carry")
    assert r["ok"], r
    assert r["result"]["turn"] == "carry" and r["result"]["turn_weight"] == 0.0
    assert "without turning" in r["text"]
    x, z = r["result"]["control_points"][2]
    assert run_line(ctx, "auto_footskate off")["ok"]
    r = run_line(ctx, f"move_control_point w 2 {x + 1.0!r} {z!r}")
    assert r["ok"], r
    e = ctx.store.get("w")
    assert np.allclose(P.root_heading(e.motion), P.root_heading(e.original), atol=1e-9)
    r = run_line(ctx, "root_path w")  # auto: a walk follows
    assert r["ok"] and r["result"]["turn"] == "auto" and r["result"]["turn_weight"] == 1.0
    bad = run_line(ctx, "root_path w spin")
    assert not bad["ok"] and "'spin'" in bad["error"] and "[auto|follow|carry]" in bad["error"]


def test_plants_the_clean_up_lets_go_are_reported():
    """The NaturalMotion walk walks out, stops, turns round and walks back: bent at control 7,
    the path edit spins the feet planted at the turn-round (docs/path.md, "Known limits") and
    the clean-up lets two toe plants go.  Their slides stay in the table; the drag step's echo,
    path_slides and its answer say which plants were let go and why, so the table's 15 cm
    "after" does not read as a clean-up gone wrong.  A bend that lets nothing go says nothing."""
    from mocapviewer.store import evaluate as ev
    ctx = Context(MotionStore())
    assert run_line(ctx, f"load {DATA / 'endorphin' / 'skeleton.asf'} {DATA / 'endorphin' / 'walking.amc'}")["ok"]
    assert run_line(ctx, "root_path walking.amc 1.5 duration auto")["ok"]
    moved = run_line(ctx, "move_control_point walking.amc 7 0.6347 1.0518")
    assert moved["ok"] and "2 plants let go, not held" in moved["text"], moved
    r = run_line(ctx, "path_slides walking.amc")
    assert r["ok"], r
    gone = r["result"]["let_go"]
    assert gone == [["left_toe", 848, 945, "the foot spins on it"], ["right_toe", 780, 873, "the foot spins on it"]], gone
    assert r["text"].splitlines()[-1].strip() == ev.let_go_text(r["result"])
    assert "left toe 848-945 (the foot spins on it), right toe 780-873 (the foot spins on it)" in r["text"]
    assert r["result"]["slides"]["right_toe"]["after_mm"] > 100.0  # what the line explains
    assert run_line(ctx, "move_control_point walking.amc 7 0.35 1.0518")["ok"]  # a smaller bend
    r = run_line(ctx, "path_slides walking.amc")
    assert r["result"]["let_go"] == [] and "let go" not in r["text"]
    assert max(v["after_mm"] for v in r["result"]["slides"].values()) <= 2.0


def _held_as_contact_says(e, layer: str) -> dict:
    """{(side, s, t, point): how far (mm) the point ``contact`` names travels over its run} in
    a motion whose layer ``layer`` cleaned up: the ball over "ball" runs, the rigid toe tip over
    "tip" runs while it is down (within 5 mm of its lowest; the toes' bent end holds after it),
    the plants the clean-up let go left out."""
    from mocapviewer.analysis.footplants import foot_points
    from mocapviewer.store import evaluate as ev
    info = ev.layer_view(e, layer).step.info
    rep = info["footskate"] if layer == "path" else info
    let_go = {(p, tuple(iv)) for p, iv in rep.get("skipped_plants", [])}
    pts = foot_points(e.motion, tips=True)
    mpu = e.motion.skeleton.metres_per_unit
    worst = {}
    for side, runs in ev.contact(e).items():
        toe = ev.thaw_plants(ev.final_plants(e))[f"{side}_toe"]
        for s, t, point in runs:
            if point not in ("ball", "tip") or any((f"{side}_toe", tuple(iv)) in let_go for iv in toe
                                                   if iv[0] <= s and t <= iv[1]):
                continue
            p = pts[f"{side}_{'toe' if point == 'ball' else 'tip'}"][s:t + 1]
            if point == "tip":
                p = p[p[:, 1] <= p[:, 1].min() + 0.005 / mpu]
            p = p[:, [0, 2]]
            worst[(side, s, t, point)] = float(np.linalg.norm(p.max(0) - p.min(0)) * mpu * 1000)
    return worst


@pytest.mark.parametrize("move", [(2, 1.5, 0.0), (3, -1.0, 1.0)])
def test_the_clean_up_of_a_path_edit_holds_the_point_contact_names(move):
    """Over each run of ``contact`` the cleaned path edit holds the point it names (07_01's
    right ball held to frame 181 by the detector, read as lifting at 160 by the clean-up, slid
    12 mm while the clean-up pinned the tip there): within 3 mm horizontally."""
    ctx = Context(MotionStore())
    assert run_line(ctx, f"load {ASSETS / '07.asf'} {ASSETS / '07_01.amc'}")["ok"]
    assert run_line(ctx, "root_path 07_01.amc")["ok"]
    assert run_line(ctx, "move_control_point 07_01.amc {} {} {}".format(*move))["ok"]
    worst = _held_as_contact_says(ctx.store.get("07_01.amc"), "path")
    assert worst and max(worst.values()) <= 3.0, {k: round(v, 1) for k, v in worst.items() if v > 3.0}


@pytest.mark.parametrize("take", ["137_16", "05_10"])
def test_a_clean_up_layer_holds_the_point_contact_names(take):
    """The same over a footskate clean-up layer, where a drag splits a toe interval (137_16's
    left toe 710-752: its held part hands over at its own ball off, 719, where ``contact`` took
    the lane's last, 733) and where a detected toe interval holds no ball off (05_10's right
    toe 771-782: ``contact`` says the ball throughout, the clean-up handed over to the tip)."""
    if take == "137_16":
        asf, amc = ASSETS / "137.asf", ASSETS / "137_16.amc"
    else:
        from conftest import shared_file
        asf, amc = shared_file("cmu/05/05.asf"), shared_file("cmu/05/05_10.amc")
    ctx = Context(MotionStore())
    assert run_line(ctx, f"load {asf} {amc}")["ok"]
    assert run_line(ctx, f"footskate_cleanup {take}.amc")["ok"]
    e = ctx.store.get(f"{take}.amc")
    worst = _held_as_contact_says(e, "footskate")
    assert worst and max(worst.values()) <= 3.0, {k: round(v, 1) for k, v in worst.items() if v > 3.0}
    if take == "137_16":  # each held part of the split interval hands over at its own ball off
        from mocapviewer.store import evaluate as ev
        runs = [r for r in ev.contact(e)["left"] if 710 <= r[0] <= 752]
        assert [720, 722, "tip"] in runs and [734, 734, "tip"] in runs, runs


def test_a_plant_the_path_layer_let_go_and_a_clean_up_layer_above_holds_is_said_held():
    """The path layer's "1 plant let go: right toe 135-199" stayed amber under a clean-up layer
    that held that toe (an animator read the two tables as contradicting each other): the
    Path panel reads which parts the layer above lets go itself (``_held_above``)."""
    from mocapviewer.app.panel_path import _held_above
    from mocapviewer.store import evaluate as ev
    ctx = Context(MotionStore())
    assert run_line(ctx, f"load {ASSETS / '07.asf'} {ASSETS / '07_01.amc'}")["ok"]
    assert run_line(ctx, "root_path 07_01.amc")["ok"]
    x, z = run_line(ctx, "path_control_points 07_01.amc")["result"][1]
    assert run_line(ctx, f"move_control_point 07_01.amc 1 {x} {z - 1.0}")["ok"]
    e = ctx.store.get("07_01.amc")
    v = ev.layer_view(e, "path")
    assert [p for p, *_ in v.step.info["footskate"]["let_go"]] == ["right_toe"]
    assert _held_above(e, v.index) is None  # no layer above
    assert run_line(ctx, "footskate_cleanup 07_01.amc")["ok"]
    e = ctx.store.get("07_01.amc")
    assert _held_above(e, v.index) == set()  # it lets none go: the right toe is held there
    slides = ev.footskate_slides(e)
    assert slides["right_toe"]["before_mm"] > 50 and slides["right_toe"]["after_mm"] < 10, slides  # pinned there
    assert run_line(ctx, f"edit_enable 07_01.amc {e.layer_index('footskate')} off")["ok"]
    assert _held_above(ctx.store.get("07_01.amc"), v.index) is None  # switched off: nothing holds it
