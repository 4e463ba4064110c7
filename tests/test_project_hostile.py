"""Hostile project files: every value of a valid saved project replaced by values of other
types and out of range.  Opening never raises an internal error; a bad value is one line
naming the file; whatever opens evaluates (no motion that fails later); a project of which
nothing opens fails the command and leaves the document as it was."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from mocapviewer.console import Context, run_line
from mocapviewer.store import MotionStore

from conftest import context_in, ok

# replacements of a value: other types and out-of-range numbers
HOSTILE = [None, True, -3, 1e300, "fast", [1, 2], {"a": 1}]


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """A small project with a motion holding a layer of every kind, a derived and an averaged motion."""
    folder = tmp_path_factory.mktemp("hostile")
    c = context_in(folder, "07.asf", "07_02.amc")
    ok(c, "load 07.asf 07_02.amc as a")
    ok(c, "set_fps a 60")
    ok(c, "band_gain a lowerback.ry 4-6 3")
    ok(c, "fft_filter a LEFT_LEG 0.2")
    cps = ok(c, "root_path a speed")["control_points"]
    ok(c, f"move_control_point a 2 {cps[2][0] + 0.2!r} {cps[2][1]!r}")
    ok(c, "footskate_cleanup a")
    ok(c, "left_stances a 60 209 351")
    ok(c, "average_motion a as avg")
    ok(c, "blend_motion a avg LOWER 0.5 as mix")
    ok(c, "save_project p.mvproj")
    return folder, json.loads((folder / "p.mvproj").read_text())


def leaves(d, at=()):
    """Every place in the JSON (paths of keys and indices), the stored channels' text left out."""
    yield at
    if isinstance(d, dict):
        for k, v in d.items():
            if k not in ("data",):
                yield from leaves(v, at + (k,))
    elif isinstance(d, list) and len(d) <= 12:
        for i, v in enumerate(d):
            yield from leaves(v, at + (i,))
    elif isinstance(d, list):  # long lists (knots, deltas, gains): the ends
        for i in (0, len(d) - 1):
            yield from leaves(d[i], at + (i,))


def replaced(d, at, v):
    d = json.loads(json.dumps(d))
    x = d
    for k in at[:-1]:
        x = x[k]
    x[at[-1]] = v
    return d


def places(d):
    skip = {("format",), ("schema",)}  # read_project's own checks (tested in test_project.py)
    return [at for at in leaves(d) if at and at not in skip]


def check_open(folder, d, name="q.mvproj"):
    (folder / name).write_text(json.dumps(d))
    c = Context(MotionStore(), cwd=str(folder))
    r = run_line(c, f"open_project {name}")
    if not r["ok"]:
        assert "internal error" not in r["error"] and "\n" not in r["error"] and name in r["error"], r
        assert not c.store.motions
        return c, None
    res = r["result"]
    assert all("\n" not in e and name in e for e in res["errors"] + res["warnings"]), res
    for n, e in c.store.motions.items():  # what opened evaluates and its commands run
        assert e.motion.n_frames > 0
        for line in (f"edits {n}", f"print_footplants {n}"):
            r2 = run_line(c, line)
            assert r2["ok"] or "internal error" not in r2["error"], (line, r2)
    ok(c, "list")
    ok(c, f"save_project {folder / 'again.mvproj'}")
    return c, res


def test_every_value_replaced_by_hostile_ones_never_breaks_the_open(saved):
    folder, d = saved
    n = 0
    for k, at in enumerate(places(d)):  # two values a place, in turn: every value meets every kind of place
        for v in (HOSTILE[k % len(HOSTILE)], HOSTILE[(k + 3) % len(HOSTILE)]):
            check_open(folder, replaced(d, at, v))
            n += 1
    assert n > 400  # the walk reached the edit parameters, not only the top level


@pytest.mark.parametrize("at,value,words", [
    (("motions", 0, "edits", 0, "params", "fps"), -3, "frame rate"),
    (("motions", 0, "edits", 0, "params", "fps"), "fast", "frame rate"),
    (("motions", 0, "edits", 1, "params", "bands"), "abc", "\"bands\""),
    (("motions", 0, "edits", 1, "params", "bands", 0, 1), [1, 2], "band gains for lowerback.ry"),
    (("motions", 0, "edits", 1, "params", "bands", 0, 0), "nosuch.ry", "channels of the motion"),
    (("motions", 0, "edits", 2, "params", "mode"), "teleport", "\"mode\""),
    (("motions", 0, "edits", 3, "params", "stretch"), -1, "\"stretch\""),
    (("motions", 0, "edits", 1, "enabled"), "no", "\"enabled\""),
    (("motions", 0, "edits", 2, "params", "delta", 0), [1], "\"delta\""),
    (("motions", 0, "edits", 1, "params", "fft", 0, 1), 1.5, "\"fft\""),
])
def test_a_bad_edit_value_leaves_that_motion_out_with_one_line(saved, at, value, words):
    folder, d = saved
    assert [e["kind"] for e in d["motions"][0]["edits"]] == ["fps", "signal", "path", "footskate"]
    c, res = check_open(folder, replaced(d, at, value))
    assert res is not None and list(c.store.motions) == ["mix"], res  # the derived motion still opens
    assert len(res["errors"]) == 1 and words in res["errors"][0] and "motion 0 (a)" in res["errors"][0], res


@pytest.mark.parametrize("key,value", [("motions", 5), ("settings", [1, 2]), ("view", "zzz"),
                                       ("color_counter", "x"), ("averaged", {"a": 1})])
def test_a_bad_document_value_is_one_line_and_the_rest_opens(saved, key, value):
    folder, d = saved
    c, res = check_open(folder, {**d, key: value})
    words = f"expected \"{key}\""
    if key == "motions":  # nothing else to open but the averaged motions (left_stances', avg)
        assert res is not None and not c.store.motions and len(c.store.averaged) == 2
    else:
        assert res is not None and set(c.store.motions) == {"a", "mix"}
    assert [e for e in res["errors"] if words in e], res


def test_nothing_opened_fails_the_command_and_keeps_the_document(saved, tmp_path):
    folder, d = saved
    bad = {**d, "averaged": [], "motions": [replaced(m, ("source", "kind"), "warp") for m in d["motions"]]}
    (tmp_path / "x.mvproj").write_text(json.dumps(bad))
    c = Context(MotionStore(), cwd=str(folder))
    ok(c, "load 07.asf 07_02.amc as keep")
    r = run_line(c, f"open_project {tmp_path / 'x.mvproj'} discard")
    assert not r["ok"] and "nothing could be opened" in r["error"] and "motion 0 (a)" in r["error"], r
    assert "1 more problem" in r["error"] and "\n" not in r["error"]
    assert list(c.store.motions) == ["keep"]
    run = subprocess.run([sys.executable, "-m", "mocapviewer", "run", "-"], input="open_project x.mvproj\n",
                         capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert run.returncode == 2 and run.stdout == "" and "nothing could be opened" in run.stderr, run


def test_problems_of_a_project_that_opened_are_warnings(saved, tmp_path):
    folder, d = saved
    d = replaced(d, ("motions", 0, "edits", 0, "params", "fps"), -3)
    (folder / "w.mvproj").write_text(json.dumps(d))
    run = subprocess.run([sys.executable, "-m", "mocapviewer", "run", "-"], input="open_project w.mvproj\nlist\n",
                         capture_output=True, text=True, cwd=folder, timeout=120)
    assert run.returncode == 0 and run.stderr == "", run
    lines = run.stdout.splitlines()
    assert lines[0].startswith("opened w.mvproj: 1 motion(s)") and lines[1].startswith("warning: w.mvproj: motion 0 (a)")
    # the motion that opened, and the one that did not in its place (first), said why
    assert any("mix" in x for x in lines[2:]) and not [x for x in lines if x.startswith("error")]
    assert any(x.startswith("  a  not open") and "(edit 0: expected" in x for x in lines[2:]), lines


def _names_saved(path):
    d = json.loads(path.read_text())
    return [m.get("name") for m in d["motions"]], [a.get("name") for a in d["averaged"]]


@pytest.mark.parametrize("how", ["nan in a motion", "second motion of a name", "bad averaged data",
                                 "second averaged id"])
def test_a_record_that_cannot_open_is_kept_by_the_next_save(saved, how):
    """What could not open is written back by the next save (four ways it was dropped, with its
    edits or its data: a NaN in a motion's display, which the kept copy could not write; a
    second motion of a name; an averaged motion whose data or id is bad)."""
    folder, d = saved
    bad = json.loads(json.dumps(d))
    if how == "nan in a motion":
        bad["motions"][0]["display"]["offset"][0] = float("nan")
    elif how == "second motion of a name":
        bad["motions"].append(json.loads(json.dumps(bad["motions"][0])))
    elif how == "bad averaged data":
        import re
        bad["averaged"][0]["data"] = re.sub(r"(?m)^fps \S+", "fps 12O", bad["averaged"][0]["data"], count=1)
        assert "fps 12O" in bad["averaged"][0]["data"]
    else:
        bad["averaged"].append(json.loads(json.dumps(bad["averaged"][0])))
    (folder / "k.mvproj").write_text(json.dumps(bad))  # (Python's writer puts NaN as NaN)
    c = Context(MotionStore(), cwd=str(folder))
    r = run_line(c, "open_project k.mvproj")
    assert r["ok"] and r["result"]["errors"], r
    if "averaged" in how:  # listed, as a kept motion is
        assert "not open, kept in the project" in run_line(c, "print_averaged_motions")["text"]
    if how == "second motion of a name":  # under a name of its own, so close can drop it
        assert [u.name for u in c.store.doc.unopened] == [f"a (record {len(bad['motions']) - 1})"]
    ok(c, "save_project k2.mvproj")
    motions, averaged = _names_saved(folder / "k2.mvproj")
    want_m, want_a = [m["name"] for m in bad["motions"]], [a["name"] for a in bad["averaged"]]
    assert motions == want_m and averaged == want_a, (motions, averaged)
    back = json.loads((folder / "k2.mvproj").read_text())  # the record kept is written back whole
    if how == "nan in a motion":
        assert back["motions"][0]["display"]["offset"][0] == "nan"  # (JSON has no NaN: kept as text)
        back["motions"][0]["display"]["offset"][0] = bad["motions"][0]["display"]["offset"][0] = 0
        assert back["motions"][0] == bad["motions"][0]
    elif how == "second motion of a name":
        assert back["motions"][-1] == bad["motions"][-1]
    else:
        kept = 0 if how == "bad averaged data" else -1
        assert back["averaged"][kept] == bad["averaged"][kept]
    if how == "second averaged id":  # a new averaged motion takes no id a kept one has
        ids = [a["id"] for a in json.loads((folder / "k2.mvproj").read_text())["averaged"]]
        assert c.store.doc.next_averaged_id > max(ids)
    c3 = Context(MotionStore(), cwd=str(folder))  # and again: nothing lost on the second round either
    assert run_line(c3, "open_project k2.mvproj")["ok"]
    ok(c3, "save_project k3.mvproj")
    assert _names_saved(folder / "k3.mvproj") == (want_m, want_a)


@pytest.mark.parametrize("value", [float("inf"), "deep"])
def test_a_view_no_save_could_write_is_left_out_and_saves_work(saved, value):
    """A non-finite number or a 600-deep nesting in the view opened silently and then made
    every save fail ("a value is not a finite number", an internal RecursionError)."""
    folder, d = saved
    bad = json.loads(json.dumps(d))
    v = {}
    for _ in range(600):
        v = {"a": v}
    bad["view"]["x"] = value if value != "deep" else v
    (folder / "v.mvproj").write_text(json.dumps(bad))
    c = Context(MotionStore(), cwd=str(folder))
    r = run_line(c, "open_project v.mvproj")
    assert r["ok"] and any('expected "view"' in e for e in r["result"]["errors"]), r
    ok(c, "save_project v2.mvproj")
    assert set(c.store.motions) == {"a", "mix"}


def test_a_project_nested_too_deeply_or_of_schema_0_is_one_line(tmp_path):
    p = tmp_path / "deep.mvproj"
    p.write_text('{"format": "mocapviewer-project", "x": ' + "[" * 100000 + "]" * 100000 + "}")
    c = Context(MotionStore(), cwd=str(tmp_path))
    r = run_line(c, "open_project deep.mvproj")
    assert not r["ok"] and "nested too deeply" in r["error"] and "\n" not in r["error"], r
    p.write_text('{"format": "mocapviewer-project", "schema": -1}')
    r = run_line(c, "open_project deep.mvproj")
    assert not r["ok"] and "schema" in r["error"], r


@pytest.mark.parametrize("at,value,words", [(("motions", 0, "display", "visible"), "false", "expected a display"),
                                            (("motions", 0, "stances", "left"), [10, 9999999], "within 0..")])
def test_a_value_of_the_wrong_kind_is_not_read_as_another(saved, at, value, words):
    """"visible": "false" (a string) was read as shown; stance frames past the motion's end
    were taken (left_stances refuses them): each is now a record that cannot open, kept."""
    folder, d = saved
    c, res = check_open(folder, replaced(d, at, value))
    assert res is not None and any(words in e for e in res["errors"]), res
    assert "a" not in c.store.motions and [u.name for u in c.store.doc.unopened] == ["a"]
