"""The viewer's pure parts (no window): instance matrices, camera rays, picking, completion,
file pairing, the plugin registry."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from conftest import ASSETS

from mocapviewer.io.loader import load
from mocapviewer.store import MotionStore


@pytest.fixture(scope="module")
def walk():
    return load(ASSETS / "07.asf", ASSETS / "07_01.amc")


def test_bone_instances_map_the_unit_cylinder_onto_each_bone(walk):
    from mocapviewer.app.scene import BONE_RADIUS, MotionArrays
    a = MotionArrays(walk)
    s = walk.skeleton.metres_per_unit
    F = walk.n_frames
    M = a.bone_mats.reshape(F, -1, 4, 4).transpose(0, 1, 3, 2)  # back to row-major
    base = M[..., :3, 3]
    tip = base + M[..., :3, 1]
    fk = walk.fk()
    np.testing.assert_allclose(base, fk.starts[:, a.bone_joints] * s, atol=1e-5)
    np.testing.assert_allclose(tip, fk.positions[:, a.bone_joints] * s, atol=1e-5)
    # the cross-section is a circle of the bone radius, perpendicular to the bone
    r0 = np.linalg.norm(M[..., :3, 0], axis=-1)
    r2 = np.linalg.norm(M[..., :3, 2], axis=-1)
    np.testing.assert_allclose(r0, BONE_RADIUS, rtol=1e-4)
    np.testing.assert_allclose(r2, BONE_RADIUS, rtol=1e-4)
    dots = np.einsum("fbi,fbi->fb", M[..., :3, 0], M[..., :3, 1])
    assert np.abs(dots).max() < 1e-5
    # metres: a CMU subject is between 1.4 and 2 m tall
    h = a.positions[0, :, 1].max() - a.positions[0, :, 1].min()
    assert 1.3 < h < 2.0


def test_gather_instances_adds_offsets_and_colours(walk):
    from mocapviewer.app.scene import CharacterDraw, MotionArrays, gather_instances
    a = MotionArrays(walk)
    c1 = CharacterDraw(a, 10, np.array([0, 0, 0], np.float32), (1, 0, 0), 1.0)
    c2 = CharacterDraw(a, 10, np.array([2, 0, -1], np.float32), (0, 0, 1), 0.0)
    bones, joints = gather_instances([c1, c2])
    B = len(a.bone_joints)
    J = walk.skeleton.n_joints
    assert bones.shape == (2 * B, 20) and joints.shape == (2 * J, 8)
    np.testing.assert_allclose(joints[:J, :3], a.positions[10], atol=1e-5)
    np.testing.assert_allclose(joints[J:, :3] - joints[:J, :3], np.tile([2, 0, -1], (J, 1)), atol=1e-5)
    np.testing.assert_allclose(bones[B:, 12:15] - bones[:B, 12:15], np.tile([2, 0, -1], (B, 1)), atol=1e-5)
    assert (bones[:B, 16:20] == [1, 0, 0, 0]).all() and (bones[B:, 16:20] == [0, 0, 1, 0]).all()  # no pale fill
    # the selection is a rim: the highlighted character's bones and joints, thicker, in the rim colour
    from mocapviewer.app.scene import OUTLINE_SCALE, SELECT_COLOR, outline_instances
    rb, rj = outline_instances([c1, c2], bones, joints)
    assert rb.shape == (B, 20) and rj.shape == (J, 8)
    np.testing.assert_allclose(rb[:, 12:16], bones[:B, 12:16])  # same place
    radius = np.linalg.norm(bones[:B, 0:3], axis=1)
    np.testing.assert_allclose(np.linalg.norm(rb[:, 0:3], axis=1), OUTLINE_SCALE * radius, rtol=1e-5)
    np.testing.assert_allclose(rb[:, 4:8], bones[:B, 4:8])  # same length
    np.testing.assert_allclose(rj[:, 7], OUTLINE_SCALE * joints[:J, 7], rtol=1e-6)
    rim = np.float32([*SELECT_COLOR, 1])
    assert (rb[:, 16:20] == rim).all() and (rj[:, 3:7] == rim).all()
    assert outline_instances([c2], bones[B:], joints[J:])[0].shape == (0, 20)
    # frame clamped to the motion
    c3 = CharacterDraw(a, 10 ** 6, np.zeros(3, np.float32), (1, 1, 1))
    b3, _ = gather_instances([c3])
    np.testing.assert_array_equal(b3[:, :16], a.bone_mats[-1])


def test_camera_ray_and_projection_agree():
    from mocapviewer.app.scene import Camera, ground_point
    cam = Camera(target=np.array([1.0, 0.5, -2.0]), distance=6, yaw=35, pitch=25)
    pts = np.array([[0.0, 0.0, 0.0], [1.0, 1.5, -2.0], [3.0, 0.2, 1.0]])
    px, ok = cam.project(pts, 800, 600)
    assert ok.all()
    for p, (x, y) in zip(pts, px):
        o, d = cam.ray(x, y, 800, 600)
        # the point lies on the ray through its own pixel
        t = np.dot(p - o, d)
        assert np.linalg.norm(o + t * d - p) < 1e-6
    o, d = cam.ray(400, 500, 800, 600)
    gx, gz = ground_point(o, d)
    q = o + d * (-o[1] / d[1])
    assert abs(q[1]) < 1e-9 and (gx, gz) == pytest.approx((q[0], q[2]))
    assert ground_point(np.array([0, 1.0, 0]), np.array([0, 1.0, 0])) is None


def test_views_and_framing():
    from mocapviewer.app.scene import Camera
    cam = Camera()
    cam.set_view("front")
    assert cam.eye()[2] > cam.target[2]
    cam.set_view("side")
    assert cam.eye()[0] > cam.target[0]
    cam.set_view("top")
    assert cam.eye()[1] > cam.target[1] + 0.9 * cam.distance
    cam.set_view("front")
    cam.frame_box(np.array([-1.0, 0, -1]), np.array([1.0, 2, 1]), 16 / 9)
    px, ok = cam.project(np.array([[-1.0, 0, -1], [1, 2, 1], [1, 0, 1], [-1, 2, -1]]), 1600, 900)
    assert ok.all() and (px >= 0).all() and (px[:, 0] <= 1600).all() and (px[:, 1] <= 900).all()
    d = cam.distance
    cam.zoom(3)
    assert cam.distance < d
    y = cam.yaw
    cam.orbit(100, 0)
    assert cam.yaw != y


def test_pick_finds_the_character_under_the_ray(walk):
    from mocapviewer.app.scene import Camera, CharacterDraw, MotionArrays, dist_ray_segments, pick
    a = MotionArrays(walk)
    chars = [CharacterDraw(a, 0, np.zeros(3, np.float32), (1, 1, 1)),
             CharacterDraw(a, 0, np.array([1.5, 0, 0], np.float32), (1, 1, 1))]
    cam = Camera(yaw=0, pitch=5)
    cam.frame_box(np.array([-1.0, 0, -1]), np.array([3.0, 1.8, 1]))
    j = walk.skeleton.index("lfemur")
    for k, name in enumerate(("a", "b")):
        mid = (a.starts[0, j] + a.positions[0, j]) / 2 + chars[k].offset
        (x, y), = cam.project(mid[None], 1280, 720)[0]
        o, d = cam.ray(x, y, 1280, 720)
        assert pick(chars, ["a", "b"], o, d) == name
    o, d = cam.ray(5, 5, 1280, 720)  # the sky corner
    assert pick(chars, ["a", "b"], o, d) is None
    # distance of a ray to segments, against a brute-force sampling
    rng = np.random.default_rng(1)
    P0, P1 = rng.normal(size=(20, 3)), rng.normal(size=(20, 3))
    o, u = rng.normal(size=3), rng.normal(size=3)
    u /= np.linalg.norm(u)
    ts = np.linspace(0, 1, 2001)
    seg = P0[:, None] + ts[None, :, None] * (P1 - P0)[:, None]
    w = seg - o
    s = np.maximum(np.einsum("ntk,k->nt", w, u), 0)
    brute = np.linalg.norm(w - s[..., None] * u, axis=-1).min(axis=1)
    got = dist_ray_segments(o, u, P0, P1)
    assert np.all(got >= brute - 1e-3)  # never closer than the truth
    assert np.mean(np.abs(got - brute)) < 0.05


def test_completion_of_commands_motions_joints_parts():
    from mocapviewer.app.ui_console import complete_line
    from mocapviewer.console import Context, run_line
    store = MotionStore()
    ctx = Context(store)
    assert run_line(ctx, f"load {ASSETS / '07.asf'} {ASSETS / '07_01.amc'}")["ok"]
    assert run_line(ctx, f"load {ASSETS / '07.asf'} {ASSETS / '07_02.amc'}")["ok"]
    assert complete_line(store, "sel") == ("select ", ["select"])
    text, cands = complete_line(store, "select 07_0")
    assert text == "select 07_0" and set(cands) == {"07_01.amc", "07_02.amc"}
    assert complete_line(store, "select 07_02")[0] == "select 07_02.amc "
    text, cands = complete_line(store, "close ")
    assert set(cands) == {"07_01.amc", "07_02.amc"}
    # joints of the motion named on the line (no 'complete' kind -> motions, joints and parts)
    from mocapviewer.console.registry import COMMANDS
    joint_cmd = next((c for c in COMMANDS.values() if "joint" in c.complete), None)
    if joint_cmd is not None:
        k = joint_cmd.complete.index("joint")
        toks = [joint_cmd.name] + ["07_01.amc"] * k
        _, cands = complete_line(store, " ".join(toks) + " lfe")
        assert "lfemur" in cands
    part_cmd = next((c for c in COMMANDS.values() if "part" in c.complete), None)
    if part_cmd is not None:
        k = part_cmd.complete.index("part")
        line = " ".join([part_cmd.name] + ["07_01.amc"] * k) + " LOW"
        assert "LOWER" in complete_line(store, line)[1]
    assert complete_line(store, "zzzz")[1] == []


def test_history_steps():
    from mocapviewer.app.ui_console import ConsoleState
    st = ConsoleState(["a", "b", "c"])
    assert st.history_step(-1) == "c"
    assert st.history_step(-1) == "b"
    assert st.history_step(-1) == "a"
    assert st.history_step(-1) == "a"
    assert st.history_step(1) == "b"
    assert st.history_step(1) == "c"
    assert st.history_step(1) == ""


def test_console_wraps_long_lines_to_its_width():
    """A line wider than the scrollback wraps at blanks (a word wider than a row where it
    must), no row is wider than the width, nothing is lost; new lines are wrapped as they come
    and a new width wraps everything again."""
    from mocapviewer.app.ui_console import ConsoleState, wrap_line
    measure = lambda t: 7.0 * len(t)  # noqa: E731  (a monospace font of 7 px: 20 columns = 140 px)
    text = "07_01.amc: path of 3.57 m with 5 control points (duration mode); the root follows it"
    rows = wrap_line(text, 20)
    assert len(rows) > 3 and all(measure(r) <= 140.0 for r in rows)
    assert rows[0] == "07_01.amc: path of" and all(r.startswith("  ") for r in rows[1:])
    assert " ".join(r.strip() for r in rows).split() == text.split()
    long = wrap_line("x" * 50, 10)  # one word of 50 letters in rows of 10
    assert "".join(r.strip() for r in long) == "x" * 50 and all(measure(r) <= 70.0 for r in long)
    assert wrap_line("short", 20) == ["short"] and wrap_line("", 20) == [""]
    # a first column (as help lists commands): the later rows start under the text after it
    listed = wrap_line("undo      Undo the last change and the one before it.", 40)
    assert listed == ["undo      Undo the last change and the", " " * 10 + "one before it."]
    wide_first = wrap_line("a_very_long_command_name  what it does here", 30)
    assert wide_first == ["a_very_long_command_name", "    what it does here"]  # too wide to hang under
    st = ConsoleState()
    st.add_command("help")
    st.add(text)
    rows1, row_of1 = st.rows(20)
    rows1, row_of1 = list(rows1), list(row_of1)
    st.add("frame 3")
    rows2, row_of2 = st.rows(20)
    assert rows2[:len(rows1)] == rows1 and rows2[-1] == ("frame 3", "out") and row_of2[:2] == row_of1
    fresh = ConsoleState()
    fresh.lines = list(st.lines)
    assert fresh.rows(20) == (rows2, row_of2)  # the same as wrapping all at once
    wide, row_of = st.rows(142)
    assert [t for t, _ in wide] == [t for t, _ in st.lines] and row_of == [0, 1, 2]
    st.lines.clear()
    assert st.rows(142) == ([], [])
    # a full scrollback of equal lines: the oldest leave, the newest still show
    from mocapviewer.app.ui_console import MAX_SCROLLBACK
    full = ConsoleState()
    for _ in range(MAX_SCROLLBACK):
        full.add("frame 100 (0.833 s)")
    full.rows(142)
    full.add("the newest")
    rows, row_of = full.rows(142)
    assert rows[-1] == ("the newest", "out") and len(row_of) == len(full.lines) == MAX_SCROLLBACK


def test_pair_files():
    pytest.importorskip("imgui_bundle")
    from mocapviewer.app.viewer import pair_files
    assert pair_files(["/d/07.asf", "/d/07_01.amc", "/d/07_02.amc"]) == [
        ["load", "/d/07.asf", "/d/07_01.amc"], ["load", "/d/07.asf", "/d/07_02.amc"]]
    assert pair_files(["/d/09_01.amc"]) == [["load", "/d/09_01.amc"]]
    assert pair_files(["/d/07.asf", "/d/09.asf", "/d/09_01.amc"]) == [["load", "/d/09.asf", "/d/09_01.amc"]]


def test_the_clock_stays_on_a_timeline_that_got_shorter(user_dirs):
    """Hiding (or closing) the longest motion shortens the timeline: the clock wraps onto it
    (loop on) or stops at its end (loop off), also while paused, so the transport slider, the
    status bar and the characters show one time."""
    pytest.importorskip("imgui_bundle")
    from mocapviewer.app.viewer import App
    app = App([], remote=False, open_panels=False)
    for f in ("07_01.amc", "09_01.amc"):
        assert app.run(["load", str(ASSETS / f[:2]) + ".asf", str(ASSETS / f)], echo=False)["ok"]
    app.advance(0.0)
    app.run(["frame", "300", "07_01.amc"], echo=False)
    t = app.store.transport["time"]
    app.run(["show", "07_01.amc", "off"], echo=False)
    dur = app.store.duration()
    assert t > dur  # the premise: the clock is past the new end
    app.advance(0.0)  # a paused frame
    assert app.store.transport["time"] == pytest.approx(t % dur)
    assert app.store.frame_of("09_01.amc") == round(app.store.transport["time"] * 120) % 148
    app.run(["show", "07_01.amc", "on"], echo=False)
    app.advance(0.0)  # (a frame drawn: the timeline long again)
    app.run(["frame", "300", "07_01.amc"], echo=False)
    app.run(["loop", "off"], echo=False)
    app.run(["show", "07_01.amc", "off"], echo=False)
    app.advance(0.0)
    assert app.store.transport["time"] == pytest.approx(dur) and app.store.frame_of("09_01.amc") == 147
    # a frame of the hidden, longer motion, asked while paused, stays (it does not shrink the timeline)
    app.run(["frame", "300", "07_01.amc"], echo=False)
    app.advance(0.0)
    assert app.store.frame_of("07_01.amc") == 300


def test_plugin_discovery_survives_a_broken_module(tmp_path, monkeypatch):
    import sys
    from mocapviewer.app import plugins
    pkg = tmp_path / "fakepkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "panel_good.py").write_text(
        "from mocapviewer.app.plugins import panel, overlay\n"
        "@panel('Good one', menu='Analysis')\n"
        "def draw(app):\n    pass\n")
    (pkg / "panel_bad.py").write_text("raise ImportError('missing dependency xyz')\n")
    (pkg / "other.py").write_text("raise SystemExit('must not be imported')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    try:
        errs = plugins.discover("fakepkg")
        assert "Good one" in plugins.PANELS and plugins.PANELS["Good one"].menu == "Analysis"
        assert list(errs) == ["fakepkg.panel_bad"] and "missing dependency xyz" in errs["fakepkg.panel_bad"]
        assert "fakepkg.other" not in sys.modules
    finally:
        plugins.PANELS.pop("Good one", None)
        plugins.LOAD_ERRORS.pop("fakepkg.panel_bad", None)


def test_config_lives_in_the_user_folder(tmp_path, monkeypatch):
    from mocapviewer.app import config
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "cfg"))
    monkeypatch.chdir(tmp_path)
    config.append_history("frame 3")
    config.add_recent("a.asf", "b.amc")
    config.save_settings({"msaa": 4})
    d = tmp_path / "cfg" / "mocapviewer"
    assert config.load_history() == ["frame 3"]
    assert config.load_recent()[0][1].endswith("b.amc")
    assert config.load_settings()["msaa"] == 4
    assert sorted(p.name for p in d.iterdir()) == ["history.txt", "recent.json", "settings.json"]
    assert config.ini_path().parent == d
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cfg"]  # nothing in the working directory


def test_fit_box_spans_70_percent_of_the_view():
    from mocapviewer.app.scene import Camera
    lo, hi = np.array([-0.3, 0.0, -0.4]), np.array([0.4, 1.8, 0.3])
    corners = np.array(np.meshgrid(*zip(lo, hi), indexing="ij")).reshape(3, -1).T
    for yaw, pitch, (w, h) in ((20, 15, (1247, 544)), (0, 5, (1600, 900)), (90, 60, (500, 900))):
        cam = Camera(yaw=yaw, pitch=pitch)
        cam.fit_box(lo, hi, w / h)
        px, ok = cam.project(corners, w, h)
        assert ok.all()
        ndc = np.abs(px / [w, h] * 2 - 1)
        assert abs(ndc.max() - 0.7) < 1e-6  # the tighter dimension's extreme corner at 70 %
        assert np.allclose(cam.target, (lo + hi) / 2)


def lab(rgb):
    """CIELAB of sRGB colours (D65)."""
    c = np.asarray(rgb, dtype=float)
    c = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    xyz = c @ np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]).T
    f = xyz / np.array([0.95047, 1.0, 1.08883])
    f = np.where(f > 216 / 24389, np.cbrt(f), (24389 / 27 * f + 16) / 116)
    return np.stack([116 * f[..., 1] - 16, 500 * (f[..., 0] - f[..., 1]), 200 * (f[..., 1] - f[..., 2])], -1)


def test_palette_colours_stay_apart_from_each_other_markers_selection_and_previews():
    import colorsys

    from mocapviewer.app.panel_blend import PREVIEW_COLOR
    from mocapviewer.app.panel_footplants import MARKER
    from mocapviewer.app.scene import SELECT_COLOR, SceneRenderer
    from mocapviewer.store import PALETTE
    assert len(PALETTE) >= 12
    L = lab(PALETTE)
    d = np.linalg.norm(L[:, None] - L[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    assert d.min() >= 25  # clearly different to the eye (CIE76)
    others = lab([MARKER, SELECT_COLOR, PREVIEW_COLOR[:3], SceneRenderer.CLEAR])
    assert np.linalg.norm(L[:, None] - others[None], axis=-1).min() >= 30
    for c in PALETTE:
        h, s, v = colorsys.rgb_to_hsv(*c)
        assert s > 0.5 and not 0.78 < h < 0.97  # no greys, no pinks or magentas (the blend preview)


def test_clock_wraps_each_motion_at_its_own_end_and_spans_the_visible_ones(walk):
    store = MotionStore()
    short = walk.with_channels(walk.channels[:100])
    store.add_motion(walk, "long.amc")  # 316 frames
    store.add_motion(short, "short.amc")  # 100 frames
    store.transport["time"] = 150 / 120
    assert store.frame_of("long.amc") == 150 and store.frame_of("short.amc") == 50  # looping: wrapped
    store.transport["loop"] = False
    assert store.frame_of("short.amc") == 99  # no loop: holds its last frame
    assert store.duration() == 315 / 120
    store.replace("long.amc", display=replace(store.motions["long.amc"].display, visible=False))
    assert store.duration() == 99 / 120  # the timeline spans the visible motions
    store.replace("short.amc", display=replace(store.motions["short.amc"].display, visible=False))
    assert store.duration() == 315 / 120  # none visible: all of them


def test_arrange_spreads_characters_that_start_together_and_is_a_fixed_point():
    from mocapviewer.console import Context, run_line
    from mocapviewer.console.cmd_arrange import start_and_travel
    ctx = Context(MotionStore())
    for asf, amc in (("07", "07_01"), ("07", "07_02"), ("09", "09_01"), ("137", "137_16")):
        assert run_line(ctx, f"load {ASSETS / (asf + '.asf')} {ASSETS / (amc + '.amc')}")["ok"]
    starts = {n: start_and_travel(e)[0] for n, e in ctx.store.motions.items()}
    assert np.linalg.norm(starts["07_01.amc"] - starts["07_02.amc"]) < 0.1  # the issue: they overlap
    r = run_line(ctx, "arrange")
    assert r["ok"] and set(r["result"]["moved"]) == {"07_01.amc", "07_02.amc", "09_01.amc"}
    s = np.array([start_and_travel(e)[0] for e in ctx.store.motions.values()])
    d = np.linalg.norm(s[:, None] - s[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    assert d.min() >= 1.0 - 1e-9  # everyone at least SPACING apart
    walk_dir = start_and_travel(ctx.store.motions["07_01.amc"])[1]
    line = s[1] - s[0]
    assert abs(np.dot(line, walk_dir)) / (np.linalg.norm(line) * np.linalg.norm(walk_dir)) < 0.1  # side by side
    again = run_line(ctx, "arrange")
    assert again["ok"] and again["result"]["moved"] == {}
    ctx.store.undo()
    ctx.store.undo()
    assert all(e.display["offset"] == [0.0, 0.0, 0.0] for e in ctx.store.motions.values())
    assert not run_line(ctx, "arrange -1")["ok"] and not run_line(ctx, "arrange 1 2")["ok"]


def test_arrange_leaves_no_moved_character_closer_than_the_spacing():
    """Eight characters, two of each take (a new user's case: after arrange two pairs stood
    0.5-1 m apart and overlapped): every character arrange moved stands SPACING or more from
    every other; a second arrange changes nothing."""
    from mocapviewer.console import Context, run_line
    from mocapviewer.console.cmd_arrange import start_and_travel
    ctx = Context(MotionStore())
    for _ in range(2):
        for asf, amc in (("07", "07_01"), ("07", "07_02"), ("09", "09_01"), ("137", "137_16")):
            assert run_line(ctx, f"load {ASSETS / (asf + '.asf')} {ASSETS / (amc + '.amc')}")["ok"]
    r = run_line(ctx, "arrange")
    assert r["ok"] and len(r["result"]["moved"]) >= 6
    names = list(ctx.store.motions)
    s = np.array([start_and_travel(ctx.store.motions[n])[0] for n in names])
    d = np.linalg.norm(s[:, None] - s[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    for i, n in enumerate(names):
        if n in r["result"]["moved"]:
            assert d[i].min() >= 1.0 - 1e-6, (n, d[i].min())
    assert run_line(ctx, "arrange")["result"]["moved"] == {}


def test_arrange_spreads_characters_closer_than_the_spacing_asked():
    """Characters 0.9 m apart (a new user's cartwheel and T-pose, arms crossing) are spread by
    ``arrange`` to 1 m and by ``arrange 2`` to 2 m ("nothing to arrange" came back for both:
    only starts within half the spacing were grouped); 1.5 m apart is left by ``arrange``."""
    from mocapviewer.console import Context, run_line
    from mocapviewer.console.cmd_arrange import start_and_travel
    for apart, spacing, moves in ((0.9, None, True), (1.5, None, False), (1.5, 2.0, True), (0.9, 2.0, True)):
        ctx = Context(MotionStore())
        for amc in ("07_01", "07_02"):
            assert run_line(ctx, f"load {ASSETS / '07.asf'} {ASSETS / (amc + '.amc')}")["ok"]
        s = [start_and_travel(e)[0] for e in ctx.store.motions.values()]
        side = np.array([-1.0, 0.0]) if abs(s[1][0] - s[0][0]) < 0.5 else np.array([0.0, 1.0])
        p = s[0] + apart * side - s[1]
        assert run_line(ctx, f"offset 07_02.amc {float(p[0])!r} {float(p[1])!r}")["ok"]
        r = run_line(ctx, "arrange" + (f" {spacing}" if spacing else ""))
        assert r["ok"] and bool(r["result"]["moved"]) == moves, (apart, spacing, r)
        s = [start_and_travel(e)[0] for e in ctx.store.motions.values()]
        d = float(np.linalg.norm(s[1] - s[0]))
        assert d >= (spacing or 1.0) - 1e-6 if moves else abs(d - apart) < 1e-6, (apart, spacing, d)


def test_arrange_keeps_characters_in_the_order_they_stand():
    """Four characters in a row 0.9 m apart, loaded in the reverse of the order they stand:
    arrange spreads them to 1 m keeping their order along the row, each moving a little (they
    were laid out in load order: the first loaded walked 2.85 m through the others)."""
    from mocapviewer.console import Context, run_line
    from mocapviewer.console.cmd_arrange import across, start_and_travel
    ctx = Context(MotionStore())
    for n in "abcd":
        assert run_line(ctx, f"load {ASSETS / '07.asf'} {ASSETS / '07_01.amc'} as {n}")["ok"]
    s0, tr = start_and_travel(ctx.store.get("a"))
    side = across(tr[None])
    for k, n in enumerate("dcba"):
        p = k * 0.9 * side
        assert run_line(ctx, f"offset {n} {float(p[0])!r} {float(p[1])!r}")["ok"]

    def along():
        return {n: float((start_and_travel(ctx.store.get(n))[0] - s0) @ side) for n in "abcd"}
    before = along()
    assert run_line(ctx, "arrange")["ok"]
    after = along()
    assert sorted("abcd", key=after.get) == list("dcba"), after
    assert max(abs(after[n] - before[n]) for n in "abcd") < 0.2, (before, after)
    xs = sorted(after.values())
    assert min(np.diff(xs)) >= 1.0 - 1e-6, xs


def test_a_derived_motion_starts_beside_the_others_not_inside_its_source():
    """A blend (and any derived motion: transition, graph walk) starts 1 m from every visible
    character, across its own travel (a new user's finding: it stood inside its source at the
    same place); undo takes it away with its place; a second derived motion finds the next
    free place."""
    from mocapviewer.console import Context, run_line
    from mocapviewer.console.cmd_arrange import start_and_travel
    ctx = Context(MotionStore())
    for asf, amc in (("07", "07_02"), ("137", "137_16")):
        assert run_line(ctx, f"load {ASSETS / (asf + '.asf')} {ASSETS / (amc + '.amc')}")["ok"]
    assert run_line(ctx, "average_motion 137_16.amc as drunk")["ok"]
    for name in ("b1", "b2"):
        assert run_line(ctx, f"blend_motion 07_02.amc drunk LOWER 0.5 as {name}")["ok"]
        s = {n: start_and_travel(e)[0] for n, e in ctx.store.motions.items()}
        assert min(np.linalg.norm(s[name] - v) for n, v in s.items() if n != name) >= 1.0 - 1e-6, s
        side = np.asarray(ctx.store.motions[name].display["offset"])[[0, 2]]
        walk = start_and_travel(ctx.store.motions["07_02.amc"])[1]
        assert abs(np.dot(side, walk)) < 0.1 * np.linalg.norm(side) * np.linalg.norm(walk)  # across its travel
    ctx.store.undo()
    assert "b2" not in ctx.store.motions and ctx.store.motions["b1"].display["offset"] != [0.0, 0.0, 0.0]


def test_plant_source_in_words_and_stale_marks(walk):
    from mocapviewer.app.panel_footplants import plant_source
    from mocapviewer.app.ui_panels import stale_inputs
    from mocapviewer.console import Context, run_line
    from mocapviewer.store import FootplantNotes
    store = MotionStore()
    ctx = Context(store)
    store.add_motion(walk, "w.amc")
    assert plant_source(store.get("w.amc")) == "detected (auto: threshold)"  # (auto says what it chose)
    assert run_line(ctx, "detect_footplants w.amc knee")["ok"]
    assert plant_source(store.get("w.amc")) == "detected (knee)"
    assert run_line(ctx, "right_toe_strikes w.amc 3 4")["ok"]
    assert plant_source(store.get("w.amc")) == "detected (knee); user: right toe"
    for part in ("left_heel", "left_toe", "right_heel"):
        assert run_line(ctx, f"set_footplants w.amc {part}")["ok"]
    assert plant_source(store.get("w.amc")) == "user (every lane)"
    b = store.add_motion(walk, "b.amc", plants=FootplantNotes(inherited=(), inherited_from="w.amc"))
    assert plant_source(b) == "inherited from w.amc"
    g = store.add_motion(walk, "g.amc", plants=FootplantNotes(inherited=(), inherited_from="the motion graph"))
    assert plant_source(g) == "inherited from the motion graph"
    # stale: a derived motion whose input changed since it was made
    assert run_line(ctx, f"load {ASSETS / '137.asf'} {ASSETS / '137_16.amc'}")["ok"]
    assert run_line(ctx, "average_motion 137_16.amc as drunk")["ok"]
    assert run_line(ctx, "clear_strikes w.amc")["ok"]
    assert run_line(ctx, "blend_motion w.amc drunk LOWER 0.5 as bl")["ok"]
    assert stale_inputs(store, store.get("bl")) == [] and stale_inputs(store, store.get("w.amc")) == []
    assert run_line(ctx, "band_gain w.amc lfemur.rx 6 2")["ok"]
    assert stale_inputs(store, store.get("bl")) == ["w.amc has changed"]


def test_curve_helpers_originals_only_where_edited_dashes_and_readout(walk):
    from mocapviewer.app.ui_curves import changed, dashed, readout
    store = MotionStore()
    e = store.add_motion(walk, "w.amc")
    sk = walk.skeleton
    knee = sk.channel_index("ltibia", "rx")
    from mocapviewer.console import Context, run_line
    assert run_line(Context(store), "fft_gain w.amc ltibia.rx 2")["ok"]  # the knee edited, nothing else
    e = store.get("w.amc")
    assert changed(e.original, e.motion, knee) and not changed(e.original, e.motion, sk.channel_index("root", "rx"))
    y = dashed(e.original, knee)
    assert np.isnan(y).any() and np.isfinite(y).mean() > 0.5
    np.testing.assert_array_equal(y[np.isfinite(y)], walk.channels[np.isfinite(y), knee])
    text = readout(e, "root", ["tx", "rx"], 10, sk.metres_per_unit, hovered=False)
    tx = walk.channels[10, sk.channel_index("root", "tx")] * sk.metres_per_unit * 100
    assert text.startswith("clock at frame 10:") and f"tx {tx:.1f} cm" in text and "deg" in text


def test_the_original_under_a_retimed_curve_is_drawn_on_the_frames_that_show_it(walk):
    """A ``speed`` path edit re-times the motion (316 -> more frames): the dashed original is
    the source at the frame each current frame shows, so a channel the edit leaves alone lies
    on its original."""
    from mocapviewer.app.ui_curves import _unsigned_zero, column, dashed_original
    from mocapviewer.console import Context, run_line
    store = MotionStore()
    store.add_motion(walk, "w.amc")
    c = Context(store)
    assert run_line(c, "root_path w.amc 1.5 speed")["ok"]
    assert run_line(c, "move_control_point w.amc 4 0.5 3.5")["ok"]
    e = store.get("w.amc")
    assert e.motion.n_frames > walk.n_frames + 50
    arm = e.motion.skeleton.channel_index("lhumerus", "rx")
    x, y = dashed_original(e, arm)
    cur = column(e.motion, arm)
    ok = np.isfinite(y)
    assert len(x) == e.motion.n_frames and ok.mean() > 0.5
    assert np.abs(y[ok] - cur[ok]).max() < 0.5  # degrees
    assert _unsigned_zero(-0.001, 2) == "0.00" and _unsigned_zero(-0.01, 2) == "-0.01"


def test_default_layout_leaves_the_scene_60_percent():
    """The default layout's splits (the console in the column): the scene has 60 % of the
    window's area, the console room for 12 lines; the console under the scene instead: as
    before, 12 lines as wide as the scene."""
    pytest.importorskip("imgui_bundle")
    from mocapviewer.app.ui_panels import BOTTOM, CONSOLE_SIDE, layout_splits
    for w, h in ((1600, 900), (1920, 1080), (2560, 1440)):
        dock_h = h - 2 * 21 - 12
        side, motions, console, bottom, strip = layout_splits(w, h)
        assert console.new_dock == CONSOLE_SIDE and bottom.new_dock == BOTTOM
        scene_w = w * (1 - side.ratio)
        scene_h = dock_h * (1 - strip.ratio)  # the curves' bottom dock shows once a curve window opens
        assert scene_w * scene_h >= 0.6 * w * h, (w, h, scene_w, scene_h)
        column_console = dock_h * motions.ratio * console.ratio
        assert column_console >= 12 * 16 + 60
        assert dock_h * (1 - motions.ratio) >= 17 * 15  # Motions: 4 motions and their details
        side, _, bottom, beside_curves, strip = layout_splits(w, h, console_below=True)
        assert bottom.ratio * dock_h >= 12 * 16 + 60 and beside_curves.new_dock == "ConsoleBelowSpace"

def test_undo_items_name_files_by_their_names():
    pytest.importorskip("imgui_bundle")
    from mocapviewer.app.ui_panels import _step_item
    assert _step_item("Undo", 'load "/data/my takes/07.asf" /data/x/07_01.amc') == "Undo load 07.asf 07_01.amc"
    assert _step_item("Redo", None) == "Redo"
    assert len(_step_item("Undo", "band_gain " + "x" * 100)) == len("Undo ") + 48


def test_a_curve_window_keeps_its_joint_through_a_motion_without_it():
    """A window following the selection on 07_01's ltibia, the selection passing through a
    BVH (Hips, LeftLeg, ...) and back: it shows ltibia again with the DOFs chosen (it came back
    on root, the BVH's first joint having replaced the choice)."""
    from mocapviewer.app.ui_curves import CurveWindow, shown_joint
    cw = CurveWindow(1, joint="ltibia", dofs={"rx"})
    asf = ["root", "lfemur", "ltibia", "rtibia"]
    bvh = ["Hips", "LeftUpLeg", "LeftLeg"]
    shown_joint(cw, asf)
    assert (cw.joint, cw.dofs, cw.wanted) == ("ltibia", {"rx"}, None)
    shown_joint(cw, bvh)
    assert cw.joint == "Hips" and cw.wanted == ("ltibia", frozenset({"rx"}))
    shown_joint(cw, bvh)  # (drawn again: the choice stays kept)
    assert cw.wanted == ("ltibia", frozenset({"rx"}))
    shown_joint(cw, asf)
    assert (cw.joint, cw.dofs, cw.wanted) == ("ltibia", {"rx"}, None)


def test_a_played_motion_is_drawn_from_its_whole_clip(walk):
    """``MotionArrays.at``: a few looks (a drag's new motion, while it plays) compute each frame
    alone; FULL_AFTER frame changes (playback) build the whole clip once, each frame after a
    look-up (FK of one frame per character per drawn frame cost 0.6 ms), with the same arrays."""
    from mocapviewer.app.scene import FULL_AFTER, MotionArrays
    a = MotionArrays(walk)
    one = [x.copy() for x in a.at(10)]
    for f in range(11, 11 + FULL_AFTER - 2):
        a.at(f)
    assert a._full is None
    for f in range(11 + FULL_AFTER - 2, 11 + FULL_AFTER):
        a.at(f)
    assert a._full is not None
    for x, y in zip(one, a.at(10)):
        np.testing.assert_allclose(x, y, atol=1e-6)
    ref = MotionArrays(walk)
    for x, y in zip(ref.at(200), a.at(200)):
        np.testing.assert_allclose(x, y, atol=1e-6)


def test_a_curve_window_scrubs_to_where_the_drag_is_let_go():
    """A press in the plot scrubs while held and to where it is let go, also when the
    pointer's last move and the release come in one frame (the drag ended 50 frames short at
    5 fps); a press outside the plot that comes into it does not scrub."""
    from mocapviewer.app.ui_curves import CurveWindow, scrub_frame
    cw = CurveWindow(1)
    frames = [scrub_frame(cw, True, True, True, 100.2, 316),   # pressed at frame 100
              scrub_frame(cw, True, False, True, 250.0, 316),  # dragged
              scrub_frame(cw, True, False, False, 300.0, 316),  # moved and let go in one frame
              scrub_frame(cw, True, False, False, 310.0, 316)]  # the pointer over it afterwards
    assert frames == [100, 250, 300, None]
    other = CurveWindow(2)  # pressed elsewhere (a slider), dragged over the plot
    assert [scrub_frame(other, True, False, True, 50.0, 316), scrub_frame(other, True, False, False, 60.0, 316)] \
        == [None, None]
    assert scrub_frame(CurveWindow(3), True, True, True, 999.0, 316) == 315  # kept within the motion


def test_the_root_track_is_drawn_without_building_every_frame_s_bones(walk):
    """The root path line reads the root's forward kinematics while the whole clip's draw
    arrays are not built (a drag re-derives the motion each step), and equals theirs."""
    from mocapviewer.app.scene import MotionArrays, root_path_points
    a = MotionArrays(walk)
    pts = root_path_points(a, (1.0, 0.0, 2.0))
    assert a._full is None  # not built for the line
    full = MotionArrays(walk)
    full.positions  # noqa: B018 (builds the whole clip)
    assert np.allclose(pts, root_path_points(full, (1.0, 0.0, 2.0)), atol=1e-5)
    assert pts.shape == (walk.n_frames, 3) and np.all(pts[:, 1] == np.float32(0.005))


def test_the_whole_clip_s_bounds_are_read_without_building_its_bones(walk):
    """Framing the whole clip (and ``render`` of one frame) reads the joints' forward
    kinematics, not every frame's bone matrices, and finds the box those give."""
    from mocapviewer.app.scene import MotionArrays
    a = MotionArrays(walk)
    lo, hi = a.bounds
    assert a._full is None
    full = MotionArrays(walk)
    full.positions  # noqa: B018 (builds the whole clip)
    flo, fhi = full.bounds
    assert np.allclose(lo, flo, atol=1e-5) and np.allclose(hi, fhi, atol=1e-5)


@pytest.mark.parametrize("mode", ["follow", "front"])
def test_render_frames_one_frame_without_the_clip_s_arrays(walk, mode):
    """``render``'s camera (its default "follow" included) places itself from the frame drawn
    and the clip's box without building every frame's bones (a 3261-frame take took 50 MiB
    more), as it did with them."""
    from mocapviewer.app.render import setup_camera
    from mocapviewer.app.scene import Camera, CharacterDraw, MotionArrays
    cams = []
    for build in (False, True):
        a = MotionArrays(walk)
        if build:
            a.positions  # noqa: B018 (the clip's arrays, as before)
        c = CharacterDraw(a, 60, np.zeros(3, np.float32), (1.0, 0.5, 0.2), 0.0)
        cam = Camera()
        setup_camera(cam, mode, [c], 16 / 9, whole_clip=True)
        cams.append((np.asarray(cam.target, float), cam.distance, a._full is None))
    assert cams[0][2]  # not built
    assert np.allclose(cams[0][0], cams[1][0], atol=1e-5) and abs(cams[0][1] - cams[1][1]) < 1e-5
