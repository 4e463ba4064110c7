"""Project files: the whole document saved and opened again gives every current motion back
exactly; a missing or changed source, a newer schema, a damaged or hand-edited file give
one-line errors and the rest still opens; writes are atomic and never over a source."""
from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from mocapviewer.console import Context, run_line
from mocapviewer.store import MotionStore

from mocapviewer.analysis import footplants as fp
from conftest import ASSETS, ROOT, SHARED, context_in, needs_shared, ok, shared_pairs


def snapshot(store) -> dict:
    """Everything a project must bring back, comparable."""
    out = {}
    for n, e in store.motions.items():
        out[n] = {"channels": e.motion.channels.copy(), "fps": e.motion.fps, "edits": [x.key for x in e.edits],
                  "enabled": [x.enabled for x in e.edits], "display": e.display, "plants": e.plants,
                  "stances": e.stances, "plants_now": e.effective_footplants(),
                  "recipe": (e.recipe.kind, e.recipe.inputs, e.recipe.params) if e.recipe else None}
    out["_averaged"] = {a.id: (a.name, a.source, a.data.to_text()) for a in store.averaged.values()}
    out["_selected"] = store.selected
    out["_settings"] = dict(store.settings)
    return out


def same(a: dict, b: dict, tol=1e-9):
    assert set(a) == set(b)
    for n in a:
        if n.startswith("_"):
            assert a[n] == b[n], n
            continue
        x, y = a[n], b[n]
        assert np.abs(x["channels"] - y["channels"]).max() <= tol, n
        for k in x:
            if k != "channels":
                assert x[k] == y[k], (n, k)


def reopen(path) -> Context:
    c = Context(MotionStore())
    r = run_line(c, f"open_project {path}")
    assert r["ok"], r
    assert not r["result"]["errors"], r
    return c


def every_kind(ctx, name):
    """A chain of edits of every kind on one motion."""
    ok(ctx, f"band_gain {name} SPINE 5-6 3")
    ok(ctx, f"fft_filter {name} LEFT_LEG 0.1")
    cps = ok(ctx, f"root_path {name}")["control_points"]
    x, z = cps[len(cps) // 2]
    ok(ctx, f"move_control_point {name} {len(cps) // 2} {x + 0.3!r} {z - 0.2!r}")
    r = run_line(ctx, f"footskate_cleanup {name}")  # refused (one line) where the legs do not allow IK
    assert r["ok"] or "\n" not in r["error"], r
    ok(ctx, f"set_fps {name} 100")
    ok(ctx, f"edit_enable {name} 1 off")


@pytest.fixture
def work(tmp_path):
    """The bundled samples copied into a project folder, with a document using every record."""
    c = context_in(tmp_path, "07.asf", "07_01.amc", "07_02.amc", "137.asf", "137_16.amc")
    ok(c, "load 07.asf 07_01.amc")
    ok(c, "load 07.asf 07_02.amc")
    ok(c, "load 137.asf 137_16.amc")
    every_kind(c, "07_01.amc")
    ok(c, "left_heel_strikes 07_02.amc 60 110 190 240")
    ok(c, "detect_footplants 07_02.amc knee")
    ok(c, "average_motion 137_16.amc as drunk")
    ok(c, "left_stances 07_02.amc 59 190")
    ok(c, "blend_motion 07_02.amc drunk LOWER 0.6 as blended")
    ok(c, "load 07.asf 07_01.amc as w1")
    ok(c, "transition 07_02.amc w1 150 40 as tr")
    ok(c, "build_graph 07_02.amc w1 0.08")
    ok(c, "graph_walk 3 seed 2 as walk")
    ok(c, "color 07_02.amc 0.2 0.4 0.6")
    ok(c, "offset 137_16.amc 1.5 -2")
    ok(c, "show tr off")
    ok(c, "select 07_02.amc")
    ok(c, "clamp_limits off")
    return c, tmp_path


def test_save_and_open_gives_the_document_back_exactly(work):
    c, folder = work
    want = snapshot(c.store)
    r = ok(c, "save_project p.mvproj")
    assert r["motions"] == 7 and not c.store.dirty
    d = json.loads((folder / "p.mvproj").read_text())
    assert d["schema"] == 1 and d["motions"][0]["source"]["amc"]["path"] == "07_01.amc"  # relative
    assert len(d["motions"][0]["source"]["amc"]["sha256"]) == 64
    c2 = reopen(folder / "p.mvproj")
    same(want, snapshot(c2.store))
    assert c2.store.graph is not None and not c2.store.dirty and not c2.store.can_undo()
    assert ok(c2, "edits blended")["stale"] == [] and ok(c2, "edits walk")["stale"] == []
    ok(c2, "undo") if c2.store.can_undo() else None
    # the project folder moved elsewhere: relative paths still find the sources
    moved = folder.parent / "moved"
    shutil.copytree(folder, moved)
    same(want, snapshot(reopen(moved / "p.mvproj").store))


def test_a_stale_derived_motion_stays_stale_and_its_channels_are_kept(work):
    c, folder = work
    ok(c, "band_gain 07_02.amc lfemur.rx 6 3")  # blended and tr go stale
    assert ok(c, "edits blended")["stale"]
    want = snapshot(c.store)
    ok(c, "save_project p.mvproj")
    c2 = reopen(folder / "p.mvproj")
    same(want, snapshot(c2.store))
    assert ok(c2, "edits blended")["stale"] and ok(c2, "edits tr")["stale"]
    # the same reasons: only the input that had changed (tr's w1 did not)
    for n in ("blended", "tr"):
        assert ok(c2, f"edits {n}")["stale"] == ok(c, f"edits {n}")["stale"], n
    assert ok(c2, "edits tr")["stale"] == ["07_02.amc has changed"]
    ok(c2, "rebuild blended")
    assert ok(c2, "edits blended")["stale"] == []


def test_inherited_drags_survive_a_project_and_a_users_toe_lane(tmp_path):
    """A blend into the drunk walk inherits its plants with their drags (the forefoot sliding:
    contact, not held); saved and opened again they are the same, and a user's toe lane on the
    blend keeps only the drags it covers."""
    c = context_in(tmp_path, "07.asf", "07_02.amc", "137.asf", "137_16.amc")
    ok(c, "load 137.asf 137_16.amc")
    ok(c, "load 07.asf 07_02.amc")
    ok(c, "average_motion 07_02.amc as av")
    ok(c, "blend_motion 137_16.amc av LOWER 0.5 as b")
    r0 = ok(c, "print_footplants b")
    assert r0["left_drag"] and r0["source"] == "inherited from 137_16.amc"
    ok(c, "save_project p.mvproj")
    c2 = reopen(tmp_path / "p.mvproj")
    r1 = ok(c2, "print_footplants b")
    assert {p: r1[p] for p in fp.PLANT_PARTS} == {p: r0[p] for p in fp.PLANT_PARTS}
    ok(c2, "set_footplants b left_toe 700 740")
    r2 = ok(c2, "print_footplants b")
    assert r2["left_drag"] and all(700 <= s <= e <= 740 for s, e in r2["left_drag"])
    assert r2["right_drag"] == r0["right_drag"]  # (inherited: nothing is read again)


def test_the_user_pins_a_skid_and_the_project_keeps_it(tmp_path):
    """07_01 on 137's skeleton skids its left heel at 61-62 and 192-193 (contact, not held).
    A user who wants it pinned sets the skid part empty: the clean-up's holds then start at the
    strikes; saved and opened again the override stays; cleared, the skids are back."""
    c = context_in(tmp_path, "137.asf", "07_01.amc")
    ok(c, "load 137.asf 07_01.amc")
    r0 = ok(c, "print_footplants 07_01.amc")
    assert r0["left_skid"] == [[61, 62], [192, 193]]
    assert fp.holds(r0)["left_heel"][0][0] == 63
    ok(c, "set_footplants 07_01.amc left_skid")
    r1 = ok(c, "print_footplants 07_01.amc")
    assert r1["left_skid"] == [] and fp.holds(r1)["left_heel"][0][0] == 61
    ok(c, "save_project p.mvproj")
    r2 = ok(reopen(tmp_path / "p.mvproj"), "print_footplants 07_01.amc")
    assert r2["left_skid"] == [] and r2["left_heel"] == r0["left_heel"]
    ok(c, "clear_strikes 07_01.amc left_skid")
    assert ok(c, "print_footplants 07_01.amc")["left_skid"] == r0["left_skid"]


@pytest.mark.parametrize("lane,words", [
    ({"left_skid": [[60, 61]], "nonsense": [[1, 2]]}, "unknown part 'nonsense'"),
    ({"left_heel": [[10, 40], [30, 50]]}, "intervals 10 40 and 30 50 overlap"),
    ({"left_toe": [[300, 400]]}, "runs past the motion's last frame (315)"),
])
def test_a_hand_edited_projects_bad_foot_plants_are_named(tmp_path, lane, words):
    """A project whose foot-plant overrides name an unknown part, overlap or run past the
    motion's frames: one line naming the motion's place, the part and what is wrong; the
    motion is not opened with them."""
    c = context_in(tmp_path, "137.asf", "07_01.amc")
    ok(c, "load 137.asf 07_01.amc")
    ok(c, "save_project p.mvproj")
    d = json.loads((tmp_path / "p.mvproj").read_text())
    d["motions"][0]["footplants"]["overrides"] = lane
    (tmp_path / "q.mvproj").write_text(json.dumps(d))
    c2 = Context(MotionStore())
    r = run_line(c2, f"open_project {tmp_path / 'q.mvproj'}")
    text = r.get("error") or " ".join(r["result"]["errors"])
    assert words in text and "\n" not in text, r
    assert "07_01.amc" not in c2.store.motions


def test_a_missing_source_is_named_and_the_rest_opens(work):
    c, folder = work
    ok(c, "save_project p.mvproj")
    (folder / "137_16.amc").rename(folder / "gone.amc")
    c2 = Context(MotionStore())
    r = ok(c2, f"open_project {folder / 'p.mvproj'}")
    assert len(r["errors"]) == 1 and "137_16.amc" in r["errors"][0] and "missing" in r["errors"][0]
    assert "\n" not in r["errors"][0]
    assert "07_01.amc" in c2.store.motions and "137_16.amc" not in c2.store.motions
    assert "blended" in c2.store.motions  # its channels are in the project
    rows = {r["name"]: r for r in ok(c2, "print_averaged_motions")}
    assert rows["drunk"]["stale"] == ["137_16.amc is gone"]  # the averaged motion's input is gone


def test_a_motion_that_cannot_open_is_kept_when_the_project_is_saved_again(work):
    """Opening a project whose source is missing (a drive not mounted) and saving it again must
    not drop that motion's record: it is written back as it was (also to another folder), and
    comes back whole, edits and all, once its file is back."""
    c, folder = work
    ok(c, "band_gain 137_16.amc SPINE 2 2")
    ok(c, "save_project p.mvproj")
    before = snapshot(c.store)["137_16.amc"]
    (folder / "137_16.amc").rename(folder / "gone.amc")
    c2 = Context(MotionStore())
    ok(c2, f"open_project {folder / 'p.mvproj'}")
    rows = {r["name"]: r for r in ok(c2, "list")}
    assert rows["137_16.amc"]["open"] is False and "missing" in rows["137_16.amc"]["reason"]
    ok(c2, "band_gain 07_01.amc SPINE 1 2")  # work goes on with what opened
    r = run_line(c2, "transition 07_01.amc 07_02.amc 150 40 as 137_16.amc")  # its name stays its own
    assert not r["ok"] and "could not open" in r["error"] and "137_16.amc" not in c2.store.motions, r
    r = run_line(c2, f"save_project {folder / 'p.mvproj'}")
    assert r["ok"] and r["result"]["kept"] == ["137_16.amc"] and "could not open" in r["text"], r
    (folder / "sub").mkdir()
    ok(c2, f"save_project {folder / 'sub' / 'q.mvproj'}")  # its paths are written for the new folder
    (folder / "gone.amc").rename(folder / "137_16.amc")
    for p in (folder / "p.mvproj", folder / "sub" / "q.mvproj"):
        c3 = reopen(p)
        after = snapshot(c3.store)
        same({"137_16.amc": before}, {"137_16.amc": after["137_16.amc"]})
        assert c3.store.doc.unopened == ()


def test_a_kept_motion_opens_again_with_its_edits_from_where_it_is_now(work):
    """The file found elsewhere: loading it under the kept motion's name (as it was named)
    or ``reopen NAME FILES`` opens the kept record with its edits, in its place in the list;
    no other load takes its name; ``close`` drops it (undoable)."""
    c, folder = work
    ok(c, "band_gain 137_16.amc SPINE 2 2")
    ok(c, "save_project p.mvproj")
    order = list(c.store.motions)
    before = snapshot(c.store)["137_16.amc"]
    (folder / "away").mkdir()
    (folder / "137_16.amc").rename(folder / "away" / "137_16.amc")
    c2 = Context(MotionStore())
    ok(c2, f"open_project {folder / 'p.mvproj'}")
    names = list(c2.store.motions)
    r = run_line(c2, f"load {folder / '07.asf'} {folder / '07_01.amc'} as 137_16.amc")  # another take, named so:
    assert not r["ok"] and "could not open" in r["error"] and "anyway" in r["error"], r  # refused (a name given)
    assert list(c2.store.motions) == names and c2.store.unopened_named("137_16.amc") is not None
    edited = folder / "away2" / "137_16.amc"
    edited.parent.mkdir()
    edited.write_text((folder / "away" / "137_16.amc").read_text() + "# a comment added later\n")
    r = run_line(c2, f"load {folder / '137.asf'} {edited}")  # other content under its file's name: beside it
    assert r["ok"] and r["result"]["name"] == "137_16(2).amc" and "not the project's" in r["text"], r
    assert c2.store.unopened_named("137_16.amc") is not None
    ok(c2, "undo")
    r = run_line(c2, f"reopen 137_16.amc {folder / '137.asf'} {edited}")  # other content: refused ...
    assert not r["ok"] and "anyway" in r["error"] and c2.store.unopened_named("137_16.amc") is not None, r
    r = run_line(c2, f"reopen 137_16.amc {folder / 'a.bvh'}")  # ... and another kind
    assert not r["ok"] and "same kind" in r["error"], r
    r = run_line(c2, f"reopen 137_16.amc {folder / '137.asf'} {edited} anyway")  # ... unless asked: said
    assert r["ok"] and r["result"]["reopened"] and any("changed" in w for w in r["result"]["warnings"]), r
    ok(c2, "undo")
    assert c2.store.unopened_named("137_16.amc") is not None
    assert c2.store.unique_name("137_16.amc") == "137_16(2).amc"  # its name stays its own
    r = run_line(c2, f"load {folder / '137.asf'} {folder / 'away' / '137_16.amc'}")  # found: loaded as it was named
    assert r["ok"] and r["result"]["reopened"] and not r["result"]["warnings"], r
    assert list(c2.store.motions) == order
    same({"137_16.amc": before}, {"137_16.amc": snapshot(c2.store)["137_16.amc"]}, tol=1e-12)
    ok(c2, "undo")
    r = run_line(c2, f"reopen 137_16.amc {folder / 'away' / '137_16.amc'}")  # its subject's ASF beside it? no: 137.asf
    assert not r["ok"] and "137_16.amc" in r["error"], r
    ok(c2, f"reopen 137_16.amc {folder / '137.asf'} {folder / 'away' / '137_16.amc'}")
    assert c2.store.doc.unopened == () and list(c2.store.motions) == order
    ok(c2, "undo")
    r = run_line(c2, "close 137_16.amc")
    assert r["ok"] and "could not open" in r["text"] and c2.store.doc.unopened == (), r
    ok(c2, "undo")
    assert [u.name for u in c2.store.doc.unopened] == ["137_16.amc"]
    rows = ok(c2, "list")
    assert [r["name"] for r in rows] == order and rows[order.index("137_16.amc")]["open"] is False  # in its place
    assert all(set(r) == set(rows[0]) for r in rows)  # one shape of row


def test_a_changed_source_opens_with_a_warning(work):
    c, folder = work
    ok(c, "save_project p.mvproj")
    with open(folder / "07_02.amc", "a") as fh:
        fh.write("# a comment added later\n")
    c2 = Context(MotionStore())
    r = ok(c2, f"open_project {folder / 'p.mvproj'}")
    assert not r["errors"] and any("07_02.amc" in w and "changed" in w for w in r["warnings"])
    assert "07_02.amc" in c2.store.motions


def test_a_motion_saved_over_its_own_source_starts_from_it(work):
    """``save M SOURCE overwrite``: M then starts from the file written, its layers folded in
    (kept on the old source, the next project applied them again to the file holding them: a
    gain of 1.5 became 2.25).  Another motion read from that file is said as changed; undo
    gives M its layers back."""
    c, folder = work
    ok(c, "transition 07_01.amc 07_02.amc 100 20 as t1")
    ok(c, "band_gain 07_01.amc SPINE 5-6 3")  # t1 is made from 07_01 before this: stale
    assert ok(c, "edits t1")["stale"]
    old = c.store.get("07_01.amc")
    before, fps = old.motion.channels.copy(), old.motion.fps
    assert old.edits and fps == 100.0  # (set_fps 100 in every_kind: an AMC states no rate)
    r = ok(c, "save 07_01.amc 07_01.amc overwrite")
    e = c.store.get("07_01.amc")
    assert e.edits == () and e.motion.fps == fps and "its edit layers folded in" in r  # (the AMC states its rate)
    assert e.source.fps == fps
    assert np.abs(e.motion.channels - before).max() < 1e-5  # (the AMC's six decimals)
    assert ok(c, "edits t1")["stale"]  # still made from another 07_01
    w = ok(c, "save_project p.mvproj")["warnings"]
    assert len(w) == 1 and "07_01.amc has changed on disk" in w[0], w  # w1 was read from the old file
    import hashlib
    digest = {m["name"]: m["source"]["amc"]["sha256"] for m in json.loads((folder / "p.mvproj").read_text())["motions"]
              if m["name"] in ("07_01.amc", "w1")}
    assert digest["07_01.amc"] == hashlib.sha256((folder / "07_01.amc").read_bytes()).hexdigest() != digest["w1"]
    c2 = reopen(folder / "p.mvproj")
    again = c2.store.get("07_01.amc")
    assert np.abs(again.motion.channels - e.motion.channels).max() < 1e-9 and again.motion.fps == fps
    assert ok(c2, "edits t1")["stale"]
    c.store.undo()
    assert c.store.get("07_01.amc").edits and np.abs(c.store.get("07_01.amc").motion.channels - before).max() == 0


def test_a_bvh_saved_over_itself_keeps_the_unit_it_was_set_to(tmp_path):
    """set_units then save over the source: the motion read back is in the unit set (it went
    back to the guessed one, the character ten times its size)."""
    src = ROOT / "tests" / "data" / "bvh" / "cgspeed_02_01_first10.bvh"
    shutil.copy(src, tmp_path / "x.bvh")
    (tmp_path / "x.bvh").chmod(0o644)
    c = context_in(tmp_path)
    ok(c, "load x.bvh")
    ok(c, "set_units x.bvh mm")
    mpu = c.store.get("x.bvh").motion.skeleton.metres_per_unit
    ok(c, "save x.bvh x.bvh overwrite")
    assert c.store.get("x.bvh").motion.skeleton.metres_per_unit == mpu == 0.001


@pytest.mark.parametrize("how", ["another take copied over it", "another motion saved over it"])
def test_a_source_changed_after_it_was_read_is_said_at_the_save_and_at_the_open(work, how):
    """The project records a source as it was read, not as it is when the project is saved: a
    file replaced on disk in between (another take copied over it; another motion saved over
    it) is said at the save, and the project's open says the file differs, where the project
    saved after the change had recorded the new file and opened it silently with the edits on it."""
    c, folder = work
    read = (folder / "07_01.amc").read_bytes()
    if how == "another take copied over it":
        shutil.copyfile(folder / "07_02.amc", folder / "07_01.amc")
    else:
        ok(c, "save 07_02.amc 07_01.amc overwrite")
    assert (folder / "07_01.amc").read_bytes() != read
    r = ok(c, "save_project p.mvproj")
    assert len(r["warnings"]) == 1 and str(folder / "07_01.amc") in r["warnings"][0], r["warnings"]
    refs = [m["source"] for m in json.loads((folder / "p.mvproj").read_text())["motions"] if m["name"] == "07_01.amc"]
    import hashlib
    assert refs[0]["amc"]["sha256"] == hashlib.sha256(read).hexdigest() and refs[0]["amc"]["size"] == len(read)
    r = ok(Context(MotionStore()), f"open_project {folder / 'p.mvproj'}")
    assert [w for w in r["warnings"] if "07_01.amc" in w and "changed since the motion was read" in w], r["warnings"]
    assert ok(c, "save_project p.mvproj")["warnings"]  # said at every save while the file differs
    (folder / "again").mkdir()
    (folder / "07_01.amc").unlink()  # gone: said as missing, not as changed
    r = ok(c, "save_project p.mvproj")
    assert len(r["warnings"]) == 1 and "is missing since it was read" in r["warnings"][0], r["warnings"]
    c3 = context_in(folder / "again")
    ok(c3, f"load {folder / '07.asf'} {folder / '07_02.amc'}")
    assert ok(c3, "save_project q.mvproj")["warnings"] == []  # (a file unchanged since it was read: nothing)


@pytest.mark.parametrize("edit,words", [
    (lambda d: d.update(schema=3), "newer mocapviewer"),
    (lambda d: d.update(format="something"), "not a mocapviewer project"),
    (lambda d: d.update(schema="1"), "whole-number"),
])
def test_bad_projects_are_one_line_errors(work, edit, words):
    c, folder = work
    ok(c, "save_project p.mvproj")
    d = json.loads((folder / "p.mvproj").read_text())
    edit(d)
    (folder / "q.mvproj").write_text(json.dumps(d))
    c2 = Context(MotionStore())
    r = run_line(c2, f"open_project {folder / 'q.mvproj'}")
    assert not r["ok"] and words in r["error"] and "\n" not in r["error"] and "q.mvproj" in r["error"], r
    assert not c2.store.motions


def test_damaged_and_hand_edited_projects(work):
    c, folder = work
    ok(c, "save_project p.mvproj")
    text = (folder / "p.mvproj").read_text()
    (folder / "cut.mvproj").write_text(text[: len(text) // 2])
    r = run_line(Context(MotionStore()), f"open_project {folder / 'cut.mvproj'}")
    assert not r["ok"] and "not valid JSON" in r["error"] and "cut.mvproj:" in r["error"] and "\n" not in r["error"]
    (folder / "bin.mvproj").write_bytes(b"\xff\xfe\x00garbage")
    r = run_line(Context(MotionStore()), f"open_project {folder / 'bin.mvproj'}")
    assert not r["ok"] and "\n" not in r["error"]
    d = json.loads(text)
    d["motions"][0]["edits"][0]["kind"] = "warp"  # hand-edited: one motion is bad
    d["motions"][1]["edits"] = [{"kind": "fps", "params": {"fps": float("inf")}}]
    d["motions"][2]["display"]["color"] = "red"
    (folder / "hand.mvproj").write_text(json.dumps(d))
    c2 = Context(MotionStore())
    r = ok(c2, f"open_project {folder / 'hand.mvproj'}")
    assert len(r["errors"]) == 3 and all("\n" not in e for e in r["errors"])
    assert "07_01.amc" in r["errors"][0] and "07_02.amc" in r["errors"][1] and "137_16.amc" in r["errors"][2]
    assert "blended" in c2.store.motions and "tr" in c2.store.motions


def test_open_refuses_to_drop_unsaved_changes(work):
    c, folder = work
    ok(c, "save_project p.mvproj")
    ok(c, "band_gain 07_01.amc lowerback.ry 6 2")
    assert c.store.dirty
    r = run_line(c, "open_project p.mvproj")
    assert not r["ok"] and "unsaved changes" in r["error"]
    ok(c, "undo")
    assert not c.store.dirty  # back to what was saved
    ok(c, "band_gain 07_01.amc lowerback.ry 6 2")
    ok(c, "open_project p.mvproj discard")
    assert not c.store.dirty


def test_save_never_over_a_source_and_is_atomic(work):
    c, folder = work
    r = run_line(c, "save_project 07_01.amc")
    assert not r["ok"] and ".mvproj" in r["error"]
    before = (folder / "07_01.amc").read_bytes()
    (folder / "x.mvproj").symlink_to(folder / "07_01.amc")
    r = run_line(c, "save_project x.mvproj")
    assert not r["ok"] and "refusing to overwrite" in r["error"]
    assert (folder / "07_01.amc").read_bytes() == before
    ok(c, "save_project p.mvproj")
    assert not [p for p in folder.iterdir() if p.name.startswith(".p.mvproj")]  # no temp file left
    assert ok(c, "save_project")["path"].endswith("p.mvproj")  # again, to its own file


@needs_shared
def test_every_shared_motion_with_every_kind_of_edit_reopens_exactly(tmp_path):
    c = Context(MotionStore())
    names = []
    for k, (asf, amc) in enumerate(shared_pairs()):
        name = f"m{k}"
        ok(c, f"load {asf} {amc} as {name}")
        r = run_line(c, f"root_path {name}")
        if r["ok"]:  # motions long enough for a path
            every_kind(c, name)
        else:
            ok(c, f"band_gain {name} ALL 1 2")
        names.append(name)
    want = snapshot(c.store)
    ok(c, f"save_project {tmp_path / 'all.mvproj'}")
    same(want, snapshot(reopen(tmp_path / "all.mvproj").store))


@needs_shared
def test_the_thesis_walkthrough_end_state_reopens_exactly(tmp_path):
    from mocapviewer.console import run_script
    store = MotionStore()
    script = (ROOT / "examples" / "thesis_walkthrough.txt").read_text().splitlines()
    assert run_script(script, store=store, cwd=str(ROOT), out=open("/dev/null", "w")) == 0
    want = snapshot(store)
    c = Context(store)
    ok(c, f"save_project {tmp_path / 'thesis.mvproj'}")
    same(want, snapshot(reopen(tmp_path / "thesis.mvproj").store))
    assert SHARED.is_dir()


def test_derived_motions_of_a_bvh_born_motion_reopen_exactly(tmp_path):
    """Blend, transition, graph walk and a blend of the walk, all from a BVH file: their
    skeleton is read again from that BVH (they record no file of their own)."""
    from mocapviewer.io.bvh import write_bvh
    from mocapviewer.io.loader import load
    write_bvh(load(ASSETS / "07.asf", ASSETS / "07_02.amc"), tmp_path / "w.bvh")
    c = Context(MotionStore(), cwd=str(tmp_path))
    ok(c, "load w.bvh")
    ok(c, "average_motion w.bvh as avg")
    ok(c, "blend_motion w.bvh avg ALL 0.5 as mix")
    ok(c, "transition w.bvh w.bvh 150 30 as tr")
    ok(c, "build_graph w.bvh")
    ok(c, "graph_walk 3 seed 1 as walk")
    ok(c, "blend_motion walk avg LOWER 0.3 as mix2")
    want = snapshot(c.store)
    ok(c, "save_project p.mvproj")
    d = json.loads((tmp_path / "p.mvproj").read_text())
    assert [m["source"].get("bvh", {}).get("path") for m in d["motions"]] == ["w.bvh"] * 5
    c2 = reopen(tmp_path / "p.mvproj")
    same(want, snapshot(c2.store))
    for n in ("mix", "tr", "walk", "mix2"):
        assert ok(c2, f"edits {n}")["stale"] == []
        assert c2.store.motions[n].source.skeleton.channel_names == c.store.motions[n].source.skeleton.channel_names
    ok(c2, f"save_project {tmp_path / 'q.mvproj'}")  # and again: the same file
    assert json.loads((tmp_path / "q.mvproj").read_text())["motions"] == d["motions"]


def test_stances_past_the_source_s_end_on_a_lengthened_motion_reopen(tmp_path):
    """Stance frames are frames of the current motion: a speed path edit that lengthens it
    gives frames past the source's end, which a project must open (checked against the
    source, that motion did not open)."""
    c = context_in(tmp_path, "07.asf", "07_02.amc")
    ok(c, "load 07.asf 07_02.amc")
    cps = ok(c, "root_path 07_02.amc 1.5 speed")["control_points"]
    ok(c, f"move_control_point 07_02.amc {len(cps) - 1} {cps[-1][0] + 1.5!r} {cps[-1][1]!r}")
    n = c.store.get("07_02.amc").motion.n_frames
    src = c.store.get("07_02.amc").source.n_frames
    assert n > src + 10
    ok(c, f"left_stances 07_02.amc 100 200 {n - 3}")
    ok(c, "save_project p.mvproj")
    c2 = reopen(tmp_path / "p.mvproj")
    assert c2.store.get("07_02.amc").stances[0] == (100, 200, n - 3)
