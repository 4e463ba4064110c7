"""The foot-plant track: the pure editing rules, and the real panel driven with the ImGui
Test Engine (drag an edge, add, delete, re-detect: each one console command, undoable), plus
the 3D markers."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import ASSETS

from mocapviewer.app import panel_footplants as pf

A07 = str(ASSETS / "07.asf")
M1 = str(ASSETS / "07_01.amc")


# ------------------------------------------------------------------ pure rules
def test_hit_test_prefers_edges():
    ivs = [[10, 20], [40, 60]]
    assert pf.hit_test(ivs, 20.4, 1.0) == (0, "end")
    assert pf.hit_test(ivs, 39.8, 1.0) == (1, "start")
    assert pf.hit_test(ivs, 50, 1.0) == (1, "body")
    assert pf.hit_test(ivs, 30, 1.0) is None


def test_move_edge_clamps_to_neighbours_and_length():
    ivs = [[10, 20], [40, 60]]
    assert pf.move_edge(ivs, 0, "end", 25, 100) == [[10, 25], [40, 60]]
    assert pf.move_edge(ivs, 0, "end", 45, 100) == [[10, 38], [40, 60]]  # stops before the next one
    assert pf.move_edge(ivs, 0, "end", 3, 100) == [[10, 10], [40, 60]]  # at least one frame
    assert pf.move_edge(ivs, 1, "end", 500, 100) == [[10, 20], [40, 99]]
    assert pf.move_edge(ivs, 1, "start", 15, 100) == [[10, 20], [22, 60]]


def test_the_view_pages_with_the_clock():
    """The lanes' first frame stays while the clock is in view and recentres on it once it
    leaves (or at first); clamped to the clip."""
    assert pf.view_start(None, 100, 40, 316) == 80
    assert pf.view_start(80, 110, 40, 316) == 80       # still in view: no scroll
    assert pf.view_start(80, 119, 40, 316) == 80
    assert pf.view_start(80, 120, 40, 316) == 100      # out of view: centred again
    assert pf.view_start(80, 5, 40, 316) == 0          # clamped at the start ...
    assert pf.view_start(None, 310, 40, 316) == 276    # ... and at the end
    assert pf.view_start(300, 305, 40, 316) == 276     # a zoom-out shrinks what is left


def test_a_press_on_an_edge_becomes_a_drag_only_once_the_mouse_moves():
    assert not pf.edge_moved(100.0, 102.9) and pf.edge_moved(100.0, 103.0) and pf.edge_moved(100.0, 96.0)
    assert pf.in_interval([[10, 20]], 15) and pf.in_interval([[10, 20]], 20.4)
    assert not pf.in_interval([[10, 20]], 21) and not pf.in_interval([[10, 20]], 8)


def test_the_lanes_grow_with_the_panel_between_their_bounds():
    """Short plants stay grabbable at the smallest height; a tall panel (1920x1080) gives the
    lanes its room, up to a bound."""
    assert pf.lane_height(150, 100) == pf.LANE_H
    assert pf.lane_height(5000, 100) == pf.LANE_MAX_H
    assert pf.LANE_H < pf.lane_height(230, 100) < pf.LANE_MAX_H
    assert pf.lane_height(230, 100) > pf.lane_height(230, 140)  # more text under them: lower lanes


def test_add_and_delete_intervals():
    ivs = [[10, 20], [60, 70]]
    assert pf.add_interval(ivs, 40, 100, half=5) == [[10, 20], [35, 45], [60, 70]]
    assert pf.add_interval(ivs, 25, 100, half=10) == [[10, 20], [22, 35], [60, 70]]  # shrunk to fit
    assert pf.add_interval(ivs, 15, 100) is None and pf.add_interval(ivs, 21, 100) is None
    assert pf.delete_interval(ivs, 0) == [[60, 70]]
    assert pf.lane_argv("a b.amc", "left_toe", [[60, 70], [1, 2]]) == ["set_footplants", "a b.amc", "left_toe",
                                                                       "1", "2", "60", "70"]
    assert pf.lane_argv("a b.amc", "left_toe", []) == ["set_footplants", "a b.amc", "left_toe"]


def test_set_footplants_command_allows_an_empty_lane():
    from mocapviewer.console import Context, run_line
    from mocapviewer.store import MotionStore
    c = Context(MotionStore())
    assert run_line(c, f"load {A07} {M1}")["ok"]
    r = run_line(c, "set_footplants 07_01.amc left_toe")
    assert r["ok"] and c.store.get("07_01.amc").effective_footplants()["left_toe"] == []
    c.store.undo()
    assert c.store.get("07_01.amc").effective_footplants()["left_toe"] != []
    assert not run_line(c, "set_footplants 07_01.amc left_knee 1 2")["ok"]


class FakeApp:
    def __init__(self, store):
        self.store = store

    def frame_of(self, name):
        return self.store.frame_of(name)

    def world_scale(self, e):
        return e.motion.skeleton.metres_per_unit

    def world_offset(self, e):
        import numpy as np
        return np.asarray(e.display["offset"], float)


def test_markers_under_planted_feet_only():
    from mocapviewer.console import Context, run_line
    from mocapviewer.store import MotionStore
    c = Context(MotionStore())
    assert run_line(c, f"load {A07} {M1}")["ok"]
    e = c.store.get("07_01.amc")
    app = FakeApp(c.store)
    fp = e.effective_footplants()
    f = fp["left_heel"][0][0] + 5
    c.store.transport["time"] = f / e.motion.fps
    prims = pf.plant_markers(app)
    planted = pf.planted_at(fp, f)
    assert "left_heel" in planted
    pts = [p for p in prims if p["kind"] == "points"]
    assert len(pts) == len(planted)
    # on the ground under the foot: within 2 cm of the foot point horizontally, near its floor height
    x = pf.foot_points_of(e.motion)["points"]["left_heel"][f] * e.motion.skeleton.metres_per_unit
    assert any(abs(p["points"][0, 0] - x[0]) < 0.02 and abs(p["points"][0, 2] - x[2]) < 0.02
               and abs(p["points"][0, 1] - x[1]) < 0.05 for p in pts)
    assert run_line(c, "show 07_01.amc off")["ok"]
    assert pf.plant_markers(app) == []


def test_markers_follow_an_edited_motion_s_feet_on_the_source_floor():
    """After a path edit the rings sit under the edited motion's feet (its frame's points,
    read on that frame alone) and on the floor read on the source, as before the edit."""
    import numpy as np
    from mocapviewer.console import Context, run_line
    from mocapviewer.store import MotionStore
    c = Context(MotionStore())
    assert run_line(c, f"load {A07} {M1}")["ok"]
    e = c.store.get("07_01.amc")
    fp = e.effective_footplants()
    f = fp["left_heel"][0][0] + 5
    c.store.transport["time"] = f / e.motion.fps
    app = FakeApp(c.store)
    before = [p["points"][0] for p in pf.plant_markers(app) if p["kind"] == "points"]
    cps = run_line(c, "root_path 07_01.amc")["result"]["control_points"]
    assert run_line(c, f"move_control_point 07_01.amc 1 {cps[1][0] + 0.4!r} {cps[1][1] - 0.3!r}")["ok"]
    e = c.store.get("07_01.amc")
    after = [p["points"][0] for p in pf.plant_markers(app) if p["kind"] == "points"]
    from mocapviewer.core import cache
    assert "panel_foot_points" not in cache._MEMO.get(e.motion, {})  # not the whole take's signals
    mpu = e.motion.skeleton.metres_per_unit
    x = pf.foot_points_of(e.motion)["points"]["left_heel"][f] * mpu  # (the whole take's, to compare)
    ring = min(after, key=lambda w: np.hypot(w[0] - x[0], w[2] - x[2]))
    assert np.hypot(ring[0] - x[0], ring[2] - x[2]) < 1e-6  # under the moved heel
    assert abs(ring[1] - min(before, key=lambda w: abs(w[1] - ring[1]))[1]) < 0.01  # on the same floor


def test_no_marker_under_a_drag_and_the_track_shows_it():
    """137_16's dragging left forefoot: its toe lane is in contact there but holds nothing --
    no marker (``planted_at``), a striped lower half on the lane (``lane_runs(.., "drag")``);
    the same lane's held frames have their marker."""
    from mocapviewer.console import Context, run_line
    from mocapviewer.store import MotionStore
    c = Context(MotionStore())
    assert run_line(c, f"load {ASSETS / '137.asf'} {ASSETS / '137_16.amc'}")["ok"]
    e = c.store.get("137_16.amc")
    fp = e.effective_footplants()
    r = run_line(c, "print_footplants 137_16.amc")["result"]
    s, t = max(fp["left_drag"], key=lambda iv: iv[1] - iv[0])
    mid = (s + t) // 2
    assert any(a <= mid <= b for a, b in fp["left_toe"]) and "left_toe" not in pf.planted_at(fp, mid)
    assert (s, t) in pf.lane_runs(r, "left_toe", "drag")
    assert not any(a <= mid <= b for a, b in pf.lane_runs(r, "left_heel", "drag"))  # (not in the heel lane)
    held = next(a for a, b in fp["left_toe"] if a <= s <= b)  # the plant the drag follows: held at its start
    assert "left_toe" in pf.planted_at(fp, held + 1)


def test_the_track_shows_the_motions_events_and_pivots():
    """What the panel draws for a loaded motion (``result_of`` -> ``lane_ticks``,
    ``lane_runs``): a tick at every interval bound that is an event (not the clip's edges),
    and a pivot at the end of every full toe plant."""
    from mocapviewer.console import Context, run_line
    from mocapviewer.console import cmd_footplants as cfp
    from mocapviewer.store import MotionStore
    c = Context(MotionStore())
    assert run_line(c, f"load {A07} {M1}")["ok"]
    e = c.store.get("07_01.amc")
    n = e.motion.n_frames
    r = cfp.result_of(e)
    for part in ("left_heel", "left_toe", "right_heel", "right_toe"):
        ivs = e.effective_footplants()[part]
        bounds = sorted([a for a, _ in ivs if a > 0] + [b for _, b in ivs if b < n - 1])
        assert [f for f, _ in pf.lane_ticks(r, part)] == bounds, part
        if part.endswith("toe"):  # one pivot ending each full toe plant (not cut by the clip's end)
            pivots = pf.lane_runs(r, part)
            full = [b for _, b in ivs if b < n - 1]
            assert [t for _, t in pivots] == full and len(full) >= 2, (part, pivots, ivs)
        else:
            assert pf.lane_runs(r, part) == []


def test_a_pivoting_toe_is_marked_under_its_tip():
    """While the foot pivots on its toe tip (after ball off) the toe's marker lies under the tip,
    not under the lifted ball; before ball off under the ball."""
    from mocapviewer.console import Context, run_line
    from mocapviewer.store import MotionStore
    from mocapviewer.store import evaluate as ev
    c = Context(MotionStore())
    assert run_line(c, f"load {A07} {M1}")["ok"]
    e = c.store.get("07_01.amc")
    app = FakeApp(c.store)
    pts = pf.foot_points_of(e.motion)["points"]
    mpu = e.motion.skeleton.metres_per_unit
    tip_run = next(x for x in ev.contact(e)["left"] if x[2] == "tip" and x[0] > 0)
    ball_run = next(x for x in ev.contact(e)["left"] if x[2] in ("ball", "flat") and x[0] > 0)
    for (s, t, what), point in ((tip_run, "left_tip"), (ball_run, "left_toe")):
        f = (s + t) // 2
        c.store.transport["time"] = f / e.motion.fps
        assert pf.marker_point(ev.contact(e), "left_toe", f) == point
        want = pts[point][f] * mpu
        other = pts["left_toe" if point == "left_tip" else "left_tip"][f] * mpu
        marks = [p["points"][0] for p in pf.plant_markers(app) if p["kind"] == "points"]
        assert any(np.hypot(*(p[[0, 2]] - want[[0, 2]])) < 0.01 for p in marks), (what, marks, want)
        assert np.hypot(*(want[[0, 2]] - other[[0, 2]])) > 0.03  # the two points are apart there


# ------------------------------------------------------------------ the real panel
def test_gui_track_edits_are_undoable_commands(xdisplay, user_dirs):
    pytest.importorskip("imgui_bundle")
    from imgui_bundle import imgui
    from imgui_bundle.immapp import testing
    from mocapviewer.app.viewer import App

    app = App([(A07, M1)], remote=False)
    seen = {}

    def at(ctx, x, y):  # the mouse over (x, y), a frame drawn
        ctx.mouse_move_to_pos(imgui.ImVec2(x, y))
        ctx.yield_(1)

    def test(ctx):
        store = app.store
        name = "07_01.amc"
        app.set_panel_open(pf.TITLE, True)
        ctx.yield_(4)
        e = store.get(name)
        before = [list(iv) for iv in e.effective_footplants()["left_heel"]]
        seen["before"] = before
        g = pf.lane_geometry()
        x0, y0, x1, y1 = g["left_heel"]
        ym = (y0 + y1) / 2
        n0 = len(store.history())
        xe = pf.frame_to_x(before[0][1] + 0.5)
        # 0. a click (no move) just by that edge, inside its grab zone: the clock moves, the lane does not
        at(ctx, xe + 4, ym)
        ctx.mouse_click(0)
        ctx.yield_(2)
        seen["click_lane"] = [list(iv) for iv in store.get(name).effective_footplants()["left_heel"]]
        seen["click_steps"] = len(store.history()) - n0
        seen["click_clock"] = app.frame_of(name)
        # 1. drag the end edge of the first left-heel interval 30 px to the right
        at(ctx, xe, ym)
        ctx.mouse_down(0)
        at(ctx, xe + 15, ym)
        at(ctx, xe + 30, ym)
        ctx.mouse_up(0)
        ctx.yield_(2)
        seen["after_drag"] = [list(iv) for iv in store.get(name).effective_footplants()["left_heel"]]
        seen["drag_steps"] = len(store.history()) - n0
        seen["drag_cmd"] = store.history()[-1] if store.history() else ""
        # 2. double-click an empty stretch of the right-toe lane: a new interval
        rt = store.get(name).effective_footplants()["right_toe"]
        gap = (rt[0][1] + rt[1][0]) // 2
        _, ry0, _, ry1 = pf.lane_geometry()["right_toe"]
        n1 = len(store.history())
        at(ctx, pf.frame_to_x(gap), (ry0 + ry1) / 2)
        ctx.mouse_double_click(0)
        ctx.yield_(2)
        rt2 = store.get(name).effective_footplants()["right_toe"]
        seen["added"] = [iv for iv in rt2 if iv not in rt]
        seen["add_steps"] = len(store.history()) - n1
        seen["gap"] = gap
        # 3. right-click that interval and delete it from the menu
        n2 = len(store.history())
        at(ctx, pf.frame_to_x(gap), (ry0 + ry1) / 2)
        ctx.mouse_click(1)
        ctx.yield_(2)
        s, t = seen["added"][0] if seen["added"] else (0, 0)
        ctx.item_click(f"//$FOCUSED/delete right_toe {s}-{t}")
        ctx.yield_(2)
        seen["after_delete"] = store.get(name).effective_footplants()["right_toe"]
        seen["delete_steps"] = len(store.history()) - n2
        # 4. re-detect (the method combo shows "auto")
        ctx.set_ref(pf.TITLE)
        n3 = len(store.history())
        ctx.item_click("re-detect")
        ctx.yield_(2)
        seen["redetect_steps"] = len(store.history()) - n3
        seen["method"] = store.get(name).plants.method
        # the zoom slider narrows the frames shown around the clock
        z0 = pf._ui["zoom"]
        pf._ui["zoom"] = 4.0
        ctx.yield_(2)
        f0, f1 = pf.lane_geometry()["frames"]
        seen["zoomed_span"] = f1 - f0 + 1
        # zoomed in, a double-click away from the view's centre adds there too (its first click
        # moves the clock; the view must not scroll under the second)
        rt = store.get(name).effective_footplants()["right_toe"]
        free = [f for f in range(int(f0) + 3, int(f0 + 0.3 * (f1 - f0))) if not any(s - 2 <= f <= t + 2 for s, t in rt)]
        seen["free"] = free
        if free:
            _, ry0, _, ry1 = pf.lane_geometry()["right_toe"]
            n4 = len(store.history())
            at(ctx, pf.frame_to_x(free[0]), (ry0 + ry1) / 2)
            ctx.mouse_double_click(0)
            ctx.yield_(2)
            rt4 = store.get(name).effective_footplants()["right_toe"]
            seen["zoomed_added"] = [iv for iv in rt4 if iv not in rt]
            seen["zoomed_steps"] = len(store.history()) - n4
        pf._ui["zoom"] = z0
        ctx.yield_(1)
        seen["errors"] = [t for t, k in app.console.lines if k == "err"]
        # undo everything back to the start
        for _ in range(len(store.history()) - n0):
            store.undo()
        seen["restored"] = store.get(name).effective_footplants()["left_heel"]
        ctx.yield_(1)

    testing.run(test_function=test, runner_params=app.runner_params(), add_ons_params=app.addons(),
                run_speed=testing.TestRunSpeed.fast)
    b, a = seen["before"], seen["after_drag"]
    assert seen["click_lane"] == b and seen["click_steps"] == 0, seen  # a click by an edge moves no edge ...
    assert abs(seen["click_clock"] - (b[0][1] + 1)) <= 6, seen  # ... it moves the clock there
    assert a[0][0] == b[0][0] and a[0][1] > b[0][1] + 3, (b, a)
    assert a[1:] == b[1:]
    assert seen["drag_steps"] == 1 and seen["drag_cmd"].startswith("set_footplants 07_01.amc left_heel ")
    assert seen["add_steps"] == 1 and len(seen["added"]) == 1
    s, t = seen["added"][0]
    assert s <= seen["gap"] <= t
    assert seen["delete_steps"] == 1 and seen["added"][0] not in seen["after_delete"]
    assert seen["redetect_steps"] == 1
    assert 70 <= seen["zoomed_span"] <= 90  # 316 frames / 4
    assert seen["free"], "no free frame in the zoomed view's first third"
    assert seen["zoomed_steps"] == 1 and len(seen["zoomed_added"]) == 1, seen
    s, t = seen["zoomed_added"][0]
    assert s <= seen["free"][0] <= t
    assert seen["restored"] == b
    assert not seen["errors"], seen["errors"]


def test_gui_plants_the_clean_up_let_go_are_marked_on_their_lanes(xdisplay, user_dirs, tmp_path):
    """A path bend whose clean-up lets plants go (they slide more than 30 cm): the lanes mark
    those plants (not held), on the re-timed motion's frames, and the panel's picture shows
    the amber outline there."""
    pytest.importorskip("imgui_bundle")
    from imgui_bundle.immapp import testing
    from PIL import Image
    from mocapviewer.app.viewer import App
    app = App([(A07, M1)], remote=False)
    seen = {}

    def test(ctx):
        name = "07_01.amc"
        assert app.run(["root_path", name, "1.5", "speed"])["ok"]
        r = app.run(["move_control_point", name, "4", "0.5", "3.5"])
        assert r["ok"] and "let go" in r["text"], r
        app.set_panel_open(pf.TITLE, True)
        app.scrub_to(name, 150)
        ctx.yield_(4)
        seen["marked"] = {k: [v[:2] for v in vs] for k, vs in pf._ui["let_go"].items()}
        seen["lanes"] = app.store.get(name).effective_footplants()
        seen["geometry"] = pf.lane_geometry()
        app.screenshot(str(tmp_path / "lanes.png"))
        ctx.yield_(3)

    testing.run(test_function=test, runner_params=app.runner_params(), add_ons_params=app.addons(),
                run_speed=testing.TestRunSpeed.fast)
    marked, lanes = seen["marked"], seen["lanes"]
    assert marked.get("left_toe") and marked.get("right_toe"), marked
    for part, ivs in marked.items():
        assert all(iv in [list(x) for x in lanes[part]] for iv in ivs), (part, ivs, lanes[part])
    # the amber outline's pixels on the left toe lane, over a let-go plant in view
    img = np.asarray(Image.open(tmp_path / "lanes.png").convert("RGB")).astype(int)
    x0, y0, x1, y1 = seen["geometry"]["left_toe"]
    f0, f1 = seen["geometry"]["frames"]
    a, b = next((a, b) for a, b in marked["left_toe"] if b >= f0 and a <= f1)
    xa = int(x0 + (max(a, f0) - f0 + 0.5) / (f1 - f0 + 1) * (x1 - x0)) + 4
    xb = int(x0 + (min(b, f1) - f0 + 0.5) / (f1 - f0 + 1) * (x1 - x0)) - 4
    row = img[int(y0) + 1, xa:xb]  # the outline's top edge
    amber = (row[:, 0] > 200) & (row[:, 1] > 150) & (row[:, 1] < 220) & (row[:, 2] < 120)
    assert amber.mean() > 0.5, row[:5]


def test_gui_the_panel_sets_the_detectors_thresholds(xdisplay, user_dirs):
    """The Foot plants panel's thresholds: a value typed detects again with it (one undo
    step, said in the panel's source line), re-detect keeps it, "defaults" takes it away."""
    pytest.importorskip("imgui_bundle")
    from imgui_bundle.immapp import testing
    from mocapviewer.app.viewer import App
    app = App([(A07, M1)], remote=False, settings={"window_size": [1600, 900]})
    seen = {}

    def test(ctx):
        store = app.store
        app.set_panel_open(pf.TITLE, True, front=True)
        ctx.yield_(4)
        ctx.set_ref(pf.TITLE)
        ctx.item_open("thresholds##fp")
        ctx.yield_(2)
        n0 = len(store.history())
        ctx.item_input_value("thresholds##fp/height##fp", 0.012)
        ctx.yield_(3)
        e = store.get("07_01.amc")
        seen["typed"] = (dict(e.plants.params), len(store.history()) - n0, pf.plant_source(e))
        ctx.item_click("re-detect")
        ctx.yield_(3)
        seen["redetected"] = dict(store.get("07_01.amc").plants.params)
        ctx.item_click("thresholds##fp/defaults##fp")
        ctx.yield_(3)
        seen["defaults"] = dict(store.get("07_01.amc").plants.params)

    testing.run(test_function=test, runner_params=app.runner_params(), add_ons_params=app.addons(),
                run_speed=testing.TestRunSpeed.fast)
    params, steps, source = seen["typed"]
    assert params == {"height": 0.012} and steps == 1 and "height 0.012" in source, seen
    assert seen["redetected"] == {"height": 0.012} and seen["defaults"] == {}, seen


def test_a_frame_s_foot_points_are_read_from_the_whole_take_once_it_was_played():
    """The plant rings' foot points: a frame's own forward kinematics for a motion whose whole
    take has none yet (a drag's), the whole take's kept beside it once it has (playing: a
    look-up a frame, not a forward kinematics a frame per motion); the same points."""
    import numpy as np
    import mocapviewer
    from mocapviewer.core import cache
    fresh = mocapviewer.load(A07, M1)
    one = pf.foot_points_at(fresh, 120)
    assert not fresh.fk_cached and "panel_foot_at" not in cache._MEMO.get(fresh, {})
    played = mocapviewer.load(A07, M1)
    played.fk()
    kept = pf.foot_points_at(played, 120)
    assert "panel_foot_at" in cache._MEMO.get(played, {})
    assert one.keys() == kept.keys() and all(np.allclose(one[k], kept[k], atol=1e-9) for k in one)
