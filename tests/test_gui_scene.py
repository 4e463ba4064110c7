"""The viewer's pure parts (no window): instance matrices, camera rays, picking, completion,
file pairing, the plugin registry."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import ASSETS

from mocapviewer.core.motion import load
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


def test_pair_files():
    pytest.importorskip("imgui_bundle")
    from mocapviewer.app.viewer import pair_files
    assert pair_files(["/d/07.asf", "/d/07_01.amc", "/d/07_02.amc"]) == [
        ["load", "/d/07.asf", "/d/07_01.amc"], ["load", "/d/07.asf", "/d/07_02.amc"]]
    assert pair_files(["/d/09_01.amc"]) == [["load", "/d/09_01.amc"]]
    assert pair_files(["/d/07.asf", "/d/09.asf", "/d/09_01.amc"]) == [["load", "/d/09.asf", "/d/09_01.amc"]]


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
